"""Chapter 2: the variable-length pendulum scenarios, (2.19) and the energy feedback."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

import walking.oscillators.vlp.scenarios  # noqa: F401  (registers the scenarios)
from rotto_dyn.errors import RottoError
from rotto_dyn.params import gravity, parameters
from tests.conftest import model
from walking import ScenarioResult, all_scenarios, run_scenario
from walking.errors import ControllerError
from walking.oscillators.vlp.controllers import (
    EnergyFeedback,
    energy_gain_per_period,
    run_energy_feedback,
)
from walking.oscillators.vlp.relay import run_relay
from walking.oscillators.vlp.scenarios import _swing_energy
from walking.setpoints import StepSchedule

GAIN_RTOL = 1e-6
"""(2.19) against the simulated energy jumps (integrator tolerance 1e-10)"""
VLP_SCENARIOS = sorted(name for name in all_scenarios() if name.startswith("vlp-"))
ENERGY_SCENARIOS = [
    "vlp-energy-steps",
    "vlp-energy-steps-down",
    "vlp-friction",
    "vlp-experimental",
    "vlp-experimental-down",
    "vlp-gamma",
]


def _vlp() -> tuple[float, float, float]:
    p = parameters("vlp")
    return p["mass"], p["l_min"], p["l_max"]


def test_all_scenarios_registered() -> None:
    assert set(VLP_SCENARIOS) == {"vlp-swing", "vlp-damp", *ENERGY_SCENARIOS}


@cache
def _short(name: str) -> ScenarioResult:
    """A short run, once per session (its wall-clock budget is checked by
    bench/simulation.py, not here: a loaded machine must not fail a test)."""
    return run_scenario(name, True)


@pytest.mark.parametrize("name", VLP_SCENARIOS)
def test_scenario_runs_short(name: str) -> None:
    res = _short(name)
    assert res.log.status == "completed"
    assert res.metrics["coordinates"] == ["phi", "l"]
    assert res.log.q.shape[1] == 2
    assert res.thesis
    if name in ENERGY_SCENARIOS:
        assert res.setpoint is not None
        assert res.metrics["transient_time_s"] is not None
        assert res.find_cycle()["periodic_orbit"], res.metrics["orbit"]
        orbit = res.metrics["orbit"]
        # the fixed point of the step map over a period: one passage of the hanging angle
        # each way, stable, its period about that of the free pendulum of length l0 = 0.55 m
        assert orbit["returns"] == 2 and orbit["residual"] < 1e-8
        assert 0.0 < orbit["spectral_radius"] < 1.0
        assert 1.2 < orbit["period_s"] < 1.8
    else:
        ratio = np.array(res.metrics["one_minus_cos_ratio"])
        assert ratio.size >= 3
        assert res.metrics["one_minus_cos_ratio_max_rel_error"] < GAIN_RTOL


def test_frictionless_tracking_has_no_steady_error() -> None:
    """Without friction the fixed point is H = Hs with the slide at l0: the error vanishes
    (with friction, a P-regulator, it does not)."""
    for name in ("vlp-energy-steps", "vlp-energy-steps-down", "vlp-experimental"):
        assert abs(_short(name).metrics["steady_energy_error_J"]) < 1e-3, name
    fr = _short("vlp-friction").metrics
    assert fr["steady_energy_error_J"] < -1e-2  # losses leave the energy below Hs


@pytest.mark.parametrize("phi01", [-0.1, -0.5, -1.2])
def test_gain_per_period_matches_relay_simulation(phi01: float) -> None:
    """(2.19), corrected, equals the energy after the first semi-oscillation of (2.39)
    minus the initial one; the printed factor 1/2 m l_max does not."""
    m, l_min, l_max = _vlp()
    g = gravity()
    log = run_relay("swing", phi01, 2.0)
    extreme = next(e for e in log.events if "phi' = 0" in e.guard)
    measured = extreme.energy_after - log.energy[0]
    i = int(np.searchsorted(log.t, extreme.t))
    phi04 = float(log.q[i, 0])
    predicted = energy_gain_per_period(m, g, l_min, l_max, phi01, phi04)
    assert predicted == pytest.approx(measured, rel=GAIN_RTOL)
    # phi04 from (2.13) gives the same
    assert energy_gain_per_period(m, g, l_min, l_max, phi01) == pytest.approx(
        measured, rel=GAIN_RTOL
    )
    as_printed = m * g * (l_max - l_min) * (1 - math.cos(phi04)) + 0.5 * m * l_max * (
        1 - math.cos(phi01)
    ) * ((l_max / l_min) ** 2 - 1)
    assert abs(as_printed / measured - 1) > 0.1


def test_slide_held_and_energy_conserved_between_switches() -> None:
    """Physics residual of the hold controller: between events the slide does not move
    and, without friction, the energy is constant."""
    m, l_min, l_max = _vlp()
    law = EnergyFeedback(l_min, l_max, 2.0)
    Hs = -m * gravity() * law.x0 + _swing_energy((0.7,))[0]
    log = run_energy_feedback(
        model("vlp"), law, StepSchedule.from_durations((Hs,), (4.0,)), -0.2, 4.0
    )
    assert len(log.events) >= 4
    bounds = [0.0, *(e.t for e in log.events), log.t[-1]]
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        inside = (log.t > a) & (log.t < b)
        if inside.sum() < 3:
            continue
        assert np.ptp(log.q[inside, 1]) < 1e-9
        assert np.max(np.abs(log.v[inside, 1])) < 1e-8
        assert np.ptp(log.energy[inside]) < 1e-8


def test_switch_conserves_angular_momentum() -> None:
    """(2.12): m l^2 phi' is the same just before and just after each length change."""
    m, l_min, l_max = _vlp()
    law = EnergyFeedback(l_min, l_max, 2.0)
    Hs = -m * gravity() * law.x0 + _swing_energy((1.0,))[0]
    log = run_energy_feedback(
        model("vlp"), law, StepSchedule.from_durations((Hs,), (3.0,)), -0.3, 3.0
    )
    same_t = np.flatnonzero(np.diff(log.t) == 0)
    assert same_t.size >= 3
    L = m * log.q[:, 1] ** 2 * log.v[:, 0]
    np.testing.assert_allclose(L[same_t + 1], L[same_t], rtol=1e-12, atol=1e-14)


