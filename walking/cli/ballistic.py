"""``rotto ballistic solve|ladder``: a ballistic step, and the DOF ladder."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ballistic.dofsets import stage_stance
from ballistic.gait import FORMAT as GAIT_FORMAT
from rotto_dyn.errors import RottoError
from rotto_dyn.files import check_output
from rotto_dyn.stance import StanceModel
from walking.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    add_force,
    add_json,
    add_output,
    add_robot,
    add_side,
    number,
    output_gait,
    robot_from_args,
    same_command,
)

if TYPE_CHECKING:
    from ballistic.budget import Budget
    from ballistic.feasibility import FeasibilityReport
    from ballistic.gait import Gait
    from ballistic.ladder import Stage
    from ballistic.problem import BVPResult, StepProblem
    from ballistic.solve import SolveSettings


def _angles(text: str | None, n: int, what: str) -> np.ndarray | None:
    if text is None:
        return None
    parts = [p for p in text.replace(",", " ").split() if p]
    try:
        deg = np.array([float(p) for p in parts])
    except ValueError:
        raise RottoError(f"{what}: expected {n} numbers in degrees, got {text!r}") from None
    if deg.size != n:
        raise RottoError(f"{what}: expected {n} angles in degrees, got {deg.size}")
    if not np.all(np.isfinite(deg)) or np.any(np.abs(deg) > 360.0):
        raise RottoError(f"{what}: angles must be finite and within +-360 deg, got {text!r}")
    return np.radians(deg)


def _vector(values: np.ndarray, names: list[str], unit: str) -> str:
    """``name = value`` pairs, one vector labelled by its coordinates."""
    return ", ".join(f"{n} {v:+.4f}" for n, v in zip(names, values, strict=True)) + f" [{unit}]"


_ABSOLUTE = ["psi", "alpha1", "alpha2", "beta1", "beta2"]


def _problem(args: argparse.Namespace) -> StepProblem:
    from ballistic.problem import StepProblem
    from rotto_dyn.mirror import leg_swapped

    robot = robot_from_args(args)
    if not robot.is_biped:
        why = robot.spec.sources.get("feet")
        raise RottoError(
            f"{args.model} has no feet"
            + (f" ({why})" if why else "")
            + "; ballistic steps need a robot on two feet: name them with --foot left=FRAME "
            "--foot right=FRAME (a floating base)"
        )
    if args.bent_knee is not None:
        return _bent_knee_problem(args, robot)
    if args.q0 is None and args.qT is None and not args.absolute:
        return _posture_problem(args, robot)
    if args.step_length is not None or args.height is not None:
        raise RottoError("--step-length and --height set q0 and qT: leave out --q0 and --qT")
    stance = stage_stance(robot, args.side, args.dofs) if args.dofs else robot.stance(args.side)
    n = stance.nv
    to_model = None
    if args.absolute:
        from ballistic.fivelink import FiveLinkStep

        if args.model not in ("five_link", "five_mass") or args.side != "left":
            raise RottoError(
                "--absolute reads the thesis's [psi, alpha1, alpha2, beta1, beta2] "
                "of the planar five-link models, left stance"
            )
        to_model = FiveLinkStep(args.model).from_absolute
    q0 = _angles(args.q0, n, "--q0")
    if q0 is None:
        raise RottoError(f"--q0 is required: {n} angles in degrees, order {stance.joint_names}")
    qT = _angles(args.qT, n, "--qT")
    if to_model is not None:
        q0 = to_model(q0)
        qT = None if qT is None else to_model(qT)
    if qT is None:
        qT = leg_swapped(stance, q0)
    return StepProblem(stance, q0, qT, 0.5 if args.T is None else args.T)


def _posture_problem(args: argparse.Namespace, robot: Any) -> StepProblem:
    """No ``--q0``: the ladder's boundary posture of the robot (both feet on the ground
    ``--step-length`` apart, :func:`ballistic.ladder.plan`) in the stage ``--dofs`` (default
    the first)."""
    from ballistic.dofsets import stages
    from ballistic.ladder import LadderGoals, lift, plan
    from ballistic.problem import StepProblem
    from rotto_dyn.mirror import leg_swapped

    goals = LadderGoals(
        step_length=args.step_length,
        start_step_length=args.step_length,
        height=0.95 if args.height is None else args.height,
        step_time=args.T,
    )
    p = plan(robot, args.side, goals)
    size = p.goal
    if robot.name == "rotto" and args.step_length is not None:
        raise RottoError("ROTTO's boundary postures are the thesis's: use --bent-knee HALF TILT")
    dofs = args.dofs if args.dofs is not None else stages(robot)[0].name
    stance = stage_stance(robot, args.side, dofs, reference=p.lock)
    q0 = lift(p.stance, stance, p.posture(size, 0.0))
    T = p.T if args.T is None else args.T
    return StepProblem(stance, q0, leg_swapped(stance, q0), T)


def _bent_knee_problem(args: argparse.Namespace, robot: Any) -> StepProblem:
    """``--bent-knee HALF TILT``: the ladder's boundary posture of ROTTO (both soles flat,
    the knees flexed forward, the swing ankle locked to keep its sole flat)."""
    from ballistic.ladder import bent_knee_posture, lift, swing_ankle_lock
    from ballistic.problem import StepProblem
    from rotto_dyn.mirror import leg_swapped

    if robot.name != "rotto" or args.dofs is None:
        raise RottoError(
            "--bent-knee builds ROTTO's ladder boundary: use --model rotto --dofs N (another "
            "robot's: --step-length and --height)"
        )
    if args.q0 is not None or args.qT is not None or args.absolute:
        raise RottoError("--bent-knee sets q0 and qT; leave out --q0, --qT and --absolute")
    half, tilt = (math.radians(x) for x in args.bent_knee)
    lock = swing_ankle_lock(robot, args.side, tilt)
    st5 = stage_stance(robot, args.side, 5, reference=lock)
    stance = stage_stance(robot, args.side, args.dofs, reference=lock)
    q0 = lift(st5, stance, bent_knee_posture(st5, half, tilt, 0.0))
    return StepProblem(stance, q0, leg_swapped(stance, q0), 0.5 if args.T is None else args.T)


def cmd_solve(args: argparse.Namespace) -> int:
    from ballistic.budget import Budget
    from ballistic.solve import solve_step

    # the budget runs from here: building the problem is part of the command's time
    budget = Budget(args.timeout)
    output_gait(args, args.output, "step")
    if args.contact and not args.feasible:
        raise RottoError("--contact adds constraints to --feasible; pass both")
    if args.feasible and args.solver not in ("auto", "ipopt"):
        raise RottoError(
            f"--feasible uses the IPOPT route; it cannot go with --solver {args.solver}"
        )
    problem = _problem(args)
    if not args.json:
        print(
            f"solving {problem.body.name}: T = {problem.T} s, strategy {args.solver}, "
            f"coordinates {problem.body.coordinate_names}",
            file=sys.stderr,
        )
    res = solve_step(problem, args.solver, _solve_settings(args), budget=budget)
    gait, report, unchecked = _replay_and_check(problem, res, budget)
    ok = res.converged and not unchecked
    summary = _solve_summary(args, problem, res, report, unchecked)
    if ok and args.output:
        assert gait is not None
        group = gait.save(args.output, overwrite=True)
        summary.update(
            output=str(args.output),
            group=group,
            energy_J=float(gait.energy[0]),
            energy_drift=gait.energy_drift(),
        )
    # the command's time, with the gait's replay, its feasibility report and the file
    summary["command_wall_s"] = budget.elapsed()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_solve(args, problem, res, report, unchecked, summary, budget)
    return EXIT_OK if ok else EXIT_FAILED


def _solve_settings(args: argparse.Namespace) -> SolveSettings:
    """The solver settings of ``rotto ballistic solve``'s options."""
    from ballistic.solve import SolveSettings

    return SolveSettings(
        segments=args.segments,
        jacobian=args.jacobian,
        max_nfev=args.max_nfev,
        timeout_s=args.timeout,
        feasible=args.feasible,
        clearance=args.clearance,
        contact=args.contact,
    )


