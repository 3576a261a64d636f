"""``rotto walk five-mass``: the sagittal walk of section 5.3, from standing to a steady gait,
with its steps, energy tracking, torques, falls and the stride map's multipliers."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from walking.cli import walk_options as opt
from walking.cli.options import EXIT_FAILED, EXIT_OK, figure_file, jsonable, number, output
from walking.cli.resume import interrupted_walk, keep_interrupted, keep_streamed, walk_progress


def _constraint(args: argparse.Namespace, amplitude: float) -> Any:
    from walking.walkers.sagittal import constraint as c

    if args.gait:
        from ballistic.gait import Gait

        return c.from_gait(Gait.load(args.gait, args.group))
    if args.constraint == "reduced":
        return c.reduced_constraint(amplitude)
    if args.constraint == "compass":
        return c.compass_constraint(amplitude)[0]
    if args.constraint == "linear":
        return c.linear(amplitude)
    return c.sinusoidal(amplitude)


def _rows(m: dict[str, Any], result: Any) -> list[tuple[str, str]]:
    rows = [("status", f"{m['status']}: {m['message']}"), ("steps", str(m["steps"]))]
    st = m.get("steady")
    if st:
        rows += [
            (
                "steady from" if st["settled"] else "last steps from",
                f"{st['from_s']:.2f} s ({st['steps']} steps"
                + ("" if st["settled"] else "; not settled: their times spread")
                + ")",
            ),
            ("step time", f"{st['step_time_s']:.4f} s (spread {st['step_time_spread_s']:.2g} s)"),
            ("step length", f"{st['step_length_m']:.4f} m"),
            ("speed", f"{st['speed_m_s']:.4f} m/s"),
        ]
    en = m.get("energy")
    if en:
        rel = en["relative_error"]
        rows.append(
            (
                "energy",
                f"mean {en['mean_J']:.4g} J against the set point {en['setpoint_J']:.4g} J "
                f"(error {en['steady_error_J']:+.3g} J"
                + (f", {100 * rel:+.2f} %" if rel is not None else "")
                + f"; ripple {en['ripple_J']:.3g} J in a step)",
            )
        )
    if m.get("cost_of_transport") is not None:
        rows.append(("cost of transport", f"{m['cost_of_transport']:.3f}"))
    torques = ", ".join(f"{k} {v:.3g}" for k, v in m["max_torque_N_m"].items())
    rows.append(("largest torques [N m]", torques))
    g = m.get("ground")
    if g:
        rows.append(
            (
                "ground",
                f"{g['surface']}: static sink {1e3 * g['static_sink_m']:.2f} mm, deepest "
                f"{1e3 * g['max_depth_m']:.2f} mm, stance-foot creep {1e3 * g['max_creep_m']:.2f} "
                f"mm, peak normal force {g['peak_normal_force_N']:.0f} N, friction used "
                f"{100 * g['friction_used']:.0f} % (sliding {1e3 * g['sliding_s']:.1f} ms in all)",
            )
        )
    orbit = m.get("orbit")
    if orbit is not None:
        from walking.orbits import describe

        rows.append(("stride map", describe(orbit)))
    rows.append(("wall time", f"{m['wall_s']:.1f} s for {m['duration_s']:.1f} s walked"))
    return rows


#: the options that make a five-mass walk what it is: a walk resumes only the same request
#: (its duration may grow)
_REQUEST = (
    "gait", "group", "constraint", "energy", "schedule", "law", "direction", "ground",
    "amplitude", "knee_max", "push",
)  # fmt: skip


def cmd_walk(args: argparse.Namespace) -> int:
    energy = 1.0 if args.energy is None else args.energy
    from walking.walkers.sagittal.controller import KNEE_MAX, WalkParameters
    from walking.walkers.sagittal.walk import Walker, parse_schedule
    from walking.walkers.walker import parse_push

    resume = interrupted_walk(args, _REQUEST)
    if resume is None:
        output(args, args.save_log, "rotto.simlog")
    output(args, args.plot, "figure")
    output(args, args.family_plot, "figure")
    if args.family:
        from walking.walkers.sagittal.family import parse_family

        parse_family(args.family)  # bad text fails before the walk
    amplitude = math.radians(args.amplitude)
    params = WalkParameters(
        amplitude=amplitude,
        law=args.law,
        direction=args.direction,
        knee_max=KNEE_MAX[args.direction] if args.knee_max is None else math.radians(args.knee_max),
    )
    setpoint: Any = parse_schedule(args.schedule) if args.schedule else energy
    pushes = [parse_push(p) for p in args.push or ()]
    constraint = _constraint(args, amplitude)
    ground: Any = None
    if args.ground == "rigid":
        walker = Walker(setpoint, constraint, params)
    else:
        from walking.walkers.sagittal.compliant import CompliantWalker

        ground = CompliantWalker(setpoint, args.ground, constraint, params)
        walker = ground.rigid
    # a walk on rigid ground is measured as it goes and its log written as it goes: a walk
    # of hours runs at the memory of its last seconds
    writer = None
    if args.save_log and ground is None:
        from rotto_dyn.logfile import LogWriter

        writer = LogWriter(args.save_log, name="five-mass walk")
    try:
        return _walk_on(args, walker, ground, pushes, resume, writer)
    finally:
        if writer is not None:
            writer.discard()  # nothing left half-written (a no-op once it is complete)


def _walk_on(
    args: argparse.Namespace,
    walker: Any,
    ground: Any,
    pushes: list[Any],
    resume: Any,
    writer: Any,
) -> int:
    result = _run(args, walker, ground, pushes, resume, writer)
    m = _measured(args, walker, ground, result)
    _write(args, walker, ground, result, m, writer)
    m["summary"] = _summary(m)
    if args.compare:
        from walking.walkers.sagittal.thesis import rows

        m["thesis"] = [r.to_dict() for r in rows(m)]
    if args.json:
        print(json.dumps(jsonable(m), indent=2))
    else:
        _report(args, m, result)
    return EXIT_OK if result.status == "walking" else EXIT_FAILED


def _summary(m: dict[str, Any]) -> dict[str, Any]:
    from walking.walkers.sagittal.walk import walk_summary

    return walk_summary(m).to_dict()


def _run(
    args: argparse.Namespace,
    walker: Any,
    ground: Any,
    pushes: list[Any],
    resume: Any,
    writer: Any,
) -> Any:
    """The walk on rotto's engine, its log written as it goes (rigid ground); an interrupted
    walk's pieces kept to resume from."""
    from walking.walkers.engines import WalkInterrupted

    bar, progress = walk_progress(args)
    try:
        if ground is not None:
            return ground.run(args.duration, pushes=pushes, progress=progress)
        return walker.run(
            args.duration,
            pushes=pushes,
            progress=progress,
            resume=resume.pieces() if resume is not None else None,
            tail=True,
            sink=writer.append if writer is not None else None,
        )
    except WalkInterrupted as stop:
        bar.close()
        if writer is not None:
            keep_streamed(args, writer, stop.t, resume, _REQUEST)
        else:
            rigid = args.ground == "rigid"
            cannot = (
                None if rigid else f"on the {args.ground} ground (only rigid-ground walks resume)"
            )
            keep_interrupted(args, stop.log, _REQUEST, "five-mass walk", cannot=cannot)
        raise stop.interrupt from None
    finally:
        bar.close()


