"""The verdicts of each family's rows, computed from the run (chapters 2-4)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from rotto_dyn.analytic.frontal import IMPACT, SLOWDOWN_RANGE, THESIS_SLOWDOWN, welded_impact
from walking.orbits import describe as describe_orbit
from walking.oscillators.comparison.core import (
    AMPLITUDE_ATOL_DEG,
    BAND,
    CENTRE_ATOL_DEG,
    CLOSED_FORM_RTOL,
    ENERGY_RTOL,
    EXPERIMENT_TIME_RTOL,
    IMPACT_RTOL,
    SEVERAL_SWINGS,
    SIM_TIME_RTOL,
    STEADY_ATOL,
    Verdict,
    _num,
    claim,
    combine,
    compare,
    not_comparable,
)
from walking.oscillators.comparison.steps import (
    _dp_steps,
    _first_impact_ratio,
    _frontal_steps,
    _vlp_steps,
    step_verdict,
    swings,
)
from walking.oscillators.double_pendulum.scenarios import STATIC_TORQUE
from walking.oscillators.scenarios import ScenarioResult


# --------------------------------------------------------------------------- verdicts
def relay_verdict(thesis: float) -> Callable[[ScenarioResult], Verdict]:
    """Every ratio of successive extremes against the closed form ``thesis``."""

    def verdict(res: ScenarioResult) -> Verdict:
        ratios = res.metrics["one_minus_cos_ratio"]
        if not ratios:
            return not_comparable("", "no two extremes in this run")
        worst = max(ratios, key=lambda r: abs(r / thesis - 1.0))
        return compare(
            f"worst of {len(ratios)} ratios", worst, thesis, rtol=CLOSED_FORM_RTOL, digits=10
        )

    return verdict


def _law_text(rows: Sequence[Mapping[str, Any]]) -> str:
    return "; ".join(
        f"{r['setpoint_J']:g} J: error {100 * r['relative_error']:+.1f} %, 5 % band "
        f"{_num(r['band_time_s'], 's')}, step to step {_num(r['step_to_step_J'], 'J')}"
        for r in rows
    )


def _reaching_text(res: ScenarioResult) -> str:
    m = res.metrics
    return f"ours: {_law_text(m['ours'])} | (3.83): {_law_text(m['thesis_law'])}"


def _reaching_verdict(res: ScenarioResult) -> Verdict:
    m = res.metrics
    ours = all(r["reached"] for r in m["ours"])
    theirs = all(r["reached"] for r in m["thesis_law"])
    return combine(
        claim("ours reaches every set point (within 1 %)", ours, _law_text(m["ours"])),
        claim("(3.83) reaches every set point (within 1 %)", theirs, _law_text(m["thesis_law"])),
    )


def _periodic(res: ScenarioResult, attracting: bool = True) -> Verdict:
    """The cycle as a fixed point of the step map (:mod:`walking.orbits`): orbitally stable
    (``attracting``), or only closed (a fixed point, whatever its multipliers)."""
    m = res.metrics
    orbit = m.get("orbit", {})
    if attracting:
        return claim(
            "an orbitally stable cycle (step-map fixed point, multipliers inside the unit circle)",
            bool(m.get("periodic_orbit")),
            describe_orbit(orbit),
        )
    return claim(
        "a closed phase trajectory (a fixed point of the step map)",
        bool(orbit.get("converged")),
        describe_orbit(orbit),
    )


def _cycle_text(res: ScenarioResult) -> str:
    orbit = res.metrics.get("orbit", {})
    if not orbit.get("converged"):
        return "cycle: no fixed point"
    kind = "stable" if orbit["stable"] else "neutral" if orbit.get("neutral") else "unstable"
    return (
        f"cycle: period {orbit['period_s']:.4g} s, max |multiplier| "
        f"{orbit['spectral_radius']:.3g} ({kind})"
    )


def vlp_steps_verdict(res: ScenarioResult) -> Verdict:
    """Figs. 2.9-2.12: a limit cycle at each level, several oscillations per passage."""
    found = _vlp_steps(res)
    reached = [s for s in found if s.transient_s is not None]
    passages = [
        s
        for s in reached
        if abs(s.start_J - s.target_J) > BAND * abs(s.target_J)  # the run moved to it
    ]
    counts = [swings(res, s.t0, s.t0 + float(s.transient_s or 0.0)) for s in passages]
    return combine(
        claim(
            f"each level reached ({100 * BAND:g} % band)",
            len(reached) == len(found),
            f"{len(reached)} of {len(found)}",
        ),
        claim(
            f"several oscillations per passage (>= {SEVERAL_SWINGS} swings)",
            bool(counts) and min(counts) >= SEVERAL_SWINGS,
            "swings " + (", ".join(str(n) for n in counts) or "none: no passage"),
        ),
        _periodic(res),
    )


def vlp_friction_verdict(res: ScenarioResult) -> Verdict:
    """Fig. 2.13: below the set point, varying around a value (a limit cycle)."""
    err = res.metrics["steady_energy_error_J"]
    return combine(
        claim(
            "energy below the set point",
            err is not None and err < -STEADY_ATOL,
            f"mean error over the last 20 % {_num(err, 'J')}",
        ),
        _periodic(res),
    )


def experimental_verdict(
    start: float, target: float, time_s: float
) -> Callable[[ScenarioResult], Verdict]:
    def verdict(res: ScenarioResult) -> Verdict:
        return step_verdict(_vlp_steps(res), start, target, time_s, None, EXPERIMENT_TIME_RTOL)

    return verdict


def vlp_gamma_verdict(res: ScenarioResult) -> Verdict:
    """Fig. 2.21: the smaller gamma, the slower the transient."""
    m = res.metrics
    pairs = sorted(zip(m["gammas_per_J"], m["transient_time_by_gamma_s"], strict=True))
    settled = [(g, t) for g, t in pairs if t is not None]
    evidence = ", ".join(f"{g:g}/J: {_num(t, 's')}" for g, t in pairs)
    if len(settled) < 2:
        return not_comparable("smaller gamma, slower", f"fewer than two settled: {evidence}")
    times = [t for _, t in settled]
    return claim(
        "smaller gamma, slower transient",
        all(a > b for a, b in zip(times, times[1:], strict=False)),
        evidence,
    )


def dp_steps_verdict(
    thesis_steps: Sequence[tuple[float, float, float, float | None]],
    periodic: bool = False,
    counted: str = "swings",
    attracting: bool = True,
) -> Callable[[ScenarioResult], Verdict]:
    """Each ``(start, target, time, count)`` of the thesis, and (``periodic``) the closed
    phase trajectories."""

    def verdict(res: ScenarioResult) -> Verdict:
        found = _dp_steps(res)
        parts = [step_verdict(found, *s, SIM_TIME_RTOL, counted) for s in thesis_steps]
        return combine(*parts, *([_periodic(res, attracting)] if periodic else []))

    return verdict


def frontal_steps_verdict(
    thesis_steps: Sequence[tuple[float, float, float, float | None]],
) -> Callable[[ScenarioResult], Verdict]:
    def verdict(res: ScenarioResult) -> Verdict:
        found = _frontal_steps(res)
        return combine(*(step_verdict(found, *s, SIM_TIME_RTOL) for s in thesis_steps))

    return verdict


def dp_friction_10x_verdict(res: ScenarioResult) -> Verdict:
    """Figs. 3.13-3.14: the losses are not compensated (a steady error below the set
    point), but the oscillation persists."""
    m = res.metrics
    err, hs = m["steady_energy_error_J"], m["final_setpoint_J"]
    return combine(
        claim(
            f"energy held below the set point (outside the {100 * BAND:g} % band)",
            err is not None and err < -BAND * abs(hs),
            f"mean error over the last 20 % {_num(err, 'J')} at {hs:g} J",
        ),
        claim(
            "the swing persists (an orbitally stable cycle)",
            bool(m["periodic_orbit"]) and m["amplitude_rad"] > 0,
            f"amplitude {_num(m['amplitude_rad'], 'rad')}; {describe_orbit(m.get('orbit', {}))}",
        ),
    )


def _around_setpoint(error: float | None, setpoint: float) -> Verdict:
    return claim(
        f"energy around the set point (mean within {100 * BAND:g} %)",
        error is not None and abs(error) <= BAND * abs(setpoint),
        f"mean error {_num(error, 'J')} at {setpoint:g} J",
    )


def _deflects(shift_deg: float, torque: float) -> Verdict:
    return claim(
        f"the oscillation centre deflects (by more than {CENTRE_ATOL_DEG:g} deg)",
        abs(shift_deg) > CENTRE_ATOL_DEG,
        f"{shift_deg:+.3g} deg under {torque:+g} N m",
    )


def dp_static_torque_verdict(res: ScenarioResult) -> Verdict:
    m = res.metrics
    return combine(
        _deflects(m["oscillation_centre_deg"], STATIC_TORQUE),
        _around_setpoint(m["steady_energy_error_J"], m["final_setpoint_J"]),
    )


def frontal_static_torque_verdict(res: ScenarioResult) -> Verdict:
    m = res.metrics
    shift = m["oscillation_centre_deg"] - m["oscillation_centre_without_torque_deg"]
    hs = m["final_setpoint_J"]
    return combine(
        _deflects(shift, m["static_torque_Nm"]), _around_setpoint(m["mean_energy_J"] - hs, hs)
    )


def blocked_verdict(res: ScenarioResult) -> Verdict:
    """Figs. 4.5-4.6: dies out in finite time, ever faster; the impact loss is the rigid
    body's (angular momentum about the striking foot, (3.60)-(3.71) with (3.82))."""
    m = res.metrics
    t = np.array([e.t for e in res.log.events])
    dt = np.diff(t)
    # same-stance intervals: the URDF's halves differ slightly, so left and right alternate
    faster = int(np.count_nonzero(dt[2:] < dt[:-2]))
    return combine(
        claim(
            "dies out in finite time",
            m["status"] in ("zeno", "rest"),
            f"status {m['status']} at {res.log.t[-1]:.3g} s",
        ),
        claim(
            "ever faster (each interval between impacts shorter than the same stance's last)",
            dt.size > 2 and faster == dt.size - 2,
            f"{faster} of {max(dt.size - 2, 0)}",
        ),
        compare(
            "first impact E+/E- vs the rigid-body impact",
            _first_impact_ratio(res),
            welded_impact(IMPACT, 0.0, -1.0) ** 2,
            rtol=IMPACT_RTOL,
            digits=6,
            against="closed form",
        ),
    )


