"""The thesis's numbers beside ours: the comparison table of ``rotto simulate --compare``.

Each :class:`Row` names a scenario, the quantity, what the thesis reports (with its
source), how to read our value from the run, the convention both use, a note on what the
thesis leaves open, and how the *verdict* is computed from the run. Nothing in the verdict
column is fixed text: a number is set against the thesis's with a stated tolerance
(``agrees: within 20 % (ours 0.45 s vs thesis 0.49 s)``, ``differs: ... differs by
+0.3 s (...)``), and a property the thesis claims is evaluated on the run
(``periodic orbit: yes (...)``). The tolerances are the named constants below.

A step of a multi-step protocol is compared only when the run starts it where the thesis
does (within :data:`START_RTOL` of the step); a short run (``--short``) starts multi-step
protocols at their last step, from rest, so some of its steps are "not comparable".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from rotto_dyn.analytic.frontal import IMPACT, SLOWDOWN_RANGE, THESIS_SLOWDOWN, welded_impact
from rotto_dyn.params import parameters
from walking.double_pendulum.scenarios import ENERGY_GAMMA, FRICTION, SG_GAMMA, STATIC_TORQUE
from walking.frontal.controllers import GAMMA as FRONTAL_GAMMA
from walking.orbits import describe as describe_orbit
from walking.scenarios import ScenarioResult

CLOSED_FORM_RTOL = 1e-6
"""a closed form of the thesis against the integrated run (the scenarios integrate at
rtol 1e-10; the relay ratios hold to ~1e-9)"""
IMPACT_RTOL = 2e-4
"""the welded mechanism's first impact against the rigid-body impact of (3.60)-(3.71): the
bundled URDF's left and right halves differ by ~1e-4 in M[0, 0]
(tests/test_frontal_reference.py)"""
SIM_TIME_RTOL = 0.2
"""a transient time the thesis reports from its own simulation: read off its figures to
one or two digits, with gains it does not give"""
EXPERIMENT_TIME_RTOL = 0.3
"""a transient time from the experiment ("of the order of 14 s", "approximately 8 s")"""
COUNT_ATOL = 1.0
"""oscillation counts: one either way (a transient may end within a swing)"""
ENERGY_RTOL = 0.1
"""an energy level the thesis reads off its figures (0.38 J, 0.3 J)"""
AMPLITUDE_ATOL_DEG = 0.5
"""the experiment's "1 degree less" amplitude on carpet [deg]"""
BAND = 0.05
"""relative band of the transient times (:func:`walking.scenarios.transient_time`):
inside it the energy is "at" its set point"""
START_RTOL = 0.1
"""a step is comparable when it starts within this fraction of the step size of the
thesis's starting level"""
STEADY_ATOL = 1e-3
"""[J] steady energy error of the frictionless VLP runs (tests/test_vlp_scenarios.py):
"below the set point" means below by more than this"""
CENTRE_ATOL_DEG = 0.1
"""[deg] a smaller shift of the oscillation centre is not called a deflection"""
SEVERAL_SWINGS = 2
""""several oscillations per passage": at least this many swings (zero crossings of the
angle, the count of Table 3.1)"""

#: energy conventions, cited by the rows
E_VLP = "H from the pendulum hanging at rest with l = l0 (mid-stroke); g = +9.81 down"
E_DP = "H from the hanging rest q = 0 (the thesis's zero is at O, g = -9.81)"
E_FRONTAL = (
    "H from rest in double support (phi = body roll = 0); g = +9.81 (the printed g = -9.81 "
    "would make the inverted mechanism hang)"
)

Status = Literal["agrees", "differs", "not comparable"]


@dataclass(frozen=True)
class Verdict:
    """A verdict computed from a run: its status and the evidence, one part per claim."""

    status: Status
    parts: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.status}: " + "; ".join(self.parts)


def combine(*verdicts: Verdict) -> Verdict:
    """All claims of a row: ``differs`` if one differs, else ``not comparable`` if one
    cannot be compared, else ``agrees``."""
    statuses = {v.status for v in verdicts}
    status: Status = (
        "differs"
        if "differs" in statuses
        else "not comparable"
        if "not comparable" in statuses
        else "agrees"
    )
    return Verdict(status, tuple(p for v in verdicts for p in v.parts))


def _num(x: Any, unit: str = "", digits: int = 3) -> str:
    if x is None:
        return "not reached"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int | float):
        return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"
    return str(x)


