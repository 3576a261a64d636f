"""``rotto models``, ``rotto check``, ``rotto urdf`` and ``rotto reference frontal``."""

from __future__ import annotations

import argparse
import json
import sys
import time

from walking.cli.options import EXIT_FAILED, EXIT_OK, add_json, add_robot, number, robot_from_args


def cmd_models(args: argparse.Namespace) -> int:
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
        return EXIT_OK
    print(f"{'model':30s} {'nq':>3s} {'nv':>3s} {'mass/kg':>8s}  base        description")
    for r in rows:
        print(
            f"{r['name']:30s} {r['nq']:3d} {r['nv']:3d} {r['total_mass_kg']:8.3f}  "
            f"{r['base']:11s} {r['summary']}"
        )
        joints: list[str] = r["joints"]  # type: ignore[assignment]
        print(f"{'':30s} joints: {', '.join(joints)}")
    return EXIT_OK


def cmd_check(args: argparse.Namespace) -> int:
    from rotto_dyn.check import N_STATES, run_all

    t0 = time.perf_counter()

    def progress(done: int, total: int, what: str) -> None:
        if not args.json:
            print(f"[{done}/{total}] {what}", file=sys.stderr, flush=True)

    if args.model is not None:
        from rotto_dyn.battery import run_battery

        robot = robot_from_args(args)
        results = run_battery(robot, int(args.states) if args.states else 20, progress=progress)
    else:
        results = run_all(int(args.states) if args.states else N_STATES, progress)
    wall = time.perf_counter() - t0
    asserted = [r for r in results if r.tolerance is not None]
    failed = [r for r in asserted if not r.passed]
    if args.json:
        doc = {
            "results": [r.as_dict() for r in results],
            "asserted": len(asserted),
            "failed": len(failed),
            "wall_s": wall,
        }
        print(json.dumps(doc, indent=2))
        return EXIT_FAILED if failed else EXIT_OK
    print(f"{'model':38s} {'quantity':36s} {'rel. error':>10s} {'tol':>8s}  result")
    for r in results:
        tol = "-" if r.tolerance is None else f"{r.tolerance:.0e}"
        verdict = "info" if r.tolerance is None else ("ok" if r.passed else "FAIL")
        print(f"{r.model:38s} {r.quantity:36s} {r.error:10.2e} {tol:>8s}  {verdict}")
        if r.tolerance is None and r.note:
            print(f"{'':38s}   info: {r.note}")
    # the row nearest its tolerance (errors of different rows are not on one scale)
    worst = max(asserted, key=lambda r: r.error / r.tolerance if r.tolerance else 0.0)
    info = len(results) - len(asserted)
    print(
        f"\n{len(asserted) - len(failed)} of {len(asserted)} asserted comparisons hold "
        f"({wall:.1f} s); nearest its tolerance: {worst.model}, {worst.quantity}, "
        f"{worst.error:.2e} against {worst.tolerance:.0e}"
        + (f"; {info} informational row(s), not asserted" if info else "")
    )
    if failed:
        print(f"{len(failed)} FAILED: " + "; ".join(f"{r.model} {r.quantity}" for r in failed))
    return EXIT_FAILED if failed else EXIT_OK


def cmd_urdf(args: argparse.Namespace) -> int:
    from rotto_dyn.urdfgen import GENERATORS, write_all

    stale = write_all(check=args.check)
    if args.check:
        if stale:
            print("stale URDFs (regenerate them: rotto urdf):", ", ".join(stale))
            return EXIT_FAILED
        print(f"all {len(GENERATORS)} URDFs match the parameter file")
        return EXIT_OK
    print(
        f"wrote {len(stale)} of {len(GENERATORS)} URDFs"
        + (f": {', '.join(stale)}" if stale else "")
    )
    return EXIT_OK


def cmd_reference_frontal(args: argparse.Namespace) -> int:
    from rotto_dyn.analytic import frontal as fr

    def progress(done: int, total: int, what: str) -> None:
        if not args.json:
            print(f"[{done}/{total}] {what}", file=sys.stderr, flush=True)

    rows = fr.readings_table(args.reading, jobs=int(args.jobs), progress=progress)
    if args.json:
        print(json.dumps(rows, indent=1, default=str))
    else:
        print(fr.markdown(rows))
        print()
        print(fr.conclusion(rows))
    return EXIT_OK


def _readings() -> list[str]:
    from rotto_dyn.analytic.frontal import READINGS

    return list(READINGS)


def add_commands(sub: argparse._SubParsersAction) -> None:
    _add_models(sub)
    _add_check(sub)
    _add_urdf(sub)
    _add_reference(sub)


def _add_models(sub: argparse._SubParsersAction) -> None:
    m = sub.add_parser(
        "models",
        help="list the bundled models (name, nq, nv, mass, joints)",
        description="List the bundled models: name, configuration size nq, "
        "velocity size nv, total mass, base, joint names.",
    )
    add_json(m)
    m.set_defaults(func=cmd_models)


def _add_check(sub: argparse._SubParsersAction) -> None:
    c = sub.add_parser(
        "check",
        help="compare Pinocchio with the analytic references; --robot: any robot's battery",
        description="Without --robot: compare mass matrix, RNEA, ABA, gravity and energy of "
        "every thesis model with its analytic Lagrangian model at random states, the "
        "impact map with the thesis's impact equations, and stance models with "
        "contact-constrained free-flyer models. With --robot: a battery on that robot "
        "(RNEA = M a + h with CRBA, ABA inverts RNEA, M symmetric positive definite, the "
        "analytic derivatives of RNEA and ABA against finite differences, energy conserved "
        "on an unactuated swing, MuJoCo's independent dynamics where installed), each row "
        "with its tolerance. Only asserted rows count; an 'info' row explains itself. Exit 1 "
        "if any asserted comparison fails.",
    )
    add_json(c)
    add_robot(c, default=None)
    c.add_argument(
        "--states",
        type=number(1, 100_000, integer=True),
        default=None,
        help="random states per comparison (default 100; with --robot 20)",
    )
    c.set_defaults(func=cmd_check)


def _add_urdf(sub: argparse._SubParsersAction) -> None:
    u = sub.add_parser(
        "urdf",
        help="regenerate the bundled URDFs from urdf/parameters.toml",
        description="Write every bundled URDF from the parameter file (each number cites "
        "its thesis equation or says 'assumed'); --check writes nothing.",
    )
    u.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 if any URDF differs from the parameters",
    )
    u.set_defaults(func=cmd_urdf)


def _add_reference(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser(
        "reference",
        help="independent analytic re-simulations (frontal mechanism)",
        description="Independent references that share no code with the Pinocchio models.",
    )
    rsub = r.add_subparsers(dest="reference_command", required=True, metavar="COMMAND")
    f = rsub.add_parser(
        "frontal",
        help="chapter 4 re-simulated analytically under each reading of the thesis",
        description="Run the analytic simulator of the frontal mechanism (thesis chapter "
        "4) for each reading of the thesis's model: welded-body decay, PD decay "
        "(alpha_s = 0) and the intuitive law (3.83); print the table and whether any "
        "reading reproduces the thesis's claims. About 100 s for all readings on 2 cores. "
        "Readings: " + ", ".join(_readings()),
    )
    add_json(f)
    f.add_argument(
        "--reading",
        action="append",
        metavar="NAME",
        help="run only this reading (repeatable; default: all)",
    )
    f.add_argument(
        "--jobs", type=number(1, 64, integer=True), default=2, help="worker processes (default 2)"
    )
    f.set_defaults(func=cmd_reference_frontal)