def pd_verdict(res: ScenarioResult) -> Verdict:
    """Fig. 4.8: the PD-held mechanism damps 2.5 times slower than the welded one (twice
    in section 4.5): accepted in :data:`rotto_dyn.analytic.frontal.SLOWDOWN_RANGE`."""
    s = res.metrics["damping_slowdown_vs_blocked"]
    lo, hi = SLOWDOWN_RANGE
    pair = f"ours {_num(s)} vs thesis {THESIS_SLOWDOWN:g}, accepted {lo:g}-{hi:g}"
    if lo <= s <= hi:
        return Verdict("agrees", (f"slowdown within range ({pair})",))
    way = f"{1.0 / s:.3g} times faster" if s < 1.0 else f"{s:.3g} times slower"
    return Verdict(
        "differs",
        (
            f"slowdown differs by a factor {THESIS_SLOWDOWN / s:.3g}: PD damps {way} than blocked "
            f"({pair})",
        ),
    )


def friction_verdict(res: ScenarioResult) -> Verdict:
    m = res.metrics
    return combine(
        compare("without friction", m["energy_without_friction_J"], 0.38, "J", rtol=ENERGY_RTOL),
        compare("with friction", m["energy_with_friction_J"], 0.3, "J", rtol=ENERGY_RTOL),
    )


def surfaces_verdict(res: ScenarioResult) -> Verdict:
    m = res.metrics
    hs = float(np.asarray(res.setpoint)[-1]) if res.setpoint is not None else math.nan
    err = m["carpet_mean_energy_J"] - hs
    return combine(
        compare(
            "wood minus carpet amplitude",
            m["wood_amplitude_deg"] - m["carpet_amplitude_deg"],
            1.0,
            "deg",
            atol=AMPLITUDE_ATOL_DEG,
        ),
        claim(
            f"static energy error on carpet (mean outside {100 * BAND:g} %)",
            abs(err) > BAND * abs(hs),
            f"carpet {err:+.3g} J, wood {m['wood_mean_energy_J'] - hs:+.3g} J at {hs:g} J",
        ),
    )
