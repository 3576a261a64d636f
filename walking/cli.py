"""The ``rotto`` command line.

``rotto models`` lists the bundled models; ``rotto check`` runs every comparison of
Pinocchio against the analytic references (:mod:`rotto_dyn.check`) and exits 1 if one
fails. Both take ``--json`` for machine-readable output.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence

from rotto_dyn.errors import RottoError


def _models(args: argparse.Namespace) -> int:
    from rotto_dyn.model import MODELS, load_model

    rows = []
    for name, spec in MODELS.items():
        robot = load_model(name)
        rows.append(
            {
                "name": name,
                "nq": robot.nq,
                "nv": robot.nv,
                "total_mass_kg": round(robot.total_mass, 6),
                "base": spec.base,
                "feet": dict(spec.feet) if spec.feet else None,
                "joints": robot.actuated_joint_names,
                "summary": spec.summary,
                "parameters_hash": robot.parameters_hash,
            }
        )
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'model':30s} {'nq':>3s} {'nv':>3s} {'mass/kg':>8s}  base        description")
    for r in rows:
        print(
            f"{r['name']:30s} {r['nq']:3d} {r['nv']:3d} {r['total_mass_kg']:8.3f}  "
            f"{r['base']:11s} {r['summary']}"
        )
        joints: list[str] = r["joints"]  # type: ignore[assignment]
        print(f"{'':30s} joints: {', '.join(joints)}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from rotto_dyn.check import N_STATES, run_all

    t0 = time.perf_counter()
    results = run_all(args.states or N_STATES)
    wall = time.perf_counter() - t0
    failed = [r for r in results if not r.passed]
    if args.json:
        print(
            json.dumps(
                {"results": [r.as_dict() for r in results], "failed": len(failed), "wall_s": wall},
                indent=2,
            )
        )
    else:
        print(f"{'model':38s} {'quantity':36s} {'rel. error':>10s} {'tol':>8s}  result")
        for r in results:
            tol = "-" if r.tolerance is None else f"{r.tolerance:.0e}"
            verdict = "info" if r.tolerance is None else ("ok" if r.passed else "FAIL")
            print(f"{r.model:38s} {r.quantity:36s} {r.error:10.2e} {tol:>8s}  {verdict}")
        worst = max((r for r in results if r.tolerance is not None), key=lambda r: r.error)
        print(
            f"\n{len(results) - len(failed)} of {len(results)} comparisons hold "
            f"({wall:.1f} s); largest asserted error {worst.error:.2e} "
            f"({worst.model}, {worst.quantity})"
        )
        if failed:
            print(f"{len(failed)} FAILED: " + "; ".join(f"{r.model} {r.quantity}" for r in failed))
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="rotto",
        description="rotto: biped walking as non-linear oscillation, on Pinocchio. "
        "Exact dynamics of ROTTO and the thesis's models, checked against analytic mechanics.",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    m = sub.add_parser(
        "models",
        help="list the bundled models (name, nq, nv, mass, joints)",
        description="List the bundled models: name, configuration size nq, "
        "velocity size nv, total mass, base, joint names.",
    )
    m.add_argument("--json", action="store_true", help="print JSON instead of a table")
    m.set_defaults(func=_models)
    c = sub.add_parser(
        "check",
        help="compare Pinocchio with the analytic references",
        description="Compare mass matrix, RNEA, ABA, gravity and energy of every "
        "thesis model with its analytic Lagrangian model at random states, the "
        "impact map with the thesis's impact equations, and stance models with "
        "contact-constrained free-flyer models. Exit 1 if any comparison fails.",
    )
    c.add_argument("--json", action="store_true", help="print JSON instead of a table")
    c.add_argument(
        "--states", type=int, default=None, help="random states per comparison (default 100)"
    )
    c.set_defaults(func=_check)
    from walking.ballistic_cli import add_commands

    add_commands(sub)
    from walking.simulate_cli import add_commands as add_simulate

    add_simulate(sub)
    from walking.view_cli import add_commands as add_view

    add_view(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except RottoError as exc:
        print(f"rotto: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
