"""Hypothesis strategies for what a user writes about a robot and a walk: the robot
description (feet, mirror map, gravity, slope, armature, package folders), pushes and
energy (speed) schedules, as text and as values.

Each property is the same: the input is refused with a :class:`RottoError` (on the command
line: exit 3 or 2 and one ``error:`` line), or what comes out is what was asked for, checked
independently of the code that accepted it (a mirror map is re-checked on the robot's
kinematics, a push against the mass it would move, a schedule against the rules a set point
obeys). Each test also asserts that its strategy produced both kinds, so a strategy that only
ever hits one side would fail.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from rotto_dyn.errors import RottoError
from rotto_dyn.model import RobotModel, load_robot
from rotto_dyn.symmetry import REFLECT
from walking.cli import main
from walking.walkers.pushes import MAX_PUSH_SPEED

SEED = 20261224
#: how far mirrored feet may be from mirror images [m]: as far as the verification lets
#: them (``rotto_dyn.symmetry.MIRROR_TOL``, 1e-4 m); a wrong map misses by centimetres
MIRROR_CHECK_TOL = 1e-4
#: random configurations the accepted mirror maps are re-checked at
MIRROR_CHECK_SAMPLES = 5
ROBOTS = ("five_link", "bolt")


def _fuzz(examples: int):  # type: ignore[no-untyped-def]
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )


_wild_floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, -9.81, 1e300]),
)


def _sometimes(draw: st.DrawFn) -> bool:
    """One field in three is changed: most fuzzed descriptions change one or two things."""
    return draw(st.integers(0, 2)) == 0


def _mostly(draw: st.DrawFn, good: st.SearchStrategy, wild: st.SearchStrategy) -> object:
    """A value that works two times in three, else any."""
    return draw(wild if draw(st.integers(0, 2)) == 0 else good)


@st.composite
def robot_changes(draw: st.DrawFn) -> tuple[str, dict[str, object]]:
    """A robot of example-robot-data or a bundled one, and what a user might change of its
    description: feet among its frames (or not), a mirror map pairing its joints in any way
    with any signs (or its own map with signs flipped), gravity, slope, armature on its
    joints (or others), package folders that are not folders."""
    name = draw(st.sampled_from(ROBOTS))
    base = load_robot(name)
    assert base.spec.feet is not None and base.spec.mirror is not None
    frames = [f.name for f in base.model.frames] + ["no_such_frame"]
    joints = list(base.actuated_joint_names)
    own = base.spec.mirror
    changes: dict[str, object] = {}
    if _sometimes(draw):
        feet = st.just((base.spec.feet["right"], base.spec.feet["left"]))  # swapped
        pair = _mostly(draw, feet, st.lists(st.sampled_from(frames), min_size=2, max_size=2))
        changes["feet"] = dict(zip(("left", "right"), pair, strict=True))  # type: ignore[arg-type]
    if _sometimes(draw):
        if draw(st.booleans()):  # the robot's own pairs, a pair's sign perhaps flipped
            flip = draw(st.sets(st.sampled_from(joints), max_size=2))
            flip |= {own[j][0] for j in flip}  # both ways: the map stays its own inverse
            changes["mirror"] = {
                j: (own[j][0], -own[j][1] if j in flip else own[j][1]) for j in joints
            }
        else:  # any pairing with any signs
            partner = draw(st.permutations(joints))
            signs = draw(st.lists(st.sampled_from([1.0, -1.0, 0.5]), min_size=len(joints)))
            changes["mirror"] = {j: (p, s) for j, p, s in zip(joints, partner, signs, strict=False)}
    if _sometimes(draw):
        changes["gravity"] = _mostly(draw, st.floats(0.1, 30.0), _wild_floats)
    if _sometimes(draw):
        changes["slope"] = _mostly(draw, st.floats(-0.3, 0.3), _wild_floats)
    if _sometimes(draw):
        keys = st.sampled_from(joints) if draw(st.booleans()) else st.just("no_such_joint")
        values = _mostly(draw, st.floats(0.0, 0.1), _wild_floats)
        changes["armature"] = {draw(keys): values}
    if draw(st.integers(0, 5)) == 0:
        changes["package_dirs"] = (draw(st.sampled_from(["/nonexistent/pkgs", "/etc/hostname"])),)
    return name, changes


def _mirror_holds(robot: RobotModel, rng: np.random.Generator) -> float:
    """The largest distance [m] between the left foot at random configurations and the
    mirror image of the right foot at the configuration the mirror map gives, and the
    other way round: recomputed from the kinematics, not the map's own verification."""
    from rotto_dyn.mirror import mirror_configuration

    worst = 0.0
    left, right = robot.foot_frame("left"), robot.foot_frame("right")
    for _ in range(MIRROR_CHECK_SAMPLES):
        q = robot.neutral()
        for name in robot.actuated_joint_names:
            lo, hi = robot.limits.get(name, (-1.0, 1.0))
            robot.set_joint(q, name, float(rng.uniform(max(lo, -1.0), min(hi, 1.0))))
        m = mirror_configuration(robot, q)
        for a, b in ((left, right), (right, left)):
            pa = robot.frame_placement(q, a).translation
            pb = robot.frame_placement(m, b).translation
            worst = max(worst, float(np.max(np.abs(REFLECT @ pa - pb))))
    return worst


