"""Double-pendulum control laws (3.15)-(3.30) and the chapter-3 scenarios."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from rotto_dyn.analytic.lagrangian import TwoLinkPendulum
from rotto_dyn.errors import RottoError
from walking import ScenarioResult, all_scenarios, run_scenario
from walking.errors import ControllerError
from walking.oscillators.double_pendulum import scenarios as dp_scenarios
from walking.oscillators.double_pendulum.controllers import (
    AdjustedAngleControl,
    SpeedGradientControl,
    adjustment,
    energy_above_rest,
    j_inertias,
    speed_gradient_direction,
)
from walking.setpoints import StepSchedule

FD_STEP = 1e-6
"""central-difference step for F'(alpha) [rad]"""
FD_TOL = 1e-8
IDENTITY_TOL = 1e-10
"""(3.15)'s bracket equals alpha' to rounding"""
MONOTONE_TOL = 1e-9
"""allowed growth of |H - H_s| between log samples [J] (integrator tolerance 1e-8)"""

DP_NAMES = (
    "dp-speed-gradient",
    "dp-optimal-up",
    "dp-optimal-down",
    "dp-friction",
    "dp-friction-10x",
    "dp-static-torque",
)


@cache
def run(name: str, short: bool = True) -> ScenarioResult:
    return run_scenario(name, short)


def pendulum(name: str = "double_pendulum") -> TwoLinkPendulum:
    return TwoLinkPendulum.double_pendulum(name)


@pytest.mark.parametrize("name", ["double_pendulum", "double_pendulum_experimental"])
def test_adjustment_is_the_integral_of_j2_over_j1(name: str) -> None:
    m = pendulum(name)
    alpha = np.linspace(-3.0, 3.0, 61)
    j1, j2 = j_inertias(m, alpha)
    dF = (adjustment(m, alpha + FD_STEP) - adjustment(m, alpha - FD_STEP)) / (2 * FD_STEP)
    np.testing.assert_allclose(dF, j2 / j1, atol=FD_TOL)
    assert float(adjustment(m, 0.0)) == 0.0


def test_speed_gradient_bracket_is_the_interlink_rate(rng: np.random.Generator) -> None:
    m = pendulum()
    for _ in range(20):
        q, v = rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        assert math.isclose(speed_gradient_direction(m, q, v), v[1], abs_tol=IDENTITY_TOL)


def test_unsaturated_speed_gradient_never_increases_the_energy_error() -> None:
    m = pendulum()
    steps = (0.0, 1.5, 3.0)
    hs = StepSchedule((3.8, 6.0, 2.0), steps)
    law = SpeedGradientControl(m, gamma=0.1, setpoint=hs)
    log = dp_scenarios._run("double_pendulum", law, np.array([0.2, 0.0]), 4.5)
    assert log.status == "completed"
    Hs = np.array([hs(t) for t in log.t])
    # power of M_c: dH/dt = M_c alpha' (no friction, no torque at O)
    dH = log.tau[:, 1] * log.v[:, 1]
    assert np.all(dH * (log.energy - Hs) <= MONOTONE_TOL)
    for a, b in zip(steps, (*steps[1:], math.inf), strict=False):
        s = (log.t >= a) & (log.t < b)
        err = np.abs(log.energy[s] - Hs[s])
        assert np.all(np.diff(err) <= MONOTONE_TOL)


