"""``rotto walk rotto``: ROTTO walking in 3-D (section 5.4.2), on rotto's ground or MuJoCo's,
with the section's measures and, with ``--compare``, the thesis's figures beside them."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from walking.cli import walk_options as opt
from walking.cli.options import EXIT_FAILED, EXIT_OK, jsonable, number, output

#: the options that make a ROTTO walk what it is: a walk resumes only the same request
_REQUEST = (
    "gait", "group", "constraint", "library", "step_length", "step_time", "energy", "schedule",
    "law", "ground", "push", "speed", "slope", "turn", "armature",
)  # fmt: skip


def cmd_walk_rotto(args: argparse.Namespace) -> int:
    import time

    from walking.cli.resume import interrupted_walk
    from walking.walkers.walker import parse_push

    resume = interrupted_walk(args, _REQUEST) if args.engine == "rotto" else None
    if resume is None:
        output(args, args.save_log, "rotto.simlog")
    output(args, args.plot, "figure")
    pushes = [parse_push(p) for p in args.push or ()]
    walker, step, plan = _walker(args)
    wall0 = time.perf_counter()
    run = _run(args, walker, pushes, resume, wall0)
    m = _metrics(args, run, step, plan, time.perf_counter() - wall0)
    _write(args, run, m)
    if args.json:
        print(json.dumps(jsonable(m), indent=2))
    else:
        _print(m, args)
    return EXIT_OK if m["status"] == "walking" else EXIT_FAILED


#: the frontal law of each ``--law``
LAWS = {"thesis": "intuitive", "optimal": "optimal", "integral": "reaching"}


def _walker(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """ROTTO's walker of the request (its step from the library, a speed command, a gait
    file or a constraint; its turn, ground and slope), the library step and the speed plan
    (None where not asked for)."""
    from walking.walkers.sagittal.walk import parse_schedule
    from walking.walkers.spatial import Rotto3D
    from walking.walkers.spatial.walk import RottoWalker

    energy = 1.5 if args.energy is None else args.energy
    setpoint: Any = parse_schedule(args.schedule) if args.schedule else energy
    plan = _speed_plan(args)
    step = plan.steps[0] if plan is not None else _library_step(args)
    constraint = step.constraint if step is not None else _constraint(args)
    shape = step.shape() if step is not None else None
    if args.turn:
        from dataclasses import replace

        from walking.walkers.spatial.controller import StepShape
        from walking.walkers.spatial.frontal import HALF_SWING

        turn = math.radians(args.turn) * HALF_SWING  # a step's share of the rate
        shape = replace(shape, turn=turn) if shape is not None else StepShape(turn=turn)
    if not (args.json or args.quiet):
        if plan is not None:
            print(f"speed command: {plan.describe()}", file=sys.stderr)
        elif step is not None:
            print(f"{step.describe()} ({_asked(args, step)})", file=sys.stderr)
    robot = Rotto3D(args.ground, slope=math.radians(args.slope), armature=args.armature)
    law = LAWS[args.law]
    walker = RottoWalker.of(robot, setpoint, law=law, constraint=constraint, shape=shape, plan=plan)
    return walker, step, plan


def _run(
    args: argparse.Namespace, walker: Any, pushes: list[Any], resume: Any, wall0: float
) -> Any:
    """The walk on the engine of ``--engine``, measured; an interrupted walk on rotto's
    engine kept to resume from."""
    import time

    from walking.cli.resume import keep_interrupted, walk_progress
    from walking.walkers.engines import RottoEngine, WalkInterrupted, engine

    if not (args.json or args.quiet):
        print(
            f"walking ROTTO for {args.duration:g} s on {args.engine}'s ground (about "
            f"{5 if args.engine == 'rotto' else 3} s of wall time a second) ...",
            file=sys.stderr,
        )
    bar, progress = walk_progress(args)
    try:
        runner = engine(args.engine, walker)
        if isinstance(runner, RottoEngine):
            resumed = resume.log() if resume is not None else None
            log = runner.run(walker, args.duration, pushes, progress, resumed)
        else:
            log = runner.run(walker, args.duration, pushes, progress)
        return walker.measure(log, pushes)
    except WalkInterrupted as stop:
        bar.close()
        keep_interrupted(args, stop.log, _REQUEST, "ROTTO 3-D walk (rotto)")
        raise stop.interrupt from None
    except KeyboardInterrupt:
        bar.close()
        written = [f for f in (args.save_log, args.plot) if f]
        print(
            f"walk stopped after {time.perf_counter() - wall0:.1f} s of wall time; "
            + (f"nothing written to {', '.join(written)} " if written else "nothing written ")
            + "(a walk on MuJoCo's engine is one run: it starts again from standing)",
            file=sys.stderr,
            flush=True,
        )
        raise
    finally:
        bar.close()


def _metrics(
    args: argparse.Namespace, run: Any, step: Any, plan: Any, wall_s: float
) -> dict[str, Any]:
    """The walk's measures (:func:`walking.walkers.spatial.measures.summary`), with the request's,
    the library step's and the speed command's, the walkers' common summary and, with
    ``--compare``, the thesis's table."""
    from walking.walkers.spatial.measures import speed_tracking, summary, thesis_rows, walk_summary

    m = summary(run, args.engine, wall_s)
    m["law"] = LAWS[args.law]
    m["constraint"] = run.constraint
    if step is not None:
        m["library_step"] = {
            "key": step.row["key"],
            "step_length_m": step.step_length,
            "step_time_s": step.step_time,
            "amplitude_deg": math.degrees(step.constraint.amplitude),
            "energy_J": float(step.row["energy"]),
            "distance_grid": step.distance,
            "walked_over_library_step": m["step_length_m"] / step.step_length
            if m.get("step_length_m")
            else math.nan,
        }
    if plan is not None:
        m["speed_command"] = speed_tracking(run, plan)
    m["ground"] = args.ground
    m["slope_deg"] = args.slope
    m["turn_deg_s"] = args.turn
    m["armature_kg_m2"] = args.armature
    m["summary"] = walk_summary(m).to_dict()
    if args.compare:
        m["thesis"] = [r.to_dict() for r in thesis_rows(m)]
    return m


