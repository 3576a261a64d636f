"""Bad URDFs give a one-line URDFError naming the element and the value, never a traceback from
yourdfpy or Pinocchio (rotto_dyn/urdf_check.py).

A table of hand-made bad files, one per rule; the files each rule must let through (point
masses, massless frames, non-unit axes, the bundled URDFs); and property-based tests that
mutate the bundled URDFs at random and accept only a URDFError or a model whose mass matrix is
finite.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn.errors import URDFError
from rotto_dyn.model import MODELS, RobotModel, load_model
from rotto_dyn.params import urdf_dir
from rotto_dyn.urdf_check import INERTIA_RTOL, JOINT_TYPES, MAX_MAGNITUDE, validate_urdf

try:
    import hypothesis
    from hypothesis import strategies as st
except ImportError:
    if os.environ.get("CI"):  # a dev dependency: under CI its absence fails the run
        raise
    hypothesis = None  # type: ignore[assignment]

URDFS = sorted(urdf_dir().glob("*.urdf"))
#: a bad file is refused at once, whatever its kind [s]
MAX_REFUSAL_S = 0.5
#: mutated bundled URDFs tried by the property test (about 5 s on one core)
N_EXAMPLES = 500

#: a valid two-link arm: a massive upper arm on a revolute joint, a massless tip frame on a
#: fixed one; each table case changes one thing of it
ARM = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.2"/></geometry>
    </visual>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="upper"/>
    <child link="tip"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
  </joint>
</robot>
"""
EXTRA_JOINT = (
    '<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/></joint>'
)


def arm(old: str, new: str) -> str:
    """The arm with one piece of text replaced (which must occur)."""
    assert old in ARM, old
    return ARM.replace(old, new, 1)


def extra_joint(name: str, parent: str, child: str) -> str:
    return arm("</robot>", EXTRA_JOINT.format(name=name, parent=parent, child=child) + "</robot>")


WRIST = ARM[ARM.index('  <joint name="wrist"') : ARM.index("</robot>")]
INERTIA = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"'
ZERO_INERTIA = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'
INERTIAL = ARM[ARM.index("<inertial>") : ARM.index("</inertial>") + len("</inertial>")]

