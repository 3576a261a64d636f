"""``rotto library build|info``: gait libraries (:mod:`ballistic.library`)."""

from __future__ import annotations

import argparse
import json
import math
import shlex
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from walking.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    add_force,
    add_json,
    add_output,
    add_spec_options,
    figure_file,
    number,
    output,
    output_gait,
    robot_from_args,
)

if TYPE_CHECKING:
    from ballistic.library import LibraryInfo


def cmd_build(args: argparse.Namespace) -> int:
    from ballistic.library import (
        BuildSettings,
        RunSettings,
        build,
        check_scheduler,
        family_of,
        parse_grid,
    )

    output(args, args.output, "rotto.library", adds_to=True)  # a build completes a library
    fam = family_of(robot_from_args(args), args.stage)
    axes = parse_grid(args.grid, fam.parameters)
    total = math.prod(a.size for a in axes)
    if args.scheduler:  # refused before the build's first line, as a bad grid is
        check_scheduler(args.scheduler)
    if not args.json:
        print(
            f"library of {fam.name}: {total} grid points ("
            + " x ".join(f"{a.name} {a.size}" for a in axes)
            + f") into {args.output}, "
            + (
                f"scheduler {args.scheduler}" if args.scheduler else f"{args.workers} local workers"
            ),
            flush=True,
        )
    try:
        report = build(
            fam.ref,
            axes,
            args.output,
            BuildSettings(timeout_s=args.timeout, feasible=args.feasible),
            RunSettings(
                workers=args.workers,
                scheduler=args.scheduler,
                checkpoint_s=args.checkpoint,
                progress=not args.json and not args.quiet,
            ),
        )
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: one line, the count and the resume
        return _interrupted(args, exc)
    summary = {
        "library": str(report.path),
        "grid_points": report.total,
        "already_stored": report.already,
        "computed": report.computed,
        "converged_now": report.converged,
        "failed_now": report.failed,
        "statuses": report.statuses,
        "wall_s": report.wall_s,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"{report.total} points: computed {report.computed} new ({report.converged} "
            f"converged, {report.failed} failed), reused {report.already} stored, in "
            f"{report.wall_s:.1f} s; the library now holds "
            + ", ".join(f"{n} {s}" for s, n in sorted(report.statuses.items()))
        )
    return EXIT_OK if report.statuses.get("missing", 0) == 0 else EXIT_FAILED


def _interrupted(args: argparse.Namespace, exc: KeyboardInterrupt) -> int:
    """A build stopped by Ctrl-C or SIGTERM: one line on stderr with what is stored and the
    command that resumes it; returns the exit code, 128 + the signal."""
    from ballistic.library import BuildInterrupted
    from walking.cli.options import Terminated  # (rotto's main raises it for SIGTERM)

    stop = exc.interrupt if isinstance(exc, BuildInterrupted) else exc
    signum = signal.SIGTERM if isinstance(stop, Terminated) else signal.SIGINT
    stored = ""
    if isinstance(exc, BuildInterrupted):  # (else: interrupted again in its clean-up)
        r = exc.report
        stored = (
            f": {r.stored} of {r.total} grid points stored in {r.path} (computed "
            f"{r.computed} new, reused {r.already})"
        )
    print(
        f"rotto: interrupted ({signum.name}){stored}; resume with: {_resume_command(args)}",
        file=sys.stderr,
    )
    return 128 + int(signum)


def _resume_command(args: argparse.Namespace) -> str:
    """The command that completes this build: the same robot, grid, output and solver
    settings (they are part of each stored gait's key), and the same run options."""
    cmd = ["rotto", "library", "build", args.model, "--grid", args.grid, "-o", args.output]
    for side_frame in args.foot or ():
        cmd += ["--foot", side_frame]
    for folder in args.package_dir or ():
        cmd += ["--package-dir", folder]
    if args.stage is not None:
        cmd += ["--stage", args.stage]
    if args.feasible:
        cmd += ["--feasible"]
    if args.scheduler:
        cmd += ["--scheduler", args.scheduler]
    elif args.workers != DEFAULT_WORKERS:
        cmd += ["--workers", f"{args.workers}"]
    for flag, default, _ in BUILD_SECONDS:
        value = getattr(args, flag[2:])
        if value != default:
            cmd += [flag, repr(value)]
    cmd += [flag for flag in ("--quiet", "--json") if getattr(args, flag[2:])]
    return shlex.join(cmd)


#: local Dask workers of a build by default
DEFAULT_WORKERS = 2
#: a build's options in seconds: flag, default, what it is
BUILD_SECONDS = (
    ("--timeout", 120.0, "wall-clock budget of one point's solve"),
    ("--checkpoint", 30.0, "merge the committed points into the library file this often"),
)


