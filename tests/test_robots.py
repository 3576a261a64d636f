"""Your own biped: robots of example-robot-data and synthetic URDFs through every layer.

What is checked, and the mutation that breaks each check:

* the model is Pinocchio's: M(q) and the joint order of ``load_robot`` equal
  ``pin.buildModelFromUrdf``'s (a massless link's inertia zeroed, as rotto once did, or the
  graph's joints in file order: :func:`test_model_is_plain_pinocchio`,
  :func:`test_an_altered_model_is_refused_at_load`);
* real robots that Pinocchio loads are not refused (round-off and massless links noted);
* feet, soles and point feet from geometry against closed forms (a box's corners, a disc's
  radius, a sphere's point), a sole that must lie in its frame's plane;
* the mirror map: pairs by name, signs from the axes, verified (a sign flipped in a given map
  is refused); a step whose end is its start is refused;
* the spec: TOML round trip, ``rotto robot show --json`` and ``init``, clear errors;
* the thesis's method on Bolt: the ladder from its sagittal stage to 9 DOF, the point-foot
  moment of the planar stage equal to the rate of change of the angular momentum about the
  foot (an independent computation), a feasible 3-D step; Talos: a step of non-zero length
  judged on its mesh's sole.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ballistic import Gait, StepProblem, feasibility
from ballistic.errors import ProblemError
from ballistic.ladder import run_ladder
from rotto_dyn import RobotSpec, SpecError, load_robot, mirror_configuration
from rotto_dyn.errors import UnknownJointError, URDFError
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import RobotModel
from rotto_dyn.sources import erd_robot
from rotto_dyn.symmetry import pair_names
from walking.cli import main

#: rotto's model against Pinocchio's parser on the same file: the same numbers
RTOL_SAME = 1e-12
SEED = 20261224
#: robots of example-robot-data that Pinocchio loads (rotto refused three of them once)
ERD_BIPEDS = ("bolt", "talos_legs", "talos", "romeo", "icub", "human", "g1")


def plain(name: str) -> pin.Model:
    """Pinocchio's own model of an example-robot-data robot's URDF, free-flyer root, with
    the joints rotto's ``talos_legs`` locks reduced at the same values."""
    robot = erd_robot(name)
    model = pin.buildModelFromUrdf(str(robot.urdf), pin.JointModelFreeFlyer())
    if robot.legs_only:
        locked = load_robot(name).locked
        q = pin.neutral(model)
        for joint, value in locked.items():
            q[model.joints[model.getJointId(joint)].idx_q] = value
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], q)
    return model


@pytest.mark.parametrize("name", ERD_BIPEDS)
def test_model_is_plain_pinocchio(name: str) -> None:
    """Joint order and names as Pinocchio's; M(q) and RNEA equal to 1e-12 at seeded random
    states (Bolt's massless feet keep their rotational inertia; Talos's torso comes after its
    legs, as in Pinocchio)."""
    robot = load_robot(name)
    ref = plain(name)
    assert list(robot.model.names) == list(ref.names)
    rng = np.random.default_rng(SEED)
    data = ref.createData()
    for _ in range(10):
        q = pin.randomConfiguration(ref, -np.ones(ref.nq), np.ones(ref.nq))
        v, a = rng.normal(size=ref.nv), rng.normal(size=ref.nv)
        M = robot.mass_matrix(q)
        upper = np.triu(pin.crba(ref, data, q))
        M_ref = upper + np.triu(upper, 1).T
        assert np.max(np.abs(M - M_ref)) <= RTOL_SAME * np.max(np.abs(M_ref))
        tau = robot.rnea(q, v, a)
        tau_ref = pin.rnea(ref, data, q, v, a)
        assert np.max(np.abs(tau - tau_ref)) <= RTOL_SAME * np.max(np.abs(tau_ref))


