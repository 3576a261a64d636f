"""``rotto simulate NAME|--all|--list`` and ``rotto log show FILE``."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from rotto_dyn.hybrid import SimLog
from rotto_dyn.logfile import FORMAT as LOG_FORMAT
from walking.cli.options import EXIT_FAILED, EXIT_OK, add_force, add_json, figure_file, output
from walking.oscillators.registry import all_scenarios, get_scenario
from walking.oscillators.scenarios import ScenarioResult

#: metric-name endings -> unit shown in the table
_UNITS = (
    ("_J", "J"),
    ("_s", "s"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_Nm", "N m"),
    ("_m", "m"),
    ("_per_J", "1/J"),
    ("_rad_s", "rad/s"),
)


def figure(
    log: SimLog,
    names: list[str],
    path: Path,
    title: str,
    setpoint: Any = None,
    angle_index: int = 0,
) -> None:
    """Thesis-style transients (coordinates, rates, energy with its set point, control)
    and the phase portrait of the main coordinate (:func:`walking.viz.plots.transients`);
    the format follows the file's extension (PNG, SVG, PDF)."""
    from walking.viz.plots import save, transients

    fig = transients(
        log.t,
        log.q,
        log.v,
        log.tau,
        log.energy,
        names,
        setpoint=setpoint,
        angle_index=angle_index,
        title=title,
    )
    save(fig, path)


def scenario_figure(res: ScenarioResult, path: Path) -> None:
    """:func:`figure` of a scenario's run, titled with its name and description."""
    figure(
        res.log,
        res.coordinate_names(),
        path,
        f"{res.name}: {res.description}",
        res.setpoint,
        res.angle_index,
    )


