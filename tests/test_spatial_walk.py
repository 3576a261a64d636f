"""ROTTO walking in 3-D, the sagittal step paced by the frontal rocking (thesis section 5.4.2),
on rotto's ground and, through the same controller, on MuJoCo's."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from rotto_dyn.params import gravity
from walking.errors import ControllerError
from walking.setpoints import StepSchedule
from walking.walkers.spatial import Rotto3D
from walking.walkers.spatial.controller import Pacing, StepShape
from walking.walkers.spatial.frontal import FALL_TILT
from walking.walkers.spatial.measures import WalkRun, segments
from walking.walkers.spatial.measures import summary as walk_summary
from walking.walkers.spatial.walk import pushed, walk
from walking.walkers.walker import Push, parse_push

if os.environ.get("CI"):
    import mujoco  # noqa: F401  (a dev dependency: under CI its absence fails the run)
else:
    pytest.importorskip("mujoco")

#: the frontal energy set point [J] and the length of the walks [s]; the walks start at
#: LOW and are raised to HS at RAISE [s]. A short walk that shows all of it (measured, rotto
#: and MuJoCo: the first forward step at 3.6 and 4.4 s, H 1.24 and 1.22 J over the 3 s
#: before the raise, 1.49 and 1.50 J over the last 3 s; 24 and 23 forward steps in 15 s, 22
#: and 21 in 14 s): the 20 s walk of the issue, raised at 11 s, had the same speeds within
#: 5 % and 34 forward steps
HS, DURATION = 1.5, 15.0
LOW, RAISE = 1.3, 8.0
#: the issue's count of steps
STEPS = 20
#: MuJoCo's forward speed within this of rotto's, relative (the issue's 30 %)
SPEED = 0.30
#: the reaching law's mean energy over the last 4 s against its set point, relative
#: (measured: 0.7 % below, 3 s after the raise to 7 s after it)
ENERGY = 0.05
#: the push the walk goes through [N s] (forward, at the torso's centre of mass), and when
#: [s]: its centre of mass sped up by ``P / m``, 0.14 m/s, twice the walk's speed
PUSH, PUSH_AT = 3.0, 5.0
#: the swing sole clears the ground by at least this on most steps [m]
LIFT = 5e-3


@pytest.fixture(scope="module")
def robot() -> Rotto3D:
    return Rotto3D("wood")


@pytest.fixture(scope="module")
def ours(robot: Rotto3D) -> WalkRun:
    return walk(robot, RAISED, DURATION, pushes=PUSHES)


#: the set points of the walks, and their push
RAISED = StepSchedule((LOW, HS), (0.0, RAISE))
PUSHES = (Push(PUSH_AT, PUSH),)


def faster_after_the_raise(run: WalkRun) -> None:
    """The energy set point raised, the robot walks faster with longer steps (thesis section
    5.4.2): over each segment's last 3 s (:func:`walking.walkers.spatial.measures.segments`)."""
    before, after = segments(run)
    assert before["setpoint_J"] == LOW and after["setpoint_J"] == HS
    assert after["speed_m_s"] > before["speed_m_s"] > 0
    assert after["step_length_m"] > before["step_length_m"]
    assert after["mean_energy_J"] > before["mean_energy_J"]


def walks(run: WalkRun, robot: Rotto3D) -> None:
    """No fall, 20 steps forward or more on alternating feet, the swing sole lifted, the
    robot moving forward and not turning away, every leg joint within its URDF range."""
    log = run.log
    assert not robot.outside_limits(log.q)
    assert log.status == "completed", log.message
    assert len(run.forward_steps) >= STEPS
    sides = [s.side for s in run.steps]
    assert all(a != b for a, b in zip(sides, sides[1:], strict=False))
    assert np.median([s.lift for s in run.forward_steps]) > LIFT
    assert run.com[-1, 0] - run.com[0, 0] > STEPS * 0.02
    assert run.speed(DURATION / 2) > 0
    assert np.max(np.abs(log.q[:, 4:6])) < FALL_TILT
    assert abs(log.q[-1, 3]) < math.radians(10.0)


def test_rotto_walks_forward_from_standing(robot: Rotto3D, ours: WalkRun) -> None:
    """From standing, pushed forward on the way (:func:`walked_through`), faster at the
    raised energy, at its energy, carried by its feet."""
    walks(ours, robot)
    faster_after_the_raise(ours)
    late = ours.log.t > DURATION - 4.0
    assert abs(ours.H[late].mean() - HS) < ENERGY * HS
    # the support foot carries the robot: the vertical reactions' time-mean is the weight
    weight = robot.mass * gravity()
    mean = np.trapezoid(ours.normal.sum(axis=1), ours.log.t) / ours.log.t[-1]
    assert mean == pytest.approx(weight, rel=1e-2)