def _measured(args: argparse.Namespace, walker: Any, ground: Any, result: Any) -> dict[str, Any]:
    """The walk's metrics, with its constraint, the stride map's fixed point (rigid ground,
    unless ``--no-orbit``) and the family of gaits (``--family``)."""
    m = dict(result.metrics)
    m["constraint"] = {
        "source": walker.constraint.source,
        "max_error_rad": walker.constraint.max_error,
    }
    if ground is not None:
        m["orbit_note"] = "the stride map is computed on the rigid ground only"
    elif not args.no_orbit and result.status == "walking":
        from walking.walkers.sagittal.family import walk_cycle

        if not args.json and not args.quiet:
            print("finding the stride map's fixed point ...", file=sys.stderr)
        m.update(walk_cycle(walker, result))
    if args.family:
        if ground is not None or result.status != "walking":
            m["family"] = {"message": "a family continues a walk on the rigid ground only"}
        else:
            from walking.walkers.sagittal.family import family_both_ways, parse_family

            if not args.json and not args.quiet:
                print("following the gait family ...", file=sys.stderr)
            family = family_both_ways(walker, result, parse_family(args.family))
            m["family"] = {"rows": family}
            if args.family_plot:
                from walking.viz.walk import family_figure

                family_figure(family, args.family_plot, "five-mass gaits by energy set point")
    return m