def _write(args: argparse.Namespace, run: Any, m: dict[str, Any]) -> None:
    if args.plot:
        from walking.viz.walk3d import walk3d_figure

        walk3d_figure(run, args.plot, f"ROTTO 3-D walk ({args.engine}): {m['status']}")
    if args.save_log:
        from rotto_dyn.logfile import save_log

        save_log(
            args.save_log, run.log, name=f"ROTTO 3-D walk ({args.engine})", metrics=jsonable(m)
        )


def _library_step(args: argparse.Namespace) -> Any:
    """The step of ``--library`` (None without it); ``--step-length``/``--step-time``
    without ``--library`` is a usage error."""
    if not args.library:
        given = [f for f, v in (("--step-length", args.step_length), ("--step-time",
                 args.step_time)) if v is not None]  # fmt: skip
        if given:  # a usage error (exit 2)
            args._parser.error(f"{' and '.join(given)} choose a step from --library LIB")
        return None
    from walking.walkers.spatial.library_steps import library_step

    return library_step(args.library, args.step_length, args.step_time)


def _speed_plan(args: argparse.Namespace) -> Any:
    """The speed command of ``--speed`` through ``--library`` (None without it); ``--speed``
    without ``--library``, or with ``--step-length`` (the command sets the steps' lengths),
    is a usage error."""
    if args.speed is None:
        return None
    if not args.library:
        args._parser.error("--speed takes its steps from --library LIB")
    if args.step_length is not None:
        args._parser.error("--speed sets the steps' lengths: leave out --step-length")
    from walking.walkers.spatial.library_steps import speed_plan

    return speed_plan(args.library, args.speed, args.step_time)


def _asked(args: argparse.Namespace, step: Any) -> str:
    asked = [f"{k} {v:g}" for k, v in (("step length", args.step_length), ("step time",
             args.step_time)) if v is not None]  # fmt: skip
    what = "asked " + ", ".join(asked) if asked else "asked the defaults: 9 cm, 0.35 s"
    return f"{what}; {step.distance:.2g} grid spacings away"


