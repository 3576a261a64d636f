"""Figures of motions: joint angles, phase portraits, stick figures, centre of mass, energy.

Every function builds on :class:`matplotlib.figure.Figure` directly, never on ``pyplot``:
no window and no global figure registry, so it runs under any backend (Agg included) and
figures are freed with their last reference. Each returns its figure; pass ``fig`` (a
figure or a sub-figure) to draw into an existing layout, as :func:`gait_report` does.
All functions share one style (:data:`STYLE`) and label every axis with its unit.

Two families: the gait figures (:func:`joint_angles`, :func:`energy`,
:func:`phase_portrait`, :func:`stick_figure`, :func:`com_projection`, :func:`gait_report`)
and the scenario figures of the energy-control chapters (:func:`transients`, the figure of
``rotto simulate --plot``, and its parts :func:`coordinates`, :func:`energy_tracking`,
:func:`coordinate_phase`), which plot angle coordinates in deg and deg/s and length
coordinates in m and m/s (:func:`coordinate_units`). :func:`curves` draws any other
curves with unit-checked axis labels, and :func:`layout` composes figures into one.

Rules every figure keeps, so that a person can read it:

* no two curves of one axes look the same: curve k has colour k mod 10 and line style
  k // 10 (:func:`series_style`, 40 distinct curves);
* angles in one unit per figure, degrees (deg, deg/s), as the command line prints them;
  :func:`curves` refuses axis labels that mix deg and rad in one figure;
* no constant or pure-noise panels: data whose range is below :data:`FLAT_RANGE` (SI
  units) are not drawn; a note says what they are and their value;
* short titles that do not overlap (constrained layout), and a legend for every marker.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import wraps
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, ParamSpec, TypeVar

import matplotlib as mpl
import numpy as np
import pinocchio as pin
from cycler import cycler
from matplotlib.figure import Figure, FigureBase
from matplotlib.lines import Line2D

from rotto_dyn.errors import DimensionError, OutputError, ParameterError
from rotto_dyn.files import atomic
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel

if TYPE_CHECKING:
    from ballistic.gait import Gait

Plane = Literal["sagittal", "frontal"]
#: plane -> the world axes (horizontal, vertical) it shows
PLANES: dict[str, tuple[int, int]] = {"sagittal": (0, 2), "frontal": (1, 2)}
_AXIS = "xyz"

#: rc parameters of every figure of this module
STYLE: dict[Any, Any] = {
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.prop_cycle": cycler(color=mpl.color_sequences["tab10"]),
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 7,
    "legend.framealpha": 0.8,
    "lines.linewidth": 1.4,
    "font.size": 9,
    "savefig.dpi": 120,
}
#: colour of the robot in stick figures and of the stance foot
ROBOT_COLOUR = "#1f3a5f"
FOOT_COLOUR = "#8c564b"
#: colours of :data:`STYLE`'s cycle, and the line styles combined with them
N_COLOURS = 10
LINESTYLES = ("-", "--", ":", "-.")
#: data whose range (max - min) is below this, in SI units (rad, m, N m, N, J, or [-] for
#: a relative energy drift), are a constant or numerical noise: their panel (or curve) is
#: not drawn, and a note names them with their value instead
FLAT_RANGE = 1e-9

P = ParamSpec("P")
R = TypeVar("R")


def _styled(func: Callable[P, R]) -> Callable[P, R]:
    """Run ``func`` under :data:`STYLE` (artists read rc parameters when created)."""

    @wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with mpl.rc_context(STYLE):
            return func(*args, **kwargs)

    return wrapper


def _target(fig: FigureBase | None, size: tuple[float, float]) -> tuple[FigureBase, Figure]:
    """The figure to draw in (a new one of ``size`` inches if None) and its root figure."""
    if fig is None:
        new = Figure(figsize=size, layout="constrained")
        return new, new
    root = fig.get_figure(root=True)
    assert isinstance(root, Figure)
    return fig, root


def _grid(count: int, max_cols: int) -> tuple[int, int]:
    cols = max(min(count, max_cols), 1)
    return max(-(-count // cols), 1), cols


def series_style(k: int) -> dict[str, Any]:
    """Colour and line style of curve ``k`` of an axes: colour ``k mod 10``, line style
    ``k // 10`` of :data:`LINESTYLES`, so that 40 curves of one axes all look different."""
    return {
        "color": f"C{k % N_COLOURS}",
        "linestyle": LINESTYLES[(k // N_COLOURS) % len(LINESTYLES)],
    }


def is_flat(y: Array | float) -> bool:
    """Whether data [SI units] span less than :data:`FLAT_RANGE` (a constant or noise)."""
    a = np.asarray(y, float)
    return a.size == 0 or float(np.nanmax(a) - np.nanmin(a)) < FLAT_RANGE


def _value(x: float, scale: float = 1.0) -> str:
    """``scale * x`` for a note; 0 when ``|x|`` [SI] is below :data:`FLAT_RANGE` (noise)."""
    return "0" if abs(x) < FLAT_RANGE else f"{scale * x:.4g}"


def _note(ax: Any, text: str, size: float = 8.0) -> None:
    """Turn ``ax`` into a note: no axis, ``text`` in its middle."""
    ax.set_axis_off()
    ax.text(
        0.5, 0.5, text, ha="center", va="center", fontsize=size, wrap=True, transform=ax.transAxes
    )


def _deg(unit: str) -> tuple[str, str, float]:
    """(value unit, rate unit, factor from SI) of a coordinate of SI ``unit``."""
    plot_unit, rate_unit, _, _, factor = UNITS[unit]
    return plot_unit, rate_unit, factor


# ---------------------------------------------------------------------- time series
@_styled
def joint_angles(t: Array, q: Array, names: Sequence[str], fig: FigureBase | None = None) -> Figure:
    """Joint angles [deg] against time [s], one line per joint (:func:`series_style`); a
    joint that does not move is named in the legend with its value, without a line."""
    q = np.atleast_2d(np.asarray(q, float))
    target, root = _target(fig, (6.0, 3.5))
    ax = target.subplots()
    for j, name in enumerate(names):
        if is_flat(q[:, j]):
            label = f"{name} = {_value(q[0, j], np.degrees(1.0))} deg (constant)"
            ax.plot([], [], ls="none", label=label)
        else:
            ax.plot(t, np.degrees(q[:, j]), label=name, **series_style(j))
    ax.set(xlabel="time t [s]", ylabel="joint angle q [deg]", title="joint angles")
    _legend(ax, len(names))
    return root


def _legend(ax: Any, count: int) -> None:
    """A legend inside the axes for a few curves, beside it (outside the data) for many."""
    if count > 6:
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), ncols=1 if count <= 16 else 2)
    else:
        ax.legend(loc="best")