def _write(
    args: argparse.Namespace, walker: Any, ground: Any, result: Any, m: dict[str, Any], writer: Any
) -> None:
    """The figure (``--plot``) and the log (``--save-log``: closed as streamed, or written
    whole from a compliant ground's world log)."""
    if args.plot:
        from walking.viz.walk import walk_figure

        where = "" if ground is None else " on " + args.ground
        walk_figure(result, walker, args.plot, f"five-mass walk{where}: {result.message}")
    if writer is not None:
        log = result.log
        writer.close(log.status, log.message, log.wall_s, log.rhs_evals, jsonable(m), log.extras)
    elif args.save_log:
        from rotto_dyn.logfile import save_log

        log = result.world_log if result.world_log is not None else result.log
        save_log(args.save_log, log, name=f"five-mass walk on {args.ground}", metrics=jsonable(m))


def _report(args: argparse.Namespace, m: dict[str, Any], result: Any) -> None:
    """The walk's figures as text: its rows, pushes, segments, family, the thesis's table."""
    rows = _rows(m, result)
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    for push in m.get("pushes", ()):
        detail = (
            f"recovered after {push['steps']} disturbed steps ({push['time_s']:.2f} s)"
            if push.get("recovered")
            else push["message"]
        )
        print(f"  push {push['impulse_N_s']:+g} N s at {push['t_s']:g} s: {detail}")
    for seg in m["segments"]:
        if "step_time_s" in seg:
            print(
                f"  set point {seg['setpoint_J']:g} J from {seg['from_s']:g} s: step "
                f"{seg['step_time_s']:.4f} s, {seg['step_length_m']:.4f} m, "
                f"{seg['speed_m_s']:.4f} m/s (last {seg['steps']} steps)"
            )
    _report_family(m.get("family", {}))
    if args.compare:
        from walking.walkers.sagittal.thesis import table

        print("\nbeside the thesis (section 5.3):\n" + table(m))
    for what, path in (
        ("figure", args.plot),
        ("family figure", args.family_plot if "rows" in m.get("family", {}) else None),
        ("log", args.save_log),
    ):
        if path:
            print(f"wrote {what} {path}")


def _report_family(fam: dict[str, Any]) -> None:
    if "rows" in fam:
        print("\ngait family (stride map's fixed point at each set point):")
        print("  H_s [J]  step [s]  length [m]  speed [m/s]  |lambda|max  mean H [J]  ground")
        for r in fam["rows"]:
            if r.get("converged"):
                print(
                    f"  {r['setpoint_J']:7.3g}  {r['period_s']:8.4f}"
                    f"  {r['step_length_m']:10.4f}  {r['speed_m_s']:11.4f}"
                    f"  {r['spectral_radius']:11.3g}"
                    f"  {r['mean_energy_J']:10.3g}  {r['ground']}"
                )
            else:
                print(f"  {r['setpoint_J']:7.3g}  no gait: {r.get('message', '')}")
    elif fam:
        print(fam["message"])


def add_commands(sub: argparse._SubParsersAction) -> None:
    w = sub.add_parser(
        "walk",
        help="sagittal walking of the five-mass biped (section 5.3), 3-D walking of ROTTO "
        "(section 5.4.2)",
        description="Walk a biped from standing under an energy law. `rotto walk five-mass`: "
        "the sagittal walk of section 5.3; `rotto walk rotto`: ROTTO in 3-D (section 5.4.2). "
        "Each takes only the options it uses (`rotto walk five-mass --help`, `rotto walk "
        "rotto --help`). Exit 1 when the robot falls or the set point is out of its reach.",
    )
    walkers = w.add_subparsers(dest="robot", required=True, metavar="ROBOT")
    _five_mass_parser(walkers)
    from walking.cli.walk3d import add_parser

    add_parser(walkers)


