"""Figures of motions: joint angles, phase portraits, stick figures, centre of mass, energy.

Every function builds on :class:`matplotlib.figure.Figure` directly, never on ``pyplot``:
no window and no global figure registry, so it runs under any backend (Agg included) and
figures are freed with their last reference. Each returns its figure; pass ``fig`` (a
figure or a sub-figure) to draw into an existing layout, as :func:`gait_report` does.
All functions share one style (:data:`STYLE`) and label every axis with its unit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import wraps
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, ParamSpec, TypeVar

import matplotlib as mpl
import numpy as np
import pinocchio as pin
from cycler import cycler
from matplotlib.figure import Figure, FigureBase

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


def foot_polygon(stance: StanceModel) -> Array:
    """Outline (k x 3) [m] of the stance foot on the ground, in the stance world frame: the
    sole box of a flat foot (from the URDF's box visual of the foot link), the single
    point of a point foot."""
    urdf = stance.floating.urdf
    link: str | None = stance.foot
    parent_of = {j.child: j for j in urdf.robot.joints}
    while link is not None:
        for visual in urdf.link_map[link].visuals:
            if visual.geometry.box is not None:
                sx, sy, _ = np.asarray(visual.geometry.box.size, float) / 2
                corners = np.array([[sx, sy, 0], [-sx, sy, 0], [-sx, -sy, 0], [sx, -sy, 0]])
                origin = np.eye(4) if visual.origin is None else np.asarray(visual.origin)
                box = origin[:3, :3] @ corners.T + origin[:3, 3:4]
                place = stance.frame_placement(stance.neutral(), link)
                world = place.rotation @ box + place.translation[:, None]
                world[2] = 0.0
                return np.asarray(world.T)
        joint = parent_of.get(link)
        link = joint.parent if joint is not None and joint.type == "fixed" else None
    return np.zeros((1, 3))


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
    """Write a PNG summary of a gait: joint angles, energy drift, centre-of-mass
    projection, stick figures (the sagittal plane, the frontal one, or both for a 3-D
    model) and phase portraits; returns the figure.

    Args:
        gait: the gait; its stance model is rebuilt (:meth:`Gait.stance_model`).
        path: the PNG file to write.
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
    com_projection(gait.com, foot_polygon(stance), fig=right)
    phase_portrait(gait.q, gait.v, gait.joint_names, fig=bottom)
    fig.savefig(path, dpi=dpi or STYLE["savefig.dpi"])
    return fig
