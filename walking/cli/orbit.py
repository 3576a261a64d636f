"""``rotto orbit find|continue|basin``: periodic orbits of passive walkers and of the thesis's
controlled oscillations, their Floquet multipliers, families and basins.

Angles are in degrees on the command line (options, tables, JSON fields named ``_deg``) and
in radians everywhere below it: :func:`_radians` and :func:`_degrees` (with
:data:`DEG_PER_RAD`, the scale of a table or plot in degrees) are the one place they are
converted."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, TypeVar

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
    robot_from_args,
)
from walking.cli.orbit_branches import (
    BranchKeeper,
    branch_record,
    continue_outputs,
    continue_request,
    resumable,
    resume_command,
)

#: degrees per radian
DEG_PER_RAD = math.degrees(1.0)

_Angle = TypeVar("_Angle", float, np.ndarray)


def _radians(deg: float) -> float:
    """An angle the user gave [deg] in the library's unit [rad]."""
    return math.radians(deg)


def _degrees(rad: _Angle) -> _Angle:
    """An angle (or an array of them) of the library [rad] as the user reads it [deg]."""
    return rad * DEG_PER_RAD


def _walker_map(args: argparse.Namespace, slope_deg: float, period: int) -> Any:
    """The step map of the passive walker ``args.target`` names (any robot ``--robot``
    takes, with ``--foot``/``--package-dir``) on a ``slope_deg`` slope."""
    from rotto_dyn.walkers import PassiveWalker

    spec_args = argparse.Namespace(**vars(args))
    spec_args.model = args.target
    robot = robot_from_args(spec_args).on_slope(_radians(slope_deg))
    return PassiveWalker(robot).step_map(returns=period)


def _guess(args: argparse.Namespace, size: int) -> np.ndarray:
    from rotto_dyn.errors import ParameterError
    from rotto_dyn.walkers import reference_guess

    if args.guess is None:
        g = reference_guess(args.target)
    else:
        try:
            g = np.array([float(x) for x in args.guess.split(",")])
        except ValueError:
            raise ParameterError(f"--guess {args.guess!r}: comma-separated numbers") from None
    if g.size != size or not np.all(np.isfinite(g)):
        raise ParameterError(
            f"--guess has {g.size} numbers; a state [q, v] of {args.target}'s stance model "
            f"has {size}"
        )
    return g


def _state_names(smap: Any) -> list[str]:
    body = smap.modes[smap.mode].body
    names = list(body.joint_names)
    nz = smap.size - 2 * len(names)
    return names + [f"{n}'" for n in names] + [f"z{k}" for k in range(nz)]


def _multipliers(lam: np.ndarray) -> list[dict[str, float]]:
    return [{"re": float(z.real), "im": float(z.imag), "abs": float(abs(z))} for z in lam]


def _orbit_json(orbit: Any, smap: Any, extra: dict[str, Any]) -> dict[str, Any]:
    fq = orbit.floquet
    return {
        **extra,
        "status": orbit.status,
        "converged": orbit.converged,
        "message": orbit.message,
        "state_names": _state_names(smap),
        "x": orbit.x.tolist(),
        "period_s": orbit.period,
        "residual": orbit.residual,
        "iterations": orbit.iterations,
        "monodromy_method": orbit.monodromy_method,
        "multipliers": _multipliers(fq.multipliers),
        "spectral_radius": fq.spectral_radius,
        "stable": fq.stable,
        "margin": fq.margin,
        "wall_s": orbit.wall_s,
    }


def _print_orbit(orbit: Any, smap: Any, title: str) -> None:
    fq = orbit.floquet
    print(title)
    print(f"  {orbit.message} ({orbit.monodromy_method} monodromy, {orbit.wall_s:.2f} s)")
    if not orbit.converged:
        return
    n = smap.modes[smap.mode].body.nv
    for name, value in zip(_state_names(smap), orbit.x, strict=True):
        k = _state_names(smap).index(name)
        unit = "deg" if k < n else "deg/s" if k < 2 * n else ""
        scale = DEG_PER_RAD if k < 2 * n else 1.0
        print(f"  {name:>22} = {value * scale:+.6f} {unit}")
    print(f"  period {orbit.period:.6f} s over {orbit.returns} step(s)")
    print("  Floquet multipliers (the trivial one along the flow left out):")
    for z in fq.multipliers:
        print(f"    {z.real:+.10f} {z.imag:+.10f}i   |{abs(z):.10f}|")
    verdict = "orbitally stable" if fq.stable else "unstable"
    print(f"  {verdict}: max |multiplier| {fq.spectral_radius:.6g}, margin {fq.margin:+.4g}")