def _replay_and_check(
    problem: StepProblem, res: BVPResult, budget: Budget
) -> tuple[Gait | None, FeasibilityReport | None, str]:
    """The gait of a converged solution and its feasibility report, or (the budget ran out
    while it was replayed and checked) None and why: ``(gait, report, unchecked)``."""
    from ballistic.errors import SolveTimeoutError
    from ballistic.feasibility import feasibility
    from ballistic.gait import Gait

    if not res.converged:
        return None, None, ""
    try:
        gait = Gait.from_solution(problem, res, name="step", replay="auto", budget=budget)
        report = feasibility(gait, budget=budget)
    except SolveTimeoutError as exc:
        return None, None, f"{exc}: the solution found was not replayed and checked"
    gait.extras["feasibility"] = report.as_dict()
    return gait, report, ""


def _solve_summary(
    args: argparse.Namespace,
    problem: StepProblem,
    res: BVPResult,
    report: FeasibilityReport | None,
    unchecked: str,
) -> dict[str, Any]:
    """What ``rotto ballistic solve --json`` prints (but the file written and the
    command's time)."""
    spent = bool(res.extras["budget"]["spent"]) or bool(unchecked)
    summary = {
        "converged": res.converged,
        "feasible": None if report is None else report.feasible,
        # inf when nothing was replayed: null, as JSON has no infinity
        "residual_norm": res.residual_norm if math.isfinite(res.residual_norm) else None,
        "v0_rad_s": dict(zip(problem.body.coordinate_names, res.v0.tolist(), strict=True)),
        "T_s": res.T,
        "step_length_m": problem.step_length if isinstance(problem.body, StanceModel) else None,
        "wall_s": res.wall_s,
        "budget_s": args.timeout,
        "budget_spent": spent,
        "longest_iteration_s": float(res.extras["budget"]["longest_iteration_s"]),
        "nfev": res.nfev,
        "njev": res.njev,
        "solver": res.solver,
        "message": unchecked or res.message,
        "attempts": res.extras.get("attempts", []),
        "problem": problem.describe(),
    }
    if args.absolute:
        from ballistic.fivelink import FiveLinkStep

        absolute = FiveLinkStep(args.model).to_absolute(res.v0)
        summary["v0_absolute_rad_s"] = dict(zip(_ABSOLUTE, absolute.tolist(), strict=True))
    if report is not None:
        summary["feasibility"] = report.as_dict()
    return summary