#: (case, file content, fragment of the message)
BAD: list[tuple[str, str | bytes, str]] = [
    # 1. text
    ("latin-1", ARM.replace('name="arm"', 'name="bra\xe7o"').encode("latin-1"), "not UTF-8"),
    ("binary", bytes(range(256)) * 4, "byte 128 (0x80) is not UTF-8"),
    ("zero bytes", b"\x00" * 64, "not well-formed XML"),
    ("empty", b"", "not well-formed XML"),
    ("truncated", ARM[: ARM.index("</joint>")], "not well-formed XML"),
    ("not a robot", arm("<robot name", "<sdf name").replace("</robot>", "</sdf>"), "<sdf>"),
    ("robot without name", arm('<robot name="arm">', "<robot>"), "<robot> has no name"),
    # 2. tree
    ("no link", '<robot name="arm"/>', "has no <link>"),
    ("missing link", arm('<child link="upper"/>', '<child link="uper"/>'), "link='uper'"),
    ("no child", arm('<child link="tip"/>', ""), "joint 'wrist' has no <child link"),
    ("joint type", arm('type="revolute"', 'type="hinge"'), "joint 'shoulder' has type 'hinge'"),
    (
        "duplicate link",
        arm('<link name="tip"/>', '<link name="tip"/><link name="tip"/>'),
        "2 links are named 'tip'",
    ),
    ("duplicate joint", arm('name="wrist"', 'name="shoulder"'), "2 joints are named 'shoulder'"),
    (
        "two parents",
        extra_joint("clamp", "base", "tip"),
        "link 'tip' has 2 parent joints ['wrist', 'clamp']: a closed kinematic loop, which rotto "
        "does not support",
    ),
    ("cycle", extra_joint("loop", "tip", "base"), "cycle of links base -> upper -> tip -> base"),
    (
        "self loop",
        arm('<parent link="upper"/>', '<parent link="tip"/>'),
        "cycle of links tip -> tip",
    ),
    ("two roots", arm(WRIST, ""), "found 2: ['base', 'tip']"),
    ("mimic", arm("<limit lower", '<mimic joint="elbow"/><limit lower'), "<mimic joint='elbow'>"),
    (
        "two axes",
        arm('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><axis xyz="1 0 0"/>'),
        "joint 'shoulder': <joint> has 2 <axis>",
    ),
    (
        "two inertials",
        arm("</visual>", "</visual>" + INERTIAL),
        "link 'upper': <link> has 2 <inertial>",
    ),
    (
        "no shape",
        arm('<cylinder radius="0.02" length="0.2"/>', ""),
        "<visual> <geometry> holds nothing",
    ),
    (
        "capsule",
        arm("<cylinder ", "<capsule ").replace("</cylinder", "</capsule"),
        "holds ['capsule']",
    ),
    ("cylinder length", arm(' length="0.2"', ""), "<visual> <geometry><cylinder> lacks length"),
    # 3. numbers
    (
        "nan origin",
        arm('xyz="0 0 1"', 'xyz="0 nan 1"'),
        "joint 'shoulder' <origin> xyz='0 nan 1': 'nan' is not a finite number",
    ),
    (
        "inf rpy",
        arm('<origin xyz="0 0 -0.2" rpy="0 0 0"/>', '<origin xyz="0 0 -0.2" rpy="0 -inf 0"/>'),
        "joint 'wrist' <origin> rpy='0 -inf 0'",
    ),
    (
        "nan mass",
        arm('<mass value="1"/>', '<mass value="NaN"/>'),
        "link 'upper' <inertial><mass> value='NaN'",
    ),
    ("overflow", arm('<mass value="1"/>', '<mass value="1e400"/>'), "'1e400' overflows to inf"),
    ("huge origin", arm('xyz="0 0 1"', 'xyz="0 0 3e12"'), "3e12 exceeds 1e+09"),
    ("inf inertia", arm('iyy="0.01"', 'iyy="inf"'), "<inertia> iyy='inf'"),
    ("text mass", arm('<mass value="1"/>', '<mass value="one"/>'), "'one' is not a number"),
    ("xacro", arm('<mass value="1"/>', '<mass value="${m}"/>'), "expand xacro"),
    ("short axis", arm('<axis xyz="0 1 0"/>', '<axis xyz="0 1"/>'), "xyz='0 1': expected 3"),
    (
        "nan geometry",
        arm('radius="0.02"', 'radius="nan"'),
        "<visual><geometry><cylinder> radius='nan'",
    ),
    # 4. mass
    (
        "negative mass",
        arm('<mass value="1"/>', '<mass value="-2"/>'),
        "link 'upper' <mass value='-2'>: mass is negative",
    ),
    ("no inertia", arm(f"<inertia {INERTIA}/>", ""), "link 'upper' <inertial> has no <inertia>"),
    ("inertia entry", arm(' iyz="0"', ""), "link 'upper' <inertia> lacks iyz"),
    # 5. inertia
    ("negative moment", arm('ixx="0.01"', 'ixx="-0.01"'), "ixx is negative"),
    (
        "small negative moment",
        arm('izz="0.001"', 'izz="-1e-6"'),
        "izz is negative",
    ),
    ("indefinite", arm('ixy="0"', 'ixy="0.02"'), "principal moments (-0.01, 0.001, 0.03)"),
    (
        "triangle",
        arm('izz="0.001"', 'izz="0.03"'),
        "izz=0.03: principal moments (0.01, 0.01, 0.03) kg m^2: the largest exceeds",
    ),
    # 6. axes
    (
        "zero axis",
        arm('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'),
        "joint 'shoulder' <axis xyz='0 0 0'>: a revolute joint needs a non-zero axis",
    ),
    ("nan axis", arm('<axis xyz="0 1 0"/>', '<axis xyz="0 nan 0"/>'), "<axis> xyz='0 nan 0'"),
    # 7. limits
    (
        "lower > upper",
        arm('lower="-1" upper="1"', 'lower="1" upper="-1"'),
        "joint 'shoulder' <limit lower='1' upper='-1'>: lower exceeds upper",
    ),
    ("inf limit", arm('upper="1"', 'upper="inf"'), "<limit> upper='inf'"),
    (
        "no limit",
        arm('<limit lower="-1" upper="1" effort="10" velocity="5"/>', ""),
        "a revolute joint needs <limit",
    ),
    ("no effort", arm(' effort="10"', ""), "joint 'shoulder' <limit> lacks effort"),
    (
        "negative velocity",
        arm('velocity="5"', 'velocity="-5"'),
        "joint 'shoulder' <limit velocity='-5'>: velocity is negative",
    ),
]


