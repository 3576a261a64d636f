"""Generic figures: :func:`curves` draws any curves with unit-checked axis labels (one angle
unit per figure), and :func:`layout` composes the figures of :mod:`walking.viz.plots` into
one through their ``fig`` argument."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.figure import Figure, FigureBase

from rotto_dyn.errors import DimensionError, ParameterError
from rotto_dyn.multibody import Array
from walking.viz.plots.style import _styled, _target, series_style


@dataclass
class Curve:
    """One line of :func:`curves`: ``y`` against ``x`` in the units of the axes."""

    x: Array
    y: Array
    label: str | None = None
    style: str = "-"
    color: str | None = None


@_styled
def curves(
    lines: Sequence[Curve],
    xlabel: str,
    ylabel: str,
    title: str | None = None,
    logy: bool = False,
    vlines: Sequence[tuple[float, str | None, str]] = (),
    fig: FigureBase | None = None,
) -> Figure:
    """Generic curves on one axes. ``xlabel`` and ``ylabel`` must end with their unit in
    brackets, e.g. ``"step time T [s]"`` ([-] for a ratio), and angles must be in one unit
    across the figure (deg, deg/s; or rad, rad/s); ``vlines``: (x, label, style) vertical
    lines, e.g. turning points. A curve without a colour gets :func:`series_style` ``(k)``
    (its solid line, if its style has one, in line style ``k // 10``); a curve with a colour
    keeps its style.

    Raises:
        ParameterError: a label without a unit, or angle units that mix deg and rad.
    """
    for axis_label in (xlabel, ylabel):
        if not _UNIT.search(axis_label):
            raise ParameterError(f"axis label {axis_label!r} has no unit in brackets, e.g. [s]")
    target, root = _target(fig, (6.0, 3.6))
    mixed = angle_units([xlabel, ylabel, *_axis_labels(root)])
    if len(mixed) > 1:
        raise ParameterError(
            f"axis labels {xlabel!r}, {ylabel!r} put angles in {' and '.join(sorted(mixed))} "
            "in one figure: use one unit (deg and deg/s, as the rest of rotto)"
        )
    ax = target.subplots()
    for k, line in enumerate(lines):
        x, y = np.asarray(line.x, float), np.asarray(line.y, float)
        if len(x) != len(y):
            raise DimensionError(f"curve {line.label!r}: {len(x)} x values, {len(y)} y values")
        style = line.style
        kwargs: dict[str, Any] = {"color": line.color}
        if line.color is None:
            kwargs = series_style(k)
            ls, rest = _split_format(style)
            if ls == "-":
                style = rest
            elif ls is not None or rest:
                del kwargs["linestyle"]  # the caller's line style, or markers only
        ax.plot(x, y, *([style] if style else []), label=line.label, ms=4, **kwargs)
    for x0, label, style in vlines:
        ax.axvline(x0, ls=style, color="k" if style == ":" else "C3", lw=1, label=label)
    if logy:
        ax.set_yscale("log")
    ax.set(xlabel=xlabel, ylabel=ylabel)
    if title:
        ax.set_title(title)
    if any(line.label for line in lines) or any(label for _, label, _ in vlines):
        ax.legend(loc="best", ncols=2 if len(lines) > 6 else 1)
    return root


_UNIT = re.compile(r"\[[^\]]+\]\s*$")
_BRACKETS = re.compile(r"\[([^\]]+)\]")
_ANGLE_UNITS = {"deg": re.compile(r"\bdeg\b"), "rad": re.compile(r"\brad\b")}


def angle_units(texts: Sequence[str]) -> set[str]:
    """The angle units (``"deg"``, ``"rad"``) named in the brackets of ``texts``."""
    units = [u for text in texts for u in _BRACKETS.findall(text)]
    return {name for name, pattern in _ANGLE_UNITS.items() if any(pattern.search(u) for u in units)}


def _axis_labels(fig: Figure) -> list[str]:
    return [label for ax in fig.get_axes() for label in (ax.get_xlabel(), ax.get_ylabel())]


def _split_format(fmt: str) -> tuple[str | None, str]:
    """A matplotlib format string as (its line style or None, the rest: markers, colour)."""
    for ls in ("--", "-.", "-", ":"):
        if ls in fmt:
            return ls, fmt.replace(ls, "", 1)
    return None, fmt


def layout(
    rows: int,
    cols: int = 1,
    panel: tuple[float, float] = (5.5, 3.2),
    title: str | None = None,
) -> tuple[Figure, Any]:
    """A figure of ``rows x cols`` sub-figures (``panel`` inches each) for composing the
    functions of :mod:`walking.viz.plots` through their ``fig`` argument; returns the
    figure and the sub-figures as a (rows x cols) array."""
    fig = Figure(figsize=(panel[0] * cols, panel[1] * rows), layout="constrained")
    subs = fig.subfigures(rows, cols, squeeze=False)
    if title:
        fig.suptitle(title)
    return fig, subs