def _rimless_check(args: argparse.Namespace, orbit: Any) -> dict[str, Any] | None:
    """The rimless wheel's closed forms beside the computed orbit, with a computed verdict."""
    if args.target != "rimless_wheel" or args.period != 1 or not orbit.converged:
        return None
    from rotto_dyn.params import gravity, parameters
    from rotto_dyn.walkers import rimless_wheel_fixed_point

    p = parameters("rimless_wheel")
    omega, lam = rimless_wheel_fixed_point(
        int(p["spokes"]), p["leg"], _radians(args.slope), gravity()
    )
    d_omega = abs(float(orbit.x[1]) - omega)
    d_lam = float(np.max(np.abs(orbit.multipliers - lam)))
    return {
        "omega_closed_form": omega,
        "multiplier_closed_form": lam,
        "omega_error": d_omega,
        "multiplier_error": d_lam,
        "agrees_1e-10": d_omega < 1e-10 and d_lam < 1e-10,
    }


def cmd_find(args: argparse.Namespace) -> int:
    from walking.oscillators.registry import all_scenarios

    output(args, args.output, "rotto.simlog")
    if args.target in all_scenarios():
        return _find_scenario(args)
    from rotto_dyn.orbit import find_orbit

    smap = _walker_map(args, args.slope, args.period)
    guess = _guess(args, smap.size)
    orbit = find_orbit(smap, guess, monodromy="fd" if args.fd else "exact")
    closed = _rimless_check(args, orbit)
    info = {"model": args.target, "slope_deg": args.slope, "steps": args.period}
    if args.json:
        out = _orbit_json(orbit, smap, info)
        if closed:
            out["closed_form"] = closed
        print(json.dumps(out, indent=2))
    else:
        _print_orbit(orbit, smap, f"{args.target} on a {args.slope:g} deg slope")
        if closed:
            verdict = "agrees" if closed["agrees_1e-10"] else "differs"
            print(
                f"  closed forms: omega* = {closed['omega_closed_form']:.12f} rad/s, "
                f"multiplier cos^2(2 alpha) = {closed['multiplier_closed_form']:.12f}: {verdict} "
                f"(errors {closed['omega_error']:.1e}, {closed['multiplier_error']:.1e}; "
                "tolerance 1e-10)"
            )
    if args.output and orbit.converged:
        from rotto_dyn.orbit_file import save_orbit

        path = save_orbit(args.output, orbit, smap, args.periods, extras=info)
        if not args.json:
            print(f"wrote {path}: the orbit and {args.periods} period(s) walked along it")
    return EXIT_OK if orbit.converged else EXIT_FAILED


def _find_scenario(args: argparse.Namespace) -> int:
    from walking.orbits import describe
    from walking.oscillators.registry import run_scenario

    res = run_scenario(args.target, short=not args.full)
    res.find_cycle()
    if "orbit" not in res.metrics or res.cycle is None:
        from rotto_dyn.errors import ParameterError

        raise ParameterError(
            f"scenario {args.target} does not end on a cycle of a held set point (the relays "
            "and decays of chapters 2-4 have none); the scenarios with one report 'orbit' in "
            "rotto simulate"
        )
    orbit = res.metrics["orbit"]
    if args.json:
        print(json.dumps({"scenario": args.target, **orbit}, indent=2, default=float))
    else:
        print(f"{args.target}: {res.description}")
        print(f"  {describe(orbit)}")
        if orbit.get("converged"):
            for z in orbit["multipliers"]:
                print(f"    {z[0]:+.8f} {z[1]:+.8f}i   |{math.hypot(*z):.8f}|")
    cyc = res.cycle
    if args.output and cyc.orbit is not None:
        from rotto_dyn.orbit_file import save_orbit

        path = save_orbit(args.output, cyc.orbit, cyc.step_map(), args.periods, name=args.target)
        if not args.json:
            print(f"wrote {path}: the cycle and {args.periods} period(s) along it")
    return EXIT_OK if orbit.get("converged") else EXIT_FAILED


