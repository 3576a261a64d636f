"""Figures of a sagittal walk (:class:`walking.walkers.sagittal.walk.WalkResult`): energy against
its
set point, step time and speed step by step, the support leg's phase portrait over the
steady steps, the joint torques, and the walk itself as stick figures over the ground with
the footprints and the centre of mass's path."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from rotto_dyn.multibody import Array
from walking.viz.plots.style import FOOT_COLOUR, ROBOT_COLOUR, _styled, save

JOINTS = ("stance knee", "stance hip", "swing hip", "swing knee")
#: the stick figures show the walk's last this many seconds [s]
STICK_SECONDS = 4.0


def _points(result: Any, walker: Any, i: int) -> Array:
    """Stick-figure points (x, z) in the world at sample ``i``: stance foot, knee, hip,
    torso top, and the swing knee and foot."""
    st = walker.stance
    import pinocchio as pin

    pin.framesForwardKinematics(st.model, st.data, result.log.q[i])
    names = [
        st.foot,
        "left_knee_pitch",
        walker.robot.root_link,
        None,
        walker.robot.root_link,
        "right_knee_pitch",
        st.swing_foot,
    ]
    pts = []
    for n in names:
        if n is None:
            R = st.data.oMf[st.frame_id(walker.robot.root_link)]
            top = R.translation + R.rotation @ np.array([0.0, 0.0, walker.torso_length])
            pts.append(top)
            continue
        pts.append(st.data.oMf[st.frame_id(n)].translation.copy())
    p = np.array(pts)[:, [0, 2]]
    p[:, 0] += result.foot_x[i]
    return p


def _band(ax: Any, t: Array, lo: Array, hi: Array, label: str) -> None:
    """A curve's envelope: the band between its least and largest values per bin, edged."""
    (edge,) = ax.plot(t, hi, lw=0.4, label=label)
    ax.plot(t, lo, lw=0.4, color=edge.get_color())
    ax.fill_between(t, lo, hi, color=edge.get_color(), alpha=0.35, lw=0)


@_styled
def walk_figure(result: Any, walker: Any, path: str | Path, title: str = "") -> Path:
    """The walk's figure (module docstring), written to ``path``."""
    fig = Figure(figsize=(11, 8.5), layout="constrained")
    axs = fig.subplots(3, 2)
    # the whole walk's time series: every sample of the log, or of a walk measured as it
    # went (only its end kept) the overview's envelope, bin by bin (a curve through every
    # sample of a long walk would only fill that band, at a cost in memory by the sample)
    view = getattr(result, "overview", None)
    _energy_panel(axs[0, 0], result, view)
    _steps_panel(axs[0, 1], result)
    _phase_panel(axs[1, 0], result)
    _torque_panel(axs[1, 1], result, view)
    gs = axs[2, 0].get_gridspec()
    for a in axs[2]:
        a.remove()
    _stick_panel(fig.add_subplot(gs[2, :]), result, walker)
    fig.suptitle(title or "five-mass sagittal walk")
    return save(fig, path)


def _energy_panel(ax: Any, result: Any, view: Any) -> None:
    """Energy against its set point over the whole walk, the mean over each step and the
    touchdowns."""
    label = "H (energy above standing still)"
    if view is None:
        ax.plot(result.log.t, result.H, lw=0.6, label=label)
        ax.plot(result.log.t, result.Hs, "--", label="set point H_s")
    else:
        _band(ax, view.t, view.H_min, view.H_max, label=label)
        ax.plot(view.t, view.Hs, "--", label="set point H_s")
    means = np.asarray(result.metrics.get("step_mean_energy_J", []), float)
    if means.size:
        ax.plot(result.step_times[1 : means.size + 1], means, "o", ms=3, label="mean over a step")
    # one artist for all the touchdowns (a line each would cost memory by the step)
    ax.vlines(
        result.step_times,
        0,
        1,
        transform=ax.get_xaxis_transform(),
        colors="0.85",
        lw=0.5,
        zorder=0,
    )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("energy [J]")
    ax.set_title("energy and its set point (grey: touchdowns)")
    ax.legend()


def _steps_panel(ax: Any, result: Any) -> None:
    """Step time, speed and step length at each touchdown."""
    if result.step_times.size > 1:
        T = np.diff(result.step_times)
        L = result.step_lengths[1:]
        ax.plot(result.step_times[1:], T, "o-", ms=3, label="step time [s]")
        ax.plot(result.step_times[1:], L / T, "s-", ms=3, label="speed [m/s]")
        ax.plot(result.step_times[1:], L, "^-", ms=3, label="step length [m]")
        ax.legend()
    ax.set_xlabel("t [s] (at each touchdown)")
    ax.set_title("steps")