def _coverage(rows: list[dict[str, Any]], x: str, y: str) -> tuple[list[float], list[float], Any]:
    xs = sorted({float(r[x]) for r in rows})
    ys = sorted({float(r[y]) for r in rows})
    grid = np.full((len(ys), len(xs)), None, dtype=object)
    for r in rows:
        grid[ys.index(float(r[y])), xs.index(float(r[x]))] = r
    return xs, ys, grid


_MARK = {
    "converged": "o",
    "not converged": "x",
    "fold": "F",
    "blow-up": "B",
    "unstable": "u",
    "error": "E",
}


def cmd_info(args: argparse.Namespace) -> int:
    output(args, args.plot, "figure", inputs=[args.file])
    from ballistic.library import verify_library

    info = verify_library(args.file)
    rows = info.rows
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    feasible = sum(1 for r in rows if r.get("feasible") == 1)
    varying = [p for p in info.parameters if len({r[p] for r in rows}) > 1]
    if args.plot and len(varying) < 2:
        from rotto_dyn.errors import RottoError

        raise RottoError(
            f"a map needs two grid axes that vary; this library varies {varying or 'none'}"
        )
    if args.json:
        summary = {
            "family": info.family,
            "model": info.model,
            "parameters_hash": info.parameters_hash,
            "settings": info.settings,
            "package_version": info.package_version,
            "points": len(rows),
            "statuses": counts,
            "feasible": feasible,
            "failed_checks": info.failed_checks,
            "index": rows,
        }
        print(json.dumps(summary, indent=2, default=float))
    else:
        print(
            f"{args.file}: library of {info.family} (model {info.model}, parameters "
            f"{info.parameters_hash[:12]}, rotto {info.package_version}), {len(rows)} points: "
            + ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
            + f"; {feasible} feasible"
        )
        _print_health(info)
        if len(varying) >= 1:
            _print_coverage(rows, varying)
    if args.plot:
        _heat_map(info, varying, args.plot, args.quantity)
        if not args.json:
            print(f"map of {args.quantity} written to {args.plot}")
    return EXIT_OK


def _print_health(info: LibraryInfo) -> None:
    """How many converged gaits fail which check of feasibility, and how many are too
    unstable to replay by one shot."""
    from ballistic.problem import RESIDUAL_TOL

    rows = info.rows
    if info.failed_checks:
        print(
            f"not feasible ({sum(1 for r in rows if r.get('feasible') == 0)} converged "
            "gaits), by failed check: "
            + ", ".join(f"{c} {n}" for c, n in sorted(info.failed_checks.items()))
        )
    tol = RESIDUAL_TOL
    unstable = sum(1 for r in rows if float(r.get("single_shot_residual", 0.0)) > tol)
    if unstable:
        print(
            f"{unstable} converged gaits are too unstable to replay by one shot from v(0) "
            f"(it misses their end by more than {tol:g} rad); every gait is sampled "
            "segment by segment from its shooting nodes"
        )


def _print_coverage(rows: list[dict[str, Any]], varying: list[str]) -> None:
    """A mark per grid point (:data:`_MARK`) over the first one or two axes that vary."""
    x = varying[0]
    y = varying[1] if len(varying) > 1 else None
    legend = ", ".join(f"{m} {s}" for s, m in _MARK.items())
    print(f"coverage ({legend}; upper case: feasible):")
    if y is None:
        print("  " + " ".join(_mark(r) for r in sorted(rows, key=lambda r: r[x])))
        return
    xs, ys, grid = _coverage(rows, x, y)
    labels = [f"{v:.3g}" for v in xs]
    print(f"  {y:>8s} \\ {x}: " + " ".join(labels))
    pad = " " * (len(x) + 3)
    for j, yv in enumerate(ys):
        marks = (_mark(grid[j, i]).ljust(len(labels[i])) for i in range(len(xs)))
        print(f"  {yv:8.4g}  {pad}" + " ".join(marks))


def _mark(row: dict[str, Any] | None) -> str:
    if row is None:
        return "."
    m = _MARK.get(row["status"], "?")
    return m.upper() if row.get("feasible") == 1 else m


def _heat_map(info: Any, varying: list[str], path: str, quantity: str) -> None:
    from walking.viz.plots import library_map

    fig = library_map(info.rows, varying[0], varying[1], quantity, title=info.family)
    from walking.viz.plots import save

    save(fig, Path(path))