def _print_solve(
    args: argparse.Namespace,
    problem: StepProblem,
    res: BVPResult,
    report: FeasibilityReport | None,
    unchecked: str,
    summary: dict[str, Any],
    budget: Budget,
) -> None:
    """``rotto ballistic solve``'s report for a reader (``unchecked``: why a solution found
    was not replayed and checked)."""
    spent, longest = summary["budget_spent"], summary["longest_iteration_s"]
    ok = res.converged and not unchecked
    state = "converged" if res.converged else "NOT converged"
    if spent and not res.converged:
        state += " within the time budget"
    # with the longest iteration once the budget stopped a solve: how much of a
    # longer budget one more iteration takes
    took = f"budget {args.timeout:g} s" + (
        f", longest solver iteration {longest:.3g} s" if spent else ""
    )
    print(
        f"{state}: residual {res.residual_norm:.2e} rad, {res.nfev} residual and "
        f"{res.njev} Jacobian evaluations ({res.solver}), in {budget.elapsed():.2f} s "
        f"({took})"
    )
    print(
        "v(0), joint rates of the stance model:",
        _vector(res.v0, problem.body.coordinate_names, "rad/s"),
    )
    if summary["step_length_m"] is not None:
        print(f"step length (the swing foot's travel): {summary['step_length_m']:.4f} m")
    if "v0_absolute_rad_s" in summary:
        absolute = np.array(list(summary["v0_absolute_rad_s"].values()))
        print("v(0), absolute link rates (Fig. 5.5):", _vector(absolute, _ABSOLUTE, "rad/s"))
    if report is not None:
        print(report.summary())
    if not ok:
        print(f"reason: {summary['message']}")
        if unchecked:
            print("nothing written; a longer --timeout leaves time to check it")
        elif spent:
            print("a longer --timeout may find one")
    elif args.output:
        print(f"gait written to {args.output} (group {summary['group']})")


def _yes(flag: bool | None) -> str:
    return "-" if flag is None else ("yes" if flag else "NO")


def _stage_line(stage: Stage) -> str:
    r, rep = stage.result, stage.report
    line = (
        f"{stage.name:16s} {stage.dofs:4d} {_yes(r.converged):>9s} "
        f"{r.residual_norm:10.1e} {stage.energy if r.converged else float('nan'):10.3f} "
        f"{stage.wall_s:8.1f} "
        f"{_yes(None if rep is None else not set(rep.failed_checks) & _LIMITS):>7s} "
        f"{_yes(None if rep is None else 'clearance' not in rep.failed_checks):>6s} "
        f"{_yes(None if rep is None else not set(rep.failed_checks) & _WRENCH):>6s} "
        f"{_yes(None if rep is None else rep.feasible):>8s}"
    )
    if rep is not None:
        line += "".join(f"\n{'':21s}- {f}" for f in rep.failures)
    else:  # not converged, or the budget ran out before its replay
        line += f"\n{'':21s}- {r.message}"
    return line