def _constraint(args: argparse.Namespace) -> Any:
    """The step constraint ``f`` of (4.21): from ``--gait`` (a ROTTO ladder step, or a
    planar biped's step), ``--constraint``, or the default (the walk's own)."""
    from walking.walkers.sagittal import constraint as c
    from walking.walkers.spatial.controller import STEP_AMPLITUDE

    if args.gait:
        from ballistic.gait import Gait

        gait = Gait.load(args.gait, args.group)
        return c.rotto_step_constraint(gait) if gait.model == "rotto" else c.from_gait(gait)
    if args.constraint in (None, "reduced"):
        return None
    if args.constraint == "compass":
        return c.compass_constraint(STEP_AMPLITUDE)[0]
    return c.linear(STEP_AMPLITUDE) if args.constraint == "linear" else c.sinusoidal(STEP_AMPLITUDE)


def _rows(m: dict[str, Any]) -> list[tuple[str, str]]:
    """The walk's figures as (name, text) rows."""
    rows = [
        ("status", f"{m['status']}: {m['message']}"),
        (
            "engine",
            f"{m['engine']} ("
            + (
                "rotto's " + m["ground"]
                if m["engine"] == "rotto"
                else "MuJoCo's contact, " + m["ground"] + "'s friction"
            )
            + (f", sloping {m['slope_deg']:+g} deg" if m.get("slope_deg") else "")
            + f"), frontal law {m['law']}",
        ),
        ("step shape f", m["constraint"]),
        ("steps", f"{m['forward_steps']} forward of {m['support_changes']} support changes"),
        ("distance", f"{m['distance_m']:.3f} m"),
        (
            "speed",
            f"{m['speed_m_s']:.4f} m/s ({3.6 * m['speed_m_s']:.3f} km/h) from "
            f"{m['steady_from_s']:.1f} s",
        ),
    ]
    if "step_length_m" in m:
        rows += [
            ("step length", f"{100 * m['step_length_m']:.2f} cm"),
            ("foot lift", f"{100 * m['foot_lift_m']:.2f} cm"),
            ("swing knee", f"{m['knee_deg']:.1f} deg"),
        ]
    rows += [
        ("support leg", f"{m['support_leg_deg']:.2f} deg from the vertical (sagittal, at most)"),
        ("frontal angle", f"{m['max_frontal_deg']:.2f} deg at most"),
        ("energy", f"mean {m['mean_energy_J']:.4g} J"),
        (
            "heading",
            f"{m['yaw_end_deg']:+.2f} deg at the end, turning {m['yaw_rate_deg_s']:+.3g} deg/s"
            + (f" (asked {m['turn_deg_s']:+g})" if m.get("turn_deg_s") else ""),
        ),
        ("wall time", f"{m['wall_s']:.1f} s for {m['duration_s']:.1f} s walked"),
    ]
    return rows + _schedule_rows(m)


def _schedule_rows(m: dict[str, Any]) -> list[tuple[str, str]]:
    """Rows of the set points' segments, the speed command and the pushes."""
    rows = []
    for g in m.get("segments", ()):
        speed = "-" if g["speed_m_s"] is None else f"{g['speed_m_s']:.4f} m/s"
        step = "-" if g["step_length_m"] is None else f"{100 * g['step_length_m']:.2f} cm"
        rows.append(
            (
                "set point",
                f"{g['setpoint_J']:g} J from {g['from_s']:g} s: over "
                f"{g['window_s']:g}-{g['to_s']:g} s speed {speed}, steps {step}",
            )
        )
    for g in m.get("speed_command", ()):
        speed = "-" if g["speed_m_s"] is None else f"{g['speed_m_s']:.4f} m/s"
        verdict = (
            "-"
            if g["error"] is None
            else f"{100 * g['error']:+.1f} %: " + ("tracked" if g["tracked"] else "NOT tracked")
        )
        rows.append(
            (
                "speed command",
                f"{g['commanded_m_s']:g} m/s from {g['from_s']:g} s (library step "
                f"{100 * g['library_step_length_m']:.3g} cm): over {g['window_s']:g}-"
                f"{g['to_s']:g} s {speed}, {verdict} (within 20 %)",
            )
        )
    for p in m.get("pushes", ()):
        if p["outcome"] == "fell":
            detail = f"fell {p['fell_after_s']:.2f} s after it"
        elif p["outcome"] == "walked on":
            detail = f"walked on, {p['steps_after']} forward steps after it"
        else:
            detail = p["outcome"]
        rows.append(
            (
                "push",
                f"{p['impulse_N_s']:+g} N s at {p['t_s']:g} s, {p['direction_deg']:g} deg from "
                f"the heading: {detail}",
            )
        )
    return rows


