"""``rotto ballistic solve|ladder``, ``rotto gait show`` and ``rotto demo``."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ballistic.dofsets import LADDER, stage_stance
from ballistic.gait import FORMAT as GAIT_FORMAT
from rotto_dyn.errors import RottoError
from rotto_dyn.files import check_output
from walking.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    add_force,
    add_json,
    add_model,
    add_output,
    add_side,
    figure_file,
    number,
)

if TYPE_CHECKING:
    from ballistic.ladder import Stage
    from ballistic.problem import StepProblem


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
    from rotto_dyn.model import load_model

    robot = load_model(args.model)
    if not robot.is_biped:
        raise RottoError(f"{args.model} has no feet; ballistic steps need a biped model")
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
    return StepProblem(stance, q0, qT, args.T)


def cmd_solve(args: argparse.Namespace) -> int:
    from ballistic.gait import Gait
    from ballistic.solve import solve_step

    if args.output:
        check_output(args.output, GAIT_FORMAT)
    problem = _problem(args)
    if args.output:
        _check_group(Path(args.output), "step", args.force)
    if not args.json:
        print(
            f"solving {problem.body.name}: T = {problem.T} s, strategy {args.solver}, "
            f"joints {problem.body.joint_names}",
            file=sys.stderr,
        )
    res = solve_step(
        problem,
        args.solver,
        segments=args.segments,
        jacobian=args.jacobian,
        max_nfev=args.max_nfev,
        timeout_s=args.timeout,
    )
    summary = {
        "converged": res.converged,
        "residual_norm": res.residual_norm,
        "v0_rad_s": dict(zip(problem.body.joint_names, res.v0.tolist(), strict=True)),
        "T_s": res.T,
        "wall_s": res.wall_s,
        "nfev": res.nfev,
        "njev": res.njev,
        "solver": res.solver,
        "message": res.message,
        "attempts": res.extras.get("attempts", []),
        "problem": problem.describe(),
    }
    if args.absolute:
        from ballistic.fivelink import FiveLinkStep

        absolute = FiveLinkStep(args.model).to_absolute(res.v0)
        summary["v0_absolute_rad_s"] = dict(zip(_ABSOLUTE, absolute.tolist(), strict=True))
    if res.converged and args.output:
        gait = Gait.from_solution(problem, res, name="step")
        group = gait.save(args.output, overwrite=True)
        summary.update(
            output=str(args.output),
            group=group,
            energy_J=float(gait.energy[0]),
            energy_drift=gait.energy_drift(),
        )
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        state = "converged" if res.converged else "NOT converged"
        print(
            f"{state}: residual {res.residual_norm:.2e} rad, {res.nfev} residual and "
            f"{res.njev} Jacobian evaluations, {res.wall_s:.2f} s ({res.solver})"
        )
        print(
            "v(0), joint rates of the stance model:",
            _vector(res.v0, problem.body.joint_names, "rad/s"),
        )
        if "v0_absolute_rad_s" in summary:
            absolute = np.array(list(summary["v0_absolute_rad_s"].values()))
            print("v(0), absolute link rates (Fig. 5.5):", _vector(absolute, _ABSOLUTE, "rad/s"))
        if not res.converged:
            print(f"reason: {res.message}")
        elif args.output:
            print(f"gait written to {args.output} (group {summary['group']})")
    return EXIT_OK if res.converged else EXIT_FAILED


def _check_group(path: Path, group: str, force: bool) -> None:
    """Refuse, before the work, to replace a gait already in ``path`` without ``force``."""
    from ballistic.gait import list_gaits

    if path.exists() and group in list_gaits(path) and not force:
        raise RottoError(
            f"{path} already holds a gait {group!r}; pass --force to replace it or choose "
            "another file"
        )


def _stage_line(stage: Stage) -> str:
    r = stage.result
    return (
        f"{stage.name:16s} {stage.dofs:4d} {'yes' if r.converged else 'NO':>9s} "
        f"{r.residual_norm:10.1e} {stage.energy if r.converged else float('nan'):10.3f} "
        f"{stage.wall_s:8.1f}"
    )


HEADER = (
    f"{'stage':16s} {'DOF':>4s} {'converged':>9s} {'residual':>10s} {'energy/J':>10s} "
    f"{'time/s':>8s}"
)


def _run_ladder(
    out: Path | None, side: str, quiet: bool = False, restart: bool = False
) -> tuple[list[Stage], float]:
    """Run the ladder, one gait file per stage in ``out``. Stages whose files hold a gait
    that still replays within the residual tolerance are taken as they are, unless
    ``restart``."""
    from ballistic.gait import Gait
    from ballistic.ladder import STAGES, resume_from_gaits, run_ladder
    from rotto_dyn.model import load_model

    t0 = time.perf_counter()
    files = {}
    if out is not None:
        if out.exists() and not out.is_dir():
            raise RottoError(f"{out} is a file; the ladder writes its gaits into a folder")
        out.mkdir(parents=True, exist_ok=True)
        files = {name: out / f"{k:02d}_{name}.h5" for k, (name, _) in enumerate(STAGES, 1)}
        for path in files.values():
            check_output(path, GAIT_FORMAT)
    if not quiet:
        print(HEADER, flush=True)

    def progress(stage: Stage) -> None:
        if out is not None and stage.converged and not stage.resumed:
            gait = Gait.from_solution(
                stage.problem,
                stage.result,
                name=stage.name,
                extras={"stage": stage.name, "dofs": stage.dofs},
            )
            gait.save(files[stage.name], overwrite=True)
        if not quiet:
            print(_stage_line(stage) + ("  (resumed)" if stage.resumed else ""), flush=True)

    resume = resume_from_gaits(files) if files and not restart else None
    stages = run_ladder(load_model("rotto"), side, progress=progress, resume=resume)
    return stages, time.perf_counter() - t0


def cmd_ladder(args: argparse.Namespace) -> int:
    stages, wall = _run_ladder(
        Path(args.output) if args.output else None, args.side, args.json, args.restart
    )
    ok = bool(stages) and stages[-1].dofs == 14 and stages[-1].converged
    if args.json:
        print(
            json.dumps(
                {
                    "converged": ok,
                    "wall_s": wall,
                    "stages": [
                        {
                            "name": s.name,
                            "dofs": s.dofs,
                            "converged": s.converged,
                            "residual_norm": s.result.residual_norm,
                            "wall_s": s.wall_s,
                            "resumed": s.resumed,
                            "message": s.result.message,
                        }
                        for s in stages
                    ],
                },
                indent=2,
            )
        )
    else:
        print(
            f"ladder {'reached 14 DOF' if ok else 'stopped'} in {wall:.1f} s"
            + (f"; gaits in {args.output}/" if args.output else "")
        )
    return EXIT_OK if ok else EXIT_FAILED


def cmd_gait_show(args: argparse.Namespace) -> int:
    from ballistic.feasibility import feasibility
    from ballistic.gait import Gait, list_gaits

    if not Path(args.file).is_file():
        raise RottoError(f"{args.file}: no such file")
    found = list_gaits(args.file)
    if not found:
        raise RottoError(
            f"no gaits in {args.file}"
            + (" (it is a simulation log: rotto log show)" if _is_log(args.file) else "")
        )
    if args.group and args.group not in found:
        raise RottoError(f"{args.file} has no gait {args.group!r}; its gaits are {found}")
    groups = [args.group] if args.group else found
    if args.plot:
        check_output(args.plot)
    rows: list[dict[str, Any]] = []
    summaries: list[str] = []
    for group in groups:
        g = Gait.load(args.file, group)
        swing_height = float(np.max(g.swing_foot[:, 2]))
        report = feasibility(g)
        rows.append(
            {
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
                "max_swing_foot_height_m": swing_height,
                "solver": g.solver,
                "parameters_hash": g.parameters_hash,
                "package_version": g.package_version,
                "feasibility": report.as_dict(),
            }
        )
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
            print(
                f"[{r['group']}] {r['model']} {r['stance_side']} stance, T = {r['T_s']} s, "
                f"{len(r['joints'])} DOF, residual {r['residual_norm']:.1e} rad, "
                f"H = {r['energy_J']:.4f} J (drift {r['energy_drift']:.1e}), "
                f"torque the samples need {r['required_torque_Nm']:.1e} N m (RNEA on "
                f"finite differences, h = {1e3 * r['fd_step_s']:.2g} ms), independent replay "
                f"within {r['replay_deviation_rad']:.1e} rad, swing foot up to "
                f"{r['max_swing_foot_height_m']:.3f} m"
                + (f"; plot {r['plot']}" if "plot" in r else "")
            )
            print(summary)
    return EXIT_OK


def _is_log(path: str) -> bool:
    from rotto_dyn.logfile import is_log_file

    return is_log_file(path)


def add_restart(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--restart",
        action="store_true",
        help="solve every ladder stage again; by default a rerun keeps the stages whose gait "
        "files exist and still replay (the ladder resumes where it was interrupted)",
    )


def cmd_demo(args: argparse.Namespace) -> int:
    from ballistic.fivelink import THESIS_HALF_ANGLE, THESIS_T, THESIS_V0, FiveLinkStep
    from ballistic.solve import solve_step

    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    print("rotto demo: ballistic (zero-torque) steps, section 5.2 of the thesis\n")
    print(
        f"1. five-link biped (section 5.2.1): T = {THESIS_T} s, half inter-leg angle "
        f"{math.degrees(THESIS_HALF_ANGLE):.0f} deg"
    )
    step = FiveLinkStep()
    p = step.problem()
    res = solve_step(p, "continuation")
    alt = solve_step(p, "ipopt")
    for label, r in (
        ("linearised guess at T = 0.15 s + continuation in T", res),
        ("IPOPT collocation from a straight line + LM polish", alt),
    ):
        print(
            f"   {label}: {'converged' if r.converged else 'NOT converged'}, residual "
            f"{r.residual_norm:.1e} rad, {r.wall_s:.2f} s"
        )
    if res.converged and alt.converged:
        print(f"   the two agree to {float(np.max(np.abs(res.v0 - alt.v0))):.1e} rad/s")
    if not res.converged and alt.converged:
        res = alt
    print(
        "   v(0), absolute link rates (Fig. 5.5):",
        _vector(step.to_absolute(res.v0), _ABSOLUTE, "rad/s"),
    )
    print("   v(0), joint rates of the stance model:", _vector(res.v0, p.body.joint_names, "rad/s"))
    print(
        f"   velocity jump over the step {step.velocity_jump(p, res.v0):.1e} rad/s (the "
        "symmetric step); the thesis's symmetric step reads",
        np.array2string(THESIS_V0["symmetric"], precision=4),
        "(not reproduced under any reading of its conventions: ballistic.fivelink)",
    )
    if res.converged:
        from ballistic.gait import Gait

        Gait.from_solution(p, res, name="five_link_12deg").save(
            out / "five_link.h5", overwrite=True
        )
    print("\n2. the DOF ladder of section 5.2.2 on ROTTO, 5 -> 14 DOF")
    stages, wall = _run_ladder(out / "ladder", "left", restart=args.restart)
    ok = bool(stages) and stages[-1].dofs == 14 and stages[-1].converged
    if ok:
        from ballistic.gait import Gait
        from ballistic.ladder import step_features

        g = Gait.load(out / "ladder" / "07_3d-arms.h5")
        f = step_features(g.stance_model(), g.q, g.com)
        print(
            f"\n14-DOF step (Fig. 5.10-5.11): pelvis yaw up to "
            f"{math.degrees(f.pelvis_yaw_amplitude):.1f} deg, shoulders "
            f"{math.degrees(f.shoulder_yaw_amplitude):.1f} deg (torso-yaw joint vs pelvis yaw: "
            f"correlation {f.torso_pelvis_yaw_correlation:+.3f}); pelvis roll up to "
            f"{math.degrees(f.pelvis_roll_amplitude):.1f} deg; CoM projection outside the "
            f"stance sole {100 * f.com_outside_foot:.0f} % of the step (by at least "
            f"{100 * f.com_min_distance_outside:.1f} cm)"
        )
        from walking.viz.motion import Motion
        from walking.viz.viewer import export_html

        html = out / "rotto_gait.html"
        size = export_html(Motion.from_gait(g, duration=2.0), html)
        print(
            f"\n3. the 14-DOF step walked for 2 s, as one HTML animation that plays offline: "
            f"{html} ({size / 1e6:.1f} MB; live: rotto view {out}/ladder/07_3d-arms.h5)"
        )
    print(
        f"\nladder {'reached 14 DOF' if ok else 'stopped'} in {wall:.1f} s; gaits in "
        f"{out}/ (see them: rotto gait show {out}/ladder/07_3d-arms.h5 --plot step.png)"
    )
    return EXIT_OK if (ok and res.converged) else EXIT_FAILED


def add_commands(sub: argparse._SubParsersAction) -> None:
    from ballistic.solve import STRATEGIES

    b = sub.add_parser(
        "ballistic",
        help="ballistic (zero-torque) steps: solve, ladder",
        description="Ballistic steps (section 5.2): boundary-value problems "
        "for the zero-torque single-support motion.",
    )
    bsub = b.add_subparsers(dest="ballistic_command", required=True, metavar="COMMAND")
    s = bsub.add_parser(
        "solve",
        help="solve one step",
        description="Find the initial "
        "velocities of the zero-torque motion from q0 to qT in time T. Angles "
        "in degrees, in the stance model's joint order (rotto models lists "
        "it), or with --absolute the thesis's absolute link angles. Exit 1 "
        "if no ballistic motion was found (nothing is written then).",
    )
    add_model(s)
    add_side(s)
    s.add_argument(
        "--dofs",
        type=number(integer=True),
        choices=list(LADDER),
        default=None,
        help=f"ROTTO's DOF-ladder stage ({', '.join(map(str, LADDER))}; default: every joint)",
    )
    s.add_argument(
        "--T",
        type=number(0.0, 10.0, lo_open=True),
        default=0.5,
        help="step time [s], in (0, 10] (default 0.5)",
    )
    s.add_argument("--q0", help="start configuration [deg], e.g. '0 -12 12 -12 12'")
    s.add_argument("--qT", help="end configuration [deg] (default: q0 with the legs swapped)")
    s.add_argument(
        "--absolute",
        action="store_true",
        help="q0/qT are the thesis's [psi, alpha1, alpha2, beta1, beta2] of Fig. 5.5; "
        "v(0) is printed in both coordinates",
    )
    s.add_argument(
        "--solver",
        default="auto",
        choices=STRATEGIES,
        help="lm: single shooting; ms: multiple shooting; ipopt: collocation + "
        "LM polish; continuation: in T from a quick step; auto (default): ipopt, "
        "then ms, then continuation",
    )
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
    s.add_argument(
        "--timeout",
        type=number(0.0, 86400.0, lo_open=True),
        default=600.0,
        metavar="S",
        help="wall-clock budget of the solve [s] (default 600): a solve still running then "
        "stops, exit 1, nothing written",
    )
    add_output(s, "gait file (HDF5) to write on success, as the gait 'step'")
    add_force(s)
    add_json(s)
    s.set_defaults(func=cmd_solve)
    la = bsub.add_parser(
        "ladder",
        help="ROTTO's DOF ladder 5 -> 14 (section 5.2.2)",
        description="Grow a ballistic step of ROTTO from the 5-DOF planar "
        "model to 14 DOF, stage by stage; each stage's gait is saved.",
    )
    add_output(la, "folder for the stage gaits", default="ladder")
    add_side(la)
    add_restart(la)
    add_json(la)
    la.set_defaults(func=cmd_ladder)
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
    gs.set_defaults(func=cmd_gait_show)
    d = sub.add_parser(
        "demo",
        help="the main job: five-link step and the ladder to 14 DOF",
        description="Solve the thesis's five-link step (12 deg, 0.5 s) and "
        "run ROTTO's DOF ladder to 14 DOF; print a summary table.",
    )
    add_output(d, "folder for the gait files and the HTML animation", default="rotto-demo")
    add_restart(d)
    d.set_defaults(func=cmd_demo)