def test_mujoco_walks_too_at_a_speed_near_rotto_s(robot: Rotto3D, ours: WalkRun) -> None:
    from walking.walkers.spatial.mujoco_engine import MujocoRotto
    from walking.walkers.spatial.mujoco_engine import walk as walk_mujoco

    theirs = walk_mujoco(MujocoRotto(robot), RAISED, DURATION, pushes=PUSHES)
    walks(theirs, robot)
    walked_through(theirs)
    faster_after_the_raise(theirs)
    since = DURATION / 2
    assert theirs.speed(since) == pytest.approx(ours.speed(since), rel=SPEED)


def test_bad_walk_inputs_are_refused(robot: Rotto3D) -> None:
    with pytest.raises(ControllerError, match="duration"):
        walk(robot, HS, 0.0)
    with pytest.raises(ControllerError, match="set point"):
        walk(robot, -1.0, 1.0)
    with pytest.raises(ControllerError, match="unknown frontal law"):
        walk(robot, HS, 1.0, law="bang-bang")
    with pytest.raises(ControllerError, match="step amplitude"):
        StepShape(amplitude=0.0)
    with pytest.raises(ControllerError, match="knee"):
        StepShape(knee=-0.1)
    with pytest.raises(ControllerError, match="pitch damping"):
        StepShape(pitch_damping=-0.1)
    with pytest.raises(ControllerError, match="pacing"):
        Pacing(tau_r=0.0)
    with pytest.raises(ControllerError, match="r_min"):
        Pacing(r_min=1.0)


def test_a_push_changes_the_momentum_by_its_impulse(robot: Rotto3D) -> None:
    """The push's velocity change ``M^-1 J^T P``: the robot's linear momentum changes by
    ``P`` and its angular momentum about the pushed point not at all (impulse-momentum)."""
    import pinocchio as pin

    body = robot.body
    rng = np.random.default_rng(15)
    q = robot.equilibrium(robot.bent())
    q[robot.legs] += rng.normal(0.0, 0.05, len(robot.legs))
    v = rng.normal(0.0, 0.2, body.nv)
    push = Push(1.0, 4.0, math.radians(30.0))
    P = push.vector(float(q[3]))
    after = pushed(robot, q, v, P)
    h0 = pin.computeCentroidalMomentum(body.model, body.data, q, v).linear.copy()
    h1 = pin.computeCentroidalMomentum(body.model, body.data, q, after).linear.copy()
    np.testing.assert_allclose(h1 - h0, P, atol=1e-9)
    torso = body.frame_placement(q, "torso")
    point = torso.act(robot.robot.link_inertias["torso"].lever)
    L0, L1 = (body.angular_momentum_about(q, w, point) for w in (v, after))
    np.testing.assert_allclose(L1 - L0, 0.0, atol=1e-9)
    # 90 deg is to the robot's left
    np.testing.assert_allclose(
        Push(1.0, 2.0, math.radians(90.0)).vector(0.0), [0.0, 2.0, 0.0], atol=1e-12
    )


def test_bad_pushes_are_refused(robot: Rotto3D) -> None:
    assert parse_push("8:3:90") == Push(8.0, 3.0, math.radians(90.0))
    assert parse_push("8:3") == Push(8.0, 3.0)
    for bad in ("8", "8:x", "1:2:3:4"):
        with pytest.raises(ControllerError, match="T:N"):
            parse_push(bad)
    with pytest.raises(ControllerError, match="positive"):
        Push(0.0, 1.0)
    with pytest.raises(ControllerError, match="finite"):
        Push(1.0, math.inf)
    with pytest.raises(ControllerError, match="after the walk's end"):
        walk(robot, HS, 1.0, pushes=[Push(2.0, 1.0)])


def walked_through(run: WalkRun) -> None:
    """The push at :data:`PUSH_AT` is walked through: no fall, stepping forward after it
    (measured, rotto: 20 forward steps after it; MuJoCo: 21). Without the support ankle's
    pitch damping a 3 N s push at 8 s toppled the robot backwards 1.8 s after (the rebound
    off its toes)."""
    (row,) = walk_summary(run, "run", 0.0)["pushes"]
    assert run.log.status == "completed", run.log.message
    assert row["outcome"] == "walked on" and row["steps_after"] >= 5
    assert row["speed_after_m_s"] > 0  # from 8 to 11 s
    assert [e.guard for e in run.log.events].count("push0") == 1


def test_rotto_walks_through_a_forward_push(ours: WalkRun) -> None:
    walked_through(ours)