def _print(m: dict[str, Any], args: argparse.Namespace) -> None:
    rows = _rows(m)
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    if "thesis" in m:
        print("\nbeside the thesis (section 5.4.2):")
        print(f"  {'quantity':<16} {'ours':>10} {'thesis':>8} {'difference':>11}  verdict (30 %)")
        for r in m["thesis"]:
            ours = "-" if r["ours"] is None else f"{r['ours']:.4g}"
            diff = "-" if r["difference"] is None else f"{100 * r['difference']:+.1f} %"
            why = f": {r['why']}" if r["why"] else ""
            print(
                f"  {r['quantity']:<16} {ours:>10} {r['thesis']:>8g} {diff:>11}  "
                f"{r['verdict']}{why}"
            )
    for what, path in (("figure", args.plot), ("log", args.save_log)):
        if path:
            print(f"wrote {what} {path}")


def add_parser(walkers: argparse._SubParsersAction) -> None:
    """``rotto walk rotto``'s parser, under ``rotto walk``'s."""
    rotto = walkers.add_parser(
        "rotto",
        help="ROTTO in 3-D (section 5.4.2), on rotto's ground or MuJoCo's",
        description="Walk ROTTO in 3-D from standing: it rocks on its soles under a frontal "
        "energy law and the sagittal step follows the rocking, (4.21)-(4.22). Reports "
        "steps, step length, foot lift, knee bend, support-leg angle, speed and energy, on "
        "rotto's ground or MuJoCo's (--engine). Exit 1 when the robot falls.",
    )
    opt.step_source(
        rotto,
        "a gait file whose step gives the constraint: a ROTTO step of rotto ballistic ladder "
        "(its support angle centred), or a planar biped's step (compass, five_mass, "
        "five_link)",
        library=True,
    )
    opt.energy(rotto, "1.5, reached along a 3 s ramp")
    opt.law(
        rotto,
        ["thesis", "optimal", "integral"],
        "integral",
        "the thesis's frontal law (3.83), its optimal frontal law (3.80)-(3.81), or ours "
        "with integral action, which reaches its set point (default integral)",
    )
    _where(rotto)
    opt.duration(rotto, 20.0)
    opt.pushes(
        rotto,
        "T:N[:DEG]",
        "a horizontal push on the torso of N [N s] at T [s], forward or DEG from the "
        "heading, 90 to the robot's left (repeatable)",
    )
    opt.outputs(rotto)
    opt.compare(rotto, "the thesis's figures of section 5.4.2 beside the walk's")
    opt.common(rotto)
    rotto.set_defaults(func=cmd_walk_rotto)


def _where(rotto: argparse.ArgumentParser) -> None:
    """Where ROTTO walks: the engine, the ground, a turn and a slope."""
    rotto.add_argument(
        "--engine",
        choices=["rotto", "mujoco"],
        default="rotto",
        help="rotto's simulator and ground, or MuJoCo's (the independent cross-check, "
        "`pip install rotto[mujoco]`) (default rotto)",
    )
    rotto.add_argument(
        "--ground",
        choices=["wood", "carpet"],
        default="wood",
        help="the compliant wood (default) or carpet of urdf/parameters.toml (on rotto's "
        "carpet it falls within 3 s: one sole there is softer in pitch, 121 N m/rad, than "
        "gravity topples the robot held on it, 132 N m/rad; MuJoCo takes carpet's friction "
        "only)",
    )
    rotto.add_argument(
        "--turn",
        type=number(-20.0, 20.0),
        default=0.0,
        metavar="DEG_PER_S",
        help="turn at this yaw rate [deg/s], to the left for a positive rate (beyond the "
        "thesis): each step's swing foot is placed turned by the rate times the 0.5 s "
        "stance and the support hip turns the pelvis after it (default 0)",
    )
    rotto.add_argument(
        "--armature",
        type=number(0.0, 10.0),
        default=0.0,
        metavar="KG_M2",
        help="each leg motor's rotor inertia through its gearbox [kg m^2], on both engines "
        "(default 0: the thesis gives none; BENCHMARKS.md says what 0.01 and 0.1 change)",
    )
    rotto.add_argument(
        "--slope",
        type=number(-10.0, 10.0),
        default=0.0,
        metavar="DEG",
        help="the ground rises by DEG ahead (downhill for a negative DEG): gravity tilted, "
        "the energy's potential the height above the ground (default 0)",
    )