def test_an_altered_model_is_refused_at_load(monkeypatch: pytest.MonkeyPatch) -> None:
    """rotto's old rule (a link of mass 0 has no inertia) differs from Pinocchio's on Bolt's
    feet: the load says so instead of answering wrong."""
    from rotto_dyn import model as model_module
    from rotto_dyn import urdf_graph

    original = urdf_graph.link_inertia

    def zeroed(link: object) -> pin.Inertia:
        inertial = getattr(link, "inertial", None)
        if inertial is not None and not inertial.mass:
            return pin.Inertia.Zero()
        return original(link)

    monkeypatch.setattr(model_module, "link_inertia", zeroed)
    monkeypatch.setattr(urdf_graph, "link_inertia", zeroed)
    with pytest.raises(URDFError, match="differs from Pinocchio's URDF parser's"):
        load_robot("bolt")


def test_real_robots_load_with_what_was_accepted_noted() -> None:
    """iCub's 2.4e-35 kg m^2 of round-off, Romeo's massless finger links, the human model's
    virtual links: loaded, each noted."""
    icub = load_robot("icub")
    assert any("round-off" in n and "head" in n for n in icub.notes)
    romeo = load_robot("romeo")
    assert any("LFinger11Link" in n and "mass 0" in n for n in romeo.notes)
    human = load_robot("human")
    assert any("no <inertial>" in n for n in human.notes)


# ---------------------------------------------------------------------- synthetic bipeds
LEG = """
  <link name="{side}_thigh">
    <inertial><origin xyz="0 0 -0.2"/><mass value="2"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="{side}_shank">
    <inertial><origin xyz="0 0 -0.2"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="{side}_foot">
    <inertial><origin xyz="0.03 0 0.02"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
    <collision><origin xyz="{fx} 0 {fz}"/><geometry>{foot}</geometry></collision>
  </link>
  <joint name="{side}_hip" type="revolute"><parent link="pelvis"/><child link="{side}_thigh"/>
    <origin xyz="0 {y} 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="20"/></joint>
  <joint name="{side}_hip_roll" type="revolute"><parent link="{side}_thigh"/>
    <child link="{side}_shank"/><origin xyz="0 0 -0.4"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="50" velocity="20"/></joint>
  <joint name="{side}_ankle" type="revolute"><parent link="{side}_shank"/>
    <child link="{side}_foot"/><origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="50" velocity="20"/></joint>
"""


def biped(tmp_path: Path, foot: str, fx: float = 0.03, fz: float = -0.0, names: str = "lr") -> Path:
    """A small 3-D biped whose feet carry the collision ``foot``; sides named
    ``left``/``right`` (``names="lr"``) or ``l``/``r`` (``"l_"``)."""
    sides = {"lr": ("left", "right"), "l_": ("l", "r")}[names]
    legs = "".join(
        LEG.format(side=s, y=y, foot=foot, fx=fx, fz=fz)
        for s, y in zip(sides, (0.1, -0.1), strict=True)
    )
    text = (
        '<?xml version="1.0"?>\n<robot name="test_biped">\n  <link name="pelvis">\n'
        '    <inertial><mass value="8"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.06"/></inertial>\n'
        f"  </link>{legs}</robot>\n"
    )
    path = tmp_path / f"biped_{abs(hash(foot)) % 10**6}_{names}.urdf"
    path.write_text(text)
    return path


def test_a_box_foot_is_a_flat_sole_with_its_corners(tmp_path: Path) -> None:
    """A 0.2 x 0.1 m box whose bottom face is the foot frame's z = 0 plane, 3 cm ahead: the
    sole's corners are (0.03 +- 0.1, +-0.05); feet and base inferred."""
    robot = load_robot(biped(tmp_path, '<box size="0.2 0.1 0.04"/>', fx=0.03, fz=0.02))
    assert robot.spec.base == "free_flyer" and robot.spec.feet == {
        "left": "left_foot",
        "right": "right_foot",
    }
    sole = robot.spec.foot_contact("left").polygon
    want = {(0.13, 0.05), (-0.07, 0.05), (-0.07, -0.05), (0.13, -0.05)}
    assert len(sole) == 4
    assert {tuple(np.round(c, 12)) for c in sole} == want