def _label(label: str) -> str:
    return f"{label}: " if label else ""


def compare(
    label: str,
    ours: float | None,
    thesis: float,
    unit: str = "",
    *,
    rtol: float | None = None,
    atol: float | None = None,
    digits: int = 3,
    against: str = "thesis",
) -> Verdict:
    """``ours`` against ``thesis`` within ``rtol`` (relative) or ``atol`` (absolute);
    ``against`` names where the reference value comes from."""
    if atol is not None and rtol is None:
        tol, tol_text = atol, _num(atol, unit)
    elif rtol is not None and atol is None:
        tol = rtol * abs(thesis)
        tol_text = f"{100 * rtol:g} %" if rtol >= 0.01 else f"{rtol:.0e} relative"
    else:
        raise ValueError("give exactly one of rtol and atol")
    if ours is None or not math.isfinite(ours):
        return Verdict(
            "differs",
            (f"{_label(label)}not reached in this run ({against} {_num(thesis, unit, 6)})",),
        )
    pair = f"ours {_num(ours, unit, digits)} vs {against} {_num(thesis, unit, 6)}"
    d = ours - thesis
    if abs(d) <= tol:
        return Verdict("agrees", (f"{_label(label)}within {tol_text} ({pair})",))
    by = f"{d:+.3g}" + (f" {unit}" if unit else "")
    return Verdict("differs", (f"{_label(label)}differs by {by} ({pair}; tolerance {tol_text})",))


def claim(label: str, holds: bool, evidence: str) -> Verdict:
    """A property the thesis claims, evaluated on the run: ``label: yes/no (evidence)``."""
    return Verdict("agrees" if holds else "differs", (f"{label}: {_num(holds)} ({evidence})",))


def not_comparable(label: str, why: str) -> Verdict:
    return Verdict("not comparable", (f"{_label(label)}not comparable ({why})",))


# --------------------------------------------------------------------------- steps
@dataclass(frozen=True)
class SetpointStep:
    """One set-point step of a run, energies in the row's convention [J]."""

    t0: float
    """[s] when the set point changed (the run's start for the first step)"""
    start_J: float
    """energy when the set point changed"""
    target_J: float
    transient_s: float | None
    """time into the 5 % band of the target for good (None: never)"""
    count: float | None
    """oscillations or swings during the transient, as the family counts them"""
    end_mean_J: float
    """mean energy over the last 20 % of the step"""


def steps(
    res: ScenarioResult,
    transients: Sequence[float | None],
    counts: Sequence[float | None] | None = None,
    offset: float = 0.0,
) -> list[SetpointStep]:
    """The run's set-point steps (where ``res.setpoint`` changes) with the per-step
    ``transients`` and ``counts`` of its metrics; energies less ``offset``."""
    if res.setpoint is None:
        raise KeyError("setpoint")
    Hs, log = np.asarray(res.setpoint), res.log
    starts = [0, *(np.flatnonzero(np.diff(Hs) != 0) + 1).tolist()]
    if len(starts) != len(transients):
        raise ValueError(f"{len(starts)} set-point steps but {len(transients)} transient times")
    out = []
    for k, (a, b) in enumerate(zip(starts, [*starts[1:], Hs.size], strict=True)):
        t, e = log.t[a:b], log.energy[a:b] - offset
        late = t >= t[0] + 0.8 * (t[-1] - t[0])
        out.append(
            SetpointStep(
                float(t[0]),
                float(e[0]),
                float(Hs[a] - offset),
                transients[k],
                None if counts is None else counts[k],
                float(np.mean(e[late])),
            )
        )
    return out


def swings(res: ScenarioResult, t0: float, t1: float) -> int:
    """Zero crossings of the run's angle in ``[t0, t1]``."""
    sel = (res.log.t >= t0) & (res.log.t <= t1)
    x = np.sign(res.log.q[sel, res.angle_index])
    x = x[x != 0]
    return int(np.count_nonzero(np.diff(x)))


def _step_to(found: Sequence[SetpointStep], target: float) -> SetpointStep | None:
    return next((s for s in found if math.isclose(s.target_J, target, rel_tol=1e-6)), None)