def _progress(total: int, quiet: bool, unit: str, initial: int = 0) -> Any:
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit=unit,
        disable=quiet,
        file=sys.stderr,
        dynamic_ncols=True,
    )


def _follow_branches(
    args: argparse.Namespace,
    family: Any,
    guess: np.ndarray,
    settings: Any,
    keeper: BranchKeeper,
) -> list[tuple[str, Any]]:
    """The period-1 branch and (``--period-two``) the period-2 one, each resumed from the
    keeper's file where it stopped, or taken as it is there when it was finished."""
    from functools import partial

    from rotto_dyn.bifurcation import continue_orbits, period_two_branch

    def followed(label: str, follow: Any) -> Any:
        stored = keeper.branches.get(label)
        if stored is not None and stored.finished:
            return stored
        done = len(stored.points) if stored is not None else 0
        with _progress(args.max_points, args.quiet, "orbit", done) as bar:
            branch = follow(
                progress=keeper.progress(label, bar),
                checkpoint=keeper.checkpoint(label),
                resume=stored,
            )
        keeper.keep(label, branch)
        return branch

    p_end = _radians(args.to)
    p0 = _radians(args.slope)
    one = followed("period 1", partial(continue_orbits, family, guess, p0, p_end, 1, settings))
    branches = [("period 1", one)]
    doublings = [b for b in one.bifurcations if b.kind == "period_doubling"]
    if doublings and args.period_two:
        pd = doublings[0]
        two = followed("period 2", partial(period_two_branch, family, pd, p_end, settings))
        branches.append(("period 2", two))
    return branches


def cmd_continue(args: argparse.Namespace) -> int:
    from rotto_dyn.bifurcation import OrbitContinuationSettings
    from rotto_dyn.model import load_model

    path = continue_outputs(args)
    smap0 = _walker_map(args, args.slope, 1)
    guess = _guess(args, smap0.size)

    def family(s: float) -> Any:
        from rotto_dyn.walkers import PassiveWalker

        return PassiveWalker(load_model(args.target, slope=s)).step_map()  # bundled walkers

    settings = OrbitContinuationSettings(
        ds=args.ds, ds_max=max(args.ds, 5 * args.ds), max_points=args.max_points
    )
    request = continue_request(args, guess)
    record = branch_record(args.target, request, settings, smap0.settings)
    keeper = BranchKeeper(path, record, resumable(args, path, record))
    branches = _follow_keeping(args, family, guess, settings, keeper, request)
    branch = branches[0][1]
    keeper.write(
        "completed" if branch.converged else "failed",
        "; ".join(f"{label}: {br.message}" for label, br in branches),
    )
    if args.json:
        out = [_branch_json(label, br, keeper) for label, br in branches]
        summary: dict[str, Any] = {"model": args.target, "parameter": "slope", "branches": out}
        if path is not None:
            summary["output"] = str(path)
        print(json.dumps(summary, indent=2))
    else:
        _print_branches(args.target, branches, keeper)
    if args.plot:
        _plot_branches(args.plot, branches, family)
        if not args.json:
            print(f"bifurcation diagram written to {args.plot}")
    return EXIT_OK if branch.converged else EXIT_FAILED


def _follow_keeping(
    args: argparse.Namespace,
    family: Any,
    guess: np.ndarray,
    settings: Any,
    keeper: BranchKeeper,
    request: dict[str, Any],
) -> list[tuple[str, Any]]:
    """:func:`_follow_branches`, the branch file marked interrupted (with the command that
    resumes it) on Ctrl-C or SIGTERM, or failed when the continuation raises."""
    from rotto_dyn.errors import RottoError

    try:
        return _follow_branches(args, family, guess, settings, keeper)
    except KeyboardInterrupt:  # Ctrl-C, or SIGTERM (main raises a KeyboardInterrupt for it)
        if keeper.path is not None:
            keeper.interrupted()
            print(
                f"rotto: {keeper.points} points stored in {keeper.path}; resume with: "
                f"{resume_command(args, request)}",
                file=sys.stderr,
                flush=True,
            )
        raise
    except RottoError as exc:
        if keeper.branches:
            keeper.write("failed", str(exc))
        raise


