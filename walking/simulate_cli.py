"""``rotto simulate NAME|--all [--plot PNG] [--json] [--compare]``."""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path
from typing import Any

from rotto_dyn.errors import RottoError
from walking.scenarios import SCENARIOS, ScenarioResult

#: modules that register scenarios (each imported if present)
SCENARIO_MODULES = ("walking.vlp_scenarios", "walking.dp_scenarios", "walking.frontal_scenarios")


def load_scenarios() -> dict[str, Any]:
    for mod in SCENARIO_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
    return SCENARIOS


def figure(res: ScenarioResult, path: Path) -> None:
    """Thesis-style transients (coordinates, rates, energy with its set point, control)
    and the phase portrait of the main coordinate (:func:`rotto_dyn.plots.transients`)."""
    from rotto_dyn.plots import STYLE, transients

    log = res.log
    fig = transients(
        log.t,
        log.q,
        log.v,
        log.tau,
        log.energy,
        log_names(res),
        setpoint=res.setpoint,
        angle_index=res.angle_index,
        title=f"{res.name}: {res.description}",
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=STYLE["savefig.dpi"])


def log_names(res: ScenarioResult) -> list[str]:
    n = res.log.q.shape[1]
    names = res.metrics.get("coordinates")
    return list(names) if names else [f"q{k}" for k in range(n)]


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


def cmd_simulate(args: argparse.Namespace) -> int:
    scenarios = load_scenarios()
    if args.all:
        names = list(scenarios)
    elif args.name:
        if args.name not in scenarios:
            raise RottoError(f"unknown scenario {args.name!r}; scenarios are {sorted(scenarios)}")
        names = [args.name]
    else:
        raise RottoError(f"name a scenario or give --all; scenarios are {sorted(scenarios)}")
    out = []
    results: dict[str, ScenarioResult] = {}
    for name in names:
        res = scenarios[name][1](args.short)
        results[name] = res
        row = summary(res)
        if args.plot:
            path = Path(args.plot)
            if len(names) > 1:
                path = path.with_name(f"{path.stem}_{name}{path.suffix or '.png'}")
            figure(res, path)
            row["plot"] = str(path)
        if args.save_log:
            from rotto_dyn.logfile import save_log

            path = Path(args.save_log)
            if len(names) > 1:
                path = path.with_name(f"{path.stem}_{name}{path.suffix or '.h5'}")
            save_log(path, res.log, name=name, metrics=res.metrics)
            row["log"] = str(path)
        out.append(row)
        if not args.json:
            m = res.metrics
            print(
                f"{name:22s} {res.log.status:10s} t = {res.log.duration:6.2f} s, "
                f"{len(res.log.events):4d} events, "
                + ", ".join(
                    f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                    for k, v in m.items()
                    if k != "coordinates"
                ),
                flush=True,
            )
    table = None
    if args.compare:
        from walking.comparison import comparison, markdown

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
    return 0 if all(r["status"] in ("completed", "zeno") for r in out) else 1


def add_commands(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "simulate",
        help="energy-control scenarios of chapters 2-4",
        description="Run a scenario of the thesis's chapters 2-4 (variable-length "
        "pendulum, double pendulum, frontal biped with impacts) and report its "
        "metrics; --plot writes the transients and the phase portrait.",
    )
    s.add_argument("name", nargs="?", help="scenario (see --all)")
    s.add_argument("--all", action="store_true", help="every scenario")
    s.add_argument(
        "--compare",
        action="store_true",
        help="after the runs, a table of the thesis's numbers beside ours, with the "
        "conventions (energy zero, sign of g) and why they differ where they do",
    )
    s.add_argument("--short", action="store_true", help="shortened runs (tests)")
    s.add_argument("--plot", help="PNG file for the figure")
    s.add_argument(
        "--save-log",
        metavar="H5",
        help="write the run (HDF5) for `rotto view` / `rotto export-html`; with --all one "
        "file per scenario (the name gets _SCENARIO)",
    )
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_simulate)