def test_printed_sign_of_2_44_drives_energy_away() -> None:
    """With the sign printed in (2.44) (``+dl`` for phi phi' > 0), which is what
    ``distance=False`` gives on the point-mass pendulum, the energy moves away from a
    set point above it: the law used (opposite sign) is the consistent one."""
    m, l_min, l_max = _vlp()
    H_rest = -m * gravity() * 0.5 * (l_min + l_max)
    Hs = H_rest + _swing_energy((0.7,))[0]
    sp = StepSchedule.from_durations((Hs,), (6.0,))
    body = model("vlp")
    good = run_energy_feedback(body, EnergyFeedback(l_min, l_max, 2.0), sp, -0.3, 6.0)
    printed = run_energy_feedback(
        body, EnergyFeedback(l_min, l_max, 2.0, distance=False), sp, -0.3, 6.0
    )
    e0 = abs(Hs - good.energy[0])
    assert abs(Hs - good.energy[-1]) < 0.05 * e0
    assert np.max(np.abs(printed.q[:, 0])) < 0.3 + 1e-9  # never swings higher
    assert abs(Hs - printed.energy[-1]) > 0.5 * e0


@pytest.mark.parametrize(
    "make",
    [
        lambda: EnergyFeedback(0.6, 0.5, 1.0),
        lambda: EnergyFeedback(0.5, 0.5, 1.0),
        lambda: EnergyFeedback(0.5, 0.6, -1.0),
        lambda: EnergyFeedback(0.5, 0.6, math.nan),
        lambda: energy_gain_per_period(0.5, 9.81, 0.6, 0.5, -0.1),
        lambda: energy_gain_per_period(-0.5, 9.81, 0.5, 0.6, -0.1),
        lambda: energy_gain_per_period(0.5, 9.81, 0.5, 0.6, math.inf),
        lambda: run_energy_feedback(
            model("vlp"), EnergyFeedback(0.5, 0.6, 1.0), lambda t: -2.0, math.nan, 1.0
        ),
        lambda: run_energy_feedback(
            model("vlp"), EnergyFeedback(0.5, 0.6, 1.0), lambda t: -2.0, -0.1, 1.0, -0.1
        ),
        lambda: StepSchedule.from_durations((1.0, 2.0), (1.0,)),
    ],
)
def test_bad_parameters_rejected(make: object) -> None:
    with pytest.raises(ControllerError) as info:
        make()  # type: ignore[operator]
    assert isinstance(info.value, RottoError)
    assert str(info.value)


def test_saturation_2_46() -> None:
    law = EnergyFeedback(0.5, 0.6, 2.0)
    assert law.length(-3.0, 0.0, outward=True) == 0.5  # far below Hs: raise, l_min
    assert law.length(-3.0, 0.0, outward=False) == 0.6
    assert law.length(0.0, 0.0, outward=True) == pytest.approx(0.55)
    assert law.length(0.1, 0.0, outward=True) == pytest.approx(0.55 + 0.1 * 2.0 * 0.05)


def test_smaller_gain_slows_the_transient() -> None:
    """Fig. 2.21: (2.44) behaves as a P-regulator."""
    m = _short("vlp-gamma").metrics
    slow, fast = m["transient_time_by_gamma_s"]
    assert m["gammas_per_J"][0] < m["gammas_per_J"][1]
    assert slow > 1.3 * fast


def test_experimental_setup_goes_down_from_3_to_1_joule() -> None:
    """Fig. 2.20. Without the setup's dissipation the last part of the approach is slow
    (the energy error decays about tenfold per 12 s), so the short run ends with a small
    error that is still shrinking, not with none."""
    res = _short("vlp-experimental-down")
    m = res.metrics
    assert m["setpoints_above_reference_J"] == [3.0, 1.0]
    assert m["transient_3J_to_1J_s"] is not None and res.find_cycle()["periodic_orbit"]
    t, err = res.log.t, res.log.energy - res.setpoint
    early = np.mean(err[(t > 28.0) & (t <= 33.0)])
    late = np.mean(err[(t > 43.0) & (t <= 48.0)])
    assert 0 < late < 0.3 * early
    assert late < 0.01 * 1.0