_LIMITS = {"position limits", "rate limits"}
_WRENCH = {"normal force", "friction", "centre of pressure", "point-foot moment"}

HEADER = (
    f"{'stage':16s} {'DOF':>4s} {'converged':>9s} {'residual':>10s} {'energy/J':>10s} "
    f"{'time/s':>8s} {'limits':>7s} {'clear':>6s} {'ground':>6s} {'feasible':>8s}"
)
LEGEND = (
    "limits: joints within their URDF position and rate limits; clear: swing foot above the "
    "ground; ground: normal force > 0, friction ratio <= 0.8 and CoP inside the sole (a point "
    "foot: no moment from the ground); feasible: all of them and a consistent impact"
)


def _run_ladder(
    out: Path | None,
    side: str,
    robot: Any,
    quiet: bool = False,
    restart: bool = False,
    budget: Budget | None = None,
) -> tuple[list[Stage], float]:
    """Run the robot's ladder, one gait file per stage in ``out``. Stages whose files hold a
    gait that still replays within the residual tolerance are taken as they are, unless
    ``restart``. ``budget``: the whole ladder's (:func:`ballistic.ladder.run_ladder`)."""
    from ballistic.ladder import resume_from_gaits, run_ladder, stage_names

    t0 = time.perf_counter()
    files = {}
    names = stage_names(robot)
    if out is not None:
        if out.exists() and not out.is_dir():
            raise RottoError(f"{out} is a file; the ladder writes its gaits into a folder")
        out.mkdir(parents=True, exist_ok=True)
        files = {name: out / f"{k:02d}_{name}.h5" for k, (name, _) in enumerate(names, 1)}
        for path in files.values():
            check_output(path, GAIT_FORMAT)
    if not quiet:
        print(LEGEND)
        print(HEADER, flush=True)

    def progress(stage: Stage) -> None:
        if out is not None and stage.gait is not None and not stage.resumed:
            stage.gait.save(files[stage.name], overwrite=True)
        if not quiet:
            print(_stage_line(stage) + ("  (resumed)" if stage.resumed else ""), flush=True)

    resume = resume_from_gaits(files) if files and not restart else None
    try:
        stages = run_ladder(robot, side, progress=progress, resume=resume, budget=budget)
    except KeyboardInterrupt:
        if out is not None:
            stored = sum(path.exists() for path in files.values())
            print(
                f"ladder stopped after {time.perf_counter() - t0:.1f} s: {stored} of "
                f"{len(files)} stage gaits stored in {out}/, each complete; {same_command()} "
                "resumes from them (replayed, not solved again)",
                file=sys.stderr,
                flush=True,
            )
        raise
    return stages, time.perf_counter() - t0


def cmd_ladder(args: argparse.Namespace) -> int:
    from ballistic.budget import Budget
    from ballistic.ladder import stage_names

    # the budget runs from here: loading the robot is part of the command's time
    budget = Budget(math.inf if args.timeout is None else args.timeout)
    robot = robot_from_args(args)
    names = stage_names(robot)
    stages, _ = _run_ladder(
        Path(args.output) if args.output else None,
        args.side,
        robot,
        args.json,
        args.restart,
        budget,
    )
    wall = budget.elapsed()
    ok = bool(stages) and stages[-1].name == names[-1][0] and stages[-1].on_branch
    spent = not ok and budget.spent
    longest = max((s.longest_iteration_s for s in stages), default=0.0)
    saved = sum(s.gait is not None for s in stages)
    if args.json:
        summary = {
            "robot": robot.name,
            "converged": ok,
            "wall_s": wall,
            "budget_s": args.timeout,
            "budget_spent": spent,
            "longest_iteration_s": longest,
            "stages": [_stage_json(s) for s in stages],
        }
        print(json.dumps(summary, indent=2))
    else:
        if ok:
            state = f"reached {names[-1][1]} DOF"
        elif spent:
            state = (
                f"stopped by its time budget of {budget.timeout_s:g} s (longest solver "
                f"iteration {longest:.3g} s) at stage {stages[-1].name if stages else '-'}, "
                f"{saved} of {len(names)} stages done"
            )
        else:
            state = "stopped"
        where = f"; gaits in {args.output}/" if args.output and saved else ""
        print(f"{robot.name}: ladder {state}, in {wall:.2f} s{where}")
    return EXIT_OK if ok else EXIT_FAILED