def test_energy_of_the_controller_matches_the_log() -> None:
    m = pendulum()
    res = run("dp-speed-gradient")
    for k in (0, len(res.log.t) // 2, -1):
        H = energy_above_rest(m, res.log.q[k], res.log.v[k])
        assert math.isclose(H, res.log.energy[k], abs_tol=1e-9)


@pytest.mark.parametrize(("law", "e0", "grows"), [("swing", 0.05, True), ("damp", 2.0, False)])
def test_optimal_swinging_and_damping(law: str, e0: float, grows: bool) -> None:
    """(3.27) pumps, (3.28) drains: the energy at successive turning points is monotone."""
    m = pendulum("double_pendulum_experimental")
    ctrl = AdjustedAngleControl(m, law)  # type: ignore[arg-type]
    q0 = dp_scenarios.turning_point(m, e0)
    log = dp_scenarios._run("double_pendulum_experimental", ctrl, q0, 6.0)
    phi_dot = log.v[:, 0]
    turns = np.flatnonzero(np.diff(np.signbit(phi_dot)))[1:]
    e_turn = log.energy[turns]
    assert e_turn.size >= 4
    d = np.diff(e_turn)
    assert np.all(d > 0) if grows else np.all(d < 0)


def test_every_scenario_is_registered_with_its_thesis_source() -> None:
    for name in DP_NAMES:
        assert name in all_scenarios()
    res = run("dp-optimal-down")
    assert res.metrics["coordinates"] == ["phi", "alpha"]
    assert "Table 3.1" in res.thesis["source"]


def test_speed_gradient_reaches_every_set_point() -> None:
    res = run("dp-speed-gradient")
    assert all(t is not None for t in res.metrics["transient_times_s"])


def test_speed_gradient_at_its_set_point_has_no_attracting_cycle() -> None:
    """At H = H_s the law (3.15) vanishes and what remains is the free double pendulum. The
    step map (section phi = 0 upwards) has a fixed point near the run's end, a closed
    trajectory, but a neutral one: the free motion on an energy level is conservative, so its
    two multipliers within the level lie on the unit circle with product 1 (the level's
    return map preserves area); the third, across the levels, is the law's attraction. The
    run does not settle (its section points spread), as a neutral cycle lets it."""
    res = run("dp-speed-gradient", short=False)
    res.find_cycle()
    m = res.metrics
    orbit = m["orbit"]
    assert orbit["converged"] and orbit["residual"] < 1e-9
    assert not m["periodic_orbit"] and orbit["neutral"]
    lam = sorted((complex(*z) for z in orbit["multipliers"]), key=abs)
    across, level = lam[0], lam[1:]
    assert 0.0 < abs(across) < 0.1
    assert abs(abs(level[0] * level[1]) - 1.0) < 1e-8
    assert all(abs(abs(z) - 1.0) < 1e-8 for z in level)
    assert m["poincare_spread"] > 0.1


@pytest.mark.parametrize("name", ["dp-optimal-up", "dp-optimal-down", "dp-friction"])
def test_energy_law_reaches_set_point_and_a_periodic_orbit(name: str) -> None:
    res = run(name)
    m = res.metrics
    assert m["transient_time_s"] is not None
    assert res.find_cycle()["periodic_orbit"]
    # the angle law never asks for more than alpha_0 = 10 deg (the PD loop lags below it)
    assert m["max_interlink_angle_deg"] <= 10.5


def test_tenfold_friction_leaves_an_energy_deficit_on_a_periodic_orbit() -> None:
    """Table 3.1: the law cannot compensate; the amplitude drops but the swing persists."""
    weak, strong = run("dp-friction").metrics, run("dp-friction-10x").metrics
    assert run("dp-friction-10x").find_cycle()["periodic_orbit"]
    assert strong["steady_energy_error_J"] < -0.05 * strong["final_setpoint_J"]
    assert strong["amplitude_rad"] < weak["amplitude_rad"]


def test_static_torque_shifts_the_oscillation_centre() -> None:
    res = run("dp-static-torque", short=False)
    res.find_cycle()
    m = res.metrics
    p = pendulum("double_pendulum_experimental")
    # equilibrium of the rigid pendulum (alpha = 0) under the torque: M = |b1 + b2| sin phi
    static_shift = math.degrees(math.asin(dp_scenarios.STATIC_TORQUE / -(p.b11 + p.b12 + p.b13)))
    assert m["periodic_orbit"]
    assert 0.5 * static_shift < m["oscillation_centre_deg"] < 2.0 * static_shift
    assert abs(m["steady_energy_error_J"]) < 0.1 * m["final_setpoint_J"]


@pytest.mark.parametrize(
    "make",
    [
        lambda m: SpeedGradientControl(m, gamma=-1.0, setpoint=lambda t: 1.0),
        lambda m: SpeedGradientControl(m, gamma=0.1, setpoint=lambda t: 1.0, m_max=-5.0),
        lambda m: SpeedGradientControl(m, gamma=math.nan, setpoint=lambda t: 1.0),
        lambda m: AdjustedAngleControl(m, "swing", k_p=-50.0),
        lambda m: AdjustedAngleControl(m, "swing", k_d=-1.0),
        lambda m: AdjustedAngleControl(m, "swing", alpha_0=4.0),
        lambda m: AdjustedAngleControl(m, "energy"),
        lambda m: AdjustedAngleControl(m, "pump"),
        lambda m: StepSchedule((1.0, 2.0), (1.0, 2.0)),
        lambda m: StepSchedule((1.0, 2.0), (0.0, 0.0)),
    ],
)
def test_bad_parameters_raise(make) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ControllerError) as info:
        make(pendulum())
    assert isinstance(info.value, RottoError)


def test_non_finite_state_raises() -> None:
    m = pendulum()
    for ctrl in (
        SpeedGradientControl(m, gamma=0.1, setpoint=lambda t: 1.0),
        AdjustedAngleControl(m, "swing"),
    ):
        with pytest.raises(ControllerError):
            ctrl.torque(0.0, np.array([math.nan, 0.0]), np.zeros(2), np.zeros(0))
