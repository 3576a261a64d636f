"""Figures of periodic orbits: the bifurcation diagram of orbit families and the basin of
an orbit (the style and rules of :mod:`walking.viz.plots`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure, FigureBase
from matplotlib.lines import Line2D

from rotto_dyn.basin import OUTCOMES, Basin
from rotto_dyn.bifurcation import Branch
from rotto_dyn.multibody import Array
from rotto_dyn.orbit import StepMap
from walking.viz.plots.style import _styled, _target

OUTCOME_COLOURS = {"converges": "C2", "falls": "C3", "other": "C7"}
BIFURCATION_MARKERS = {"fold": "s", "period_doubling": "D", "neimark_sacker": "o"}


@dataclass
class BranchCurve:
    """One family to draw: the parameter's values, one or more values of the plotted
    coordinate per orbit (a period-k orbit has k states on the section), stability, and the
    spectral radius of each orbit."""

    label: str
    p: Array
    values: Array
    """(n, k): the coordinate at the k section states of each orbit"""
    stable: Array
    radius: Array
    bifurcations: Sequence[tuple[str, float, Sequence[float]]] = ()
    """(kind, p, coordinate values) of each bifurcation on the branch"""


def _runs(mask: Array) -> list[slice]:
    """Maximal runs of equal values of a boolean array."""
    out, start = [], 0
    for k in range(1, mask.size + 1):
        if k == mask.size or mask[k] != mask[start]:
            out.append(slice(start, k))
            start = k
    return out


def branch_curve(
    branch: Branch,
    family: Callable[[float], StepMap],
    label: str,
    coordinate: int = 0,
    scale: float = math.degrees(1.0),
    parameter_scale: float = math.degrees(1.0),
) -> BranchCurve:
    """A followed family as a curve of :func:`bifurcation_diagram`: state ``coordinate`` of
    each orbit's section states (a period-k orbit has k: the map of ``family(p)`` gives the
    others), times ``scale`` (default: rad to deg), against the parameter times
    ``parameter_scale``; each bifurcation joins the curve between its neighbours with the
    stability of the part it begins, so that the line style changes there."""

    def states(x: Array, p: float) -> list[float]:
        out = [x]
        smap = family(p)
        for _ in range(branch.returns - 1):
            out.append(smap(out[-1]))
        return [float(s[coordinate]) * scale for s in out]

    rows = [
        (pt.p, states(pt.x, pt.p), pt.stable, pt.floquet.spectral_radius) for pt in branch.points
    ]
    for b in branch.bifurcations:
        k = next(
            (
                i
                for i in range(len(rows) - 1)
                if min(rows[i][0], rows[i + 1][0]) <= b.p <= max(rows[i][0], rows[i + 1][0])
            ),
            None,
        )
        if k is not None:
            rows.insert(k + 1, (b.p, states(b.x, b.p), rows[k + 1][2], 1.0))
    bifs = [
        (b.kind, b.p * parameter_scale, [float(b.x[coordinate]) * scale])
        for b in branch.bifurcations
    ]
    return BranchCurve(
        label,
        np.array([r[0] for r in rows]) * parameter_scale,
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
        np.array([r[3] for r in rows]),
        bifs,
    )


@_styled
def bifurcation_diagram(
    branches: Sequence[BranchCurve],
    parameter: str,
    coordinate: str,
    fig: FigureBase | None = None,
) -> Figure:
    """Top: the coordinate of each orbit's section states against the parameter, stable
    orbits solid, unstable dashed, bifurcations marked. Bottom: the largest multiplier's
    modulus, with the unit circle's 1."""
    target, root = _target(fig, (7.0, 6.0))
    top, bottom = target.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    handles = []
    for k, br in enumerate(branches):
        colour = f"C{k % 10}"
        for run in _runs(np.asarray(br.stable, bool)):
            # extend each run by one point so that the curve has no gap at a change
            sl = slice(run.start, min(run.stop + 1, br.p.size))
            style = "-" if br.stable[run.start] else "--"
            for col in range(br.values.shape[1]):
                top.plot(br.p[sl], br.values[sl, col], style, color=colour)
            bottom.plot(br.p[sl], br.radius[sl], style, color=colour)
        handles.append(Line2D([], [], color=colour, label=br.label))
        for kind, p, values in br.bifurcations:
            marker = BIFURCATION_MARKERS.get(kind, "x")
            top.plot([p] * len(values), values, marker, color="k", markersize=6)
            bottom.plot([p], [1.0], marker, color="k", markersize=6)
    bottom.axhline(1.0, color="k", linewidth=0.8)
    kinds = sorted({kind for br in branches for kind, _, _ in br.bifurcations})
    handles += [
        Line2D([], [], color="0.3", linestyle="-", label="stable"),
        Line2D([], [], color="0.3", linestyle="--", label="unstable"),
        *(
            Line2D(
                [],
                [],
                color="k",
                marker=BIFURCATION_MARKERS.get(kd, "x"),
                linestyle="",
                label=kd.replace("_", " "),
            )
            for kd in kinds
        ),
    ]
    top.legend(handles=handles, loc="best")
    top.set(ylabel=coordinate, title="orbit families")
    bottom.set(xlabel=parameter, ylabel="max |multiplier| [-]")
    return root


@_styled
def basin_plot(
    basin: Basin,
    center: tuple[float, float],
    labels: tuple[str, str],
    scale: tuple[float, float] = (1.0, 1.0),
    fig: FigureBase | None = None,
) -> Figure:
    """The perturbed starts on the two chosen coordinates (``center`` plus the
    perturbations, times ``scale`` for the axes' units), coloured by outcome."""
    target, root = _target(fig, (6.0, 5.0))
    ax = target.subplots()
    pts = np.asarray(basin.perturbations, float)
    xs = (center[0] + pts[:, 0]) * scale[0]
    ys = (center[1] + pts[:, 1]) * scale[1]
    outcomes = np.array(basin.outcomes)
    for outcome in OUTCOMES:
        sel = outcomes == outcome
        if sel.any():
            ax.scatter(
                xs[sel],
                ys[sel],
                s=18,
                color=OUTCOME_COLOURS[outcome],
                label=f"{outcome} ({100 * basin.fraction(outcome):.0f} %)",
            )
    ax.plot([center[0] * scale[0]], [center[1] * scale[1]], "k*", markersize=12, label="orbit")
    ax.set(
        xlabel=labels[0],
        ylabel=labels[1],
        title=f"basin: {len(outcomes)} starts, seed {basin.seed}",
    )
    ax.legend(loc="best")
    return root