def _stage_json(s: Stage) -> dict[str, Any]:
    """A ladder stage in ``rotto ballistic ladder --json``."""
    return {
        "name": s.name,
        "dofs": s.dofs,
        "converged": s.converged,
        "residual_norm": s.result.residual_norm,
        "wall_s": s.wall_s,
        "longest_iteration_s": s.longest_iteration_s,
        "resumed": s.resumed,
        "message": s.result.message,
        "feasible": s.feasible,
        "feasibility": None if s.report is None else s.report.as_dict(),
    }


def add_restart(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--restart",
        action="store_true",
        help="solve every ladder stage again; by default a rerun keeps the stages whose gait "
        "files exist and still replay (the ladder resumes where it was interrupted)",
    )


def add_commands(sub: argparse._SubParsersAction) -> None:
    _add_ballistic(sub)


def _add_ballistic(sub: argparse._SubParsersAction) -> None:
    """``rotto ballistic solve|ladder``."""
    b = sub.add_parser(
        "ballistic",
        help="ballistic (zero-torque) steps: solve, ladder",
        description="Ballistic steps (section 5.2): boundary-value problems "
        "for the zero-torque single-support motion.",
    )
    bsub = b.add_subparsers(dest="ballistic_command", required=True, metavar="COMMAND")
    _add_solve(bsub)
    _add_ladder(bsub)


def _add_solve(bsub: argparse._SubParsersAction) -> None:
    s = bsub.add_parser(
        "solve",
        help="solve one step",
        description="Find the initial "
        "velocities of the zero-torque motion from q0 to qT in time T. Angles "
        "in degrees, in the stance model's joint order (rotto models lists "
        "it), or with --absolute the thesis's absolute link angles. Exit 1 "
        "if no ballistic motion was found (nothing is written then).",
    )
    add_robot(s)
    add_side(s)
    _add_stage_options(s)
    _add_posture_options(s)
    _add_strategy_options(s)
    _add_lm_options(s)
    _add_timeout(
        s,
        600.0,
        "wall-clock budget of the command [s] (default 600), one for every solver, "
        "every stage and the replay and feasibility check of what they find (each stops "
        "within one evaluation of its model): a solve still running then stops, exit 1, "
        "nothing written; the time taken is printed with the result",
    )
    add_output(s, "gait file (HDF5) to write on success, as the gait 'step'")
    add_force(s)
    add_json(s)
    s.set_defaults(func=cmd_solve)


def _add_stage_options(s: argparse.ArgumentParser) -> None:
    """``--dofs`` and ``--T``: the stance model and the step time of a step problem."""
    s.add_argument(
        "--dofs",
        default=None,
        metavar="STAGE",
        help="a DOF-ladder stage of the robot, by DOF count or name (`rotto robot show` lists "
        "them; ROTTO's: 5, 7, 9, 10, 14, 15); default: every joint with --q0, the first "
        "stage without",
    )
    s.add_argument(
        "--T",
        type=number(0.0, 10.0, lo_open=True),
        default=None,
        help="step time [s], in (0, 10] (default 0.5 with --q0; without, the ladder's: "
        "1.4 sqrt(h / g) for a pelvis standing h high)",
    )


def _add_posture_options(s: argparse.ArgumentParser) -> None:
    """The boundary postures of a step problem: given (``--q0``, ``--qT``, ``--absolute``)
    or the ladder's (``--step-length``, ``--height``, ``--bent-knee``)."""
    s.add_argument(
        "--q0",
        help="start configuration [deg], e.g. '0 -12 12 -12 12'; without it (and without "
        "--bent-knee), the ladder's posture: both feet on the ground --step-length apart",
    )
    s.add_argument(
        "--step-length",
        type=number(0.0, 5.0, lo_open=True),
        metavar="M",
        help="without --q0: the distance [m] between the feet at both ends (default: 0.17 "
        "times the pelvis's standing height)",
    )
    s.add_argument(
        "--height",
        type=number(0.0, 1.0, lo_open=True),
        metavar="FRACTION",
        help="without --q0: the pelvis's height at the ends, a fraction of its standing "
        "height (default 0.95: the knees bend)",
    )
    s.add_argument(
        "--bent-knee",
        nargs=2,
        type=number(-60.0, 60.0),
        metavar=("HALF", "TILT"),
        help="instead of --q0 (ROTTO with --dofs): the ladder's boundary posture, thighs "
        "spread by HALF deg either side of the vertical, both shanks leaning forward by "
        "TILT deg, both soles flat (e.g. 7 26)",
    )
    s.add_argument("--qT", help="end configuration [deg] (default: q0 with the legs swapped)")
    s.add_argument(
        "--absolute",
        action="store_true",
        help="q0/qT are the thesis's [psi, alpha1, alpha2, beta1, beta2] of Fig. 5.5; "
        "v(0) is printed in both coordinates",
    )