def test_a_disc_foot_and_a_ball_foot(tmp_path: Path) -> None:
    """A vertical cylinder of radius 5 cm standing on the frame's plane: a 32-gon with every
    corner 5 cm from its axis; a sphere: a point foot pivoting about three axes (the robot is
    3-D: it has a roll joint)."""
    disc = load_robot(biped(tmp_path, '<cylinder radius="0.05" length="0.02"/>', fx=0.0, fz=0.01))
    sole = disc.spec.foot_contact("right").polygon
    assert len(sole) == 32
    assert np.allclose(np.hypot(sole[:, 0], sole[:, 1]), 0.05, rtol=0, atol=1e-12)
    ball = load_robot(biped(tmp_path, '<sphere radius="0.03"/>', fx=0.0, fz=0.0))
    contact = ball.spec.foot_contact("left")
    assert contact.kind == "point" and contact.pivot == ("pitch", "roll", "yaw")


def test_a_sole_below_its_frame_gets_a_frame_of_its_own(tmp_path: Path) -> None:
    """The box's bottom 2 cm under the foot link's frame: a frame is added on the sole
    (``left_foot_sole``, 2 cm below), the foot is that frame, and the stance model stands on
    it: the foot link 2 cm above the ground; Pinocchio's joints unchanged."""
    path = biped(tmp_path, '<box size="0.2 0.1 0.04"/>', fz=0.0)
    robot = load_robot(path)
    assert robot.spec.feet == {"left": "left_foot_sole", "right": "right_foot_sole"}
    parent, xyz = robot.spec.frames["left_foot_sole"]
    assert parent == "left_foot" and np.allclose(xyz, (0.0, 0.0, -0.02), rtol=0, atol=1e-15)
    assert "frames added on them" in robot.spec.sources["contacts"]
    st = robot.stance("left")
    assert st.frame_placement(st.neutral(), "left_foot").translation[2] == pytest.approx(0.02)
    ref = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    assert list(robot.model.names) == list(ref.names)


def test_a_given_sole_must_be_convex_and_under_its_foot(tmp_path: Path) -> None:
    path = biped(tmp_path, '<box size="0.2 0.1 0.04"/>', fz=0.02)
    base = load_robot(path).spec
    with pytest.raises(SpecError, match="not convex"):
        base.with_(
            contacts={
                s: base.foot_contact(s).__class__(
                    "flat", ((0.1, 0.05), (-0.1, -0.05), (-0.1, 0.05), (0.1, -0.05))
                )
                for s in ("left", "right")
            }
        )
    far = {
        s: base.foot_contact(s).__class__("flat", ((0.5, 0.5), (0.4, 0.5), (0.4, 0.4)))
        for s in ("left", "right")
    }
    with pytest.raises(SpecError, match="outside the foot's geometry"):
        load_robot(base.with_(contacts=far))


@pytest.mark.parametrize(
    ("names", "expected"),
    [
        (["leg_left_1_joint", "leg_right_1_joint", "torso"], "left/right"),
        (["l_hip", "r_hip", "neck"], "l_/r_"),
        (["LLEG_HIP", "RLEG_HIP", "WAIST"], "L/R prefix"),
        (["FL_HAA", "FR_HAA"], "FL/FR"),
        (["hip_l", "hip_r", "knee_l", "knee_r"], "_l/_r"),
        (["LEFT_HIP_X", "RIGHT_HIP_X", "SPINE_Z"], "LEFT/RIGHT"),
    ],
)
def test_naming_rules_pair_the_common_conventions(names: list[str], expected: str) -> None:
    rule, pairs, label = pair_names(names)
    assert rule is not None and label == expected
    assert pairs[names[0]] == names[1] and pairs[names[1]] == names[0]