def _branch_json(label: str, br: Any, keeper: BranchKeeper) -> dict[str, Any]:
    """One branch in ``orbit continue --json``."""
    return {
        "branch": label,
        "status": br.status,
        "message": br.message,
        "points": len(br.points),
        "resumed_points": keeper.resumed.get(label, 0),
        "computed_points": keeper.computed.get(label, 0),
        "steps": br.steps,
        "wall_s": br.wall_s,
        "slope_deg": _degrees(br.p).tolist(),
        "period_s": br.period.tolist(),
        "spectral_radius": br.spectral_radius().tolist(),
        "stable": br.stable.tolist(),
        "bifurcations": [
            {
                "kind": b.kind,
                "slope_deg": _degrees(b.p),
                "test": b.test,
                "multipliers": _multipliers(b.multipliers),
            }
            for b in br.bifurcations
        ],
    }


def _print_branches(target: str, branches: list[tuple[str, Any]], keeper: BranchKeeper) -> None:
    """The branches as tables (a dozen of their orbits each) and their bifurcations."""
    for label, br in branches:
        print(
            f"{target}, {label} branch: {len(br.points)} orbits, {br.message} "
            f"({br.wall_s:.1f} s, {br.steps} steps)"
        )
        every = max(1, len(br.points) // 12)
        print(f"  {'slope deg':>10} {'period s':>10} {'max|mult|':>10}  stable")
        for pt in br.points[::every]:
            print(
                f"  {_degrees(pt.p):10.5f} {pt.period:10.5f} "
                f"{pt.floquet.spectral_radius:10.5f}  {'yes' if pt.stable else 'no'}"
            )
        for b in br.bifurcations:
            print(f"  {b.describe('slope', ' deg', DEG_PER_RAD)}")
    if keeper.path is not None:
        resumed = sum(keeper.resumed.values())
        tail = f", {resumed} of them resumed from the file" if resumed else ""
        print(f"branch file written to {keeper.path}: {keeper.points} points{tail}")


def _plot_branches(plot: str, branches: list[tuple[str, Any]], family: Any) -> None:
    """The bifurcation diagram of the branches, written to ``plot``."""
    from walking.viz.orbits import bifurcation_diagram, branch_curve
    from walking.viz.plots import save

    curves = [branch_curve(br, family, label) for label, br in branches]
    fig = bifurcation_diagram(curves, "slope [deg]", "stance leg angle after the impact [deg]")
    save(fig, plot)


def _coords(text: str, names: list[str]) -> tuple[int, int]:
    from rotto_dyn.errors import ParameterError

    parts = [p.strip() for p in text.split(",")]
    idx = []
    for p in parts:
        if p in names:
            idx.append(names.index(p))
        elif p.isdigit() and int(p) < len(names):
            idx.append(int(p))
        else:
            raise ParameterError(f"--coords {text!r}: {p!r} is not one of {names} or an index")
    if len(idx) != 2 or idx[0] == idx[1]:
        raise ParameterError(f"--coords {text!r}: two different state coordinates")
    return idx[0], idx[1]


def cmd_basin(args: argparse.Namespace) -> int:
    output(args, args.plot, "figure")
    from rotto_dyn.basin import basin
    from rotto_dyn.errors import ParameterError
    from rotto_dyn.model import MODELS
    from rotto_dyn.orbit import find_orbit

    if args.target not in MODELS:
        raise ParameterError(
            f"{args.target}: basins are for a bundled walker ({', '.join(MODELS)})"
        )
    smap = _walker_map(args, args.slope, 1)
    orbit = find_orbit(smap, _guess(args, smap.size))
    if not orbit.converged:
        print(f"no orbit to perturb: {orbit.message}", file=sys.stderr)
        return EXIT_FAILED
    names = _state_names(smap)
    n = smap.modes[smap.mode].body.nv
    default = f"{names[n]},{names[n + 1]}" if n >= 2 else f"{names[0]},{names[1]}"
    i, j = _coords(args.coords or default, names)
    bar = _progress(args.samples, args.quiet, "start")
    b = basin(
        smap,
        orbit.x,
        (i, j),
        (args.scale, args.scale),
        samples=args.samples,
        seed=args.seed,
        max_steps=args.max_steps,
        names=(names[i], names[j]),
        progress=lambda k, o: bar.update(1),
    )
    bar.close()
    if args.json:
        print(json.dumps(_basin_json(args, orbit, b, [names[i], names[j]]), indent=2))
    else:
        print(f"{args.target} on a {args.slope:g} deg slope: {b.summary()} ({b.wall_s:.1f} s)")
    if args.plot:
        _plot_basin(args.plot, b, orbit, names, (i, j), n)
        if not args.json:
            print(f"basin written to {args.plot}")
    return EXIT_OK


def _basin_json(
    args: argparse.Namespace, orbit: Any, b: Any, coordinates: list[str]
) -> dict[str, Any]:
    """``orbit basin --json``: the orbit, the perturbations and where each one went."""
    return {
        "model": args.target,
        "slope_deg": args.slope,
        "orbit": orbit.x.tolist(),
        "coordinates": coordinates,
        "scale": args.scale,
        "seed": args.seed,
        "samples": args.samples,
        "fractions": b.fractions,
        "wall_s": b.wall_s,
        "perturbations": b.perturbations.tolist(),
        "outcomes": b.outcomes,
    }


def _plot_basin(
    plot: str, b: Any, orbit: Any, names: list[str], ij: tuple[int, int], n: int
) -> None:
    """The basin on the coordinates ``ij`` (angles and rates in degrees), written to
    ``plot``; ``n`` joint angles come first in the state."""
    from walking.viz.orbits import basin_plot
    from walking.viz.plots import save

    def unit(k: int) -> tuple[str, float]:
        return ("deg", DEG_PER_RAD) if k < n else ("deg/s", DEG_PER_RAD)

    i, j = ij
    (ui, si), (uj, sj) = unit(i), unit(j)
    fig = basin_plot(
        b,
        (float(orbit.x[i]), float(orbit.x[j])),
        (f"{names[i]} [{ui}]", f"{names[j]} [{uj}]"),
        (si, sj),
    )
    save(fig, plot)


def add_commands(sub: argparse._SubParsersAction) -> None:
    orb = sub.add_parser(
        "orbit",
        help="periodic orbits: fixed points, multipliers, families, basins",
        description="Walking as a stable periodic orbit: the fixed point of the step map "
        "(Newton with the exact monodromy: variational equations, saltation matrices, the "
        "impact's Jacobian), its Floquet multipliers, families of orbits followed through "
        "folds and period doublings, and basins of attraction.",
    )
    osub = orb.add_subparsers(dest="orbit_command", required=True, metavar="COMMAND")
    _add_find(osub)
    _add_continue(osub)
    _add_basin(osub)


# ---------------------------------------------------------------- option families
def _add_walker_options(p: argparse.ArgumentParser) -> None:
    """``--slope`` and ``--guess``: the walker's ground and its start."""
    p.add_argument(
        "--slope",
        type=number(-60.0, 60.0),
        default=3.0,
        metavar="DEG",
        help="the ground's inclination [deg], descending forward (default 3; the rimless "
        "wheel's reference case is 0.08 rad = 4.584 deg)",
    )
    p.add_argument(
        "--guess",
        metavar="X",
        help="comma-separated start [q, v] right after an impact, rad and rad/s (default "
        "the walker's reference guess)",
    )


def _add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_plot(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--plot", type=figure_file, help=what)


def _add_bundled_target(p: argparse.ArgumentParser) -> None:
    p.add_argument("target", help="a bundled walker model")


# ---------------------------------------------------------------------- commands
def _add_find(osub: argparse._SubParsersAction) -> None:
    from rotto_dyn.model import MODELS

    walkers = ", ".join(
        m for m in MODELS if m in ("rimless_wheel", "compass_gait", "simplest_walker")
    )
    f = osub.add_parser(
        "find",
        help="the orbit of a walker or of a scenario, with its multipliers",
        description="A passive walker (a bundled point-foot biped on its slope, e.g. "
        f"{walkers}) or a scenario of rotto simulate that ends on a cycle: the fixed point, "
        "period, Floquet multipliers and stability. Exit 1 if Newton does not converge.",
    )
    f.add_argument(
        "target",
        help="a scenario name (rotto simulate --list), or a passive walker: a bundled one "
        "(compass_gait, rimless_wheel, simplest_walker) or any robot with point feet that "
        "--robot takes (a URDF, a spec file; give --guess)",
    )
    add_spec_options(f)
    _add_walker_options(f)
    f.add_argument(
        "--period",
        type=number(1, 8, integer=True),
        default=1,
        help="steps per orbit (2: a period-2 orbit, both legs; default 1)",
    )
    f.add_argument(
        "--fd",
        action="store_true",
        help="finite-difference monodromy (the baseline) instead of the exact one",
    )
    f.add_argument("--full", action="store_true", help="a scenario's full run (default short)")
    f.add_argument(
        "--periods",
        type=number(1, 100, integer=True),
        default=4,
        help="periods walked into the output file (default 4)",
    )
    add_output(f, "orbit file (HDF5; rotto export-html shows it)")
    add_json(f)
    add_force(f)
    f.set_defaults(func=cmd_find)


def _add_continue(osub: argparse._SubParsersAction) -> None:
    c = osub.add_parser(
        "continue",
        help="follow a walker's orbits in slope through folds and period doublings",
        description="Pseudo-arclength continuation of a walker's period-1 orbits from --slope "
        "to --to, with folds, period doublings and Neimark-Sacker points located; "
        "--period-two follows the period-2 family born at the first doubling.",
    )
    _add_bundled_target(c)
    _add_walker_options(c)
    _add_quiet(c)
    c.add_argument(
        "--to", type=number(-60.0, 60.0), required=True, metavar="DEG", help="end slope [deg]"
    )
    c.add_argument(
        "--ds",
        type=number(1e-5, 1.0, lo_open=True),
        default=0.01,
        help="first arclength step (rad, rad/s; default 0.01)",
    )
    c.add_argument(
        "--max-points",
        type=number(2, 10000, integer=True),
        default=200,
        help="orbits per branch at most (default 200)",
    )
    c.add_argument(
        "--period-two",
        action="store_true",
        help="also follow the period-2 branch from the first period doubling",
    )
    _add_plot(c, "bifurcation diagram (.png/.svg/.pdf)")
    add_output(
        c,
        "branch file (HDF5, rotto.branch): rewritten after each orbit found; after Ctrl-C or "
        "SIGTERM the same command resumes it from its last orbit",
    )
    add_json(c)
    add_force(c)
    c.set_defaults(func=cmd_continue)


def _add_basin(osub: argparse._SubParsersAction) -> None:
    b = osub.add_parser(
        "basin",
        help="which perturbations of a walker's orbit return to it",
        description="Seeded perturbations of two state coordinates of the orbit's start, "
        "uniform within +-scale, each walked step by step: converges, falls, or other.",
    )
    _add_bundled_target(b)
    _add_walker_options(b)
    _add_quiet(b)
    b.add_argument(
        "--coords", help="two state coordinates by name or index (default the two first rates)"
    )
    b.add_argument(
        "--scale",
        type=number(0.0, 10.0, lo_open=True),
        default=0.3,
        help="perturbation half-width (rad or rad/s; default 0.3)",
    )
    b.add_argument(
        "--samples",
        type=number(1, 100000, integer=True),
        default=100,
        help="perturbed starts (default 100)",
    )
    b.add_argument(
        "--seed", type=number(0, 2**32 - 1, integer=True), default=0, help="random seed (default 0)"
    )
    b.add_argument(
        "--max-steps",
        type=number(1, 10000, integer=True),
        default=40,
        help="steps a start may take to return (default 40)",
    )
    _add_plot(b, "the basin on the two coordinates")
    add_json(b)
    add_force(b)
    b.set_defaults(func=cmd_basin)