def _add_strategy_options(s: argparse.ArgumentParser) -> None:
    """``--solver`` and the constraints of the feasible route (``--feasible``,
    ``--contact``, ``--clearance``)."""
    from ballistic.solve import STRATEGIES

    s.add_argument(
        "--solver",
        default="auto",
        choices=STRATEGIES,
        help="lm: single shooting; ms: multiple shooting; ipopt: collocation + "
        "LM polish; continuation: in T from a quick step; auto (default): ipopt, "
        "then ms, then continuation",
    )
    s.add_argument(
        "--feasible",
        action="store_true",
        help="ask for a step the robot can make: IPOPT with the joint limits as bounds and "
        "the swing foot held --clearance above the ground; exit 1 if the least-torque step "
        "under those constraints needs torque (no ballistic step meets them)",
    )
    s.add_argument(
        "--contact",
        action="store_true",
        help="with --feasible: also the stance foot's ground wrench as constraints (normal "
        "force >= 1 N, friction ratio within 0.8, centre of pressure inside the sole)",
    )
    s.add_argument(
        "--clearance",
        type=number(0.0, 1.0),
        default=0.01,
        metavar="M",
        help="with --feasible: height [m] of the swing sole's corners (of a point foot: its "
        "frame) between 10 %% and 90 %% of the step (default 0.01)",
    )


def _add_lm_options(s: argparse.ArgumentParser) -> None:
    """The shooting solves' ``--segments``, ``--jacobian`` and ``--max-nfev``."""
    s.add_argument(
        "--segments",
        type=number(1, 200, integer=True),
        default=4,
        help="multiple-shooting segments, 1 to 200 (default 4)",
    )
    s.add_argument(
        "--jacobian",
        default="exact",
        choices=["exact", "fd"],
        help="LM Jacobian: variational equations (default) or finite differences",
    )
    s.add_argument(
        "--max-nfev",
        type=number(1, 100_000, integer=True),
        default=200,
        help="residual evaluations allowed to LM, 1 to 100000 (default 200)",
    )


def _add_timeout(p: argparse.ArgumentParser, default: float | None, help_text: str) -> None:
    """``--timeout S``: a command's wall-clock budget [s], up to a day."""
    p.add_argument(
        "--timeout",
        type=number(0.0, 86400.0, lo_open=True),
        default=default,
        metavar="S",
        help=help_text,
    )


def _add_ladder(bsub: argparse._SubParsersAction) -> None:
    la = bsub.add_parser(
        "ladder",
        help="a robot's DOF ladder (ROTTO's: 5 -> 14, section 5.2.2, -> 15)",
        description="Grow a ballistic step from a robot's sagittal stage to all its ladder "
        "stages (ROTTO: the thesis's 5 -> 14 DOF, then 15 with the stance ankle roll passive; "
        "another robot: its pitch, then roll, then yaw joints, `rotto robot show`), each "
        "seeded by the one before; each stage's gait is saved with its feasibility report. "
        "Exit 1 if a stage does not converge or leaves the joint limits or the ground "
        "clearance.",
    )
    add_output(la, "folder for the stage gaits", default="ladder")
    add_robot(la, default="rotto")
    add_side(la)
    add_restart(la)
    _add_timeout(
        la,
        None,
        "wall-clock budget of the whole ladder [s], one budget shared by all stages, "
        "not one per stage (default: none; each solve still stops after 600 s): the stage "
        "running when it is spent stops, the stages done before stay saved, exit 1, and "
        "the time taken is printed",
    )
    add_json(la)
    la.set_defaults(func=cmd_ladder)