def test_mirror_map_of_bolt_pairs_front_left_and_front_right() -> None:
    """FL_*/FR_*: the abduction (roll) reverses, the flexions (pitch) keep their sign; the
    mirror image of a random configuration is not itself (it was, with left_/right_ only)."""
    bolt = load_robot("bolt")
    mirror = bolt.spec.mirror
    assert mirror is not None
    assert mirror["FL_HAA"] == ("FR_HAA", -1.0)
    assert mirror["FL_HFE"] == ("FR_HFE", 1.0) and mirror["FL_KFE"] == ("FR_KFE", 1.0)
    rng = np.random.default_rng(SEED)
    q = bolt.neutral()
    for name in bolt.actuated_joint_names:
        bolt.set_joint(q, name, float(rng.uniform(-0.5, 0.5)))
    assert np.max(np.abs(mirror_configuration(bolt, q) - q)) > 0.1


def test_a_mirror_map_that_does_not_mirror_is_refused() -> None:
    bolt = load_robot("bolt")
    assert bolt.spec.mirror is not None
    wrong = dict(bolt.spec.mirror)
    wrong["FL_HFE"] = ("FR_HFE", -1.0)
    wrong["FR_HFE"] = ("FL_HFE", -1.0)
    with pytest.raises(SpecError, match="does not mirror"):
        load_robot(bolt.spec.with_(mirror=wrong, sources={}))


def test_a_step_whose_end_is_its_start_is_refused() -> None:
    bolt = load_robot("bolt")
    st = bolt.stance("left", pivot=("pitch",))
    q0 = st.neutral()
    for name in st.joint_names:
        st.set_joint(q0, name, 0.2 if "KFE" in name else -0.1)
    with pytest.raises(ProblemError, match="the step has no length"):
        StepProblem(st, q0, q0.copy(), 0.3, check_posture=False)


# ---------------------------------------------------------------------- the spec
def test_spec_round_trips_through_toml(tmp_path: Path) -> None:
    robot = load_robot("talos_legs")
    path = tmp_path / "talos.toml"
    path.write_text(robot.spec.to_toml())
    again = RobotSpec.from_toml(path)
    assert again == robot.spec
    assert load_robot(path).parameters_hash == robot.parameters_hash


@pytest.mark.parametrize(
    ("change", "error", "match"),
    [
        ({"feet": {"left": "left_sole_lnk", "right": "right_sole_link"}}, SpecError,
         "did you mean"),
        ({"feet": {"left": "left_sole_link"}}, SpecError, "exactly two feet"),
        ({"gravity": 0.0}, SpecError, "gravity"),
        ({"slope": math.pi / 2}, SpecError, "slope"),
        ({"armature": {"leg_left_4_joint": -0.1}}, SpecError, "armature"),
        ({"armature": {"leg_left_4_joint": math.nan}}, SpecError, "armature"),
        ({"locked": {"no_such_joint": 0.0}}, UnknownJointError, "no_such_joint"),
        ({"base": "fixed", "feet": {"left": "left_sole_link", "right": "right_sole_link"}},
         SpecError, "fixed base"),
    ],
)  # fmt: skip
def test_a_spec_that_does_not_match_its_urdf_is_refused(
    change: dict[str, object], error: type[Exception], match: str
) -> None:
    with pytest.raises(error, match=match):
        load_robot("talos_legs", **change)


