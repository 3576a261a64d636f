"""Walking on a slope (project issue 13, deliverable 1): a ground inclined by ``slope``,
modelled by tilting gravity in the ground's frame (``RobotModel.on_slope``).

References, each independent of the tilted model: the level model of the same robot with
its configuration rotated by the slope about the stance foot (rigid-body dynamics are
invariant under a rotation of robot and gravity together), the total mass times the drop
down the slope, and the conservation of energy along a passive motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotto_dyn.errors import ParameterError
from rotto_dyn.model import load_model
from rotto_dyn.params import gravity

SLOPE = math.radians(3.0)
#: agreement of two exact evaluations (rounding) [N m], [J], [rad/s^2]
EXACT = 1e-10
#: energy drift of a DOP853 integration at rtol 1e-12 over 1 s [J]
DRIFT = 1e-8


def test_gravity_is_tilted_by_the_slope() -> None:
    robot = load_model("five_link", slope=SLOPE)
    g = gravity()
    np.testing.assert_allclose(
        robot.model.gravity.linear, [g * math.sin(SLOPE), 0.0, -g * math.cos(SLOPE)], atol=1e-15
    )
    assert robot.slope == SLOPE and robot.on_slope(0.0).slope == 0.0
    # the stance models and locked variants inherit the slope
    assert robot.stance("left").model.gravity == robot.model.gravity
    assert robot.locked_variant({"left_knee_pitch": 0.0}).slope == SLOPE
    # a model on a slope is another model: its parameters hash says so
    level = load_model("five_link")
    assert robot.parameters_hash != level.parameters_hash
    assert robot.on_slope(0.0).parameters_hash == level.parameters_hash


def _pivot_sense(stance) -> float:  # type: ignore[no-untyped-def]
    """+1 if raising the stance pivot rotates the robot by +angle about the world's y, -1
    if by -angle (from the kinematics alone)."""
    q = np.zeros(stance.nq)
    q[stance.idx_q(stance.pivot)] = 0.1
    R = stance.frame_placement(q, stance.floating.root_link).rotation
    R0 = stance.frame_placement(np.zeros(stance.nq), stance.floating.root_link).rotation
    rel = R @ R0.T  # rotation about y by +-0.1
    return float(np.sign(rel[0, 2]))


@pytest.mark.parametrize("name", ["five_link", "compass"])
def test_a_slope_is_the_level_ground_with_the_robot_rotated(name: str) -> None:
    """Gravity g_s = R_y(-slope) g on the slope: the robot at q in g_s moves as the robot
    rotated by R_y(+slope) about its foot in the level field."""
    rng = np.random.default_rng(13)
    level = load_model(name).stance("left")
    tilted = load_model(name, slope=SLOPE).stance("left")
    shift = np.zeros(level.nq)
    shift[level.idx_q(level.pivot)] = _pivot_sense(level) * SLOPE
    for _ in range(5):
        q = rng.uniform(-0.5, 0.5, level.nq)
        v = rng.uniform(-1.0, 1.0, level.nv)
        tau = rng.uniform(-1.0, 1.0, level.nv)
        np.testing.assert_allclose(
            tilted.nonlinear_effects(q, v), level.nonlinear_effects(q + shift, v), atol=EXACT
        )
        np.testing.assert_allclose(tilted.aba(q, v, tau), level.aba(q + shift, v, tau), atol=EXACT)
        assert tilted.potential_energy(q) == pytest.approx(
            level.potential_energy(q + shift), abs=EXACT
        )


def test_walking_down_the_slope_lowers_the_energy_by_m_g_sin() -> None:
    robot = load_model("five_link", slope=SLOPE)
    q0 = robot.neutral()
    q1 = q0.copy()
    q1[0] += 1.0  # the free flyer's x: 1 m down the slope, the same height above the ground
    drop = robot.potential_energy(q0) - robot.potential_energy(q1)
    assert drop == pytest.approx(robot.total_mass * gravity() * math.sin(SLOPE), rel=1e-12)


def test_a_passive_motion_on_the_slope_conserves_its_energy() -> None:
    st = load_model("five_link", slope=SLOPE).stance("left")
    n = st.nv

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[n:], st.aba(x[:n], x[n:], np.zeros(n))])

    x0 = np.concatenate([np.array([-0.2, 0.1, 0.3, 0.2, -0.1]), np.array([1.0, 0, -1.0, 0.5, 0])])
    sol = solve_ivp(f, (0.0, 1.0), x0, "DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    H = [st.total_energy(x[:n], x[n:]) for x in sol.sol(np.linspace(0, 1, 50)).T]
    assert max(H) - min(H) < DRIFT
    # ... and it is not the level motion: the tilted field does work on it
    lv = load_model("five_link").stance("left")
    assert abs(st.total_energy(x0[:n], x0[n:]) - lv.total_energy(x0[:n], x0[n:])) > 1e-2


@pytest.mark.parametrize("bad", [math.nan, math.inf, math.pi / 2, -2.0])
def test_a_ground_steeper_than_a_wall_is_refused(bad: float) -> None:
    with pytest.raises(ParameterError, match="slope"):
        load_model("five_link", slope=bad)
