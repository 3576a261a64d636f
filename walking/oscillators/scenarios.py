"""Scenario registry and metrics for ``rotto simulate`` (thesis chapters 2-4).

A scenario is a function ``run(short: bool) -> ScenarioResult``; it builds its hybrid system
with the thesis's parameters, simulates, and returns the log, the energy set point(s) and
the metrics. Register it with :func:`scenario`; :mod:`walking.oscillators.registry` lists and runs
them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotto_dyn.hybrid import SimLog
from rotto_dyn.multibody import Array


@dataclass
class ScenarioResult:
    name: str
    description: str
    log: SimLog
    setpoint: Array | None = None
    """energy set point at each log sample [J] (None: no energy tracking)"""
    metrics: dict[str, Any] = field(default_factory=dict)
    thesis: dict[str, Any] = field(default_factory=dict)
    """the thesis's numbers for this scenario, with their source, for the comparison"""
    angle_index: int = 0
    """which coordinate the phase portrait and the Poincare section use"""
    cycle: Any = None
    """the hybrid system of the run's last set point with its section
    (:class:`walking.orbits.Cycle`) when the scenario settles on a cycle; :meth:`find_cycle`
    finds its fixed point"""

    def find_cycle(self) -> dict[str, Any]:
        """The metrics ``periodic_orbit`` and ``orbit`` of the run's cycle, found once (the
        fixed point of the step map by Newton, with its multipliers: :mod:`walking.orbits`)
        and kept in :attr:`metrics`; empty when the scenario has no cycle. It takes a step
        map's Newton, seconds to a minute, so a run alone does not."""
        if self.cycle is None:
            return {}
        if "orbit" not in self.metrics:
            from walking.orbits import cycle_metrics

            self.metrics.update(cycle_metrics(self.cycle))
        return {k: self.metrics[k] for k in ("periodic_orbit", "orbit")}

    def coordinate_names(self) -> list[str]:
        """Names of the log's coordinates (``q0, q1, ...`` when the scenario names none)."""
        names = self.metrics.get("coordinates")
        return list(names) if names else [f"q{k}" for k in range(self.log.q.shape[1])]


Runner = Callable[[bool], ScenarioResult]


@dataclass(frozen=True)
class Scenario:
    """A registered scenario: ``run(short)`` simulates it (``short``: a shortened run)."""

    name: str
    description: str
    run: Runner


#: every scenario registered so far, by name (:mod:`walking.oscillators.registry` imports the
#: families)
REGISTERED: dict[str, Scenario] = {}


def scenario(name: str, description: str) -> Callable[[Runner], Runner]:
    """Register ``fn`` as the scenario ``name`` (a one-line ``description``)."""

    def register(fn: Runner) -> Runner:
        REGISTERED[name] = Scenario(name, description, fn)
        return fn

    return register


def transient_time(t: Array, H: Array, Hs: Array, band: float = 0.05) -> float | None:
    """First time after which |H - Hs| stays within ``band * |Hs|`` until the set point
    changes or the log ends [s], measured from the last set-point change; None if never."""
    change = np.flatnonzero(np.diff(Hs) != 0)
    start = int(change[-1]) + 1 if change.size else 0
    err = np.abs(H[start:] - Hs[start:])
    tol = band * np.abs(Hs[start:])
    outside = np.flatnonzero(err > tol)
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last == err.size - 1:
        return None
    return float(t[start + last + 1] - t[start])


def poincare_crossings(t: Array, q: Array, v: Array, index: int = 0) -> tuple[Array, Array]:
    """States at the upward zero crossings of ``q[index]`` (linear interpolation)."""
    x = q[:, index]
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    w = -x[i] / (x[i + 1] - x[i])
    states = np.hstack(
        [q[i] + w[:, None] * (q[i + 1] - q[i]), v[i] + w[:, None] * (v[i + 1] - v[i])]
    )
    return t[i] + w * (t[i + 1] - t[i]), states


def orbit_metrics(log: SimLog, index: int = 0, settle: float = 0.5) -> dict[str, Any]:
    """Oscillations, amplitude and the spread of the Poincare section (the last three
    upward crossings of ``q[index] = 0``) over the last ``1 - settle`` of the run. Whether
    the run ends on a cycle is not judged from the spread: a scenario that has one finds
    it as the step map's fixed point, with its multipliers (:mod:`walking.orbits`,
    metrics ``periodic_orbit`` and ``orbit``)."""
    tc, xs = poincare_crossings(log.t, log.q, log.v, index)
    keep = tc >= log.t[0] + settle * log.duration
    xs_late = xs[keep]
    late = log.t >= log.t[0] + settle * log.duration
    return {
        "oscillations": int(tc.size),
        "amplitude_rad": float(np.max(np.abs(log.q[late, index]))) if late.any() else 0.0,
        "poincare_spread": float(np.max(np.ptp(xs_late[-3:], axis=0)))
        if xs_late.shape[0] >= 3
        else None,
    }


def energy_metrics(log: SimLog, Hs: Array) -> dict[str, Any]:
    late = log.t >= log.t[0] + 0.8 * log.duration
    return {
        "transient_time_s": transient_time(log.t, log.energy, Hs),
        "steady_energy_error_J": float(np.mean(log.energy[late] - Hs[late]))
        if late.any()
        else None,
        "final_setpoint_J": float(Hs[-1]),
    }
