"""``rotto simulate`` scenarios of chapter 2: the variable-length pendulum.

* ``vlp-swing``, ``vlp-damp``: the relay laws (2.39) and (2.40) (Figs. 2.4-2.7).
* ``vlp-energy-steps``, ``vlp-energy-steps-down``: the energy feedback (2.44)-(2.46)
  with the set point stepped over three levels (Figs. 2.9-2.12).
* ``vlp-friction``: the same with viscous pivot friction c = 0.01 N m s (Figs. 2.13-2.14).
* ``vlp-experimental``: the feedback on the two-mass model of the setup (2.47)-(2.49),
  1 J -> 3 J (section 2.4.2, Figs. 2.17-2.18).

Set points of the point-mass pendulum are given as the amplitude ``a`` of the free
pendulum of length ``l0`` (2.45) with that energy, ``Hs = -m g l0 cos a`` (energy zero at
O); the thesis gives no numbers for the levels of Figs. 2.9-2.14.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from rotto_dyn.hybrid import SimLog
from rotto_dyn.model import load_model
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.params import gravity, parameters
from walking.orbits import Cycle, guess_after_event
from walking.oscillators.scenarios import (
    ScenarioResult,
    energy_metrics,
    orbit_metrics,
    scenario,
    transient_time,
)
from walking.oscillators.vlp.controllers import (
    EnergyFeedback,
    feedback_modes,
    hanging_angle,
    run_energy_feedback,
)
from walking.oscillators.vlp.relay import Law, extremes, run_relay
from walking.setpoints import StepSchedule

COORDINATES = ["phi", "l"]
GAMMA_VLP = 2.0
"""gain of (2.44) for the (2.41) pendulum [1/J]. A switch at the vertical changes the
energy by about ``m g (l_max - l_min) = 0.49 J`` per unit of ``gamma (Hs - H)``; above
about 2.5 /J the loop overshoots into a relay limit cycle, below 1 /J it is slow and, with
friction, leaves a period-2 orbit."""
GAMMA_EXPERIMENTAL = 0.5
"""gain of (2.44) for the setup (2.47) [1/J]: the same reasoning with m2 g stroke = 2.2 J"""
THESIS_SIM = "§2.4.1, Figs. 2.9-2.14 (MATLAB-Simulink; no set-point values given)"


def _post_reset(log: SimLog) -> SimLog:
    """The log without the pre-event sample of each event, for the Poincare section:
    the section phi = 0 is also a guard, and a pair of samples at one instant with two
    slide lengths would make the section state depend on round-off."""
    return log.samples(np.append(np.diff(log.t) > 0, True))


def _relay(name: str, description: str, law: Law, phi0: float, t_end: float) -> ScenarioResult:
    p = parameters("vlp")
    l_min, l_max = p["l_min"], p["l_max"]
    log = run_relay(law, phi0, t_end)
    ext = extremes(log)
    ratio = (1.0 - np.cos(ext[1:])) / (1.0 - np.cos(ext[:-1]))
    expected = (l_max / l_min) ** 3 if law == "swing" else (l_min / l_max) ** 3
    metrics: dict[str, Any] = {
        "coordinates": COORDINATES,
        "extremes_rad": ext.tolist(),
        "one_minus_cos_ratio": ratio.tolist(),
        "one_minus_cos_ratio_expected": expected,
        "one_minus_cos_ratio_max_rel_error": float(np.max(np.abs(ratio / expected - 1.0)))
        if ratio.size
        else None,
        "energy_start_J": float(log.energy[0]),
        "energy_end_J": float(log.energy[-1]),
        **orbit_metrics(_post_reset(log)),
    }
    # the relay log has q = [phi] only; add the length for the plots and the coordinates
    length = np.where(np.array(log.mode) == "l_min", l_min, l_max)
    log = dataclasses.replace(
        log,
        q=np.column_stack([log.q[:, 0], length]),
        v=np.column_stack([log.v[:, 0], np.zeros_like(length)]),
        tau=np.column_stack([log.tau[:, 0], np.zeros_like(length)]),
    )
    sign = ">" if law == "swing" else "<"
    thesis = {
        "one_minus_cos_ratio": f"(2.14): (l_max/l_min)^3 = {(l_max / l_min) ** 3:.4f} per "
        "semi-oscillation for (2.39); (l_min/l_max)^3 for (2.40) by the same argument",
        "behaviour": f"{'Fig. 2.4/2.5' if law == 'swing' else 'Fig. 2.6/2.7'}: amplitude "
        f"{'increases' if law == 'swing' else 'decreases'}; phi' jumps at the switches "
        f"(phi'_{{after}} {sign} phi'_{{before}} at phi = 0), (2.12)",
        "parameters": "(2.41): m = 0.5 kg, l_min = 0.5 m, l_max = 0.6 m, c = 0",
    }
    return ScenarioResult(name, description, log, None, metrics, thesis, 0)


@scenario("vlp-swing", "variable-length pendulum, swinging relay (2.39) from phi = -0.1 rad")
def vlp_swing(short: bool) -> ScenarioResult:
    # (1 - cos) grows 1.728-fold per semi-oscillation: over the top after ~11 of them (8 s)
    return _relay(
        "vlp-swing", "swinging relay (2.39), Fig. 2.4", "swing", -0.1, 3.0 if short else 6.5
    )


@scenario("vlp-damp", "variable-length pendulum, damping relay (2.40) from phi = -pi/2")
def vlp_damp(short: bool) -> ScenarioResult:
    return _relay(
        "vlp-damp", "damping relay (2.40), Fig. 2.6", "damp", -math.pi / 2, 3.0 if short else 10.0
    )


def _energy(
    name: str,
    description: str,
    levels: tuple[float, ...],
    phi0: float,
    durations: tuple[float, ...],
    friction: float = 0.0,
    experimental: bool = False,
    gamma: float | None = None,
) -> tuple[ScenarioResult, Array]:
    """The feedback (2.44)-(2.46) with set points ``levels`` [J above the reference] held
    ``durations`` [s], gain ``gamma`` (default :data:`GAMMA_VLP` or
    :data:`GAMMA_EXPERIMENTAL`). Returns the result and the per-level transient times [s]."""
    if experimental:
        body = load_model("vlp_experimental")
        stroke = parameters("vlp_experimental")["stroke"]
        law = EnergyFeedback(0.0, stroke, gamma or GAMMA_EXPERIMENTAL, distance=False)
        # E_0 of (2.48) is not given: the energy of rest hanging with the slide at x0,
        # the position the law holds at the set point
        x0 = law.x0
        reference = body.total_energy(np.array([hanging_angle(body, x0), x0]), np.zeros(2))
    else:
        body = load_model("vlp")
        p = parameters("vlp")
        law = EnergyFeedback(p["l_min"], p["l_max"], gamma or GAMMA_VLP)
        reference = -p["mass"] * gravity() * law.x0
    setpoint = StepSchedule.from_durations(tuple(reference + h for h in levels), durations)
    log = run_energy_feedback(body, law, setpoint, phi0, sum(durations), friction)
    Hs = np.array([setpoint(float(t)) for t in log.t])
    steady = _steady_cycle(body, law, float(Hs[-1]), friction, log)
    # per step, with the band relative to the energy above the reference (the swing
    # energy), not to |Hs| with its arbitrary zero
    times = []
    bounds = np.cumsum((0.0, *durations))
    for k in range(len(levels)):
        sel = (log.t >= bounds[k]) & (log.t < bounds[k + 1])
        times.append(transient_time(log.t[sel], log.energy[sel] - reference, Hs[sel] - reference))
    late = log.t >= log.t[-1] - 0.2 * durations[-1]
    metrics: dict[str, Any] = {
        "coordinates": COORDINATES,
        **energy_metrics(log, Hs),
        **orbit_metrics(_post_reset(log)),
        "energy_reference_J": reference,
        "setpoints_above_reference_J": list(levels),
        "transient_times_per_step_s": times,
        "final_step_energy_error_ptp_J": float(np.ptp(log.energy[late] - Hs[late])),
        "gamma_per_J": law.gamma,
        "friction_N_m_s": friction,
    }
    thesis: dict[str, Any] = {"source": THESIS_SIM}
    res = ScenarioResult(name, description, log, Hs, metrics, thesis, 0, cycle=steady)
    return res, np.array(times)


#: the section of the feedback's cycles: the passage through the hanging angle, twice per
#: period
SECTION = "inward->outward at phi = phi_eq"


def _steady_cycle(
    body: MultiBody, law: EnergyFeedback, Hs: float, friction: float, log: SimLog
) -> Cycle:
    """The feedback with its last set point held; the section at the hanging angle (twice
    per period: ``returns = 2``), the guess the run's last passage."""
    modes = feedback_modes(body, law, lambda t: Hs, friction)
    passes = [ev.t for ev in log.events if ev.guard == SECTION]
    period = passes[-1] - passes[-3] if len(passes) >= 3 else 1.0
    guess = guess_after_event(log, SECTION, "outward")
    return Cycle(modes, "outward", SECTION, guess, period, returns=2)