def cmd_get(args: argparse.Namespace) -> int:
    from ballistic.library import query

    out = output_gait(args, args.output, "gait", inputs=[args.file])
    point = {
        k: v
        for k, v in (("step_length", args.step_length), ("T", args.T), ("bending", args.bending))
        if v is not None
    }
    t0 = time.perf_counter()
    q = query(args.file, point, interpolate=args.interpolate)
    wall = time.perf_counter() - t0
    e = q.entry
    summary: dict[str, Any] = {
        "point": q.point,
        "nearest": {k: q.nearest[k] for k in ("key", *q.point)},
        "distance_grid_steps": q.distance,
        "corners": [{"key": r["key"], "weight": w} for r, w in q.corners],
        "status": e.status,
        "residual_norm": e.residual_norm,
        "wall_s": wall,
        "message": e.message,
        "feasibility": None if e.gait is None else e.gait.extras.get("feasibility"),
    }
    if e.gait is not None:
        summary["max_required_torque"] = e.gait.max_torque()
    if e.gait is not None and out is not None:
        e.gait.save(out, group="gait", overwrite=True)
        summary["output"] = str(out)
    ok = e.status in ("converged", "interpolated")
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
        return EXIT_OK if ok else EXIT_FAILED
    where = ", ".join(f"{k} = {v:g}" for k, v in q.point.items())
    written = f"; written to {out} (group 'gait')" if "output" in summary else ""
    if e.status == "interpolated":
        print(
            f"{where}: interpolated from {len(q.corners)} stored gaits in {wall:.2f} s; not "
            f"ballistic: its zero-torque replay, segment by segment from the blend's states at "
            f"the shooting nodes, misses by {e.residual_norm:.2g} rad, and it needs up to "
            f"{summary['max_required_torque']:.3g} N m{written}"
        )
        return EXIT_OK
    start = (
        f"the {len(q.corners)} stored gaits around it"
        if q.corners
        else f"the stored gait {q.nearest['key']} ({q.distance:.2f} grid steps away)"
    )
    print(
        f"{where}: {e.status}, residual {e.residual_norm:.1e} rad, from {start} in "
        f"{wall:.2f} s{written}"
    )
    if e.status != "converged":
        print(f"reason: {e.message}")
    return EXIT_OK if ok else EXIT_FAILED


def cmd_export(args: argparse.Namespace) -> int:
    from ballistic.library import export

    kind = (args.format or Path(args.output).suffix.lstrip(".")).lower()
    out = output(args, args.output, kind, inputs=[args.file])
    gaits = export(args.file, out, args.format)
    print(
        f"wrote {out}: the index"
        + (f" and {gaits} gaits (t, q, v, joint names, grid point)" if gaits else "")
    )
    return EXIT_OK


def add_commands(sub: argparse._SubParsersAction) -> None:
    lib = sub.add_parser(
        "library",
        help="gait libraries: build, info, get, export",
        description="Families of ballistic gaits over a grid of step length, step time and "
        "body bending, built on a Dask cluster, stored so that a crash loses nothing.",
    )
    lsub = lib.add_subparsers(dest="library_command", required=True, metavar="COMMAND")
    _add_build(lsub)
    _add_info(lsub)
    _add_get(lsub)
    _add_export(lsub)


def _add_build(lsub: argparse._SubParsersAction) -> None:
    b = lsub.add_parser(
        "build",
        help="build or complete a library",
        description="Solve every grid point of a gait family: chains along T, each point "
        "warm-started from its neighbour (LM, then continuation, which reports folds), the "
        "first cold; failures are recorded with their reason. Finished points are committed "
        "at once; a rerun after a crash or kill computes only what is missing. Ctrl-C or "
        "SIGTERM stops a build cleanly: what was committed is merged into the library, and "
        "its last line is the command that completes it (exit 130 or 143). One build at a "
        "time per file (it holds FILE.lock; a lock its dead holder left is taken over). Exit "
        "1 if a point ends without any record.",
    )
    _add_family_options(b)
    b.add_argument(
        "--grid",
        required=True,
        help="axes as name=lo:hi:n (n values, ends included) or name=value, comma-separated: "
        "step_length [m], T [s], bending [rad] and, for a --stage family of a robot other "
        "than ROTTO, height (the pelvis's, a fraction of its standing height); e.g. "
        "'step_length=0.1:0.4:16, T=0.35:0.7:15'",
    )
    add_output(b, "library file (HDF5)", required=True)
    _add_run_options(b)
    add_json(b)
    b.set_defaults(func=cmd_build)


def _add_family_options(b: argparse.ArgumentParser) -> None:
    """The family a build solves: the robot, its ladder ``--stage`` and ``--feasible``."""
    from ballistic.library import FAMILIES

    b.add_argument(
        "model",
        metavar="ROBOT",
        help="the robot whose steps the library holds: a bundled family ("
        + ", ".join(FAMILIES)
        + ") or any robot --robot takes (a library of its DOF ladder's first stage)",
    )
    add_spec_options(b)
    b.add_argument(
        "--stage",
        metavar="STAGE",
        help="the ladder stage of the robot's steps, by DOF count or name (`rotto robot "
        "show`; default the first, the sagittal one): the ladder's bent-knee boundaries, a "
        "later stage's steps solved at the first and carried up the ladder; for a bundled "
        "robot a family of its own (five_link:sagittal, rotto:3d-ankle-roll), apart from "
        "the bundled one",
    )
    b.add_argument(
        "--feasible",
        action="store_true",
        help="cold starts on the feasible branch: IPOPT with the joint limits as bounds and "
        "the swing foot held 1 cm clear (the ladder's first step), then LM; the warm starts "
        "follow their neighbour (default: the unconstrained strategies of `ballistic solve "
        "--solver auto`)",
    )


