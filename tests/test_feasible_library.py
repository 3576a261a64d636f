"""Libraries of gaits the robot can make (project issue 27): the ladder's bent-knee families.

References: the boundary geometry (both feet on the ground one step apart, the pelvis at
the asked height) measured on the robot's frames, not taken from the posture code; the
independent replay of each gait (LSODA on the CRBA dynamics); the mirror boundary
condition; the feasibility report's checks against the URDF's limits; and, for the branch,
the straight-legged family of the thesis's five-link steps, whose swing foot touches the
ground mid-step at the same step length and time.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import rotto_here

from ballistic.library import (
    BuildSettings,
    LibraryError,
    family,
    family_of,
    load_gait,
    read_library,
    solve_point,
)
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import load_model

#: boundary geometry [m]: the posture solver's tolerance
GEOMETRY_TOL = 1e-9
#: boundary residual of a stored gait [rad] (the solver's tolerance)
RESIDUAL_TOL = 1e-9
#: independent replay (LSODA + CRBA) against the samples [rad] (tests/test_gait.py)
REPLAY_TOL_Q = 3e-8


def _feet(robot_name: str, stage: str, point: dict[str, float]) -> tuple[np.ndarray, ...]:
    robot = load_model(robot_name)
    fam = family_of(robot, stage)
    problem = fam.problem(point)
    st = problem.body
    out = [
        st.frame_placement(problem.q0, robot.spec.feet[s]).translation for s in ("left", "right")
    ]
    root = st.frame_placement(problem.q0, st.floating.root_link).translation
    return out[0], out[1], root


@pytest.mark.parametrize(
    ("robot", "stage", "point"),
    [
        ("five_link", "sagittal", {"step_length": 0.3, "height": 0.85}),
        ("rotto", "3d-ankle-roll", {"step_length": 0.09}),
    ],
)
def test_a_ladder_family_puts_the_feet_one_step_apart(
    robot: str, stage: str, point: dict[str, float]
) -> None:
    stance_foot, swing_foot, root = _feet(robot, stage, point)
    # both on the ground, the swing foot one step behind along the walking direction (x)
    assert abs(stance_foot[2]) <= GEOMETRY_TOL and abs(swing_foot[2]) <= GEOMETRY_TOL
    assert stance_foot[0] - swing_foot[0] == pytest.approx(point["step_length"], abs=GEOMETRY_TOL)
    if "height" in point:  # the pelvis at its fraction of the standing height (legs 0.5 m)
        assert root[2] == pytest.approx(point["height"] * 0.5, abs=GEOMETRY_TOL)


def test_a_bundled_robot_s_ladder_family_is_named_apart() -> None:
    robot = load_model("five_link")
    bent = family_of(robot, "sagittal")
    assert bent.name == "five_link:sagittal" and family("five_link").name == "five_link"
    assert "height" in bent.parameters and "height" not in family("five_link").parameters
    with pytest.raises(LibraryError, match="0.9 m apart"):
        bent.problem({"step_length": 0.9})  # longer than two legs of 0.5 m


def test_bent_knees_make_the_step_that_straight_legs_cannot() -> None:
    """At 0.2 m and 0.4 s the thesis's straight-legged boundaries give a ballistic step whose
    swing foot meets the ground mid-step; the ladder's bent-knee boundaries at 0.9 of the
    standing height give one the robot can make: within every limit, the swing foot clear,
    both knees flexed forward all the way (never through straight)."""
    point = {"step_length": 0.2, "T": 0.4}
    straight = solve_point(family("five_link").ref, point, BuildSettings())
    assert straight.status == "converged"
    assert straight.row["feasible"] == 0 and straight.row["clearance"] <= 0.0
    fam = family_of(load_model("five_link"), "sagittal")
    bent = solve_point(fam.ref, {**point, "height": 0.9}, BuildSettings(feasible=True))
    assert bent.status == "converged" and bent.row["feasible"] == 1, bent.row
    g = bent.gait
    assert g is not None and g.replay_deviation_q <= REPLAY_TOL_Q
    assert bent.row["clearance"] > 0.01  # the IPOPT seed holds 1 cm, the step keeps more
    for j in ("left_knee_pitch", "right_knee_pitch"):
        knee = g.q[:, g.joint_names.index(j)]
        assert np.all(np.sign(knee) == np.sign(knee[0])), (j, knee.min(), knee.max())


@pytest.fixture(scope="module")
def rotto15(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """ROTTO's 15-DOF steps (the ladder's last stage, the stance ankle roll passive) as a
    library of 2 x 2 points, built by the command in its own process."""
    path = tmp_path_factory.mktemp("rotto15") / "rotto15.h5"
    r = subprocess.run(
        [
            sys.executable, "-m", "walking.cli", "library", "build", "rotto", "--stage", "15",
            "--feasible", "--grid", "step_length=0.09:0.12:2, T=0.3:0.35:2", "-o", str(path),
            "--json", "--workers", "1",
        ],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    return path


def test_a_library_of_15_dof_rotto_steps_the_robot_can_make(rotto15: Path) -> None:
    """Each chain's first point solved at 5 DOF and carried up the ladder, the next warm
    from it; every step feasible (limits, clearance, the ground wrench within the sole and
    friction), exact by an independent replay, the mirror of itself."""
    info = read_library(rotto15)
    assert info.family == "rotto:3d-ankle-roll" and info.settings["feasible"] is True
    assert [x["status"] for x in info.rows] == ["converged"] * 4, info.rows
    assert sorted(x["warm"] for x in info.rows) == [0, 0, 1, 1]  # chains along T
    for x in info.rows:
        g = load_gait(rotto15, x["key"])
        assert len(g.joint_names) == 15
        assert g.residual_norm <= RESIDUAL_TOL and g.replay_deviation_q <= REPLAY_TOL_Q
        np.testing.assert_allclose(g.q[-1], leg_swapped(g.stance_model(), g.q[0]), atol=1e-9)
        assert x["feasible"] == 1, g.extras["feasibility"]["failures"]
    shown = rotto_here("library", "info", str(rotto15), "--json")
    assert shown.returncode == 0 and json.loads(shown.stdout)["feasible"] == 4


def _leg_angles(g: Any) -> tuple[np.ndarray, np.ndarray]:
    """The support leg's angle (sole to hip, from the vertical) and the inter-leg angle of a
    ROTTO step, from its frames (section 5.4.2's definitions)."""
    st = g.stance_model()
    swing = "right" if g.stance_side == "left" else "left"

    def line(hip: str, sole: str) -> np.ndarray:
        d = np.array(
            [st.frame_placement(q, hip).translation - st.frame_placement(q, sole).translation
             for q in g.q]
        )  # fmt: skip
        return np.arctan2(d[:, 0], d[:, 2])

    support = line(f"{g.stance_side}_hip_pitch", f"{g.stance_side}_sole")
    return support, support - line(f"{swing}_hip_pitch", f"{swing}_sole")


#: the step constraint's spline against the step it interpolates [rad]
CONSTRAINT_TOL = 1e-3


def test_the_walk_takes_the_nearest_feasible_step_that_paces_it(rotto15: Path) -> None:
    """``walk rotto --library``: the nearest feasible step whose support leg sweeps
    monotonically; every nearer one does not; its constraint is the step's own inter-leg
    angle against its support angle, and the walk takes it at the step's own amplitude."""
    from walking.walkers.sagittal.constraint import ConstraintError, rotto_step_constraint
    from walking.walkers.spatial.library_steps import library_step

    info = read_library(rotto15)
    spacing = np.array([0.03, 0.05])  # the grid's: 0.09-0.12 m and 0.3-0.35 s, two each
    for asked in ((0.12, 0.30), (0.09, 0.35), (0.10, 0.34)):
        step = library_step(rotto15, *asked)
        assert step.row["feasible"] == 1

        def dist(r: dict[str, Any], asked: tuple[float, float] = asked) -> float:
            d = (np.array([r["step_length"], r["T"]]) - np.array(asked)) / spacing
            return float(np.hypot(*d))

        assert step.distance == pytest.approx(dist(step.row), abs=1e-12)
        nearer = [r for r in info.rows if dist(r) < step.distance - 1e-12]
        assert step.passed_over == len(nearer)
        for r in nearer:  # passed over for a reason
            with pytest.raises(ConstraintError, match="monoton"):
                rotto_step_constraint(load_gait(rotto15, r["key"]))
        support, inter = _leg_angles(step.gait)
        mid = 0.5 * (support[0] + support[-1])
        f = np.array([step.constraint(x)[0] for x in support - mid])
        assert np.max(np.abs(f - inter)) <= CONSTRAINT_TOL
        assert step.shape().amplitude == pytest.approx(0.5 * (inter[-1] - inter[0]), abs=1e-9)
    exact = library_step(rotto15, 0.12, 0.30)
    assert exact.distance == 0.0 or exact.passed_over > 0


def test_a_speed_command_takes_the_library_step_of_each_speed(rotto15: Path) -> None:
    """``walk rotto --library LIB --speed``: each speed takes the step
    :func:`library_step` gives for that speed over the walk's stance time; the command
    ramps between speeds; the step's angle is the command's length on ROTTO's legs."""
    from walking.walkers.spatial.controller import LEG, step_angle
    from walking.walkers.spatial.library_steps import (
        SPEED_RAMP,
        STANCE_TIME,
        library_step,
        speed_plan,
    )

    plan = speed_plan(rotto15, "0:0.18, 10:0.24")
    assert plan.times == (0.0, 10.0) and plan.speeds == (0.18, 0.24)
    for v, step in zip(plan.speeds, plan.steps, strict=True):
        assert step.row["key"] == library_step(rotto15, v * STANCE_TIME).row["key"]
    assert plan.speed(9.99) == 0.18 and plan.speed(10.0 + SPEED_RAMP) == 0.24
    assert plan.speed(10.0 + SPEED_RAMP / 2) == pytest.approx(0.21, abs=1e-12)
    # two legs LEG long at +-A/2 put the soles 2 LEG sin(A/2) apart
    for length in (0.03, 0.09, 0.12):
        assert 2 * LEG * math.sin(step_angle(length) / 2) == pytest.approx(length, abs=1e-12)