def _swing_energy(amplitudes: tuple[float, ...]) -> tuple[float, ...]:
    """Energy above rest of the free pendulum of length l0 with these amplitudes [J]."""
    p = parameters("vlp")
    l0 = 0.5 * (p["l_min"] + p["l_max"])
    return tuple(p["mass"] * gravity() * l0 * (1.0 - math.cos(a)) for a in amplitudes)


AMPLITUDES = (0.4, 0.7, 1.0)
"""set points of ``vlp-energy-steps`` as free-swing amplitudes at l0 [rad]"""
AMPLITUDES_DOWN = (1.0, 0.7, 0.5)
"""and of ``vlp-energy-steps-down``: convergence slows with the amplitude (the net gain
per half swing ~ 3 m g (1 - cos a) dl), so the lowest level is 0.5 rad, not 0.4"""


@scenario("vlp-energy-steps", "energy feedback (2.44)-(2.46), set point stepped up 3 levels")
def vlp_energy_steps(short: bool) -> ScenarioResult:
    res, _ = _energy(
        "vlp-energy-steps",
        "energy feedback (2.44)-(2.46), steps up, Figs. 2.9/2.10",
        _swing_energy(AMPLITUDES),
        -0.1,
        (10.0, 10.0, 15.0) if short else (15.0, 15.0, 30.0),
    )
    res.thesis["behaviour"] = (
        "Fig. 2.10: three limit cycles, one per level; each passage takes several oscillations"
    )
    return res


