"""``rotto demo``: the main job, the five-link step and ROTTO's ladder to 14 and 15 DOF."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rotto_dyn.errors import OutputError
from walking.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    add_output,
    add_robot,
    robot_from_args,
)

if TYPE_CHECKING:
    from ballistic.ladder import Stage


from walking.cli.ballistic import _ABSOLUTE, _run_ladder, _vector, add_restart


def _robot_demo(args: argparse.Namespace, out: Path) -> int:
    """``rotto demo --robot ROBOT``: the thesis's method on another robot: its DOF ladder,
    each stage's feasibility, and an HTML animation of the last step it reached."""
    from ballistic.ladder import stage_names

    robot = robot_from_args(args)
    names = stage_names(robot)
    print(
        f"rotto demo on {robot.name}: its DOF ladder, {' -> '.join(str(n) for _, n in names[2:])}"
    )
    print(f"   {robot.spec.sources.get('ladder', '')}")
    stages, wall = _run_ladder(out / "ladder", args.side, robot, restart=args.restart)
    ok = bool(stages) and stages[-1].name == names[-1][0] and stages[-1].on_branch
    if stages and not stages[-1].on_branch:
        print(f"\nthe ladder stopped at {stages[-1].name}: {stages[-1].result.message}")
    shown = next((s for s in reversed(stages) if s.gait is not None), None)
    if shown is not None:
        from walking.viz.motion import Motion
        from walking.viz.viewer import export_html

        assert shown.gait is not None
        html = out / f"{robot.name}_gait.html"
        size = export_html(Motion.from_gait(shown.gait, duration=2.0), html)
        print(
            f"\nthe {shown.name} step ({shown.dofs} DOF) walked for 2 s: {html} "
            f"({size / 1e6:.1f} MB)"
        )
    print(
        f"\nladder {'reached ' + str(names[-1][1]) + ' DOF' if ok else 'stopped'} in {wall:.1f} s;"
        f" gaits in {out / 'ladder'}/"
    )
    return EXIT_OK if ok else EXIT_FAILED


def cmd_demo(args: argparse.Namespace) -> int:
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out} is a file; `rotto demo -o` names the folder it writes into")
    if args.model is not None and args.model != "rotto":
        return _robot_demo(args, out)
    print("rotto demo: ballistic (zero-torque) steps, section 5.2 of the thesis\n")
    five_link = _five_link_demo(out)
    ok = _rotto_ladder_demo(out, args.restart)
    return EXIT_OK if (ok and five_link) else EXIT_FAILED


def _five_link_demo(out: Path) -> bool:
    """Part 1 of ``rotto demo``: the thesis's five-link step solved two ways, its gait
    written to ``out``, and its three branches checked; returns whether it converged."""
    from ballistic.fivelink import THESIS_HALF_ANGLE, THESIS_T, THESIS_V0, FiveLinkStep
    from ballistic.solve import solve_step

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

        out.mkdir(parents=True, exist_ok=True)
        Gait.from_solution(p, res, name="five_link_12deg").save(
            out / "five_link.h5", overwrite=True
        )
    from ballistic.fivelink import branch_feasibility

    print("   the three five-link branches (section 5.2.1) and whether the robot could walk them:")
    for b in branch_feasibility(step):
        print(f"   - {b.name}: the swing knee {b.knees}; {b.report.summary()}")
    return res.converged


def _rotto_ladder_demo(out: Path, restart: bool) -> bool:
    """Parts 2 and 3 of ``rotto demo``: ROTTO's DOF ladder into ``out / "ladder"``, its
    steps summarised, and the last one written as an HTML animation; returns whether the
    ladder reached its last stage."""
    from ballistic.ladder import stage_names
    from rotto_dyn.model import load_model

    rotto = load_model("rotto")
    names = stage_names(rotto)

    print(
        "\n2. the DOF ladder of section 5.2.2 on ROTTO, 5 -> 14 DOF (the thesis's stages), "
        "then 15 DOF"
    )
    print(
        "   (+ the stance ankle roll, passive), on bent-knee, flat-foot boundaries; every "
        "stage's step is checked against what the robot can do"
    )
    stages, wall = _run_ladder(out / "ladder", "left", rotto, restart=restart)
    last_name, last_dofs = names[-1]
    ok = bool(stages) and stages[-1].name == last_name and stages[-1].on_branch
    if stages and not stages[-1].on_branch:
        print(f"\nthe ladder stopped at {stages[-1].name}: {stages[-1].result.message}")
    done = {s.name: s for s in stages if s.gait is not None}
    for name in ("3d-arms", last_name):
        if name in done:
            print("\n" + _step_summary(done[name]))
    first3d = done.get("3d-pelvis-roll")
    if first3d is not None and first3d.report is not None and not first3d.report.feasible:
        print("\n" + _contact_evidence(first3d))
    k = len(names)
    final = out / "ladder" / f"{k:02d}_{last_name}.h5"
    if ok:
        from walking.viz.motion import Motion
        from walking.viz.viewer import export_html

        gait = done[last_name].gait
        assert gait is not None
        html = out / "rotto_gait.html"
        size = export_html(Motion.from_gait(gait, duration=2.0), html)
        print(
            f"\n3. the {last_dofs}-DOF step walked for 2 s, as one HTML animation that plays "
            f"offline: {html} ({size / 1e6:.1f} MB; live: rotto view {final})"
        )
    print(
        f"\nladder {'reached ' + str(last_dofs) + ' DOF' if ok else 'stopped'} in {wall:.1f} s; "
        f"gaits in {out}/ (see them: rotto gait show {final} --plot step.png)"
    )
    return ok