@_styled
def energy(t: Array, H: Array, fig: FigureBase | None = None) -> Figure:
    """Relative energy drift ``(H - H0) / max(|H0|, 1 J)`` [-] against time [s]; a note
    instead when it stays below :data:`FLAT_RANGE` (numerical noise)."""
    H = np.asarray(H, float)
    H0 = float(H[0])
    target, root = _target(fig, (6.0, 3.0))
    ax = target.subplots()
    drift = (H - H0) / max(abs(H0), 1.0)
    if is_flat(drift):
        _note(ax, f"not plotted: {_drift_note(drift, H0)}", size=9.0)
        return root
    ax.plot(t, drift, color="C3")
    ax.set(
        xlabel="time t [s]",
        ylabel="(H - H0) / max(|H0|, 1 J) [-]",
        title=f"energy drift (H0 = {H0:.6g} J)",
    )
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    return root


def _drift_note(drift: Array, H0: float) -> str:
    return (
        f"energy drift max |H - H0| / max(|H0|, 1 J) = {float(np.max(np.abs(drift))):.2g} "
        f"< {FLAT_RANGE:g}, numerical noise (H0 = {H0:.6g} J)"
    )


@_styled
def phase_portrait(
    q: Array,
    v: Array,
    names: Sequence[str],
    fig: FigureBase | None = None,
    max_cols: int = 5,
    units: Sequence[str] | None = None,
) -> Figure:
    """One panel per joint: rate against value, angles in deg and deg/s (data in rad and
    rad/s), lengths in m and m/s (``units`` as in :func:`transients`); start o, end x (the
    legend of the first panel says so). A joint that does not move (:func:`is_flat`) gets a
    note with its value instead of a panel."""
    q, v = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(v, float))
    units = _check_units(names, units)
    rows, cols = _grid(len(names), max_cols)
    target, root = _target(fig, (2.6 * cols, 2.3 * rows))
    axes = np.atleast_1d(target.subplots(rows, cols, squeeze=False)).ravel()
    first = True
    for j, (ax, name, unit) in enumerate(zip(axes, names, units, strict=False)):
        plot_unit, rate_unit, factor = _deg(unit)
        x, xdot = factor * q[:, j], factor * v[:, j]
        if is_flat(q[:, j]) and is_flat(v[:, j]):
            value, rate = _value(q[0, j], factor), _value(v[0, j], factor)
            _note(ax, f"{name} does not move:\n{value} {plot_unit}, {rate} {rate_unit}")
            continue
        colour = series_style(j)["color"]
        ax.plot(x, xdot, color=colour)
        ax.plot(x[0], xdot[0], "o", color=colour, ms=4, label="start")
        ax.plot(x[-1], xdot[-1], "x", color=colour, ms=5, label="end")
        ax.set(xlabel=f"{name} [{plot_unit}]", ylabel=f"d/dt {name} [{rate_unit}]")
        ax.xaxis.label.set_fontsize(7)
        ax.yaxis.label.set_fontsize(7)
        ax.xaxis.set_major_locator(mpl.ticker.MaxNLocator(5))
        if first:
            ax.legend(loc="best", fontsize=6)
            first = False
    for ax in axes[len(names) :]:
        ax.set_axis_off()
    return root


