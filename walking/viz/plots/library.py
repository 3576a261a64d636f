"""The map of a gait library: a quantity over two grid axes, each point marked by its
status (:func:`library_map`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure, FigureBase

from walking.viz.plots.style import _styled, _target

_LIBRARY_UNITS = {
    "energy": "J",
    "speed": "m/s",
    "max_rate": "rad/s",
    "worst_margin": "rad",
    "iterations": "-",
    "wall_s": "s",
    "clearance": "m",
    "single_shot_residual": "rad",
    "bezier_error": "rad",
    # grid axes
    "step_length": "m",
    "T": "s",
    "bending": "rad",
}


@_styled
def library_map(
    rows: Sequence[Mapping[str, Any]],
    x: str,
    y: str,
    quantity: str = "energy",
    title: str = "",
    fig: FigureBase | None = None,
) -> Figure:
    """A gait library's ``quantity`` over two grid axes (the index rows of
    :func:`ballistic.library.read_library`): converged points coloured, the others marked
    by their status (x not converged, F fold, B blow-up, u unstable), feasible points
    ringed."""
    xs = sorted({float(r[x]) for r in rows})
    ys = sorted({float(r[y]) for r in rows})
    Z = np.full((len(ys), len(xs)), np.nan)
    target, root = _target(fig, (7.0, 5.0))
    ax = target.subplots()
    marks = {"not converged": "x", "fold": "F", "blow-up": "B", "unstable": "u", "error": "E"}
    for r in rows:
        i, j = xs.index(float(r[x])), ys.index(float(r[y]))
        if r["status"] == "converged":
            Z[j, i] = float(r[quantity])
        else:
            ax.text(xs[i], ys[j], marks.get(r["status"], "?"), ha="center", va="center")
    if np.isfinite(Z).any():
        mesh = ax.pcolormesh(xs, ys, Z, shading="nearest", cmap="viridis")
        root.colorbar(mesh, ax=ax, label=f"{quantity} [{_LIBRARY_UNITS.get(quantity, '-')}]")
    feas = [(float(r[x]), float(r[y])) for r in rows if r.get("feasible") == 1]
    if feas:
        fx, fy = zip(*feas, strict=True)
        ax.plot(fx, fy, "o", mfc="none", mec="white", ms=9, label="feasible")
        ax.legend(loc="best")
    ax.set(
        xlabel=f"{x} [{_LIBRARY_UNITS.get(x, '-')}]",
        ylabel=f"{y} [{_LIBRARY_UNITS.get(y, '-')}]",
        title=f"{title}: {quantity} over the grid" if title else quantity,
    )
    return root