def _flipped(name: str, joint: str) -> dict[str, tuple[str, float]]:
    """The robot's own mirror map with the sign of ``joint``'s pair flipped (both ways)."""
    own = load_robot(name).spec.mirror
    assert own is not None
    flip = {joint, own[joint][0]}
    return {j: (b, -s if j in flip else s) for j, (b, s) in own.items()}


def test_a_fuzzed_robot_description_is_refused_or_right() -> None:
    """A description that loads has two distinct feet among the URDF's frames, gravity
    finite and positive, a slope gravity presses the robot onto, armature finite and not
    negative on joints of the robot, and a mirror map under which the feet really mirror."""
    seen = {"refused": 0, "loaded": 0}
    rng = np.random.default_rng(SEED)

    @_fuzz(60)
    @given(case=robot_changes())
    @example(case=("bolt", {"mirror": _flipped("bolt", "FL_HFE")}))
    @example(case=("five_link", {"mirror": _flipped("five_link", "left_knee_pitch")}))
    @example(case=("five_link", {"feet": {"left": "universe", "right": "root_joint"}}))
    @example(case=("bolt", {"feet": {"left": "FL_SHOULDER", "right": "FL_KFE"}}))
    @example(case=("bolt", {"feet": {"left": "FR_FOOT", "right": "FL_FOOT"}}))
    def run(case: tuple[str, dict[str, object]]) -> None:
        name, changes = case
        try:
            robot = load_robot(name, **changes)
        except RottoError as exc:
            assert str(exc) and "\n" not in str(exc).strip()
            seen["refused"] += 1
            return
        seen["loaded"] += 1
        spec = robot.spec
        assert spec.feet is not None and spec.feet["left"] != spec.feet["right"]
        names = {f.name for f in robot.model.frames}
        assert spec.feet["left"] in names and spec.feet["right"] in names
        assert math.isfinite(spec.gravity) and spec.gravity > 0
        assert math.isfinite(spec.slope) and abs(spec.slope) < math.pi / 2
        for joint, value in spec.armature.items():
            assert joint in robot.all_joint_names and math.isfinite(value) and value >= 0
        if spec.mirror is not None:  # a robot without one is asked for it when needed
            assert _mirror_holds(robot, rng) < MIRROR_CHECK_TOL

    run()
    assert seen["refused"] > 5 and seen["loaded"] > 5, seen


# ---------------------------------------------------------------- pushes and schedules
_number_text = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-5.0, 40.0).map(lambda x: f"{x:.3g}"),
    st.integers(-(10**7), 10**7).map(str),
    st.sampled_from(["nan", "inf", "-inf", "1e309", "", "abc", "1,5", "0x10", " 2 "]),
)


@st.composite
def push_texts(draw: st.DrawFn) -> str:
    """``T:N`` or ``T:N:DEG`` as a user types it: any numbers, a part missing or extra."""
    parts = draw(st.lists(_number_text, min_size=1, max_size=4))
    return draw(st.sampled_from([":", ";", ":"])).join(parts)