def test_robot_show_json_and_init(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robot", "show", "bolt", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["feet"] == {"left": "FL_FOOT", "right": "FR_FOOT"}
    assert {"joint": "FL_HAA", "mirror": "FR_HAA", "sign": -1.0} in doc["mirror"]["pairs"]
    assert doc["contacts"]["left"]["kind"] == "point"
    assert [s["dofs"] for s in doc["ladder"]] == [5, 8, 9]
    out = tmp_path / "bolt.toml"
    assert main(["robot", "init", "bolt", "-o", str(out)]) == 0
    assert load_robot(out).spec == load_robot("bolt").spec.with_(
        urdf=load_robot(out).spec.urdf, sources=load_robot(out).spec.sources
    )
    assert main(["robot", "init", "bolt", "-o", str(out)]) == 3  # exists: --force
    capsys.readouterr()


# ---------------------------------------------------------------------- the thesis's method
@pytest.fixture(scope="module")
def bolt_ladder() -> list:  # type: ignore[type-arg]
    return run_ladder(load_robot("bolt"))


def test_bolt_ladder_reaches_all_leg_joints_with_a_feasible_step(bolt_ladder: list) -> None:  # type: ignore[type-arg]
    """Sagittal (5 DOF, the point foot a pitch hinge) -> + hip abductions and the pivot's
    roll (8) -> + the pivot's yaw (9): every stage converges with a step of non-zero length;
    the planar stages need a moment no point foot gives, the last needs none and is
    feasible."""
    names = [s.name for s in bolt_ladder]
    assert names == ["2d-step", "2d-length", "2d-bending", "3d-roll", "3d-yaw"]
    assert all(s.converged and s.problem.step_length > 0.05 for s in bolt_ladder)
    first, last = bolt_ladder[0], bolt_ladder[-1]
    assert first.report is not None and "point-foot moment" in first.report.failed_checks
    assert last.report is not None and last.report.feasible, last.report.failures
    assert last.report.point_moment_axes == []


def test_point_foot_moment_is_the_rate_of_angular_momentum(bolt_ladder: list) -> None:  # type: ignore[type-arg]
    """The moment the planar stage's hinge carries about the foot point equals
    dL/dt - c x (m g) about that fixed point, from the sampled motion's angular momentum
    differenced in time (Pinocchio's centroidal momentum, not the RNEA the report uses)."""
    stage = bolt_ladder[0]
    gait, report = stage.gait, stage.report
    st = gait.stance_model()
    L = np.array(
        [st.angular_momentum_about(q, v, np.zeros(3)) for q, v in zip(gait.q, gait.v, strict=True)]
    )
    h = float(gait.t[1] - gait.t[0])
    dL = (L[2:] - L[:-2]) / (2 * h)
    g = st.model.gravity.linear
    gravity_moment = np.array([np.cross(st.com(q), st.total_mass * g) for q in gait.q[1:-1]])
    ground = dL - gravity_moment
    reported = report.samples["moment"][1:-1]
    held = [0, 2]  # roll and yaw: the hinge turns about pitch only
    scale = float(np.max(np.abs(ground[:, held])))
    assert scale > 0.1  # the robot's weight beside the foot: a real moment
    assert np.max(np.abs(ground[:, held] - reported[:, held])) < 1e-3 * scale
    assert report.point_moment == pytest.approx(
        float(np.max(np.linalg.norm(report.samples["moment"][:, held], axis=1))), rel=1e-12
    )


def test_a_bolt_gait_file_plays_and_checks_without_its_urdf(
    bolt_ladder: list, tmp_path: Path
) -> None:  # type: ignore[type-arg]
    gait = bolt_ladder[-1].gait
    path = tmp_path / "bolt.h5"
    gait.save(path)
    loaded = Gait.load(path)
    robot = RobotModel(RobotSpec.from_dict(loaded.robot_spec), text=loaded.urdf_text)
    assert robot.parameters_hash == gait.parameters_hash and robot.path is None
    assert feasibility(loaded).feasible


def test_talos_step_is_judged_on_its_real_sole() -> None:
    """Talos's sole comes from its collision mesh (a convex hull of some 0.03 m^2 around the
    sole frame, not a point); a sagittal step of non-zero length converges and its centre of
    pressure is measured against that polygon."""
    from ballistic.ladder import LadderGoals, plan
    from ballistic.solve import solve_step

    talos = load_robot("talos_legs")
    contact = talos.spec.foot_contact("left")
    sole = contact.polygon
    area = 0.5 * abs(
        np.sum(sole[:, 0] * np.roll(sole[:, 1], -1) - np.roll(sole[:, 0], -1) * sole[:, 1])
    )
    assert contact.kind == "flat" and 0.02 < area < 0.04
    from rotto_dyn.geometry import polygon_margin

    assert polygon_margin(sole, np.zeros(2)) > 0.05  # the frame well inside its sole
    p = plan(talos, "left", LadderGoals(start_step_length=0.1, step_time=0.5))
    q0 = p.posture(p.start, 0.0)
    problem = StepProblem(p.stance, q0, leg_swapped(p.stance, q0), p.T)
    assert problem.step_length == pytest.approx(0.2, abs=1e-9)  # behind to ahead
    res = solve_step(problem, "auto")
    assert res.converged
    report = feasibility(Gait.from_solution(problem, res, replay="auto"))
    assert report.cop_margin is not None and report.cop is not None
    assert report.cop_margin == pytest.approx(polygon_margin(sole, report.cop), abs=1e-12)


def test_continuous_joints_through_every_layer(tmp_path: Path) -> None:
    """A biped whose hips are continuous (nq != nv): its model is Pinocchio's, its battery
    holds, its stance models have one angle per joint (the chart), a mirrored ballistic step
    of non-zero length is solved on them, saved with the robot, judged and shown."""
    import warnings

    from ballistic.solve import solve_step
    from rotto_dyn import run_battery
    from walking.viz import Motion, export_html

    text = biped(tmp_path, '<sphere radius="0.02"/>', fx=0.0).read_text()
    text = text.replace(
        '<joint name="left_hip" type="revolute">', '<joint name="left_hip" type="continuous">'
    )
    text = text.replace(
        '<joint name="right_hip" type="revolute">', '<joint name="right_hip" type="continuous">'
    )
    path = tmp_path / "continuous.urdf"
    path.write_text(text)
    robot = load_robot(path)
    assert robot.nq == robot.nv + 3  # the free flyer's quaternion, two (cos, sin) hips
    assert list(robot.model.names) == list(
        pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer()).names
    )
    assert all(r.passed for r in run_battery(robot, 3))
    assert robot.spec.mirror is not None and robot.spec.mirror["left_hip"] == ("right_hip", 1.0)
    st = robot.stance("left", lock={"left_hip_roll": 0.0, "right_hip_roll": 0.0}, pivot=("pitch",))
    assert st.nq == st.nv
    q0 = st.neutral()
    for name, value in (("left_ankle", 0.15), ("left_hip", -0.15), ("right_hip", 0.15),
                        ("right_ankle", -0.15)):  # fmt: skip
        st.set_joint(q0, name, st.joint_map()[name][1] * value)
    problem = StepProblem(st, q0, leg_swapped(st, q0), 0.4, check_posture=False)
    assert problem.step_length > 0.1
    res = solve_step(problem, "ms")
    assert res.converged
    gait = Gait.from_solution(problem, res, replay="auto")
    gait.save(tmp_path / "step.h5")
    loaded = Gait.load(tmp_path / "step.h5")
    assert loaded.stance_model().nq == st.nq
    assert feasibility(loaded).joint_torque_residual < 1e-6
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert export_html(Motion.from_gait(loaded, duration=0.8), tmp_path / "c.html") > 500_000


