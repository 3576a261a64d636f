"""The figure of a 3-D walk of ROTTO, as the thesis plots its robot (Figs. 5.23-5.27): total
energy with its set point and per-step mean, the frontal phase portrait, the forward
velocity, the sagittal inter-leg angle and the vertical reactions of both feet; and the
footprints with the paths of the centre of mass and of the centre of pressure (ZMP) seen
from above."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from walking.viz.plots.style import _styled, save


@_styled
def walk3d_figure(run: Any, path: str | Path, title: str = "") -> Path:
    """Write the figure of ``run`` (:class:`walking.walkers.spatial.measures.WalkRun`) to
    ``path``."""
    log = run.log
    t = log.t
    body = log.bodies[log.mode[0]] if log.mode else None
    fig = Figure(figsize=(12, 11), layout="constrained")
    ax = fig.subplots(3, 2)
    a = ax[0, 0]
    Hs = run.setpoint
    a.plot(t, [Hs(ti) for ti in t], "r", label="set point")
    a.plot(t, run.H, "b", lw=0.8, label="current")
    ends = [s.t for s in run.steps]
    if len(ends) > 1:
        means = [
            float(np.mean(run.H[(t >= u) & (t < w)]))
            for u, w in zip(ends[:-1], ends[1:], strict=True)
        ]
        a.step(ends[1:], means, "k", where="pre", label="mean over a step")
    a.set(xlabel="t [s]", ylabel="H [J]", title="energy (Fig. 5.23)")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(np.degrees(log.q[:, 5]), np.degrees(log.v[:, 5]), lw=0.6)
    a.set(
        xlabel="frontal angle phi [deg]",
        ylabel="phi' [deg/s]",
        title="frontal phase portrait (Fig. 5.24)",
    )
    a = ax[1, 0]
    keep = np.r_[True, np.diff(t) > 0]  # an event's instant is logged twice
    if keep.sum() > 1:
        a.plot(t[keep], np.gradient(run.com[keep, 0], t[keep]), lw=0.6, label="centre of mass")
    a.axhline(run.speed(t[-1] / 2) if len(t) else 0.0, color="k", ls="--", label="mean, 2nd half")
    a.set(xlabel="t [s]", ylabel="v_x [m/s]", title="forward velocity (Fig. 5.25)")
    a.legend(fontsize=8)
    a = ax[1, 1]
    if body is not None:
        hl, hr = body.idx_q("left_hip_pitch"), body.idx_q("right_hip_pitch")
        a.plot(t, np.degrees(log.q[:, hl] - log.q[:, hr]), lw=0.8)
    a.set(
        xlabel="t [s]",
        ylabel="left minus right hip pitch [deg]",
        title="sagittal inter-leg angle (Fig. 5.26)",
    )
    a = ax[2, 0]
    a.plot(t, run.normal[:, 0], label="left")
    a.plot(t, run.normal[:, 1], label="right")
    a.set(xlabel="t [s]", ylabel="F_z [N]", title="vertical reactions (Fig. 5.27)")
    a.legend(fontsize=8)
    a = ax[2, 1]
    for s in run.steps:
        a.plot(s.x, 0.115 if s.side == "left" else -0.115, "s", color="0.6", ms=6)
    a.plot(run.com[:, 0], run.com[:, 1], "b", lw=0.8, label="centre of mass")
    a.plot(run.cop[:, 0], run.cop[:, 1], "g", lw=0.4, alpha=0.7, label="centre of pressure")
    a.set(xlabel="x [m]", ylabel="y [m]", title="footprints (support feet), CoM and ZMP")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(fontsize=8)
    fig.suptitle(title)
    return save(fig, path)