def step_verdict(
    found: Sequence[SetpointStep],
    start: float,
    target: float,
    time_s: float,
    count: float | None,
    rtol: float,
    counted: str = "oscillations",
) -> Verdict:
    """The thesis's step ``start -> target`` J in ``time_s`` s and ``count`` ``counted``."""
    label = f"{start:g} -> {target:g} J"
    s = _step_to(found, target)
    if s is None:
        return not_comparable(label, f"this run has no step to {target:g} J")
    if s.transient_s is None:
        return Verdict(
            "differs",
            (
                f"{label}: never within {100 * BAND:g} % of {target:g} J (mean over the "
                f"step's last 20 % {s.end_mean_J:.3g} J, {s.end_mean_J - target:+.3g} J; "
                f"thesis {time_s:g} s)",
            ),
        )
    if abs(s.start_J - start) > START_RTOL * abs(target - start):
        return not_comparable(
            label, f"this run starts the step at {s.start_J:.3g} J, the thesis at {start:g} J"
        )
    parts = [compare(f"{label} time", s.transient_s, time_s, "s", rtol=rtol)]
    if count is not None:
        parts.append(compare(f"{label} {counted}", s.count, count, atol=COUNT_ATOL))
    return combine(*parts)


def _dp_steps(res: ScenarioResult) -> list[SetpointStep]:
    m = res.metrics
    return steps(res, m["transient_times_s"], m["transient_swings"])


def _frontal_steps(res: ScenarioResult) -> list[SetpointStep]:
    s = res.metrics["steps"]
    return steps(res, [x["transient_s"] for x in s], [x["oscillations"] for x in s])


def _vlp_steps(res: ScenarioResult) -> list[SetpointStep]:
    m = res.metrics
    return steps(res, m["transient_times_per_step_s"], None, m["energy_reference_J"])


# --------------------------------------------------------------------------- our values
def _list(xs: Sequence[Any] | None, unit: str = "") -> str:
    if xs is None:
        return "-"
    return ", ".join(_num(x, unit) for x in xs)


def _steps_text(res: ScenarioResult) -> str:
    return "; ".join(
        f"{s['to_J']:g} J: mean {s['mean_energy_last_second_J']:.3f} J, "
        + (
            "transient " + _num(s["transient_s"], "s")
            if s["transient_s"] is not None
            else "no transient into the 5 % band"
        )
        for s in res.metrics.get("steps", [])
    )


def _transients_text(res: ScenarioResult) -> str:
    m = res.metrics
    times, counts = m.get("transient_times_s", []), m.get("transient_swings", [])
    return "; ".join(
        f"to {h:g} J: {_num(t, 's')}" + ("" if n is None else f", {n} swings")
        for h, t, n in zip(m.get("setpoints_J", []), times, counts, strict=False)
    )


def _relay_ratio(res: ScenarioResult) -> str:
    m = res.metrics
    return (
        f"{_num(m['one_minus_cos_ratio'][0], '', 10)} (max rel. error "
        f"{m['one_minus_cos_ratio_max_rel_error']:.1e})"
    )


def _first_impact_ratio(res: ScenarioResult) -> float:
    e = res.log.events[0]
    return float(e.energy_after / e.energy_before)


def _impact_loss_share(res: ScenarioResult, t_end: float) -> float:
    """Share of the energy lost up to ``t_end`` that the impacts took."""
    log = res.log
    at_impacts = sum(e.energy_before - e.energy_after for e in log.events if e.t <= t_end)
    i = min(int(np.searchsorted(log.t, t_end)), log.t.size - 1)
    return float(at_impacts / (log.energy[0] - log.energy[i]))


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


# --------------------------------------------------------------------------- rows
@dataclass(frozen=True)
class Row:
    scenario: str
    quantity: str
    thesis: str
    ours: Callable[[ScenarioResult], str]
    verdict: Callable[[ScenarioResult], Verdict]
    convention: str
    note: str = ""
    """what the thesis leaves open or what explains a difference; no result of ours"""


def _vlp_ratio(law: str) -> float:
    """(2.13)-(2.14): (1 - cos) of successive extremes changes by (l_max/l_min)^3 under
    the swinging relay, (l_min/l_max)^3 under the damping one, with (2.41)."""
    p = parameters("vlp")
    r = (p["l_max"] / p["l_min"]) ** 3
    return r if law == "swing" else 1.0 / r