# ---------------------------------------------------------------------- hostile specs
def _hypothesis():  # type: ignore[no-untyped-def]
    hypothesis = pytest.importorskip("hypothesis")
    return hypothesis, hypothesis.strategies


_hyp, _st = _hypothesis()
_scalars = _st.one_of(
    _st.none(), _st.booleans(), _st.integers(-3, 3), _st.floats(allow_nan=True),
    _st.text(max_size=12), _st.sampled_from(["left", "right", "flat", "point", "pitch", "FL_FOOT"]),
)  # fmt: skip
_values = _st.recursive(
    _scalars,
    lambda inner: _st.lists(inner, max_size=4) | _st.dictionaries(_st.text(max_size=8), inner),
    max_leaves=12,
)
_KEYS = [
    *("name", "urdf", "base", "gravity", "slope", "feet", "mirror", "limits", "locked"),
    *("armature", "ladder", "frames", "package_dirs", "sources", "format", "version"),
]


@_hyp.settings(max_examples=150, deadline=None)
@_hyp.given(
    changes=_st.dictionaries(_st.sampled_from(_KEYS), _values, max_size=4),
)
def test_a_hostile_spec_is_a_spec_error_or_a_spec(changes: dict[str, object]) -> None:
    """Any plain data, in place of any of a valid spec's entries: a SpecError naming the
    problem, or a spec that writes itself back equal; never another exception."""
    base = load_robot("bolt").spec.as_dict()
    data = {**base, **changes}
    try:
        spec = RobotSpec.from_dict(data, "fuzzed")
    except SpecError:
        return
    assert RobotSpec.from_dict(spec.as_dict(), "again") == spec