def test_the_thesis_table_computes_its_verdicts() -> None:
    """Each figure beside section 5.4.2's, its difference and a verdict within 30 %; a known
    reason beside a figure that differs (figures of the 2.1 J walk, as a dict)."""
    from walking.walkers.spatial.measures import thesis_rows

    m = {"step_length_m": 0.081, "foot_lift_m": 0.034, "knee_deg": 34.0}
    m |= {"support_leg_deg": 6.7, "speed_m_s": 0.134}
    rows = {r.quantity: r.to_dict() for r in thesis_rows(m)}
    assert rows["step_length_m"]["difference"] == pytest.approx(-0.1)
    assert rows["step_length_m"]["verdict"] == "agrees"
    assert rows["foot_lift_m"]["verdict"] == "agrees"  # +13 %
    assert rows["knee_deg"]["verdict"] == "differs" and "scuff" in rows["knee_deg"]["why"]
    assert rows["support_leg_deg"]["verdict"] == "differs"  # +123 %
    assert rows["speed_km_h"]["ours"] == pytest.approx(0.4824)
    assert rows["speed_km_h"]["verdict"] == "agrees"  # -3.5 % of the thesis's top speed
    slow = {r.quantity: r.to_dict() for r in thesis_rows(m | {"speed_m_s": 0.05})}
    assert slow["speed_km_h"]["verdict"] == "below"


#: a step map moved to another place and heading against the step map where it was:
#: the integrator's steps follow the state's size, so the two agree to its tolerance's
#: order, not exactly (measured below 1e-5; the moves are 0.1-0.3 m and rad)
INVARIANCE = 1e-4


def test_the_step_map_cannot_feel_where_the_robot_stands_or_heads(
    robot: Rotto3D, ours: WalkRun
) -> None:
    """The stride map's reduction (walking.walkers.spatial.stride): the pelvis's place on the
    ground and its heading are left out because the flat ground cannot feel them. The same
    step from the walk's state moved 0.3 m forward, 0.2 m to the right and turned 0.1 rad
    (its ground velocity turned with it) ends in the same reduced state."""
    from walking.walkers.spatial.controller import controller
    from walking.walkers.spatial.stride import StrideMap, section_state

    ctrl = controller(robot, RAISED)
    log = ours.log
    k = int(np.searchsorted(log.t, RAISE + 4.0))  # the set point constant since RAISE
    state = np.concatenate([log.q[k], log.v[k], log.z[k]])
    base, ts = section_state(StrideMap(robot, ctrl, float(log.t[k])), state, float(log.t[k]))
    step = StrideMap(robot, ctrl, ts, steps=1)
    moved = base.copy()
    nq, turn = robot.body.model.nq, 0.1
    moved[0] += 0.3
    moved[1] -= 0.2
    moved[3] += turn
    vx, vy = base[nq], base[nq + 1]
    moved[nq] = math.cos(turn) * vx - math.sin(turn) * vy
    moved[nq + 1] = math.sin(turn) * vx + math.cos(turn) * vy
    here, _, _ = step.run(base)
    there, _, _ = step.run(moved)
    assert step.reduce(moved) == pytest.approx(step.reduce(base), abs=1e-12)
    assert np.max(np.abs(step.reduce(there) - step.reduce(here))) < INVARIANCE
    assert there[3] - here[3] == pytest.approx(turn, abs=INVARIANCE)  # it still heads apart


def test_on_a_slope_the_energy_counts_the_height_above_the_ground() -> None:
    """``Rotto3D(slope=...)`` tilts gravity; the energy's potential is the height above the
    ground's plane: moving the robot along the ground leaves ``H`` as it was, raising it by
    ``d`` adds ``m g cos(slope) d`` (the robot in the air, no spring pressed)."""
    slope = math.radians(2.0)
    tilted = Rotto3D("wood", slope=slope)
    g = tilted.body.model.gravity.linear
    assert g == pytest.approx(gravity() * np.array([-math.sin(slope), 0.0, -math.cos(slope)]))
    q = tilted.equilibrium(tilted.bent())
    q[2] += 0.5  # in the air
    v = np.zeros(tilted.body.nv)
    along, up = q.copy(), q.copy()
    along[0] += 1.0
    up[2] += 0.01
    assert tilted.energy(along, v) == pytest.approx(tilted.energy(q, v), abs=1e-9)
    rise = tilted.mass * gravity() * math.cos(slope) * 0.01
    assert tilted.energy(up, v) - tilted.energy(q, v) == pytest.approx(rise, rel=1e-9)
    with pytest.raises(ControllerError, match="slope"):
        Rotto3D("wood", slope=math.radians(30.0))
