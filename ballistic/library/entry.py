"""One grid point's outcome (:class:`Entry`) and its row of a library's index
(:data:`INDEX_FIELDS`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ballistic.gait import Gait
from ballistic.library.states import node_states
from rotto_dyn.multibody import Array


@dataclass
class Entry:
    """One grid point's outcome, as a task returns it."""

    key: str
    point: dict[str, float]
    status: str
    """``converged``, ``not converged``, ``fold``, ``blow-up``, ``unstable`` (solved, but
    its replay misses it, even segment by segment from the shooting nodes: too unstable to
    keep), ``error``; a query's interpolated motion is ``interpolated``"""
    message: str
    warm: bool
    """seeded by its neighbour (else a cold start)"""
    iterations: int
    wall_s: float
    residual_norm: float
    gait: Gait | None = None
    row: dict[str, Any] = field(default_factory=dict)
    """the index row (:data:`INDEX_FIELDS`)"""

    def seed(self, segments: int) -> Array | None:
        """The states of its gait at the shooting nodes (:func:`node_states`), or None."""
        return None if self.gait is None else node_states(self.gait, segments)


#: columns of the index table besides one per grid parameter
INDEX_FIELDS: dict[str, str] = {
    "status": "converged / not converged / fold / blow-up / unstable (its replay misses) / error",
    "residual": "max |residual| of the boundary conditions [rad]",
    "feasible": "1: every check of ballistic.feasibility holds, 0: not, -1: no gait",
    "worst_margin": "worst joint-limit margin [rad] (< 0: outside)",
    "clearance": "lowest swing-foot height between the end windows [m]",
    "energy": "total energy [J]",
    "speed": "mean forward speed: step length / T [m/s]",
    "max_rate": "largest joint rate [rad/s]",
    "wall_s": "wall time of the point's solve [s]",
    "iterations": "Jacobians (LM), continuation steps and IPOPT iterations spent on the point",
    "warm": "1: warm-started from its neighbour, 0: a cold start",
    "bezier_error": "max error of the gait's Bezier virtual constraints [rad] (nan: no fit)",
    "replay_segments": "N: sampled segment by segment from its N multiple-shooting nodes; "
    "1: by one shot from v(0) (0: no gait)",
    "single_shot_residual": "how far one shot from v(0) misses the step's end [rad]: the "
    "step's instability times the rounding of v(0) (nan: no gait)",
}


def _row(entry: Entry, report: Any | None) -> dict[str, Any]:
    g = entry.gait
    row: dict[str, Any] = {
        "status": entry.status,
        "residual": entry.residual_norm,
        "feasible": -1 if report is None else int(report.feasible),
        "worst_margin": math.nan if report is None else float(report.limit_margin),
        "clearance": math.nan if report is None else float(report.clearance),
        "energy": math.nan if g is None else float(g.energy[0]),
        "speed": entry.point.get("step_length", math.nan) / entry.point.get("T", math.nan),
        "max_rate": math.nan if g is None else float(np.max(np.abs(g.v))),
        "wall_s": entry.wall_s,
        "iterations": entry.iterations,
        "warm": int(entry.warm),
        "bezier_error": math.nan,
        "replay_segments": 0 if g is None else len(g.restarts),
        "single_shot_residual": math.nan
        if g is None
        else float(g.extras.get("single_shot_residual", g.replay_residual)),
    }
    if g is not None:
        row["bezier_error"] = float(
            g.extras.get("virtual_constraints", {}).get("max_error", math.nan)
        )
    return row


def _failure_row(entry: Entry) -> dict[str, Any]:
    return _row(entry, None)
