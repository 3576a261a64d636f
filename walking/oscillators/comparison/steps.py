"""The set-point steps of a run (:class:`SetpointStep`) and our values as the table's text."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from walking.oscillators.comparison.core import (
    BAND,
    COUNT_ATOL,
    START_RTOL,
    Verdict,
    _num,
    combine,
    compare,
    not_comparable,
)
from walking.oscillators.scenarios import ScenarioResult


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