def write(tmp_path: Path, content: str | bytes) -> Path:
    path = tmp_path / "bad.urdf"
    if isinstance(content, str):
        content = content.encode()
    path.write_bytes(content)
    return path


def test_arm_loads(tmp_path: Path) -> None:
    robot = load_model(write(tmp_path, ARM))
    assert robot.nv == 1 and robot.total_mass == pytest.approx(1.0)


@pytest.mark.parametrize(("case", "content", "fragment"), BAD, ids=[c for c, *_ in BAD])
def test_bad_urdf_is_refused(
    case: str, content: str | bytes, fragment: str, tmp_path: Path
) -> None:
    path = write(tmp_path, content)
    start = time.perf_counter()
    with pytest.raises(URDFError) as exc:
        load_model(path)
    elapsed = time.perf_counter() - start
    message = str(exc.value)
    assert fragment in message
    assert message.startswith(str(path)) and "\n" not in message
    assert exc.value.__cause__ is None  # nothing from a deeper layer is chained to it
    assert exc.value.__context__ is None or exc.value.__suppress_context__
    assert elapsed < MAX_REFUSAL_S


def test_table_cases_are_many_and_distinct() -> None:
    assert len(BAD) >= 20
    assert len({c for c, *_ in BAD}) == len(BAD)


# ------------------------------------------------------------------ what must pass
@pytest.mark.parametrize("path", URDFS, ids=[p.stem for p in URDFS])
def test_bundled_urdfs_pass(path: Path) -> None:
    checked = validate_urdf(path.read_bytes(), str(path))
    assert checked.text == path.read_text()
    assert all(math.isclose(float(np.linalg.norm(a)), 1.0) for a in checked.axes.values())


