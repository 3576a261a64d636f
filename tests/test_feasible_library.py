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
import subprocess
import sys
from pathlib import Path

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


def test_a_library_of_15_dof_rotto_steps_the_robot_can_make(tmp_path: Path) -> None:
    """ROTTO's 15-DOF steps (the ladder's last stage, the stance ankle roll passive) built as
    a library: the first point solved at 5 DOF and carried up the ladder, the next warm from
    it; both feasible (limits, clearance, ground wrench within the sole and friction)."""
    path = tmp_path / "rotto15.h5"
    r = subprocess.run(
        [
            sys.executable, "-m", "walking.cli", "library", "build", "rotto", "--stage", "15",
            "--feasible", "--grid", "step_length=0.09, T=0.33:0.36:2", "-o", str(path),
            "--json", "--workers", "1",
        ],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    info = read_library(path)
    assert info.family == "rotto:3d-ankle-roll" and info.settings["feasible"] is True
    assert [x["status"] for x in info.rows] == ["converged"] * 2, info.rows
    assert sorted(x["warm"] for x in info.rows) == [0, 1]
    for x in info.rows:
        g = load_gait(path, x["key"])
        assert len(g.joint_names) == 15
        assert g.residual_norm <= RESIDUAL_TOL and g.replay_deviation_q <= REPLAY_TOL_Q
        np.testing.assert_allclose(g.q[-1], leg_swapped(g.stance_model(), g.q[0]), atol=1e-9)
        assert x["feasible"] == 1, g.extras["feasibility"]["failures"]
    shown = rotto_here("library", "info", str(path), "--json")
    assert shown.returncode == 0 and json.loads(shown.stdout)["feasible"] == 2