def _flat(metrics: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    for key, value in metrics.items():
        if key == "coordinates":
            continue
        if isinstance(value, Mapping):
            yield from _flat(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def metrics_table(metrics: Mapping[str, Any]) -> str:
    """The metrics as rows ``name  value  unit`` (4 significant digits)."""
    rows = []
    for key, value in _flat(metrics):
        unit = next((u for end, u in _UNITS if key.endswith(end)), "")
        rows.append((key, _fmt(value), unit))
    width = max((len(k) for k, _, _ in rows), default=0)
    return "\n".join(f"  {k:{width}s}  {v:>12s} {u}" for k, v, u in rows)


def summary(res: ScenarioResult) -> dict[str, Any]:
    log = res.log
    return {
        "scenario": res.name,
        "description": res.description,
        "status": log.status,
        "message": log.message,
        "duration_s": log.duration,
        "events": len(log.events),
        "wall_s": log.wall_s,
        "metrics": res.metrics,
        "thesis": res.thesis,
    }


def _per_scenario(path: Path, name: str, several: bool, suffix: str) -> Path:
    return path.with_name(f"{path.stem}_{name}{path.suffix or suffix}") if several else path


def cmd_list(args: argparse.Namespace) -> int:
    scenarios = all_scenarios()
    if args.json:
        print(json.dumps({n: s.description for n, s in scenarios.items()}, indent=2))
        return EXIT_OK
    width = max(len(n) for n in scenarios)
    for name, sc in scenarios.items():
        print(f"{name:{width}s}  {sc.description}")
    return EXIT_OK


def cmd_simulate(args: argparse.Namespace) -> int:
    if args.list:
        return cmd_list(args)
    if args.all:
        names = list(all_scenarios())
    else:  # the parser requires a name, --all or --list
        names = [get_scenario(args.name).name]
    several = len(names) > 1
    plots = {n: _per_scenario(Path(args.plot), n, several, ".png") for n in names if args.plot}
    logs = {
        n: _per_scenario(Path(args.save_log), n, several, ".h5") for n in names if args.save_log
    }
    for n in names:  # every output is checked before the first run
        output(args, str(plots[n]) if args.plot else None, "figure")
        output(args, str(logs[n]) if args.save_log else None, LOG_FORMAT)
    out = []
    results: dict[str, ScenarioResult] = {}
    for k, name in enumerate(names, 1):
        if not args.json:
            print(f"[{k}/{len(names)}] {name} ...", file=sys.stderr, flush=True)
        res = get_scenario(name).run(args.short)
        res.find_cycle()  # the cycle's fixed point and multipliers, when it has one
        results[name] = res
        row = summary(res)
        if args.plot:
            scenario_figure(res, plots[name])
            row["plot"] = str(plots[name])
        if args.save_log:
            from rotto_dyn.logfile import save_log

            save_log(logs[name], res.log, name=name, metrics=res.metrics)
            row["log"] = str(logs[name])
        out.append(row)
        if not args.json:
            log = res.log
            print(
                f"{name}: {log.status}, {log.duration:.2f} s simulated, {len(log.events)} "
                f"events, {log.wall_s:.1f} s wall ({res.description})"
            )
            print(metrics_table(res.metrics), flush=True)
    table = None
    if args.compare:
        from walking.oscillators.comparison import comparison, markdown

        table = comparison(results)
        if not args.json:
            print(
                "\nThe thesis beside rotto"
                + (
                    " (short runs: multi-step protocols start at their last step, so their "
                    "transient times are not the thesis's; run without --short)"
                    if args.short
                    else ""
                )
                + ":\n"
            )
            print(markdown(table))
    if args.json:
        doc: Any = {"scenarios": out, "comparison": table} if table is not None else out
        print(json.dumps(doc, indent=2, default=float))
    return EXIT_OK if all(r["status"] in ("completed", "zeno") for r in out) else EXIT_FAILED


def cmd_log_show(args: argparse.Namespace) -> int:
    from rotto_dyn.logfile import load_log

    output(args, args.plot, "figure", inputs=[args.file])
    saved = load_log(args.file)
    log = saved.log
    meta = saved.meta
    modes = sorted(set(log.mode))
    doc = {
        "file": str(args.file),
        "name": meta.get("name", ""),
        "model": saved.model,
        "status": log.status,
        "message": log.message,
        "duration_s": log.duration,
        "samples": int(log.t.size),
        "events": len(log.events),
        "modes": modes,
        "energy_J": [float(log.energy.min()), float(log.energy.max())] if log.t.size else [],
        "metrics": meta.get("metrics", {}),
        "parameters_hash": meta.get("parameters_hash"),
        "package_version": meta.get("package_version"),
    }
    if args.plot:
        path = Path(args.plot)
        body = saved.bodies[log.mode[0]]
        names = [n for n in body.joint_names if n != "root_joint"]
        if len(names) != log.q.shape[1]:
            names = [f"q{k}" for k in range(log.q.shape[1])]
        figure(log, names, path, f"{doc['name'] or Path(args.file).stem}: {saved.model}")
        doc["plot"] = str(path)
    if args.json:
        print(json.dumps(doc, indent=2, default=str))
        return EXIT_OK
    print(
        f"{args.file}: simulation log {doc['name']!r} of {doc['model']}, status {log.status} "
        f"({log.message}); {log.duration:.3f} s, {log.t.size} samples, {len(log.events)} "
        f"events, modes {', '.join(modes)}"
    )
    if log.t.size:
        print(f"  energy from {doc['energy_J'][0]:.4g} J to {doc['energy_J'][1]:.4g} J")
    if doc["metrics"]:
        print(metrics_table(doc["metrics"]))
    if "plot" in doc:
        print(f"  plot {doc['plot']}")
    return EXIT_OK


def add_commands(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "simulate",
        help="energy-control scenarios of chapters 2-4",
        description="Run a scenario of the thesis's chapters 2-4 (variable-length "
        "pendulum, double pendulum, frontal biped with impacts) and report its "
        "metrics; --plot writes the transients and the phase portrait. --list names them.",
    )
    which = s.add_mutually_exclusive_group(required=True)
    which.add_argument("name", nargs="?", help="scenario to run (--list names them)")
    which.add_argument("--all", action="store_true", help="run every scenario")
    which.add_argument("--list", action="store_true", help="list the scenarios with one line each")
    s.add_argument(
        "--compare",
        action="store_true",
        help="after the runs, a table of the thesis's numbers beside ours, with the "
        "conventions (energy zero, sign of g) and why they differ where they do",
    )
    s.add_argument(
        "--short", action="store_true", help="shortened runs (seconds, for tests and a look)"
    )
    s.add_argument(
        "--plot",
        type=figure_file,
        metavar="FILE",
        help="figure file (.png, .svg or .pdf); with --all one file per scenario "
        "(the name gets _SCENARIO)",
    )
    s.add_argument(
        "--save-log",
        metavar="H5",
        help="write the run (HDF5) for `rotto view` / `rotto export-html` / `rotto log show`; "
        "with --all one file per scenario (the name gets _SCENARIO); never replaces a gait file",
    )
    add_json(s)
    add_force(s)
    s.set_defaults(func=cmd_simulate)
    lg = sub.add_parser(
        "log", help="simulation-log files: show", description="Inspect simulation-log files."
    )
    lsub = lg.add_subparsers(dest="log_command", required=True, metavar="COMMAND")
    ls = lsub.add_parser(
        "show",
        help="summary (and a figure) of a simulation log",
        description="Print what a simulation log (rotto simulate --save-log) holds: model, "
        "status, duration, events, metrics; --plot draws its transients.",
    )
    ls.add_argument("file", metavar="FILE", help="simulation log (.h5)")
    ls.add_argument(
        "--plot", type=figure_file, metavar="FILE", help="figure file (.png, .svg or .pdf)"
    )
    add_json(ls)
    add_force(ls)
    ls.set_defaults(func=cmd_log_show)