@st.composite
def schedule_texts(draw: st.DrawFn) -> str:
    """``t:J,t:J,...`` as a user types it."""
    pairs = draw(st.lists(st.tuples(_number_text, _number_text), min_size=1, max_size=4))
    return ",".join(f"{a}:{b}" for a, b in pairs)


def test_a_fuzzed_push_is_refused_or_a_push() -> None:
    """A push that gets past parsing and the run's checks (one parser and one check for
    every walker) is at a positive time within the walk, finite, and moves the robot's
    centre of mass by at most MAX_PUSH_SPEED."""
    from walking.walkers.walker import check_walk, parse_push

    def check(p, duration: float, mass: float) -> None:  # type: ignore[no-untyped-def]
        check_walk(duration, [p], mass)

    seen = {"refused": 0, "accepted": 0}
    mass, duration = 21.0, 30.0

    @_fuzz(300)
    @given(text=push_texts())
    @example(text="10:50")
    @example(text="10:1e6")
    def run(text: str) -> None:
        try:
            p = parse_push(text)
            check(p, duration, mass)
        except RottoError as exc:
            assert str(exc)
            seen["refused"] += 1
            return
        seen["accepted"] += 1
        assert 0 < p.t < duration and math.isfinite(p.impulse)
        assert abs(p.impulse) / mass <= MAX_PUSH_SPEED
        assert math.isfinite(p.direction)

    run()
    assert seen["refused"] > 20 and seen["accepted"] > 5, seen


def test_a_fuzzed_schedule_is_refused_or_a_schedule() -> None:
    """A schedule that parses starts its set points at times that rise, each finite and not
    negative; what it holds at a time is the last entry at or before it."""
    from walking.walkers.sagittal.walk import parse_schedule

    seen = {"refused": 0, "accepted": 0}

    @_fuzz(300)
    @given(text=schedule_texts())
    @example(text="0:2,10:3")
    def run(text: str) -> None:
        try:
            sched = parse_schedule(text)
        except RottoError:
            seen["refused"] += 1
            return
        seen["accepted"] += 1
        times, values = list(sched.times), list(sched.values)
        assert times[0] == 0.0 and all(b > a for a, b in zip(times, times[1:], strict=False))
        assert all(math.isfinite(t) for t in times)
        assert all(math.isfinite(v) and v >= 0 for v in values)
        for k, t in enumerate(times):
            later = times[k + 1] if k + 1 < len(times) else t + 1.0
            assert sched(0.5 * (t + later)) == values[k]

    run()
    assert seen["refused"] > 20 and seen["accepted"] > 5, seen


def test_fuzzed_walk_options_end_cleanly(capsys: pytest.CaptureFixture[str]) -> None:
    """On the command line, a short five-mass walk with a fuzzed push and schedule: exit
    0 or 1 (it walked, or says what happened), 2 or 3 with one error line; no traceback."""
    seen: set[int] = set()

    @_fuzz(25)
    @given(push=push_texts(), schedule=schedule_texts())
    @example(push="0.2:3", schedule="0:2")
    def run(push: str, schedule: str) -> None:
        argv = ["walk", "five-mass", "--duration", "0.6", "--quiet"]
        argv += [f"--push={push}", f"--schedule={schedule}"]
        try:
            code = main(argv)
        except SystemExit as exc:
            code = int(exc.code or 0)
        err = capsys.readouterr().err
        assert "Traceback" not in err
        assert code in (0, 1, 2, 3), err
        if code in (2, 3):
            assert len([ln for ln in err.splitlines() if "error:" in ln]) == 1, err
        seen.add(code)

    run()
    assert 3 in seen and seen & {0, 1}, seen


def test_no_file_is_left_by_the_fuzzed_walks(tmp_path: Path) -> None:
    """A refused walk with a log requested writes no log (the output rule, under fuzz)."""

    @_fuzz(15)
    @given(push=push_texts())
    def run(push: str) -> None:
        out = tmp_path / "walk.h5"
        argv = ["walk", "five-mass", "--duration", "0.4", "--quiet", f"--push={push}"]
        try:
            code = main([*argv, "--save-log", str(out), "--force"])
        except SystemExit as exc:
            code = int(exc.code or 0)
        if code in (2, 3):
            assert not out.exists()
        out.unlink(missing_ok=True)
        assert [p.name for p in tmp_path.iterdir()] == []

    run()