@pytest.mark.parametrize(
    ("case", "old", "new"),
    [
        ("point mass", INERTIA, ZERO_INERTIA),
        ("thin rod", INERTIA, 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0"'),
        # a thin disc's moments (I1 + I2 = I3) printed to six digits: misses by 2.4e-6 of I3
        (
            "rounded disc",
            INERTIA,
            'ixx="0.000833333" ixy="0" ixz="0" iyy="0.000833333" iyz="0" izz="0.00166667"',
        ),
        ("massive root", '<link name="base"/>', f'<link name="base">{INERTIAL}</link>'),
        (
            "zero root mass",
            '<link name="base"/>',
            f'<link name="base"><inertial><mass value="0"/><inertia {ZERO_INERTIA}/>'
            "</inertial></link>",
        ),
        (
            "zero axis on a fixed joint",
            "</joint>\n</robot>",
            '<axis xyz="0 0 0"/></joint>\n</robot>',
        ),
        ("BOM and CRLF", "<?xml", "\ufeff<?xml"),
        ("lower = upper", 'lower="-1" upper="1"', 'lower="0.5" upper="0.5"'),
        (
            "extension elements",
            "</robot>",
            '<gazebo reference="tip"><mu1>0.8</mu1></gazebo></robot>',
        ),
    ],
)
def test_legitimate_urdf_loads(case: str, old: str, new: str, tmp_path: Path) -> None:
    content = arm(old, new)
    if case == "BOM and CRLF":
        content = content.replace("\n", "\r\n")
    robot = load_model(write(tmp_path, content))
    assert np.isfinite(pin.crba(robot.model, robot.data, robot.neutral())).all()


@pytest.mark.parametrize(
    ("case", "old", "new", "note"),
    [
        (
            "massless moving link",
            '<mass value="1"/>',
            '<mass value="0"/>',
            "link 'upper' is moved by revolute joint 'shoulder' and has mass 0",
        ),
        (
            "no inertial",
            INERTIAL,
            "",
            "link 'upper' is moved by revolute joint 'shoulder' and has no <inertial>",
        ),
        # iCub's head: zeros but one product of inertia, 2.4e-35 kg m^2 of round-off
        (
            "round-off inertia",
            INERTIA,
            'ixx="0" ixy="0" ixz="2.40741e-35" iyy="0" iyz="0" izz="0"',
            "within the round-off tolerance",
        ),
        (
            "tiny negative moment",
            'izz="0.001"',
            'izz="-1e-30"',
            "izz is negative; a moment of inertia is >= 0 by 1e-30",
        ),
    ],
)
def test_conventions_load_with_a_note(
    case: str, old: str, new: str, note: str, tmp_path: Path
) -> None:
    """Round-off and massless links are conventions of real robot files, not physics
    errors: the robot loads, the model keeps what the URDF says (as Pinocchio's parser
    does), and the robot's notes say what was accepted."""
    path = write(tmp_path, arm(old, new))
    robot = load_model(path)
    assert any(note in n for n in robot.notes), robot.notes
    ref = pin.buildModelFromUrdf(str(path))
    for j in range(1, ref.njoints):
        assert np.allclose(
            ref.inertias[j].toDynamicParameters(),
            robot.model.inertias[j].toDynamicParameters(),
            rtol=0.0,
            atol=1e-15,
        )


def test_a_joint_that_moves_no_mass_is_named(tmp_path: Path) -> None:
    """Without the upper arm's inertial the shoulder moves nothing (the tip is massless
    too): M(q) is singular, and the note names the joint and says to lock it; with it, the
    shoulder moves mass and no such note is made."""
    robot = load_model(write(tmp_path, arm(INERTIAL, "")))
    moved = [n for n in robot.notes if "moves no mass" in n]
    assert len(moved) == 1 and "'shoulder'" in moved[0] and "lock it" in moved[0]
    assert pin.crba(robot.model, robot.data, robot.neutral())[0, 0] == 0.0
    assert not [n for n in load_model(write(tmp_path, ARM)).notes if "moves no mass" in n]


def test_non_unit_axis_is_normalised(tmp_path: Path) -> None:
    """Pinocchio's graph builder takes an axis as given: ``0 2 0`` would scale the rotation
    and the mass matrix by 2 and 4."""
    unit = load_model(write(tmp_path, ARM))
    scaled = load_model(write(tmp_path, arm('<axis xyz="0 1 0"/>', '<axis xyz="0 -2e-200 0"/>')))
    q = np.array([0.3])
    M_unit = pin.crba(unit.model, unit.data, q)
    M_scaled = pin.crba(scaled.model, scaled.data, -q)
    assert np.allclose(M_unit, M_scaled, rtol=1e-14, atol=0.0)
    for r, angle in ((unit, q), (scaled, -q)):
        pin.forwardKinematics(r.model, r.data, angle)
    assert np.allclose(unit.data.oMi[1].rotation, scaled.data.oMi[1].rotation, atol=1e-15)


#: a thin rod (principal moments 0, 0.01, 0.01 kg m^2) given in axes turned by rpy
ROD_RPY = "-0.29218137756801177 -2.299383830896993 -0.608759060011907"
ROD = (
    'ixx="0.007016568110011367" ixy="0.003954103013080386" ixz="-0.0023018519543258546" '
    'iyy="0.004759414253592704" iyz="0.003050768404939033" izz="0.008224017636395917"'
)


def test_turned_rod_never_crashes(tmp_path: Path) -> None:
    """Turned back to the link's axes, the rod's zero moment comes out as -2e-19, which
    ``pin.Inertia`` refuses: until ``urdf_graph.link_inertia`` clamps that round-off, the
    loader says so in a URDFError."""
    text = arm(INERTIA, ROD).replace('rpy="0 0 0"/>\n      <mass', f'rpy="{ROD_RPY}"/><mass', 1)
    assert ROD_RPY in text
    validate_urdf(text, "rod")
    try:
        robot = load_model(write(tmp_path, text))
    except URDFError as exc:
        assert "link 'upper'" in str(exc) and "rpy" in str(exc)
    else:
        assert np.isfinite(pin.crba(robot.model, robot.data, robot.neutral())).all()


def test_tolerances_are_the_named_constants(tmp_path: Path) -> None:
    """The bounds sit where the constants say: just inside passes, just outside fails."""
    izz = 0.02 * (1 + 0.5 * INERTIA_RTOL)
    validate_urdf(arm('izz="0.001"', f'izz="{izz!r}"'), "inside")
    with pytest.raises(URDFError, match="largest exceeds"):
        validate_urdf(arm('izz="0.001"', f'izz="{0.02 * (1 + 2 * INERTIA_RTOL)!r}"'), "outside")
    validate_urdf(arm('xyz="0 0 1"', f'xyz="0 0 {MAX_MAGNITUDE!r}"'), "inside")
    with pytest.raises(URDFError, match="exceeds"):
        validate_urdf(arm('xyz="0 0 1"', f'xyz="0 0 {2 * MAX_MAGNITUDE!r}"'), "outside")


# ------------------------------------------------------------------ mutated bundled URDFs
#: (tag, attribute, numbers in it) that the property test overwrites
TARGETS = [
    ("mass", "value", 1),
    *(("inertia", k, 1) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")),
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    *(("limit", k, 1) for k in ("lower", "upper", "effort", "velocity")),
]
#: elements the property test deletes or duplicates
ELEMENTS = [
    *("link", "joint", "parent", "inertial", "mass", "inertia", "origin", "axis", "limit"),
    *("visual", "geometry", "cylinder", "material"),
]
SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 5e-324, 1e-300, 1e12, -1e12, 1e300]
GARBAGE = ["", "abc", "1,5", "${pi}", "0x10", "1_0"]


def mutate(root: ElementTree.Element, draw: Callable[..., Any]) -> str:
    """Change one thing of a parsed URDF in place; return what was done."""
    kind = draw(st.sampled_from(["set", "set", "set", "rename", "delete", "duplicate"]))
    if kind == "rename":
        tag, attr = draw(
            st.sampled_from([("joint", "type"), ("parent", "link"), ("child", "link")])
        )
        el = draw(st.sampled_from(list(root.iter(tag))))
        links = [lk.get("name") for lk in root.iter("link")]
        el.set(attr, draw(st.sampled_from([*JOINT_TYPES, "hinge"] if attr == "type" else links)))
        return f"rename {tag} {attr}"
    if kind == "set":
        tag, attr, n = draw(st.sampled_from(TARGETS))
        elements = [el for el in root.iter(tag) if el.get(attr) is not None]
        if not elements:
            return "none"
        el = elements[draw(st.integers(0, len(elements) - 1))]
        numbers = (el.get(attr, "").split() + ["0"] * n)[:n]  # an earlier mutation cut it
        value = draw(
            st.one_of(
                st.sampled_from(SPECIAL),
                st.floats(allow_nan=True, allow_infinity=True),
                st.floats(-10.0, 10.0),
                st.floats(0.0, 10.0),
            ).map(repr)
            | st.sampled_from(GARBAGE)
        )
        numbers[draw(st.integers(0, n - 1))] = str(value)
        el.set(attr, " ".join(numbers))
        return f"set {tag} {attr}"
    tag = draw(st.sampled_from(ELEMENTS))
    parent_of = {child: parent for parent in root.iter() for child in parent}
    elements = list(root.iter(tag))
    if not elements:
        return "none"
    el = elements[draw(st.integers(0, len(elements) - 1))]
    parent = parent_of[el]
    if kind == "delete":
        parent.remove(el)
    else:
        parent.insert(list(parent).index(el), el)
    return f"{kind} {tag}"


if hypothesis is None:

    def test_mutated_bundled_urdfs() -> None:
        pytest.skip("hypothesis is not installed: pip install -e '.[dev]'")

else:

    @hypothesis.settings(
        max_examples=N_EXAMPLES,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[hypothesis.HealthCheck.too_slow],
    )
    @hypothesis.given(path=st.sampled_from(URDFS), data=st.data(), seed=st.integers(0, 2**32 - 1))
    def test_mutated_bundled_urdfs(
        path: Path, data: st.DataObject, seed: int, tmp_path_factory: pytest.TempPathFactory
    ) -> None:
        """A URDFError or a model whose mass matrix at a random configuration is finite:
        never another exception, never a NaN."""
        root = ElementTree.fromstring(path.read_text())
        done = mutate(root, data.draw)
        hypothesis.event(done)
        bad = tmp_path_factory.mktemp("mutated") / path.name
        bad.write_bytes(ElementTree.tostring(root))
        try:
            robot = RobotModel(dataclasses.replace(MODELS[path.stem], urdf=str(bad)))
        except URDFError as exc:
            assert str(exc).startswith(str(bad)), exc  # from validate_urdf, not yourdfpy
            what = str(exc).split(": ", 1)[1].split(";")[0]
            hypothesis.event("refused: " + re.sub(r"'[^']*'|\S*\d\S*", "_", what)[:70])
            return
        hypothesis.event("loaded")
        pin.buildGeomFromUrdf(robot.model, str(bad), pin.GeometryType.VISUAL)
        pin.buildModelFromUrdf(str(bad))
        rng = np.random.default_rng(seed)
        q = pin.integrate(robot.model, robot.neutral(), rng.uniform(-np.pi, np.pi, robot.nv))
        M = pin.crba(robot.model, robot.data, q)
        assert np.isfinite(M).all(), (done, M)