ROWS: tuple[Row, ...] = (
    Row(
        "vlp-swing",
        "(1 - cos phi) ratio of successive extremes, instantaneous switching (2.39)",
        "(l_max/l_min)^3 = 1.728 (2.13)-(2.14)",
        _relay_ratio,
        relay_verdict(_vlp_ratio("swing")),
        "angles from the downward vertical",
        "a closed form: only the integration tolerance separates the two",
    ),
    Row(
        "vlp-damp",
        "same for the damping law (2.40)",
        "(l_min/l_max)^3 = 0.5787",
        _relay_ratio,
        relay_verdict(_vlp_ratio("damp")),
        "angles from the downward vertical",
        "the same argument as (2.13)-(2.14), which the thesis makes for (2.39) only",
    ),
    Row(
        "vlp-energy-steps",
        "energy feedback (2.44)-(2.46), steps up (Figs. 2.9-2.10)",
        "three limit cycles; several oscillations per passage (no numbers printed)",
        lambda r: (
            f"transients {_list(r.metrics['transient_times_per_step_s'], 's')}; "
            f"{_cycle_text(r)}; steady error {r.metrics['steady_energy_error_J']:.1e} J"
        ),
        vlp_steps_verdict,
        E_VLP,
        "the set points are ours: the thesis prints none",
    ),
    Row(
        "vlp-energy-steps-down",
        "steps down (Figs. 2.11-2.12)",
        "three limit cycles; several oscillations per passage (no numbers printed)",
        lambda r: (
            f"transients {_list(r.metrics['transient_times_per_step_s'], 's')}; {_cycle_text(r)}"
        ),
        vlp_steps_verdict,
        E_VLP,
        "the set points are ours: the thesis prints none",
    ),
    Row(
        "vlp-friction",
        "energy with pivot friction c = 0.01 N m s (Fig. 2.13)",
        "lower than the set point, varying around a value (P-regulator)",
        lambda r: f"steady error {r.metrics['steady_energy_error_J']:.3f} J; {_cycle_text(r)}",
        vlp_friction_verdict,
        E_VLP,
        "a P-regulator leaves a steady error under friction",
    ),
    Row(
        "vlp-experimental",
        "1 J -> 3 J on the setup (2.47)-(2.49), Fig. 2.17",
        "of the order of 14 s (experiment)",
        lambda r: _num(r.metrics.get("transient_1J_to_3J_s"), "s"),
        experimental_verdict(1.0, 3.0, 14.0),
        "H from rest with the slide mid-stroke (E_0 of (2.48) is not given)",
        "the model has no friction; the thesis attributes the length of its experimental "
        "transient to the setup's dissipation, which its model omits too",
    ),
    Row(
        "vlp-experimental-down",
        "3 J -> 1 J on the setup, Fig. 2.20",
        "approximately 8 s (experiment)",
        lambda r: _num(r.metrics.get("transient_3J_to_1J_s"), "s"),
        experimental_verdict(3.0, 1.0, 8.0),
        "as vlp-experimental",
        "without dissipation only the law removes energy, and its effect shrinks with the "
        "error; the thesis credits the setup's dissipation for the speed of its decrease",
    ),
    Row(
        "vlp-gamma",
        "influence of gamma (2.44), Fig. 2.21",
        "smaller gamma, slower transient (as a P-regulator)",
        lambda r: (
            "gamma "
            + ", ".join(
                f"{g:g}/J: {_num(t, 's')}"
                for g, t in zip(
                    r.metrics["gammas_per_J"], r.metrics["transient_time_by_gamma_s"], strict=True
                )
            )
        ),
        vlp_gamma_verdict,
        E_VLP,
        "a gain whose energy ripple stays wider than the 5 % band has no transient time",
    ),
    Row(
        "dp-speed-gradient",
        "speed gradient (3.15): transients 3.8 -> 6 J and 6 -> 8 J (Fig. 3.3)",
        "0.49 s and 0.25 s; closed phase trajectories",
        lambda r: f"{_transients_text(r)}; {_cycle_text(r)}",
        dp_steps_verdict(
            [(3.8, 6.0, 0.49, None), (6.0, 8.0, 0.25, None)], periodic=True, attracting=False
        ),
        E_DP,
        f"times depend on the gain gamma, which the thesis does not give (ours {SG_GAMMA:g}). "
        "At H = H_s the law vanishes and what is left is the free double pendulum: the cycle "
        "the run ends near is closed but neutral (a pair of multipliers on the unit circle, "
        "the conservative motion on the energy level), so no cycle attracts",
    ),
    Row(
        "dp-optimal-up",
        "energy law (3.29)-(3.30), Table 3.1: 0 -> 1 J and 1 -> 2 J",
        "7.5 s / 8 oscillations and 4 s / 5 (experiment 13 s / 9, 7 s / 5)",
        _transients_text,
        dp_steps_verdict([(0.0, 1.0, 7.5, 8.0), (1.0, 2.0, 4.0, 5.0)]),
        E_DP,
        f"against the simulation column; gamma of (3.30) not given (ours {ENERGY_GAMMA:g} "
        "rad/J); the run starts at 0.05 J, a 0 J start has no turning point",
    ),
    Row(
        "dp-optimal-down",
        "Table 3.1: 2 -> 1 J",
        "4 s / 5 oscillations (experiment 7 s / 5)",
        _transients_text,
        dp_steps_verdict([(2.0, 1.0, 4.0, 5.0)]),
        E_DP,
        f"against the simulation column; gamma not given (ours {ENERGY_GAMMA:g} rad/J)",
    ),
    Row(
        "dp-friction",
        "Table 3.1 with friction: 0 -> 1 J",
        "9 s / 9 oscillations (experiment 13 s / 10)",
        _transients_text,
        dp_steps_verdict([(0.0, 1.0, 9.0, 9.0)]),
        E_DP,
        f"against the simulation column; friction coefficient not given (ours {FRICTION:g} N m s)",
    ),
    Row(
        "dp-friction-10x",
        "tenfold friction (Figs. 3.13-3.14)",
        "the law cannot compensate: a steady error below the set point, the swing persists",
        lambda r: (
            f"steady error {r.metrics['steady_energy_error_J']:.3f} J; {_cycle_text(r)}; "
            "max interlink angle "
            f"{r.metrics['max_interlink_angle_deg']:.2f} deg"
        ),
        dp_friction_10x_verdict,
        E_DP,
        "whether the interlink angle reaches its 10 deg limit the thesis says both ways "
        "(Fig. 3.14: it does; Table 3.1: it does not)",
    ),
    Row(
        "dp-static-torque",
        "constant torque at O (Fig. 3.15, Table 3.1)",
        "the oscillation centre deflects; the energy varies around the set point",
        lambda r: (
            f"centre {r.metrics['oscillation_centre_deg']:.2f} deg; steady error "
            f"{r.metrics['steady_energy_error_J']:.3f} J"
        ),
        dp_static_torque_verdict,
        E_DP,
        f"torque not given (ours {STATIC_TORQUE:g} N m)",
    ),
    Row(
        "frontal-blocked",
        "welded body, released at 3 deg (Figs. 4.5-4.6)",
        "dies out in finite time, ever faster",
        lambda r: (
            f"status {r.metrics['status']} at {_num(r.metrics.get('zeno_time_s'), 's')} after "
            f"{r.metrics['impacts']} impacts; 10 % of H0 at "
            f"{_num(r.metrics.get('decay_time_10pct_s'), 's')}; first impact E+/E- "
            f"{_first_impact_ratio(r):.6f}"
        ),
        blocked_verdict,
        E_FRONTAL,
        "the rigid-body impact: rotto_dyn.analytic.frontal.welded_impact, (3.60)-(3.71) "
        "restricted to the welded mechanism",
    ),
    Row(
        "frontal-pd",
        "body held by the PD loop, alpha_s = 0 (Fig. 4.8)",
        "damps 2.5 times slower than blocked",
        lambda r: (
            f"{_num(r.metrics['damping_slowdown_vs_blocked'])} times (10 % of H0 at "
            f"{_num(r.metrics['decay_time_10pct_s'], 's')} vs "
            f"{_num(r.metrics['blocked_decay_time_10pct_s'], 's')}); impacts take "
            f"{_impact_loss_share(r, r.metrics['decay_time_10pct_s']):.0%} of the energy lost "
            "by then"
        ),
        pd_verdict,
        E_FRONTAL,
        "the thesis explains the slower decay by the body deflecting at the impacts, which "
        "would reduce the impact loss (the ours column gives the impacts' share); "
        "tests/test_frontal_reference.py checks this run against an independent analytic "
        "simulation of (3.49)-(3.50), and `rotto reference frontal` runs other readings of "
        "the text",
    ),
    Row(
        "frontal-optimal",
        "optimal laws (3.80)-(3.81): 0.25 -> 0.35 -> 0.45 J (Fig. 4.11)",
        "0.8 s / 2 oscillations, 0.9 s / 2",
        _steps_text,
        frontal_steps_verdict([(0.25, 0.35, 0.8, 2.0), (0.35, 0.45, 0.9, 2.0)]),
        E_FRONTAL,
        "alpha* of (3.81) shrinks with the energy error: a proportional law; oscillations "
        "counted as impacts / 2",
    ),
    Row(
        "frontal-intuitive",
        f"intuitive law (3.83), gamma = {FRONTAL_GAMMA:g}: 0.25 -> 0.4 J (Fig. 4.18)",
        "reached in 1 s, 3 oscillations",
        _steps_text,
        frontal_steps_verdict([(0.25, 0.4, 1.0, 3.0)]),
        E_FRONTAL,
        "(3.83) is a proportional law; `rotto reference frontal` runs it under other "
        "readings of the text (printed impact map, alpha from OB)",
    ),
    Row(
        "frontal-reaching",
        "set points reached? (3.83) against ours, (3.83) with a per-swing integral",
        "the control system reaches the desired level of the energy (Fig. 4.18)",
        _reaching_text,
        _reaching_verdict,
        E_FRONTAL,
        "(3.83) is proportional: with the impact losses it settles below its set point; the "
        "thesis's 0.4 J, reached, tips the mechanism over, so the protocol is 0.25 and 0.35 J",
    ),
    Row(
        "frontal-friction",
        "(3.83) with friction D = 1.5 N m s at O (Fig. 4.20)",
        "0.38 J -> 0.3 J",
        lambda r: (
            f"{r.metrics['energy_without_friction_J']:.3f} J -> "
            f"{r.metrics['energy_with_friction_J']:.3f} J"
        ),
        friction_verdict,
        E_FRONTAL,
        "mean energies over the last 20 % of each run, without and with the friction",
    ),
    Row(
        "frontal-surfaces",
        "(3.83) on wood and carpet (experiment, Figs. 4.24-4.26)",
        "about 1 deg less amplitude on carpet; static energy error on carpet",
        lambda r: (
            f"wood {r.metrics['wood_amplitude_deg']:.2f} deg / "
            f"{r.metrics['wood_mean_energy_J']:.3f} J, carpet "
            f"{r.metrics['carpet_amplitude_deg']:.2f} deg / "
            f"{r.metrics['carpet_mean_energy_J']:.3f} J"
        ),
        surfaces_verdict,
        E_FRONTAL,
        "the surfaces' stiffness and damping are assumed (urdf/parameters.toml): the thesis "
        "gives neither",
    ),
    Row(
        "frontal-static-torque",
        "constant moment at the support (Figs. 4.15-4.16)",
        "the oscillation centre deviates from the vertical; energy around the set point",
        lambda r: (
            f"centre {r.metrics['oscillation_centre_deg']:.2f} deg (without "
            f"{r.metrics['oscillation_centre_without_torque_deg']:.2f}); mean energy "
            f"{r.metrics['mean_energy_J']:.3f} J (without "
            f"{r.metrics['mean_energy_without_torque_J']:.3f})"
        ),
        frontal_static_torque_verdict,
        E_FRONTAL,
        "moment not given (ours in the metrics); the deflection is measured against the "
        "same run without the moment",
    ),
)

