"""``rotto gait show``: a gait file's gaits, their feasibility and figures."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rotto_dyn.errors import RottoError
from rotto_dyn.files import check_input
from walking.cli.options import (
    EXIT_OK,
    add_force,
    add_json,
    figure_file,
    output,
)

if TYPE_CHECKING:
    from ballistic.feasibility import FeasibilityReport
    from ballistic.gait import Gait


def cmd_gait_show(args: argparse.Namespace) -> int:
    from ballistic.feasibility import feasibility
    from ballistic.gait import Gait, list_gaits

    check_input(args.file)
    found = list_gaits(args.file)
    if not found:
        raise RottoError(
            f"no gaits in {args.file}"
            + (" (it is a simulation log: rotto log show)" if _is_log(args.file) else "")
        )
    if args.group and args.group not in found:
        raise RottoError(f"{args.file} has no gait {args.group!r}; its gaits are {found}")
    groups = [args.group] if args.group else found
    output(args, args.plot, "figure", inputs=[args.file])
    rows: list[dict[str, Any]] = []
    summaries: list[str] = []
    for group in groups:
        g = Gait.load(args.file, group)
        report = feasibility(g)
        rows.append(_gait_row(group, g, report))
        summaries.append(report.summary())
        if args.plot:
            from walking.viz.plots import gait_report

            path = Path(args.plot)
            if len(groups) > 1:
                path = path.with_name(f"{path.stem}_{group}{path.suffix}")
            gait_report(g, path)
            rows[-1]["plot"] = str(path)
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        for r, summary in zip(rows, summaries, strict=True):
            print(_gait_line(r))
            print(summary)
    return EXIT_OK


def _gait_row(group: str, g: Gait, report: FeasibilityReport) -> dict[str, Any]:
    """A gait in ``rotto gait show --json``."""
    return {
        "group": group,
        "model": g.model,
        "stance_side": g.stance_side,
        "T_s": g.T,
        "joints": list(g.joint_names),
        "converged": g.converged,
        "residual_norm": g.residual_norm,
        "energy_J": float(g.energy[0]),
        "energy_drift": g.energy_drift(),
        "required_torque_Nm": g.max_torque(),
        "fd_step_s": g.fd_step,
        "replay_deviation_rad": g.replay_deviation_q,
        "replay_deviation_rad_s": g.replay_deviation_v,
        "max_swing_foot_height_m": float(np.max(g.swing_foot[:, 2])),
        "solver": g.solver,
        "parameters_hash": g.parameters_hash,
        "package_version": g.package_version,
        "feasibility": report.as_dict(),
    }


def _gait_line(r: dict[str, Any]) -> str:
    """A gait's row of ``rotto gait show`` (:func:`_gait_row`) for a reader."""
    return (
        f"[{r['group']}] {r['model']} {r['stance_side']} stance, T = {r['T_s']} s, "
        f"{len(r['joints'])} DOF, residual {r['residual_norm']:.1e} rad, "
        f"H = {r['energy_J']:.4f} J (drift {r['energy_drift']:.1e}), "
        f"torque the samples need {r['required_torque_Nm']:.1e} N m (RNEA on "
        f"finite differences, h = {1e3 * r['fd_step_s']:.2g} ms), independent replay "
        f"within {r['replay_deviation_rad']:.1e} rad, swing foot up to "
        f"{r['max_swing_foot_height_m']:.3f} m" + (f"; plot {r['plot']}" if "plot" in r else "")
    )


def _is_log(path: str) -> bool:
    from rotto_dyn.logfile import is_log_file

    return is_log_file(path)


def _add_gait(sub: argparse._SubParsersAction) -> None:
    """``rotto gait show``."""
    g = sub.add_parser("gait", help="gait files: show", description="Inspect gait files.")
    gsub = g.add_subparsers(dest="gait_command", required=True, metavar="COMMAND")
    gs = gsub.add_parser(
        "show",
        help="summary and plots of a gait file",
        description="Print each gait of a gait file: model, stance, step time, residual, "
        "energy and its drift, the swing foot's height. Exit 3 if the file holds no gait.",
    )
    gs.add_argument("file", metavar="FILE", help="gait file (.h5)")
    gs.add_argument("--group", help="gait group (default: all in the file)")
    gs.add_argument(
        "--plot",
        type=figure_file,
        metavar="FILE",
        help="figure (.png, .svg or .pdf): joint angles, stick figures, CoM, phase plots",
    )
    add_json(gs)
    add_force(gs)
    gs.set_defaults(func=cmd_gait_show)


def add_commands(sub: argparse._SubParsersAction) -> None:
    _add_gait(sub)
