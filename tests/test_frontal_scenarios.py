"""Frontal mechanism of chapter 4: actuator chain, energy laws, hybrid scenarios."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from conftest import FRONTAL_RUNS
from scipy.integrate import quad, solve_ivp

from rotto_dyn.analytic.lagrangian import TwoLinkPendulum
from rotto_dyn.errors import RottoError
from rotto_dyn.hybrid import SimLog, SimulationSettings
from rotto_dyn.stance import StanceModel
from walking import ScenarioResult, all_scenarios, run_scenario
from walking.actuators import ActuatedController, PositionLoop, TorqueLoop, constant_setpoint
from walking.errors import ControllerError
from walking.orbits import Cycle, guess_after_event
from walking.oscillators.frontal import scenarios as fs
from walking.oscillators.frontal.controllers import _F, IntuitiveLaw, OptimalLaw, oscillation_energy
from walking.setpoints import StepSchedule

STEP_TOL = 1e-6  # [N m] lag step response vs closed form
IMPACT_RTOL = 1e-6  # blocked impact energy ratio vs the rigid-body closed form
OVERSHOOT_XI_0707 = 0.0432  # exp(-pi 0.707 / sqrt(1 - 0.707^2))
#: the session's blocked and PD runs are shared with tests/test_frontal_reference.py
pytestmark = pytest.mark.xdist_group(FRONTAL_RUNS)


# --------------------------------------------------------------------------- actuators
def _lag_response(loop: TorqueLoop, command: float, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    sol = solve_ivp(
        lambda t, z: loop.dz(z, command),
        (0.0, t_end),
        np.zeros(2),
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        dense_output=True,
    )
    t = np.linspace(0.0, t_end, 2001)
    return t, sol.sol(t)[0]


def test_torque_lag_step_response_matches_second_order_formula() -> None:
    loop = TorqueLoop()
    t, m = _lag_response(loop, 1.0, 0.1)
    np.testing.assert_allclose(m, loop.step_response(t), atol=STEP_TOL)
    assert loop.overshoot == pytest.approx(OVERSHOOT_XI_0707, abs=2e-4)
    assert m.max() - 1.0 == pytest.approx(loop.overshoot, abs=1e-4)
    # peak time pi / w_d
    t_peak = math.pi * loop.T / math.sqrt(1 - loop.xi**2)
    assert t[np.argmax(m)] == pytest.approx(t_peak, abs=1e-4)


def test_torque_and_angle_saturations_hold() -> None:
    loop = TorqueLoop()
    t, m = _lag_response(loop, 100.0, 0.1)  # a command 20 x the limit
    assert m.max() > loop.M_max  # the lag's state overshoots the saturated command ...
    applied = [loop.applied(np.array([x, 0.0])) for x in m]
    assert max(applied) == pytest.approx(loop.M_max)  # ... the applied torque does not
    pos = PositionLoop()
    assert pos.command(1.0, 0.0, 0.0) == pytest.approx(pos.K_p * math.radians(10.0))
    assert pos.command(-1.0, 0.0, 0.0) == pytest.approx(-pos.K_p * math.radians(10.0))
    ctl = ActuatedController(constant_setpoint(0.0))
    tau = ctl.torque(0.0, np.zeros(2), np.zeros(2), np.array([20.0, 0.0]))
    np.testing.assert_array_equal(tau, [0.0, loop.M_max])  # pivot unactuated


@pytest.mark.parametrize(
    "make",
    [
        lambda: TorqueLoop(T=0.0),
        lambda: TorqueLoop(T=-0.009),
        lambda: TorqueLoop(xi=0.0),
        lambda: TorqueLoop(M_max=-5.0),
        lambda: PositionLoop(K_p=-200.0),
        lambda: PositionLoop(K_D=-10.0),
        lambda: PositionLoop(alpha_max=0.0),
        lambda: ActuatedController(constant_setpoint(), joint=2),
        lambda: StepSchedule((0.25, 0.4), (1.0, 0.0)),
    ],
)
def test_bad_actuator_parameters_raise(make: object) -> None:
    with pytest.raises(ControllerError) as err:
        make()  # type: ignore[operator]
    assert isinstance(err.value, RottoError)


# --------------------------------------------------------------------------- laws
def test_F_closed_form_matches_quadrature() -> None:
    tp = TwoLinkPendulum.frontal()
    for a in (-0.4, 0.1, 0.3):
        ref, _ = quad(
            lambda x: (
                (tp.a22 + tp.a12 * math.cos(x)) / (tp.a11 + tp.a22 + 2 * tp.a12 * math.cos(x))
            ),
            0.0,
            a,
        )
        assert float(_F(a)) == pytest.approx(ref, abs=1e-12)


def test_optimal_law_bounds_and_mirror_symmetry() -> None:
    from rotto_dyn.model import load_model

    right = load_model("frontal").stance("right")
    Hs = StepSchedule((0.4,))
    law_r = OptimalLaw(oscillation_energy(right), Hs, side=1.0)
    # the same energy (the bundled model's mirror is exact only to ~1e-4 in M[0, 0])
    H_r = oscillation_energy(right)
    law_l = OptimalLaw(lambda q, v: H_r(-q, -v), Hs, side=-1.0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = np.array([rng.uniform(0.0, 0.05), rng.uniform(-0.1, 0.1)])
        v = rng.uniform(-0.3, 0.3, 2)
        a = law_r(0.0, q, v)
        a_star = min(law_r.alpha0, law_r.gamma * abs(0.4 - law_r.H(q, v)))
        assert abs(a) <= a_star + 1e-15
        assert law_l(0.0, -q, -v) == pytest.approx(-a)  # the left stance is the mirror
    assert OptimalLaw(law_r.H, lambda t: law_r.H(np.zeros(2), np.zeros(2)))(
        0.0, np.zeros(2), np.zeros(2)
    ) == pytest.approx(0.0)


def test_intuitive_law_leans_towards_the_fall_by_the_energy_deficit() -> None:
    H = lambda q, v: 0.25  # noqa: E731
    law = IntuitiveLaw(H, StepSchedule((0.4,)), side=1.0)
    assert law(0.0, np.array([0.02, 0.0]), np.zeros(2)) == pytest.approx(-0.14 * 0.15)
    assert law(0.0, np.array([-0.02, 0.0]), np.zeros(2)) == pytest.approx(0.14 * 0.15)
    assert law(0.0, np.zeros(2), np.zeros(2)) == pytest.approx(-0.14 * 0.15)  # side at phi = 0


# --------------------------------------------------------------------------- scenarios
def test_scenarios_are_registered() -> None:
    names = ("frontal-blocked", "frontal-pd", "frontal-intuitive", "frontal-friction")
    for name in (*names, "frontal-optimal"):
        assert name in all_scenarios()


def test_blocked_case_ends_zeno_losing_energy_at_every_impact(blocked: ScenarioResult) -> None:
    log = blocked.log
    assert log.status == "zeno", log.message
    assert blocked.metrics["coordinates"] == ["phi", "body_roll"]
    assert log.energy[0] == pytest.approx(0.275, abs=2e-3)  # 3 deg above rest
    assert all(e.energy_after < e.energy_before for e in log.events)
    gaps = np.diff([e.t for e in log.events])
    assert np.all(np.diff(gaps[:50]) < 0)  # impacts come ever faster


def test_pd_case_loses_energy_at_every_impact(pd: ScenarioResult) -> None:
    # an impact caught by the late guard happens TOUCHDOWN_SLACK below the ground: the
    # new stance model's potential is higher by at most m g slack
    slack_energy = 6.0 * 9.81 * fs.TOUCHDOWN_SLACK
    for e in pd.log.events:
        assert e.energy_after <= e.energy_before + (slack_energy if e.guard != "touchdown" else 0)
    assert pd.log.status == "zeno"  # it comes to rest too


@pytest.mark.xfail(
    strict=True,
    reason="thesis Fig. 4.8: PD damps 2.5x slower than blocked; in this model the PD-held "
    "body dissipates energy between impacts and the PD case damps ~16x faster",
)
def test_pd_case_damps_slower_than_blocked(pd: ScenarioResult) -> None:
    assert pd.metrics["damping_slowdown_vs_blocked"] > 1.0


@cache
def _short(name: str) -> ScenarioResult:
    """A short run of a scenario, once per session (the cycle search makes runs slow)."""
    return run_scenario(name, True)


def test_energy_scenarios_end_on_a_stable_cycle() -> None:
    """The rocking under (3.83) and under (3.80)-(3.81) ends on a cycle: the step map from
    one right-foot touchdown to the next has a fixed point inside the unit circle."""
    for name in ("frontal-intuitive", "frontal-optimal"):
        m = _short(name).metrics
        _short(name).find_cycle()
        orbit = m["orbit"]
        assert m["periodic_orbit"] and orbit["converged"], orbit
        assert orbit["residual"] < 1e-6 and 0.0 < orbit["spectral_radius"] < 1.0
    # iterating the map from where the run ended converges to the fixed point, the distance
    # between successive steps shrinking by the leading multiplier (a power iteration: a
    # check of the differenced monodromy by the map itself)
    res = _short("frontal-intuitive")
    orbit = res.metrics["orbit"]
    modes = fs._energy_modes("intuitive", lambda t: 0.4, 0.0, 0.0)
    cycle = Cycle(modes, "right", "touchdown", np.array(orbit["state"]), orbit["period_s"])
    smap = cycle.step_map()
    x = guess_after_event(res.log, "touchdown", "right")
    gaps = []
    for _ in range(6):
        nxt = smap(x)
        gaps.append(float(np.max(np.abs(nxt - x))))
        x = nxt
    ratios = np.array(gaps[2:]) / np.array(gaps[1:-1])
    assert np.all(np.abs(ratios - orbit["spectral_radius"]) < 0.1 * orbit["spectral_radius"])
    assert float(np.max(np.abs(x - np.array(orbit["state"])))) < 1e-4


def test_rocking_on_compliant_ground_ends_on_a_stable_cycle() -> None:
    """frontal-surfaces (wood): the step map from one right apex of the rocking to the next,
    with the lateral place pinned at the section (the uniform ground does not depend on it:
    unpinned, every cycle would have a shifted neighbour and a multiplier 1). A stable fixed
    point at an apex; iterating the map from where the run ended, successive gaps shrink by
    its leading multiplier."""
    res = _short("frontal-surfaces")
    res.find_cycle()
    orbit = res.metrics["orbit"]
    assert res.metrics["periodic_orbit"] and orbit["converged"], orbit
    assert orbit["residual"] < 1e-6
    x = np.array(orbit["state"])
    n = 4
    assert x[0] == 0.0 and x[2] > 0.0 and abs(x[n + 2]) < 1e-6  # pinned, right apex
    rho = orbit["spectral_radius"]
    assert 0.0 < rho < 1.0
    cycle = res.cycle
    smap = cycle.step_map()
    y = cycle.guess
    gaps = []
    for _ in range(3):
        nxt = smap(y)
        gaps.append(float(np.max(np.abs(nxt - y))))
        y = nxt
    assert gaps[2] / gaps[1] == pytest.approx(rho, rel=0.3)


def _intuitive(gamma: float, t_end: float, Hs: StepSchedule) -> SimLog:
    def make(s: float, st: StanceModel) -> ActuatedController:
        return ActuatedController(IntuitiveLaw(oscillation_energy(st), Hs, gamma=gamma, side=s))

    return fs._run(
        fs.frontal_modes(make), 2, t_end, settings=SimulationSettings(rtol=1e-8, atol=1e-9)
    )


def test_intuitive_law_sustains_a_periodic_orbit_and_its_reverse_dies() -> None:
    Hs = StepSchedule((0.25,))
    log = _intuitive(0.14, 8.0, Hs)
    assert log.status == "completed", log.message
    apex = fs.apex_section(log)
    assert apex["apex_periodic_orbit"], apex
    assert apex["apex_phi_deg"] > 1.0
    wrong = _intuitive(-0.14, 8.0, Hs)  # leaning away from the fall damps
    late = log.t > 6.0
    assert log.energy[late].mean() > 1.5 * wrong.energy[wrong.t > 6.0].mean()
    assert not fs.apex_section(wrong)["apex_periodic_orbit"]


def test_intuitive_law_raises_energy_with_its_set_point() -> None:
    res = _short("frontal-intuitive")
    steps = res.metrics["steps"]
    assert steps[1]["mean_energy_last_second_J"] > 1.5 * steps[0]["mean_energy_last_second_J"]
    assert res.log.status == "completed"


@pytest.mark.xfail(
    strict=True,
    reason="with gamma = 0.14 rad/J the proportional law (3.83) settles ~50 % below its set "
    "point here (the thesis's simulation reaches it in 1 s)",
)
def test_intuitive_law_reaches_its_set_point() -> None:
    res = _short("frontal-intuitive")
    assert res.metrics["steps"][1]["transient_s"] is not None


def test_optimal_law_raises_energy_with_each_set_point_step() -> None:
    res = _short("frontal-optimal")
    levels = [step["mean_energy_last_second_J"] for step in res.metrics["steps"]]
    assert res.log.status == "completed"
    assert np.all(np.diff(levels) > 0.05), levels


def test_static_moment_shifts_the_oscillation_centre() -> None:
    """Fig. 4.15-4.16: a constant moment at the support moves the oscillation's centre in its
    direction, and the energy law still holds the energy near where it holds it without."""
    from walking.oscillators.frontal.scenarios import static_torque

    m = static_torque(True).metrics
    assert m["oscillation_centre_deg"] > m["oscillation_centre_without_torque_deg"]
    assert abs(m["mean_energy_J"] - m["mean_energy_without_torque_J"]) < 0.05


def test_blocked_impact_loss_equals_the_rigid_body_closed_form(blocked: ScenarioResult) -> None:
    """The welded mechanism is one rigid body rocking from foot O onto foot F: angular
    momentum about F is conserved, so ``w+ / w- = (I_C + m (C - F).(C - O)) / I_F`` and, at
    ``phi = 0`` where the potential is the same before and after, the energy ratio is
    ``I_F w+^2 / (I_O w-^2)``. Built from (3.82) alone, without Pinocchio or the URDF."""
    from rotto_dyn.params import parameters

    p = parameters("frontal")
    m1, m2, ob, oc, bd = p["m1"], p["m2"], p["OB"], p["OC"], p["BD"]
    g0, g1 = p["gamma0"], p["gamma1"]
    # right stance at phi = 0, lateral axis towards the other foot F, heights up
    B = ob * np.array([math.sin(g1), math.cos(g1)])
    C1 = oc * np.array([math.sin(g0), math.cos(g0)])
    D = B + np.array([0.0, bd])  # the body upright (body_roll = 0)
    F = np.array([2.0 * B[0], 0.0])
    m = m1 + m2
    C = (m1 * C1 + m2 * D) / m
    I_O = p["I_O"] + p["J2"] + m2 * float(D @ D)
    I_C = I_O - m * float(C @ C)
    I_F = I_C + m * float((C - F) @ (C - F))
    ratio_w = (I_C + m * float((C - F) @ C)) / I_F  # O is the origin
    expected = I_F * ratio_w**2 / I_O
    first = blocked.log.events[0]
    assert first.energy_after / first.energy_before == pytest.approx(expected, rel=IMPACT_RTOL)


def test_reaching_law_reaches_its_set_point_and_the_thesis_law_does_not() -> None:
    """Beyond the thesis: (3.83) on a reference moved at each impact by the swing's energy
    error settles on its set point (mean energy within 1 %); (3.83) itself, proportional,
    stays well below it with the impact losses."""
    res = run_scenario("frontal-reaching", True)
    assert res.log.status == "completed"
    (ours,), (theirs,) = res.metrics["ours"], res.metrics["thesis_law"]
    assert ours["reached"] and abs(ours["relative_error"]) < 0.01
    assert ours["band_time_s"] is not None
    assert theirs["relative_error"] < -0.2 and not theirs["reached"]
    # the reference moves only at impacts: between them it is constant
    R = res.log.z[:, 2]
    jumps = np.flatnonzero(np.abs(np.diff(R)) > 0)
    impact_times = {ev.t for ev in res.log.events}
    assert jumps.size and all(res.log.t[j + 1] in impact_times for j in jumps)
