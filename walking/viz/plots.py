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
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import wraps
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, ParamSpec, TypeVar

import matplotlib as mpl
import numpy as np
import pinocchio as pin
from cycler import cycler
from matplotlib.figure import Figure, FigureBase

from rotto_dyn.errors import DimensionError, ParameterError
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
    cols = min(count, max_cols)
    return -(-count // cols), cols


# ---------------------------------------------------------------------- time series
@_styled
def joint_angles(t: Array, q: Array, names: Sequence[str], fig: FigureBase | None = None) -> Figure:
    """Joint angles [deg] against time [s], one line per joint."""
    q = np.atleast_2d(np.asarray(q, float))
    target, root = _target(fig, (6.0, 3.5))
    ax = target.subplots()
    for j, name in enumerate(names):
        ax.plot(t, np.degrees(q[:, j]), label=name)
    ax.set(xlabel="time t [s]", ylabel="joint angle q [deg]", title="joint angles")
    ax.legend(ncols=2 if len(names) > 6 else 1, loc="best")
    return root


@_styled
def energy(t: Array, H: Array, fig: FigureBase | None = None) -> Figure:
    """Relative energy drift ``(H - H0) / max(|H0|, 1 J)`` [-] against time [s]."""
    H = np.asarray(H, float)
    H0 = float(H[0])
    target, root = _target(fig, (6.0, 3.0))
    ax = target.subplots()
    ax.plot(t, (H - H0) / max(abs(H0), 1.0), color="C3")
    ax.set(
        xlabel="time t [s]",
        ylabel="(H - H0) / max(|H0|, 1 J) [-]",
        title=f"energy drift (H0 = {H0:.6g} J)",
    )
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    return root


@_styled
def phase_portrait(
    q: Array, v: Array, names: Sequence[str], fig: FigureBase | None = None, max_cols: int = 5
) -> Figure:
    """One panel per joint: velocity [rad/s] against angle [rad]; start o, end x."""
    q, v = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(v, float))
    rows, cols = _grid(len(names), max_cols)
    target, root = _target(fig, (2.6 * cols, 2.3 * rows))
    axes = np.atleast_1d(target.subplots(rows, cols, squeeze=False)).ravel()
    for j, (ax, name) in enumerate(zip(axes, names, strict=False)):
        ax.plot(q[:, j], v[:, j], color=f"C{j % 10}")
        ax.plot(q[0, j], v[0, j], "o", color=f"C{j % 10}", ms=4)
        ax.plot(q[-1, j], v[-1, j], "x", color=f"C{j % 10}", ms=5)
        ax.set(xlabel=f"{name} [rad]", ylabel=f"d/dt {name} [rad/s]")
        ax.xaxis.label.set_fontsize(7)
        ax.yaxis.label.set_fontsize(7)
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