KEYS = ("scenario", "quantity", "thesis", "ours", "verdict", "convention", "note")
#: what a row's functions may raise on a run that lacks a metric or a step
MISSING = (KeyError, IndexError, TypeError, ValueError)


def comparison(results: Mapping[str, ScenarioResult]) -> list[dict[str, str]]:
    """The rows whose scenario was run, with our value and the verdict computed."""
    out = []
    for row in ROWS:
        res = results.get(row.scenario)
        if res is None:
            continue
        res.find_cycle()
        try:
            ours = row.ours(res)
        except MISSING as exc:
            ours = f"(not in this run: {exc})"
        try:
            verdict = str(row.verdict(res))
        except MISSING as exc:
            verdict = f"not comparable: (not in this run: {exc})"
        out.append(
            {
                "scenario": row.scenario,
                "quantity": row.quantity,
                "thesis": row.thesis,
                "ours": ours,
                "verdict": verdict,
                "convention": row.convention,
                "note": row.note,
            }
        )
    return out


def markdown(rows: Sequence[Mapping[str, str]]) -> str:
    """The table as Markdown (one line per row)."""
    lines = ["| " + " | ".join(KEYS) + " |", "|" + "---|" * len(KEYS)]
    for r in rows:
        lines.append("| " + " | ".join(r[k].replace("|", "/") for k in KEYS) + " |")
    return "\n".join(lines)