def _add_run_options(b: argparse.ArgumentParser) -> None:
    """How a build runs: ``--workers``, ``--scheduler``, its seconds (:data:`BUILD_SECONDS`)
    and ``--quiet``."""
    b.add_argument(
        "--workers",
        type=number(1, 256, integer=True),
        default=DEFAULT_WORKERS,
        help=f"local Dask workers, one process each (default {DEFAULT_WORKERS}; ignored with "
        "--scheduler)",
    )
    b.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster)",
    )
    for flag, default, what in BUILD_SECONDS:
        b.add_argument(
            flag,
            type=number(0.0, 86400.0, lo_open=True),
            default=default,
            metavar="S",
            help=f"{what} [s] (default {default:g})",
        )
    b.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_info(lsub: argparse._SubParsersAction) -> None:
    i = lsub.add_parser(
        "info",
        help="what a library holds: coverage map, statuses, an optional heat map",
        description="Print a library's family, settings and coverage (a mark per grid point: "
        "o converged, x not converged, F fold, B blow-up, u unstable, E error; upper case "
        "when feasible). Every stored gait is read back against its checksum first: a "
        "damaged library is refused with the gait that is damaged.",
    )
    i.add_argument("file", help="library file")
    i.add_argument(
        "--plot", type=figure_file, help="heat map of --quantity over the grid (.png/.svg/.pdf)"
    )
    i.add_argument(
        "--quantity",
        default="energy",
        choices=[
            "energy",
            "speed",
            "max_rate",
            "worst_margin",
            "clearance",
            "iterations",
            "wall_s",
            "bezier_error",
            "single_shot_residual",
        ],
        help="what the heat map shows (default energy)",
    )
    add_json(i)
    add_force(i)
    i.set_defaults(func=cmd_info)


def _add_get(lsub: argparse._SubParsersAction) -> None:
    g = lsub.add_parser(
        "get",
        help="the gait at a point of a library's grid",
        description="The gait at the given parameters: by default solved exactly there by "
        "LM, started from the stored gaits of the grid cell around the point (blended), or "
        "from the nearest one (then continuation from it if LM fails); the residual is "
        "reported. With --interpolate, no solve: the cell's gaits blended (multilinear in "
        "the grid, each moved to the point's boundaries), which is not ballistic; its replay "
        "residual and the torque it needs are reported. A value outside the library's grid "
        "is refused. Exit 1 if the polish fails.",
    )
    g.add_argument("file", help="library file")
    _add_point_options(g)
    g.add_argument(
        "--interpolate",
        action="store_true",
        help="blend the stored gaits around the point instead of solving there (fast, "
        "approximate; needs all corners of the point's grid cell converged)",
    )
    add_output(g, "gait file (HDF5) to write, as the gait 'gait'")
    add_json(g)
    add_force(g)
    g.set_defaults(func=cmd_get)


def _add_point_options(g: argparse.ArgumentParser) -> None:
    """A point of a library's grid: ``--step-length``, ``--T``, ``--bending``."""
    for flag, lo, hi, lo_open, unit, what in (
        ("--step-length", 0.0, 10.0, True, "M", "step length [m]"),
        ("--T", 0.0, 10.0, True, "S", "step time [s]"),
        ("--bending", -1.5, 1.5, False, "RAD", "body bending [rad]"),
    ):
        g.add_argument(
            flag,
            type=number(lo, hi, lo_open=lo_open),
            metavar=unit,
            help=f"{what} (needed when the library's grid varies it)",
        )


def _add_export(lsub: argparse._SubParsersAction) -> None:
    from ballistic.library import EXPORT_FORMATS

    x = lsub.add_parser(
        "export",
        help="a library as CSV (the index), .npz or MATLAB .mat (the index and every gait)",
        description="Write a library for tools outside rotto: CSV holds the index, one row "
        "per grid point; .npz and .mat hold the index columns and every converged gait's "
        "samples (t, q, v), joint names and grid point.",
    )
    x.add_argument("file", help="library file")
    add_output(x, "file to write; its extension (.csv, .npz, .mat) picks the format", required=True)
    x.add_argument(
        "--format", choices=EXPORT_FORMATS, help="the format, if the extension does not say it"
    )
    add_force(x)
    x.set_defaults(func=cmd_export)