def _contact_evidence(stage: Stage) -> str:
    """Whether a ballistic step of the stage's DOF set that the ground can hold exists near
    the ladder's (:func:`ballistic.ladder.contact_evidence`), as a sentence."""
    from ballistic.ladder import contact_evidence

    ev = contact_evidence(stage)
    tau = float(ev.extras["max_abs_tau"])
    joints = stage.problem.body.joint_names
    worst = joints[int(np.argmax(np.abs(ev.extras["tau"]).max(axis=0)))]
    verdict = (
        "a zero-torque step meets them: the locked stance ankle roll is not what fails"
        if tau <= 1e-6
        else "no ballistic step of this DOF set near the ladder's keeps the foot flat on "
        "the ground: the stance ankle roll must be passive too (stage 3d-ankle-roll)"
    )
    return (
        f"evidence, {stage.name} ({stage.dofs} DOF, stance ankle roll locked): IPOPT "
        f"with the joint limits, sole clearance, friction and the CoP inside the sole as "
        f"constraints ({ev.extras['ipopt_status']}, {ev.wall_s:.0f} s): the least-torque "
        f"step needs max |tau| = {tau:.2f} N m (at {worst}); {verdict}"
    )


def _step_summary(stage: Stage) -> str:
    """Fig. 5.10-5.11 measured on a ladder stage's step, its knees and its feasibility."""
    from ballistic.ladder import step_features

    g, rep = stage.gait, stage.report
    assert g is not None and rep is not None
    st = g.stance_model()
    f = step_features(st, g.q, g.com)
    knees = {
        n: (math.degrees(float(g.q[:, k].min())), math.degrees(float(g.q[:, k].max())))
        for k, n in enumerate(g.joint_names)
        if "knee" in n
    }
    cop, sole = rep.samples["cop"], st.sole_polygon()
    return (
        f"{stage.dofs}-DOF step ({stage.name}; Fig. 5.10-5.11): pelvis yaw up to "
        f"{math.degrees(f.pelvis_yaw_amplitude):.1f} deg, shoulders "
        f"{math.degrees(f.shoulder_yaw_amplitude):.1f} deg (torso-yaw joint vs pelvis yaw: "
        f"correlation {f.torso_pelvis_yaw_correlation:+.3f}); pelvis roll up to "
        f"{math.degrees(f.pelvis_roll_amplitude):.1f} deg; CoM projection outside the "
        f"stance sole {100 * f.com_outside_foot:.0f} % of the step (by at least "
        f"{100 * f.com_min_distance_outside:.1f} cm)\n"
        "   knees (stance-model angles, limits from the URDF): "
        + ", ".join(f"{n} {lo:.1f} to {hi:.1f} deg" for n, (lo, hi) in knees.items())
        + f"; worst joint-limit margin {math.degrees(rep.limit_margin):.2f} deg "
        f"({rep.limit_joint}); swing sole at least {100 * rep.clearance:.1f} cm above the "
        f"ground between the end windows; CoP x {cop[:, 0].min():.3f} to "
        f"{cop[:, 0].max():.3f} m, y {cop[:, 1].min():.3f} to {cop[:, 1].max():.3f} m (sole "
        f"x {sole[:, 0].min():.3f} to {sole[:, 0].max():.3f}, y {sole[:, 1].min():.3f} to "
        f"{sole[:, 1].max():.3f} m); normal force at least {rep.min_normal_force:.1f} N, "
        f"friction ratio up to {rep.max_friction_ratio:.2f}\n"
        f"   {rep.summary()}"
    )


def _add_demo(sub: argparse._SubParsersAction) -> None:
    """``rotto demo``."""
    d = sub.add_parser(
        "demo",
        help="the main job: five-link step and the ladder to 14 and 15 DOF, with feasibility "
        "(--robot: another robot's ladder)",
        description="Solve the thesis's five-link step (12 deg, 0.5 s) and check its "
        "three branches; run ROTTO's DOF ladder to the thesis's 14 DOF and on to 15 (the "
        "stance ankle roll passive); print a summary table with each step's feasibility "
        "(joint limits, swing clearance, ground wrench, impact) and write an HTML "
        "animation of the last step. Exit 1 if the ladder stops.",
    )
    add_output(d, "folder for the gait files and the HTML animation", default="rotto-demo")
    add_robot(d, default=None)
    d.set_defaults(side="left")
    add_restart(d)
    d.set_defaults(func=cmd_demo)


def add_commands(sub: argparse._SubParsersAction) -> None:
    _add_demo(sub)
