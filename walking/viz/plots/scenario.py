"""The scenario figures of the energy-control chapters: :func:`transients` (the figure of
``rotto simulate --plot``) and its parts :func:`coordinates`, :func:`energy_tracking` and
:func:`coordinate_phase`; angle coordinates in deg and deg/s, length coordinates in m and
m/s (:func:`walking.viz.plots.style.coordinate_units`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.figure import Figure, FigureBase

from rotto_dyn.errors import DimensionError
from rotto_dyn.multibody import Array
from walking.viz.plots.style import (
    FLAT_RANGE,
    UNITS,
    _check_units,
    _deg,
    _legend,
    _note,
    _styled,
    _target,
    _value,
    is_flat,
    series_style,
)


def _samples(t: Array, **columns: Array | float | None) -> dict[str, Array]:
    """The arrays of a time series as float arrays, checked against ``len(t)`` rows."""
    t = np.asarray(t, float)
    if t.ndim != 1:
        raise DimensionError(f"time must be a 1-D array, got shape {t.shape}")
    out = {"t": t}
    for key, value in columns.items():
        if value is None:
            continue
        a = np.asarray(value, float)
        if a.ndim == 0:
            a = np.full(t.shape, float(a))
        if a.shape[0] != t.size:
            raise DimensionError(f"{key} has {a.shape[0]} samples, time has {t.size}")
        out[key] = a
    return out


def _columns(a: Array, names: Sequence[str], what: str) -> Array:
    a = a.reshape(len(a), -1)
    if a.shape[1] != len(names):
        raise DimensionError(f"{what} has {a.shape[1]} columns for {len(names)} names")
    return a


@dataclass(frozen=True)
class _Group:
    """The columns of one unit in a panel of coordinates (order 0), rates (1) or
    generalised forces (2): those that move and those that are flat (:func:`is_flat`)."""

    unit: str
    order: int
    moving: list[int]
    flat: list[int]

    @property
    def quantity(self) -> str:
        _, _, _, quantity, _ = UNITS[self.unit]
        if self.order == 2:
            return "torque" if self.unit == "rad" else "force"
        return quantity if self.order == 0 else f"{quantity} rate"

    @property
    def plot_unit(self) -> str:
        plot_unit, rate_unit, force_unit, _, _ = UNITS[self.unit]
        return (plot_unit, rate_unit, force_unit)[self.order]

    @property
    def scale(self) -> float:
        return 1.0 if self.order == 2 else UNITS[self.unit][4]

    def constant(self, y: Array, names: Sequence[str], k: int) -> str:
        """``name = value unit`` of the flat column ``k``."""
        return f"{names[k]} = {_value(float(np.mean(y[:, k])), self.scale)} {self.plot_unit}"


def _groups(y: Array, units: Sequence[str], order: int) -> list[_Group]:
    """The columns of ``y`` by unit, in the order of :data:`UNITS`."""
    out = []
    for unit in UNITS:
        cols = [k for k, u in enumerate(units) if u == unit]
        if cols:
            moving = [k for k in cols if not is_flat(y[:, k])]
            out.append(_Group(unit, order, moving, [k for k in cols if k not in moving]))
    return out


def _draw_group(ax: Any, t: Array, y: Array, names: Sequence[str], group: _Group) -> None:
    """The moving columns of ``group`` against time, in plot units; its flat ones are named
    in the legend with their value, without a line."""
    for k in group.moving:
        ax.plot(t, group.scale * y[:, k], label=names[k], **series_style(k))
    for k in group.flat:
        ax.plot([], [], ls="none", label=f"{group.constant(y, names, k)} (constant)")
    ax.set(xlabel="time t [s]", ylabel=f"{group.quantity} [{group.plot_unit}]")
    _legend(ax, len(group.moving) + len(group.flat))


def _flat_note(groups: Sequence[tuple[_Group, Array]], names: Sequence[str]) -> str:
    """The note naming the panels that are not drawn (every column flat), or ''."""
    parts = [
        f"{g.quantity} " + ", ".join(g.constant(y, names, k) for k in g.flat)
        for g, y in groups
        if not g.moving
    ]
    if not parts:
        return ""
    return f"not drawn, constant (range below {FLAT_RANGE:g} in SI units): " + "; ".join(parts)


@_styled
def transients(
    t: Array,
    q: Array,
    v: Array,
    tau: Array,
    energy: Array,
    names: Sequence[str],
    setpoint: Array | float | None = None,
    angle_index: int = 0,
    title: str = "",
    units: Sequence[str] | None = None,
    fig: FigureBase | None = None,
) -> Figure:
    """The thesis-style figure of a controlled run: coordinates, rates, energy with its set
    point, control torques / forces against time [s], and the phase portrait of coordinate
    ``angle_index``.

    Args:
        t: sample times [s] (k).
        q, v, tau: coordinates [rad or m], rates [rad/s or m/s], generalised control
            forces [N m or N] (k x n).
        energy: total energy [J] (k); ``setpoint``: its set point [J] (k or a scalar).
        names: the n coordinate names.
        units: ``"rad"`` or ``"m"`` per coordinate (default :func:`coordinate_units`);
            angles are plotted in deg and deg/s, lengths in m and m/s, with one panel per
            unit.
    """
    data = _samples(t, q=q, v=v, tau=tau, energy=energy, setpoint=setpoint)
    t = data["t"]
    q, v, tau = (_columns(data[k], names, k) for k in ("q", "v", "tau"))
    units = _check_units(names, units)
    if not 0 <= angle_index < len(names):
        raise DimensionError(f"angle_index {angle_index} is not one of {len(names)} coordinates")
    groups = [(g, y) for order, y in enumerate((q, v, tau)) for g in _groups(y, units, order)]
    drawn = {f"{g.order}_{g.unit}": (g, y) for g, y in groups if g.moving}
    rows = [row for row in drawn if not row.startswith("2")] + ["H"]
    rows += [row for row in drawn if row.startswith("2")]
    note = _flat_note(groups, names)
    mosaic: Any = [[row, "phase"] for row in rows] + ([["note", "note"]] if note else [])
    heights = [1.0] * len(rows) + ([0.2] if note else [])
    target, root = _target(fig, (12.0, 1.1 + 1.75 * len(rows) + (0.4 if note else 0.0)))
    axes = target.subplot_mosaic(mosaic, width_ratios=[1.6, 1.0], height_ratios=heights)
    for row, (group, y) in drawn.items():
        _draw_group(axes[row], t, y, names, group)
    if note:
        _note(axes["note"], note)
    _energy_axes(axes["H"], t, data["energy"], data.get("setpoint"))
    _phase_axes(
        axes["phase"], q[:, angle_index], v[:, angle_index], names[angle_index], units[angle_index]
    )
    if title:
        target.suptitle(title)
    return root


def _energy_axes(
    ax: Any,
    t: Array,
    H: Array,
    setpoint: Array | None,
    reference: float = 0.0,
    ylabel: str = "total energy H",
) -> None:
    ax.plot(t, H - reference, color="C3", label="H - reference" if reference else "H")
    if setpoint is not None:
        ax.plot(t, setpoint - reference, "--", color="k", lw=1.0, label="set point Hs")
    ax.set(xlabel="time t [s]", ylabel=f"{ylabel} [J]")
    ax.legend(loc="best")


def _phase_axes(
    ax: Any,
    x: Array,
    xdot: Array,
    name: str,
    unit: str,
    groups: Array | None = None,
    group_format: str = "{}",
) -> None:
    plot_unit, rate_unit, factor = _deg(unit)
    x, xdot = factor * x, factor * xdot
    if groups is None:
        ax.plot(x, xdot, lw=0.8, color="C0")
    else:
        for k, level in enumerate(np.unique(groups)):
            sel = groups == level
            ax.plot(x[sel], xdot[sel], lw=0.6, label=group_format.format(level), **series_style(k))
        ax.legend(loc="best")
    ax.plot(x[0], xdot[0], "o", color="k", ms=4)
    ax.plot(x[-1], xdot[-1], "x", color="k", ms=5)
    ax.set(
        xlabel=f"{name} [{plot_unit}]",
        ylabel=f"d/dt {name} [{rate_unit}]",
        title=f"phase portrait of {name} (start o, end x)",
    )


@_styled
def coordinates(
    t: Array,
    q: Array,
    names: Sequence[str],
    units: Sequence[str] | None = None,
    rates: bool = False,
    title: str | None = None,
    fig: FigureBase | None = None,
) -> Figure:
    """Coordinates (or their rates) against time [s], one panel per unit: angles in deg
    (deg/s), lengths in m (m/s); ``q`` is in rad and m (rad/s and m/s), k x n. A unit whose
    coordinates are all flat (:func:`is_flat`) gets a note instead of a panel."""
    data = _samples(t, q=q)
    y = _columns(data["q"], names, "q")
    units = _check_units(names, units)
    groups = _groups(y, units, int(rates))
    drawn = [g for g in groups if g.moving]
    note = _flat_note([(g, y) for g in groups], names)
    heights = [1.0] * len(drawn) + ([0.25] if note else [])
    target, root = _target(fig, (6.0, 0.5 + 2.6 * len(drawn) + (0.6 if note else 0.0)))
    axes = np.atleast_1d(
        target.subplots(len(heights), 1, sharex=True, squeeze=False, height_ratios=heights)
    ).ravel()
    for ax, group in zip(axes, drawn, strict=False):
        _draw_group(ax, data["t"], y, names, group)
    if note:
        _note(axes[-1], note)
    if title:
        axes[0].set_title(title)
    return root


@_styled
def energy_tracking(
    t: Array,
    H: Array,
    setpoint: Array | float | None = None,
    reference: float = 0.0,
    ylabel: str = "total energy H",
    title: str | None = None,
    fig: FigureBase | None = None,
) -> Figure:
    """Energy [J] against time [s], with its set point dashed when given; both shifted
    by ``reference`` [J] (say so in ``ylabel``, e.g. "energy above the reference")."""
    data = _samples(t, H=H, setpoint=setpoint)
    target, root = _target(fig, (6.0, 3.0))
    ax = target.subplots()
    _energy_axes(ax, data["t"], data["H"], data.get("setpoint"), reference, ylabel)
    if title:
        ax.set_title(title)
    return root


@_styled
def coordinate_phase(
    x: Array,
    xdot: Array,
    name: str,
    unit: str | None = None,
    groups: Array | None = None,
    group_format: str = "{}",
    title: str | None = None,
    fig: FigureBase | None = None,
) -> Figure:
    """Phase portrait of one coordinate: rate against value, in deg and deg/s for an angle
    (data in rad, rad/s), m and m/s for a length (``unit``: "rad" or "m", default from
    the name); ``groups`` (one value per sample) colours the samples by value, e.g. the
    set-point level, labelled with ``group_format.format(value)``."""
    data = _samples(np.arange(len(np.asarray(x))), x=x, xdot=xdot, groups=groups)
    (unit,) = _check_units([name], None if unit is None else [unit])
    target, root = _target(fig, (4.5, 4.0))
    ax = target.subplots()
    _phase_axes(ax, data["x"], data["xdot"], name, unit, data.get("groups"), group_format)
    if title:
        ax.set_title(title)
    return root
