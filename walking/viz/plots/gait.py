"""The gait figures: joint angles, energy drift and phase portraits of a motion against
time, and :func:`gait_report`, the summary figure of a ballistic gait that composes them
with the robot figures of :mod:`walking.viz.plots.robot`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure, FigureBase, SubFigure

from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel
from walking.viz.plots.robot import (
    _AXIS,
    PLANES,
    Plane,
    _com_note,
    com_projection,
    skeleton,
    stick_figure,
)
from walking.viz.plots.style import (
    FLAT_RANGE,
    _check_units,
    _deg,
    _grid,
    _legend,
    _note,
    _styled,
    _target,
    _value,
    is_flat,
    save,
    series_style,
)

if TYPE_CHECKING:
    from ballistic.gait import Gait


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
    plan = _plan_report(gait, stick_samples)
    fig, rows = _report_rows(gait, plan)
    top = _draw_robot(gait, plan, rows.pop(0))
    _draw_series(gait, plan, top if not plan.middle else [rows.pop(0)])
    if plan.moving:
        names = [gait.joint_names[j] for j in plan.moving]
        phase_portrait(gait.q[:, plan.moving], gait.v[:, plan.moving], names, fig=rows.pop(0))
    if plan.notes:
        fig.supxlabel("\n".join(f"not drawn: {note}" for note in plan.notes), fontsize=8)
    save(fig, path, dpi)
    return fig


@dataclass(frozen=True)
class _ReportPlan:
    """What :func:`gait_report` draws of a gait, and what it leaves out."""

    stance: StanceModel
    picks: Array
    """the samples of the stick figures (indices of the gait's samples)"""
    shown: list[Plane]
    """the planes of the stick figures"""
    drift_flat: bool
    """whether the energy drift is numerical noise (no panel)"""
    moving: list[int]
    """the joints that move (a phase portrait each)"""
    sole: Array
    com_note: str
    """what the centre of mass does when it has no panel, or ''"""
    notes: list[str]
    """what is not drawn, one line each"""

    @property
    def robot(self) -> int:
        """Panels of the robot: the stick figures and the centre of mass's projection."""
        return len(self.shown) + (0 if self.com_note else 1)

    @property
    def middle(self) -> bool:
        """Whether the time series get a row of their own (else they sit beside the robot)."""
        return self.robot > 1 or not self.drift_flat


def _plan_report(gait: Gait, stick_samples: int) -> _ReportPlan:
    """The panels of :func:`gait_report` whose data are not flat, and notes on the others."""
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
    return _ReportPlan(stance, picks, shown, is_flat(drift), moving, sole, com_note, notes)


def _report_rows(gait: Gait, plan: _ReportPlan) -> tuple[Figure, list[SubFigure]]:
    """The titled figure of :func:`gait_report` and its rows: the robot (stick figures,
    centre of mass) on top; the joint angles beside it when it is one panel, else below it
    with the energy drift; phase portraits at the bottom."""
    phase_rows, _ = _grid(len(plan.moving), 5)
    ratios = [4.8] + ([3.4] if plan.middle else []) + ([2.3 * phase_rows] if plan.moving else [])
    fig = Figure(figsize=(15.0, sum(ratios) + 0.3 * len(plan.notes)), layout="constrained")
    fig.suptitle(
        f"{gait.name}: {gait.model}, {gait.stance_side} stance, T = {gait.T:.4g} s, "
        f"residual {np.degrees(gait.residual_norm):.2g} deg, energy drift "
        f"{gait.energy_drift():.2g}, FD torque {gait.max_torque():.2g} N m, replay within "
        f"{np.degrees(gait.replay_deviation_q):.1g} deg",
        fontsize=11,
    )
    return fig, list(fig.subfigures(len(ratios), 1, squeeze=False, height_ratios=ratios).ravel())


def _draw_robot(gait: Gait, plan: _ReportPlan, row: SubFigure) -> list[SubFigure]:
    """The stick figures and the centre of mass's projection of :func:`gait_report` in
    ``row``; returns the room left beside them (for the time series, or none)."""
    widths = [1.0] * plan.robot + ([] if plan.middle else [2.0])
    top = list(row.subfigures(1, len(widths), squeeze=False, width_ratios=widths).ravel())
    q, times = gait.q[plan.picks], list(gait.t[plan.picks])
    for plane in plan.shown:
        title = f"{plane} plane, {len(plan.picks)} samples"
        stick_figure(plan.stance, q, plane, fig=top.pop(0), title=title, times=times)
    if not plan.com_note:
        cop = None
        if plan.stance.contact == "flat":
            from ballistic.feasibility import feasibility

            cop = feasibility(gait).samples["cop"]
        com_projection(gait.com, plan.sole, fig=top.pop(0), cop=cop)
    return top


def _draw_series(gait: Gait, plan: _ReportPlan, series: list[SubFigure]) -> None:
    """The joint angles of :func:`gait_report`, and the energy drift beside them in a row
    of their own when it is not flat."""
    if plan.middle and not plan.drift_flat:
        series = list(series[0].subfigures(1, 2, squeeze=False, width_ratios=[3, 2]).ravel())
        energy(gait.t, gait.energy, fig=series[1])
    joint_angles(gait.t, gait.q, gait.joint_names, fig=series[0])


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