@scenario("vlp-energy-steps-down", "energy feedback (2.44)-(2.46), set point stepped down")
def vlp_energy_steps_down(short: bool) -> ScenarioResult:
    res, _ = _energy(
        "vlp-energy-steps-down",
        "energy feedback (2.44)-(2.46), steps down, Figs. 2.11/2.12",
        _swing_energy(AMPLITUDES_DOWN),
        -AMPLITUDES_DOWN[0],
        (6.0, 6.0, 25.0) if short else (15.0, 15.0, 30.0),
    )
    res.thesis["behaviour"] = "Fig. 2.12: three limit cycles; several oscillations per passage"
    return res


@scenario("vlp-friction", "energy feedback with viscous pivot friction c = 0.01 N m s")
def vlp_friction(short: bool) -> ScenarioResult:
    c = 0.01
    res, _ = _energy(
        "vlp-friction",
        "energy feedback, c = 0.01 N m s, Figs. 2.13/2.14",
        _swing_energy(AMPLITUDES[1:2]),
        -0.1,
        (20.0,) if short else (40.0,),
        friction=c,
    )
    res.thesis.update(
        {
            "friction": "§2.4.1: c = 0.01 N m s",
            "behaviour": "Fig. 2.13: amplitude and energy lower than without friction, energy "
            "varies around some value (losses compensated once per half period); a "
            "P-regulator, so a steady-state energy error is expected",
        }
    )
    return res


