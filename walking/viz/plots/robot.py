"""The robot figures: the robot as world-frame segments (:func:`skeleton`), its
configurations overlaid as stick figures in the sagittal or frontal plane, and the ground
projection of its centre of mass with the stance foot and the centre of pressure."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure, FigureBase
from matplotlib.lines import Line2D

from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel
from walking.viz.plots.style import FOOT_COLOUR, ROBOT_COLOUR, _note, _styled, _target, is_flat

Plane = Literal["sagittal", "frontal"]
#: plane -> the world axes (horizontal, vertical) it shows
PLANES: dict[str, tuple[int, int]] = {"sagittal": (0, 2), "frontal": (1, 2)}
_AXIS = "xyz"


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
        _fit_view(ax, np.array(points)[:, [h, z]])
    ax.set_aspect("equal", adjustable="box")
    ax.set(
        xlabel=f"{_AXIS[h]} [m]",
        ylabel=f"{_AXIS[z]} [m]",
        title=title or f"{body.name}, {plane} plane",
    )
    return root


def _fit_view(ax: Any, pts: Array) -> None:
    """Limits of ``ax`` around the points ``pts`` (k x 2) [m], with a margin.

    An upright robot seen from the side is nearly a line: the view stays at least 0.6 times
    as wide as it is tall so that the figure stays readable.
    """
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    half = (hi - lo) / 2
    half = np.maximum(half, 0.3 * half.max()) + 0.08 * half.max() + 1e-3
    mid = (lo + hi) / 2
    ax.set(xlim=(mid[0] - half[0], mid[0] + half[0]), ylim=(mid[1] - half[1], mid[1] + half[1]))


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