def _phase_panel(ax: Any, result: Any) -> None:
    """The support leg's phase portrait over the steady steps (the whole walk if none)."""
    t = result.log.t
    steady = result.metrics.get("steady")
    t0 = steady["from_s"] if steady else t[0]
    late = t >= t0
    x, y = np.degrees(result.phi1[late]), np.degrees(result.omega1[late])
    jumps = np.flatnonzero(np.abs(np.diff(x)) > 5.0) + 1  # the support swaps
    ax.plot(np.insert(x, jumps, np.nan), np.insert(y, jumps, np.nan), lw=0.8)
    ax.set_xlabel("support-leg angle phi1 [deg]")
    ax.set_ylabel("omega1 [deg/s]")
    ax.set_title(f"phase portrait from t = {t0:.1f} s")


def _torque_panel(ax: Any, result: Any, view: Any) -> None:
    """The joint torques over the whole walk (:data:`JOINTS`)."""
    for j, name in enumerate(JOINTS):
        if view is None:
            ax.plot(result.log.t, result.log.tau[:, j + 1], lw=0.8, label=name)
        else:
            _band(ax, view.t, view.tau_min[:, j + 1], view.tau_max[:, j + 1], label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [N m]")
    ax.set_title("joint torques (the loops' commands)")
    ax.legend(ncol=2)


def _stick_panel(ax: Any, result: Any, walker: Any) -> None:
    """The walk's last :data:`STICK_SECONDS` as stick figures every 0.1 s over the ground,
    with the footprints and the centre of mass's path."""
    log = result.log
    t = log.t
    every = max(1, int(round(0.1 / max(float(np.median(np.diff(t))), 1e-6))))
    shown = np.flatnonzero(t >= t[-1] - STICK_SECONDS)
    for i in range(int(shown[0]) if shown.size else 0, t.size, every):
        p = _points(result, walker, i)
        ax.plot(p[:4, 0], p[:4, 1], color=ROBOT_COLOUR, lw=0.6, alpha=0.5)
        ax.plot(p[4:, 0], p[4:, 1], color=ROBOT_COLOUR, lw=0.6, alpha=0.3)
    com = np.array(
        [
            walker.stance.com(q)[[0, 2]] + [fx, 0.0]
            for q, fx in zip(log.q, result.foot_x, strict=True)
        ]
    )
    keep = t >= t[-1] - STICK_SECONDS
    ax.plot(com[keep, 0], com[keep, 1], color="tab:red", lw=1.0, label="centre of mass")
    feet = np.unique(np.round(result.foot_x[keep], 9))
    ax.plot(feet, np.zeros_like(feet), "^", color=FOOT_COLOUR, ms=5, label="footprints")
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"the walk's last {STICK_SECONDS:g} s, every 0.1 s")
    ax.legend(loc="upper right")


def family_figure(rows: list[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """The gait family against the energy set point: step time and speed, and the largest
    Floquet multiplier's modulus with the unit circle (open marks: not stable)."""
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    ok = [r for r in rows if r.get("converged")]
    hs = np.array([r["setpoint_J"] for r in ok])
    if ok:
        a1.plot(hs, [r["period_s"] for r in ok], "o-", label="step time [s]")
        a1.plot(hs, [r["speed_m_s"] for r in ok], "s-", label="speed [m/s]")
        rho = np.array([r["spectral_radius"] for r in ok])
        stable = rho < 1.0
        a2.plot(hs, rho, "-", color="0.5")
        a2.plot(hs[stable], rho[stable], "o", color="tab:blue", label="stable")
        if (~stable).any():
            a2.plot(hs[~stable], rho[~stable], "o", mfc="none", color="tab:red", label="unstable")
    for r in rows:
        if not r.get("converged"):
            a2.axvline(r["setpoint_J"], color="tab:red", ls=":", label="no gait found")
    a1.set_xlabel("energy set point H_s [J]")
    a1.set_title("step time and speed along the family")
    a1.legend()
    a2.axhline(1.0, color="k", lw=0.8)
    a2.set_xlabel("energy set point H_s [J]")
    a2.set_ylabel("largest |multiplier| [-]")
    a2.set_title("the stride map's largest Floquet multiplier")
    a2.legend()
    if title:
        fig.suptitle(title)
    return save(_styled_figure(fig), path)


def _styled_figure(fig: Figure) -> Figure:
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
    return fig