#: a stance or floating model's mass matrix with the spec's armature, less the same model's
#: without it, against the armature on the motors' diagonal (round-off of one crba)
ATOL_ARMATURE = 1e-12
#: a passive swing's energy (kinetic with the rotors' ``I_a q'^2 / 2``) over 1 s [J]: the
#: integrator's tolerance (rtol 1e-10)
ATOL_SWING_ENERGY = 1e-6


def test_the_specs_armature_reaches_the_stance_and_floating_models() -> None:
    """A spec's armature (rotor inertia through the gearbox) is each motor's: the stance
    models (one per foot, the joints traversed from the foot) and the floating models that
    walkers and the compliant ground build carry it, by joint name, as ``I_a`` on the
    joint's diagonal entry of ``M(q)`` and nothing else; a passive swing of the stance model
    then conserves the energy with the rotors' kinetic energy in it. (It was once dropped:
    a walk with armature ran without it, silently.)"""
    from rotto_dyn.compliant import planar_floating
    from rotto_dyn.hybrid import Mode, SimulationSettings, simulate

    armature = {"left_knee_pitch": 0.05, "right_hip_pitch": 0.02}
    robot = load_robot("five_mass", armature=armature)
    bare = load_robot("five_mass")
    rng = np.random.default_rng(SEED)
    models = [(robot.stance(side), bare.stance(side)) for side in ("left", "right")] + [
        (planar_floating(robot, "sagittal"), planar_floating(bare, "sagittal"))
    ]
    for body, reference in models:
        expected = np.zeros(body.nv)
        for name, value in armature.items():
            expected[body.idx_v(name)] = value
        assert expected.sum() == pytest.approx(sum(armature.values()))
        for _ in range(3):
            q = rng.uniform(-0.4, 0.4, body.nq)
            added = body.mass_matrix(q) - reference.mass_matrix(q)
            np.testing.assert_allclose(added, np.diag(expected), atol=ATOL_ARMATURE)
    stance = robot.stance("left")
    s = SimulationSettings(dt_log=1e-2, rtol=1e-10, atol=1e-10, method="DOP853")
    log = simulate({"swing": Mode("swing", stance)}, "swing", rng.uniform(-0.3, 0.3, 5),
                   rng.uniform(-1.0, 1.0, 5), 1.0, settings=s)  # fmt: skip
    assert log.status == "completed"
    assert np.ptp(log.energy) < ATOL_SWING_ENERGY
    rotors = 0.5 * sum(v * log.v[0, stance.idx_v(n)] ** 2 for n, v in armature.items())
    assert rotors > 1e-3  # the rotors' share of the energy is not negligible here