def _five_mass_parser(walkers: argparse._SubParsersAction) -> None:
    five = walkers.add_parser(
        "five-mass",
        help="the five-mass biped of section 5.3, sagittal",
        description="Walk the five-mass biped of section 5.3 from standing: position loops "
        "on every joint but the passive support, the knee function (4.16), the step "
        "constraint f_sri (4.17) from a ballistic step, the body set point (4.18) and an "
        "energy law (4.20). Reports step time, step length, speed, energy tracking, "
        "torques, cost of transport, a fall if there is one, and the stride map's fixed "
        "point and Floquet multipliers at the last set point. Exit 1 when the robot falls, "
        "or when the energy stays beyond the law's full lean below the set point (a set "
        "point out of the walker's reach: status 'out of reach').",
    )
    opt.step_source(
        five,
        "a gait file whose step gives the constraint (its stored one, or a fit to its samples: "
        "a step of compass, five_mass or five_link)",
    )
    opt.energy(five, "1")
    opt.law(
        five,
        ["thesis", "integral"],
        "thesis",
        "the thesis's proportional law (4.20), or ours with integral action, which "
        "reaches its set point (default thesis)",
    )
    _five_mass_gait(five)
    opt.duration(five, 30.0)
    opt.pushes(
        five,
        "T:N[:DEG]",
        "a horizontal push on the torso of N [N s] at T [s], forward or DEG 180 backward (the "
        "walk is planar: no other direction) (repeatable)",
    )
    opt.outputs(five)
    _five_mass_after(five)
    opt.common(five)
    five.set_defaults(func=cmd_walk)


def _five_mass_gait(five: argparse.ArgumentParser) -> None:
    """The five-mass gait's options: direction, ground, amplitude, swing knee."""
    five.add_argument(
        "--direction",
        choices=["forward", "backward"],
        default="forward",
        help="walk forward (knee factor 1.1 in (4.17)) or backward (0.9) (default forward)",
    )
    five.add_argument(
        "--ground",
        choices=["rigid", "wood", "carpet"],
        default="rigid",
        help="rigid ground (impacts, default), or the compliant wood or carpet of "
        "urdf/parameters.toml (spring-damper feet, no impact map; the stride map is not "
        "computed there)",
    )
    five.add_argument(
        "--amplitude",
        type=number(0.0, 60.0, lo_open=True),
        default=20.0,
        metavar="DEG",
        help="inter-leg amplitude phi_2max [deg] (section 5.3: 20)",
    )
    five.add_argument(
        "--knee-max",
        type=number(0.0, 90.0, lo_open=True),
        default=None,
        metavar="DEG",
        help="the swing knee's flexion kappa_max of (4.16) [deg] (default 40 forward, 10 "
        "backward: not given by the thesis; backward, a bent knee slips the stance foot)",
    )


def _five_mass_after(five: argparse.ArgumentParser) -> None:
    """What follows a five-mass walk: its stride map, the thesis's table, the family."""
    five.add_argument(
        "--no-orbit", action="store_true", help="skip the stride map's fixed point (minutes)"
    )
    opt.compare(
        five,
        "the thesis's step times and speeds (section 5.3) beside the walk's: its first "
        "set point against the thesis's first regime, its second against the one after "
        "the increase (use --schedule for both)",
    )
    five.add_argument(
        "--family",
        metavar="A:B:STEP",
        help="after the walk, follow its gait to the set points A, A+STEP, ..., B [J] "
        "(down and up from the walk's own; the stride map's fixed point and multipliers at "
        "each, 8 s of walking between them; rigid ground only)",
    )
    five.add_argument(
        "--family-plot", type=figure_file, metavar="FILE", help="figure of the family"
    )