# ---------------------------------------------------------------------- scenario figures
#: coordinate unit -> (axis unit, rate unit, generalised-force unit, quantity, factor):
#: angles are plotted in deg (``factor`` converts the rad of the data), lengths in m
UNITS: dict[str, tuple[str, str, str, str, float]] = {
    "rad": ("deg", "deg/s", "N m", "angle", float(np.degrees(1.0))),
    "m": ("m", "m/s", "N", "length", 1.0),
}
#: names of length coordinates (anything else is an angle): the variable-length
#: pendulum's ``l``, a planar floating base's ``base_y``, ``base_z`` ...
_LENGTHS = re.compile(r"^(l|x|y|z|length|l_\w+|(base|com|foot|hip)_[xyz])$")


def coordinate_units(names: Sequence[str]) -> list[str]:
    """The SI unit of each coordinate: ``"m"`` for lengths, ``"rad"`` for angles."""
    return ["m" if _LENGTHS.match(name) else "rad" for name in names]


def _check_units(names: Sequence[str], units: Sequence[str] | None) -> list[str]:
    units = coordinate_units(names) if units is None else list(units)
    if len(units) != len(names):
        raise DimensionError(f"{len(units)} units for {len(names)} coordinates {list(names)}")
    bad = [u for u in units if u not in UNITS]
    if bad:
        raise ParameterError(f"unknown coordinate units {bad}; choose among {list(UNITS)}")
    return units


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
    functions of this module through their ``fig`` argument; returns the figure and the
    sub-figures as a (rows x cols) array."""
    fig = Figure(figsize=(panel[0] * cols, panel[1] * rows), layout="constrained")
    subs = fig.subfigures(rows, cols, squeeze=False)
    if title:
        fig.suptitle(title)
    return fig, subs


# ---------------------------------------------------------------------- geometry
def _link_inertias(body: MultiBody) -> dict[str, pin.Inertia] | None:
    """Per-link inertias in link frames, when the model knows them (the frame inertias of
    ``pinocchio.graph`` models are not reliable: see :func:`rebuild_inertias`)."""
    if isinstance(body, StanceModel):
        return body.floating.link_inertias
    if isinstance(body, RobotModel):
        return body.link_inertias
    return None


def _foot_frames(body: MultiBody) -> list[str]:
    if isinstance(body, StanceModel):
        return [body.foot, body.swing_foot]
    if isinstance(body, RobotModel) and body.spec.feet:
        return list(body.spec.feet.values())
    return []


def skeleton(
    body: MultiBody, q: Array, frames: Sequence[str] | None = None
) -> tuple[list[tuple[Array, Array]], list[tuple[Array, Array, float]]]:
    """The robot as world-frame line segments at configuration ``q``.

    Returns:
        ``segments``: (start, end) [m] from each joint's origin to its parent joint's (the
        universe's origin for the root joint, unless it is a free flyer) and from the parent
        joint of each of ``frames`` (default: the feet) to that frame;
        ``masses``: (parent joint origin, centre of mass [m], mass [kg]) of each link with mass.
    """
    model, data = body.model, body.data
    q = body.check_q(q)
    pin.framesForwardKinematics(model, data, q)
    origin = [data.oMi[j].translation.copy() for j in range(model.njoints)]
    segments = []
    for j in range(1, model.njoints):
        parent = model.parents[j]
        if parent == 0 and model.joints[j].shortname() == "JointModelFreeFlyer":
            continue
        segments.append((origin[parent], origin[j]))
    for name in _foot_frames(body) if frames is None else frames:
        fid = body.frame_id(name)
        segments.append((origin[model.frames[fid].parentJoint], data.oMf[fid].translation.copy()))
    masses = []
    links = _link_inertias(body)
    if links is None:
        for j in range(1, model.njoints):
            inertia = model.inertias[j]
            if inertia.mass > 0.0:
                masses.append((origin[j], data.oMi[j].act(inertia.lever), float(inertia.mass)))
    else:
        for fid, frame in enumerate(model.frames):
            inertia = links.get(frame.name)
            if frame.type == pin.FrameType.BODY and inertia is not None and inertia.mass > 0.0:
                c = data.oMf[fid].act(inertia.lever)
                masses.append((origin[frame.parentJoint], c, float(inertia.mass)))
    return segments, masses


@_styled
def stick_figure(
    body: MultiBody,
    q_samples: Sequence[Array] | Array,
    plane: Plane = "sagittal",
    frames: Sequence[str] | None = None,
    fig: FigureBase | None = None,
    title: str | None = None,
    times: Sequence[float] | None = None,
) -> Figure:
    """Configurations ``q_samples`` of ``body`` overlaid, later ones more opaque.

    Links are drawn as segments between joint origins and to the foot frames (see
    :func:`skeleton`), each link's centre of mass as a dot sized by its mass, the whole
    robot's centre of mass as a cross, projected on the ``plane``: sagittal ``x-z`` or
    frontal ``y-z`` (world frame; for stance models the ground ``z = 0`` is drawn). A
    legend below the axes says what the lines, dots and shades mean; ``times`` [s] of the
    samples, when given, label the faintest and the darkest.
    """
    if plane not in PLANES:
        raise ValueError(f"unknown plane {plane!r}; choose one of {list(PLANES)}")
    h, z = PLANES[plane]
    configs = [np.asarray(q, float) for q in np.atleast_2d(np.asarray(q_samples, float))]
    target, root = _target(fig, (5.0, 5.0))
    ax = target.subplots()
    alphas = np.linspace(0.25, 1.0, len(configs)) if len(configs) > 1 else [1.0]
    drawn = [skeleton(body, q, frames) for q in configs]
    heaviest = max((m for _, masses in drawn for _, _, m in masses), default=1.0)
    points = []
    for (segments, masses), q, alpha in zip(drawn, configs, alphas, strict=True):
        links = _polyline(segments, h, z)
        ax.plot(links[:, 0], links[:, 1], "-o", color=ROBOT_COLOUR, alpha=alpha, lw=2, ms=3)
        arms = _polyline([(a, c) for a, c, _ in masses], h, z)
        ax.plot(arms[:, 0], arms[:, 1], "-", color=ROBOT_COLOUR, alpha=alpha, lw=1)
        centres = np.array([c for _, c, _ in masses]).reshape(-1, 3)
        sizes = [(3 + 5 * m / heaviest) ** 2 for _, _, m in masses]
        ax.scatter(centres[:, h], centres[:, z], s=sizes, color="C1", alpha=alpha, zorder=3)
        com = body.com(q)
        assert isinstance(com, np.ndarray)
        ax.plot(com[h], com[z], "P", color="C3", alpha=alpha, ms=8)
        points += [p for segment in segments for p in segment] + list(centres)
    ground = isinstance(body, StanceModel)
    if ground:
        ax.axhline(0.0, color=FOOT_COLOUR, lw=1.5)
    target.legend(
        handles=_stick_legend(ground, len(configs), times),
        loc="outside lower center",
        ncols=2,
        fontsize=6,
    )
    if points:
        # an upright robot seen from the side is nearly a line: keep the view at least
        # 0.6 times as wide as it is tall so that the figure stays readable
        pts = np.array(points)[:, [h, z]]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        half = (hi - lo) / 2
        half = np.maximum(half, 0.3 * half.max()) + 0.08 * half.max() + 1e-3
        mid = (lo + hi) / 2
        ax.set(xlim=(mid[0] - half[0], mid[0] + half[0]), ylim=(mid[1] - half[1], mid[1] + half[1]))
    ax.set_aspect("equal", adjustable="box")
    ax.set(
        xlabel=f"{_AXIS[h]} [m]",
        ylabel=f"{_AXIS[z]} [m]",
        title=title or f"{body.name}, {plane} plane",
    )
    return root


def _stick_legend(ground: bool, samples: int, times: Sequence[float] | None) -> list[Line2D]:
    """The legend of :func:`stick_figure`: what its lines, dots and shades mean."""
    handles = [
        Line2D(
            [], [], color=ROBOT_COLOUR, lw=2, marker="o", ms=3, label="links (dots: joints, feet)"
        ),
        Line2D(
            [],
            [],
            color=ROBOT_COLOUR,
            lw=1,
            marker="o",
            ms=6,
            mfc="C1",
            mec="C1",
            label="link centre of mass (area ~ mass)",
        ),
        Line2D([], [], color="C3", ls="none", marker="P", ms=8, label="robot centre of mass"),
    ]
    if ground:
        handles.append(Line2D([], [], color=FOOT_COLOUR, lw=1.5, label="ground z = 0"))
    if samples > 1:
        first, last = (
            ("first", "last")
            if times is None
            else (f"t = {times[0]:.2f} s", f"t = {times[-1]:.2f} s")
        )
        handles += [
            Line2D([], [], color=ROBOT_COLOUR, lw=2, alpha=0.25, label=f"faintest: {first}"),
            Line2D([], [], color=ROBOT_COLOUR, lw=2, label=f"darkest: {last}"),
        ]
    return handles


def _polyline(segments: Sequence[tuple[Array, Array]], h: int, z: int) -> Array:
    """Segments as one (3k x 2) polyline, NaN rows between them (one artist, not k)."""
    out = np.full((3 * len(segments), 2), np.nan)
    for i, (a, b) in enumerate(segments):
        out[3 * i] = a[h], a[z]
        out[3 * i + 1] = b[h], b[z]
    return out


@_styled
def com_projection(
    com: Array,
    foot_polygon: Array | None = None,
    fig: FigureBase | None = None,
    cop: Array | None = None,
) -> Figure:
    """Ground (x-y) projection [m] of a centre-of-mass path, with the stance foot's outline
    (k x 2 or k x 3 [m]; one point for a point foot) and the path of the centre of pressure
    (N x 2 or N x 3 [m], :mod:`ballistic.feasibility`) when given (Fig. 5.11). A path along
    one axis only (a planar model's constant lateral position, :func:`is_flat`) gets a note
    instead."""
    com = np.atleast_2d(np.asarray(com, float))
    target, root = _target(fig, (4.5, 4.5))
    ax = target.subplots()
    note = _com_note(com, foot_polygon)
    if note:
        _note(ax, note, size=9.0)
        return root
    if foot_polygon is not None:
        poly = np.atleast_2d(np.asarray(foot_polygon, float))[:, :2]
        if len(poly) >= 3:
            ax.fill(poly[:, 0], poly[:, 1], color=FOOT_COLOUR, alpha=0.25, label="stance foot")
        else:
            ax.plot(poly[:, 0], poly[:, 1], "^", color=FOOT_COLOUR, ms=8, label="stance foot")
    ax.plot(com[:, 0], com[:, 1], color="C3", label="centre of mass")
    ax.plot(com[0, 0], com[0, 1], "o", color="C3", ms=4, label="start")
    ax.plot(com[-1, 0], com[-1, 1], "x", color="C3", ms=6, label="end")
    title = "centre of mass, ground projection"
    if cop is not None:
        p = np.atleast_2d(np.asarray(cop, float))
        ax.plot(p[:, 0], p[:, 1], color="C0", ls="--", marker=".", ms=3, label="centre of pressure")
        title = "centre of mass (ground projection) and of pressure"
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="x [m]", ylabel="y [m]", title=title)
    ax.legend(loc="best")
    return root


def _com_note(com: Array, foot_polygon: Array | None) -> str:
    """What a centre-of-mass path along at most one ground axis does, or '' if it moves
    along both."""
    flat = [is_flat(com[:, i]) for i in (0, 1)]
    if not any(flat):
        return ""

    def span(a: Array, axis: str) -> str:
        lo, hi = float(np.min(a)), float(np.max(a))
        return f"{axis} = {lo:.4g} m" if is_flat(a) else f"{axis} from {lo:.4g} to {hi:.4g} m"

    text = "centre of mass on the ground: " + ", ".join(
        span(com[:, i], axis) + (" (constant)" if flat[i] else "") for i, axis in enumerate("xy")
    )
    if foot_polygon is not None:
        poly = np.atleast_2d(np.asarray(foot_polygon, float))
        text += "; stance foot " + ", ".join(span(poly[:, i], axis) for i, axis in enumerate("xy"))
    return text


# ---------------------------------------------------------------------- report
@_styled
def gait_report(
    gait: Gait, path: str | Path, stick_samples: int = 7, dpi: float | None = None
) -> Figure:
    """Write a summary figure of a gait (PNG, SVG or PDF by ``path``'s extension): stick
    figures (the sagittal plane, the frontal one, or both for a 3-D model), joint angles,
    energy drift, centre-of-mass projection and phase portraits; returns the figure.

    Angles are in degrees throughout. A panel whose data are flat (:func:`is_flat`: the
    energy drift of an exact replay, a stick figure in a plane the motion does not leave, a
    joint that does not move) is left out, and a footnote says what it would have shown.

    Args:
        gait: the gait; its stance model is rebuilt (:meth:`Gait.stance_model`).
        path: the file to write.
        stick_samples: configurations overlaid in the stick figures, ends included.
        dpi: resolution [dots/inch] (default :data:`STYLE`'s ``savefig.dpi``).
    """
    stance = gait.stance_model()
    picks = np.linspace(0, len(gait.t) - 1, stick_samples).round().astype(int)
    notes = []
    if stance.contact == "flat":
        planes: list[Plane] = ["sagittal", "frontal"]
    else:
        planes = ["frontal" if abs(stance.axis[0]) > abs(stance.axis[1]) else "sagittal"]
    shown = [plane for plane in planes if _moves_in(stance, gait.q[picks], plane)] or planes[:1]
    notes += [
        f"{plane} plane: no point moves along {_AXIS[PLANES[plane][0]]} (planar motion)"
        for plane in planes
        if plane not in shown
    ]
    H0 = float(gait.energy[0])
    drift = (gait.energy - H0) / max(abs(H0), 1.0)
    if is_flat(drift):
        notes.append(_drift_note(drift, H0))
    moving = [
        j
        for j in range(len(gait.joint_names))
        if not (is_flat(gait.q[:, j]) and is_flat(gait.v[:, j]))
    ]
    notes += [
        f"{name} does not move ({_value(gait.q[0, j], np.degrees(1.0))} deg)"
        for j, name in enumerate(gait.joint_names)
        if j not in moving
    ]
    sole = stance.sole_polygon()
    com_note = _com_note(gait.com, sole)
    if com_note:
        notes.append(com_note)
    # the robot (stick figures, centre of mass) on top; the joint angles beside it when it
    # is one panel, else below it with the energy drift; phase portraits at the bottom
    robot = len(shown) + (0 if com_note else 1)
    middle = robot > 1 or not is_flat(drift)
    phase_rows, _ = _grid(len(moving), 5)
    ratios = [4.8] + ([3.4] if middle else []) + ([2.3 * phase_rows] if moving else [])
    fig = Figure(figsize=(15.0, sum(ratios) + 0.3 * len(notes)), layout="constrained")
    fig.suptitle(
        f"{gait.name}: {gait.model}, {gait.stance_side} stance, T = {gait.T:.4g} s, "
        f"residual {np.degrees(gait.residual_norm):.2g} deg, energy drift "
        f"{gait.energy_drift():.2g}, FD torque {gait.max_torque():.2g} N m, replay within "
        f"{np.degrees(gait.replay_deviation_q):.1g} deg",
        fontsize=11,
    )
    rows = list(fig.subfigures(len(ratios), 1, squeeze=False, height_ratios=ratios).ravel())
    widths = [1.0] * robot + ([] if middle else [2.0])
    top = list(rows.pop(0).subfigures(1, len(widths), squeeze=False, width_ratios=widths).ravel())
    times = list(gait.t[picks])
    for plane in shown:
        title = f"{plane} plane, {stick_samples} samples"
        stick_figure(stance, gait.q[picks], plane, fig=top.pop(0), title=title, times=times)
    if not com_note:
        cop = None
        if stance.contact == "flat":
            from ballistic.feasibility import feasibility

            cop = feasibility(gait).samples["cop"]
        com_projection(gait.com, sole, fig=top.pop(0), cop=cop)
    series = top if not middle else [rows.pop(0)]
    if middle and not is_flat(drift):
        series = list(series[0].subfigures(1, 2, squeeze=False, width_ratios=[3, 2]).ravel())
        energy(gait.t, gait.energy, fig=series[1])
    joint_angles(gait.t, gait.q, gait.joint_names, fig=series[0])
    if moving:
        names = [gait.joint_names[j] for j in moving]
        phase_portrait(gait.q[:, moving], gait.v[:, moving], names, fig=rows.pop(0))
    if notes:
        fig.supxlabel("\n".join(f"not drawn: {note}" for note in notes), fontsize=8)
    save(fig, path, dpi)
    return fig


def _moves_in(body: MultiBody, q_samples: Array, plane: Plane) -> bool:
    """Whether some point of :func:`skeleton` moves along ``plane``'s horizontal axis."""
    h = PLANES[plane][0]
    tracks = []
    for q in q_samples:
        segments, masses = skeleton(body, q)
        tracks.append(
            [p[h] for segment in segments for p in segment] + [c[h] for _, c, _ in masses]
        )
    return not all(is_flat(column) for column in np.array(tracks).T)


#: file extensions :func:`save` writes, and the format each means
FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def save(fig: Figure, path: str | Path, dpi: float | None = None) -> Path:
    """Write ``fig`` in the format of ``path``'s extension (PNG, SVG or PDF; no extension:
    PNG is added).

    Raises:
        ParameterError: another extension, or a folder that does not exist.
    """
    p = Path(path)
    if not p.suffix:
        p = p.with_suffix(".png")
    fmt = FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ParameterError(f"cannot write a figure as {p.name}: use one of {', '.join(FORMATS)}")
    if not p.parent.is_dir():
        raise ParameterError(f"cannot write {p}: folder {p.parent} does not exist")
    try:
        with atomic(p) as tmp:  # an interrupted write leaves the old figure or none
            fig.savefig(tmp, format=fmt, dpi=dpi or STYLE["savefig.dpi"])
    except OSError as exc:
        raise OutputError(f"cannot write {p}: {exc.strerror or exc}") from None
    return p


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