@scenario("vlp-experimental", "energy feedback on the setup model (2.47), 1 J -> 3 J")
def vlp_experimental(short: bool) -> ScenarioResult:
    res, times = _energy(
        "vlp-experimental",
        "energy feedback on the two-mass setup (2.47)-(2.49), §2.4.2",
        (1.0, 3.0),
        -0.3,
        (8.0, 22.0) if short else (20.0, 40.0),
        experimental=True,
    )
    res.metrics["transient_1J_to_3J_s"] = times[1]
    res.thesis = {
        "source": "§2.4.2, Figs. 2.17-2.20 (experiment on the real setup, not a simulation)",
        "transient_1J_to_3J_s": "of the order of 14 s (experiment; longer than simulated "
        "because of dissipation the model omits)",
        "transient_3J_to_1J_s": "approximately 8 s (experiment; dissipation helps): "
        "scenario vlp-experimental-down",
        "assumptions": "E_0 of (2.48) not given: energies measured from rest hanging with the "
        "slide mid-stroke; switching at the hanging angle (0.07 rad, off-axis masses); "
        "m1 and the stroke assumed (urdf/parameters.toml); no friction",
    }
    return res


@scenario("vlp-experimental-down", "energy feedback on the setup model (2.47), 3 J -> 1 J")
def vlp_experimental_down(short: bool) -> ScenarioResult:
    res, times = _energy(
        "vlp-experimental-down",
        "energy feedback on the two-mass setup (2.47)-(2.49), steps down, Figs. 2.19-2.20",
        (3.0, 1.0),
        -0.6,
        (8.0, 40.0) if short else (20.0, 80.0),
        experimental=True,
    )
    res.metrics["transient_3J_to_1J_s"] = times[1]
    res.thesis = {
        "source": "§2.4.2, Figs. 2.19-2.20 (experiment on the real setup)",
        "transient_3J_to_1J_s": "approximately 8 s (experiment; shorter than going up "
        "because the setup's dissipation helps damping, which the model omits)",
        "assumptions": "as vlp-experimental",
    }
    return res


GAMMA_FACTORS = (0.25, 0.5, 1.0, 2.0)
"""``vlp-gamma``: the gains tried, as multiples of :data:`GAMMA_VLP` (short runs: the
middle two)"""


@scenario("vlp-gamma", "energy feedback (2.44): influence of the gain gamma (Fig. 2.21)")
def vlp_gamma(short: bool) -> ScenarioResult:
    """One set-point step (rest at -0.1 rad to the 0.7 rad swing) for each gain of
    :data:`GAMMA_FACTORS`; the log and figure are those of the nominal gain."""
    level = _swing_energy(AMPLITUDES[1:2])
    factors = GAMMA_FACTORS[1:3] if short else GAMMA_FACTORS
    duration = (20.0,) if short else (40.0,)
    runs = {
        f: _energy("vlp-gamma", "", level, -0.1, duration, gamma=f * GAMMA_VLP) for f in factors
    }
    res, _ = runs[1.0]
    res.description = "energy feedback (2.44), gamma x " + " / ".join(f"{f:g}" for f in factors)
    res.metrics["gammas_per_J"] = [f * GAMMA_VLP for f in factors]
    times = [runs[f][1][0] for f in factors]
    res.metrics["transient_time_by_gamma_s"] = [None if t is None else float(t) for t in times]
    res.thesis = {
        "source": "§2.4.2, Fig. 2.21 (experiment; values not printed)",
        "behaviour": "as for a P-regulator: the smaller gamma, the slower the transient",
        "note": "gamma x 2 (full run) keeps an energy ripple wider than the 5 % band: no "
        "transient time (None) although the swing is periodic",
    }
    return res