def _unit_panels(
    ax_of: Callable[[str], Any],
    t: Array,
    y: Array,
    names: Sequence[str],
    units: Sequence[str],
    order: int,
) -> None:
    """Plot the columns of ``y`` (coordinates: order 0, rates: 1, generalised forces: 2)
    grouped by unit, each group on the axes ``ax_of(unit)``, converted to plot units."""
    for unit in UNITS:
        cols = [k for k, u in enumerate(units) if u == unit]
        if not cols:
            continue
        ax = ax_of(unit)
        plot_unit, rate_unit, force_unit, quantity, factor = UNITS[unit]
        scale = 1.0 if order == 2 else factor
        for k in cols:
            ax.plot(t, scale * y[:, k], color=f"C{k % 10}", label=names[k])
        label = {
            0: f"{quantity} [{plot_unit}]",
            1: f"{quantity} rate [{rate_unit}]",
            2: f"{'torque' if unit == 'rad' else 'force'} [{force_unit}]",
        }[order]
        ax.set(xlabel="time t [s]", ylabel=label)
        ax.legend(loc="best")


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
    present = [u for u in UNITS if u in units]
    rows = [f"q_{u}" for u in present] + [f"v_{u}" for u in present] + ["H"]
    rows += [f"tau_{u}" for u in present]
    target, root = _target(fig, (12.0, 1.1 + 1.75 * len(rows)))
    axes = target.subplot_mosaic([[row, "phase"] for row in rows], width_ratios=[1.6, 1.0])
    for key, order, y in (("q", 0, q), ("v", 1, v), ("tau", 2, tau)):
        panels = {u: axes[f"{key}_{u}"] for u in present}
        _unit_panels(panels.__getitem__, t, y, names, units, order)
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
    plot_unit, rate_unit, _, _, factor = UNITS[unit]
    x, xdot = factor * x, factor * xdot
    if groups is None:
        ax.plot(x, xdot, lw=0.8, color="C0")
    else:
        for k, level in enumerate(np.unique(groups)):
            sel = groups == level
            ax.plot(x[sel], xdot[sel], lw=0.6, color=f"C{k % 10}", label=group_format.format(level))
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
    (deg/s), lengths in m (m/s); ``q`` is in rad and m (rad/s and m/s), k x n."""
    data = _samples(t, q=q)
    y = _columns(data["q"], names, "q")
    units = _check_units(names, units)
    present = [u for u in UNITS if u in units]
    target, root = _target(fig, (6.0, 0.5 + 2.6 * len(present)))
    axes = np.atleast_1d(target.subplots(len(present), 1, sharex=True, squeeze=False)).ravel()
    by_unit = dict(zip(present, axes, strict=True))
    _unit_panels(by_unit.__getitem__, data["t"], y, names, units, int(rates))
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
    brackets, e.g. ``"step time T [s]"`` ([-] for a ratio); ``vlines``: (x, label, style)
    vertical lines, e.g. turning points."""
    for axis_label in (xlabel, ylabel):
        if not _UNIT.search(axis_label):
            raise ParameterError(f"axis label {axis_label!r} has no unit in brackets, e.g. [s]")
    target, root = _target(fig, (6.0, 3.6))
    ax = target.subplots()
    for k, line in enumerate(lines):
        x, y = np.asarray(line.x, float), np.asarray(line.y, float)
        if len(x) != len(y):
            raise DimensionError(f"curve {line.label!r}: {len(x)} x values, {len(y)} y values")
        ax.plot(x, y, line.style, color=line.color or f"C{k % 10}", label=line.label, ms=4)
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
) -> Figure:
    """Configurations ``q_samples`` of ``body`` overlaid, later ones more opaque.

    Links are drawn as segments between joint origins and to the foot frames (see
    :func:`skeleton`), each link's centre of mass as a dot sized by its mass, the whole
    robot's centre of mass as a cross, projected on the ``plane``: sagittal ``x-z`` or
    frontal ``y-z`` (world frame; for stance models the ground ``z = 0`` is drawn).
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
    if isinstance(body, StanceModel):
        ax.axhline(0.0, color=FOOT_COLOUR, lw=1.5)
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


def _polyline(segments: Sequence[tuple[Array, Array]], h: int, z: int) -> Array:
    """Segments as one (3k x 2) polyline, NaN rows between them (one artist, not k)."""
    out = np.full((3 * len(segments), 2), np.nan)
    for i, (a, b) in enumerate(segments):
        out[3 * i] = a[h], a[z]
        out[3 * i + 1] = b[h], b[z]
    return out


@_styled
def com_projection(
    com: Array, foot_polygon: Array | None = None, fig: FigureBase | None = None
) -> Figure:
    """Ground (x-y) projection [m] of a centre-of-mass path, with the stance foot's outline
    (k x 2 or k x 3 [m]; one point for a point foot) when given."""
    com = np.atleast_2d(np.asarray(com, float))
    target, root = _target(fig, (4.5, 4.5))
    ax = target.subplots()
    if foot_polygon is not None:
        poly = np.atleast_2d(np.asarray(foot_polygon, float))[:, :2]
        if len(poly) >= 3:
            ax.fill(poly[:, 0], poly[:, 1], color=FOOT_COLOUR, alpha=0.25, label="stance foot")
        else:
            ax.plot(poly[:, 0], poly[:, 1], "^", color=FOOT_COLOUR, ms=8, label="stance foot")
    ax.plot(com[:, 0], com[:, 1], color="C3", label="centre of mass")
    ax.plot(com[0, 0], com[0, 1], "o", color="C3", ms=4, label="start")
    ax.plot(com[-1, 0], com[-1, 1], "x", color="C3", ms=6, label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="centre of mass, ground projection")
    ax.legend(loc="best")
    return root


# ---------------------------------------------------------------------- report
@_styled
def gait_report(
    gait: Gait, path: str | Path, stick_samples: int = 7, dpi: float | None = None
) -> Figure:
    """Write a summary figure of a gait (PNG, SVG or PDF by ``path``'s extension): joint
    angles, energy drift, centre-of-mass projection, stick figures (the sagittal plane, the
    frontal one, or both for a 3-D model) and phase portraits; returns the figure.

    Args:
        gait: the gait; its stance model is rebuilt (:meth:`Gait.stance_model`).
        path: the file to write.
        stick_samples: configurations overlaid in the stick figures, ends included.
        dpi: resolution [dots/inch] (default :data:`STYLE`'s ``savefig.dpi``).
    """
    stance = gait.stance_model()
    n = len(gait.joint_names)
    phase_rows, _ = _grid(n, 5)
    fig = Figure(figsize=(15.0, 8.0 + 2.3 * phase_rows), layout="constrained")
    fig.suptitle(
        f"{gait.name}: {gait.model}, {gait.stance_side} stance, T = {gait.T:.4g} s, "
        f"residual {gait.residual_norm:.2g} rad, energy drift {gait.energy_drift():.2g}, "
        f"max torque {gait.max_torque():.2g} N m",
        fontsize=11,
    )
    if stance.contact == "flat":
        planes: list[Plane] = ["sagittal", "frontal"]
    else:
        planes = ["frontal" if abs(stance.axis[0]) > abs(stance.axis[1]) else "sagittal"]
    ratios = [4.6, 3.2, 2.3 * phase_rows]
    top, middle, bottom = fig.subfigures(3, 1, squeeze=False, height_ratios=ratios).ravel()
    panels = top.subfigures(1, len(planes) + 1, squeeze=False, width_ratios=[1] * len(planes) + [2])
    picks = np.linspace(0, len(gait.t) - 1, stick_samples).round().astype(int)
    times = ", ".join(f"{gait.t[i]:.2f}" for i in picks)
    for sub, plane in zip(panels.ravel(), planes, strict=False):
        title = f"{plane} plane at t = {times} s\n(later = darker)"
        stick_figure(stance, gait.q[picks], plane, fig=sub, title=title)
    joint_angles(gait.t, gait.q, gait.joint_names, fig=panels.ravel()[-1])
    left, right = middle.subfigures(1, 2, squeeze=False).ravel()
    energy(gait.t, gait.energy, fig=left)
    com_projection(gait.com, stance.sole_polygon(), fig=right)
    phase_portrait(gait.q, gait.v, gait.joint_names, fig=bottom)
    save(fig, path, dpi)
    return fig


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
    fig.savefig(p, format=fmt, dpi=dpi or STYLE["savefig.dpi"])
    return p
