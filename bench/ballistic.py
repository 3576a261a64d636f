"""Cost of finding ballistic steps: shooting, continuation, the DOF ladder, Jacobians, IPOPT.

What is measured (thesis section 5.2):

1. ``five-link``: the five-link biped's 12 degree, ``T = 0.5`` s step reached from the
   linearised solution (:class:`~ballistic.linear.LinearisedModel`) of a quick 0.15 s step
   by continuation in the step time (:func:`~ballistic.continuation.continue_branch`,
   multiple shooting with 4 segments); and the 2 degree, ``T = 0.5`` s step solved
   directly by Levenberg-Marquardt multiple shooting (4 segments) from the linearised
   guess. Wall time includes the linearised guess. For the continuation, ``nfev``/``njev``
   add up the arclength system's counts (:class:`~ballistic.continuation.
   ContinuationResult`), the first solve at ``l = 0`` (its counts are not exposed: it is
   solved once more, untimed, to count them) and the final solve at ``l = 1``.
2. ``ladder``: :func:`~ballistic.ladder.run_ladder` on ROTTO, 5 -> 14 DOF: each stage's
   wall time, the counts of its final LM solve (a continuation stage's branch is not
   counted by :class:`~ballistic.ladder.Stage`) and the total. Run once (it takes tens of
   seconds).
3. ``jacobian``: one Jacobian of the single-shooting residual,
   ``SingleShooting(p, ShootingSettings(jacobian=...)).jacobian(z)``, exact (variational
   equations) against central finite differences (``jacobian="fd"``, step
   :data:`ballistic.shooting.FD_STEP`) at the same ``z``: the five-link 2 degree step at its
   solution, and the 14-DOF ROTTO step of the ladder's last stage at its solution. A new
   :class:`~ballistic.shooting.SingleShooting` is built (untimed) for every call, since it
   caches the last integration. The two Jacobians are compared by
   ``max |J_fd - J_exact| / max |J_exact|``; the comparison is repeated with central
   differences at smaller steps (:data:`FD_STEPS`) to tell finite-difference truncation
   error from an error in the exact Jacobian.
4. ``lm_vs_ipopt``: the 2 degree five-link step by LM (item 1's solve) and by
   :func:`ballistic.ipopt.solve_ipopt` (Hermite-Simpson collocation, default settings, from
   the straight line): wall time, iterations, callback counts, residual and
   ``max |v0_LM - v0_IPOPT|``. IPOPT's residual is its segment replay on its own ``N``
   knots (the zero-torque motions from the knots), not comparable with LM's ``1e-14``;
   ``v0`` carries the collocation error. Skipped with a note if :mod:`ballistic.ipopt`
   does not import or the solve raises.

Timing: solves are repeated :attr:`Mode.solve_rounds` times, Jacobians
:attr:`Mode.jac_rounds` times with the garbage collector off; the figure kept is the
minimum. Paired measurements (exact/fd, LM/IPOPT) are interleaved round by round, their
order alternating, so that both see the same load of a shared, noisy machine; their ratios
are measured in the same run, seconds apart.

Goals: the 12 degree step by continuation in < :data:`GOAL_CONTINUATION_S` s; the ladder in
< :data:`GOAL_LADDER_S` s; the exact Jacobian >= :data:`GOAL_JACOBIAN_SPEEDUP` times faster
than finite differences at 14 DOF; the two Jacobians within :data:`GOAL_JACOBIAN_AGREEMENT`.

Usage::

    python bench/ballistic.py            # full run (about a minute)
    python bench/ballistic.py --quick    # item 1 (2 degree solve) and item 3 at 5 DOF
    python bench/ballistic.py --json results.json
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

# Run as a script, this file's folder comes first on sys.path, and its name would shadow the
# ``ballistic`` package: drop the folder before importing the package.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or os.curdir).resolve() != _HERE]

from ballistic.continuation import ContinuationResult, Homotopy, continue_branch  # noqa: E402
from ballistic.dofsets import stage_stance  # noqa: E402
from ballistic.ladder import Stage, lift, run_ladder, sagittal_posture, stage_names  # noqa: E402
from ballistic.linear import LinearisedModel  # noqa: E402
from ballistic.problem import BVPResult, StepProblem  # noqa: E402
from ballistic.shooting import (  # noqa: E402
    FD_STEP,
    Jacobian,
    ShootingSettings,
    SingleShooting,
    solve_lm,
)
from rotto_dyn.mirror import leg_swapped  # noqa: E402
from rotto_dyn.model import load_model  # noqa: E402
from rotto_dyn.multibody import Array  # noqa: E402
from rotto_dyn.stance import StanceModel  # noqa: E402

GOAL_CONTINUATION_S = 1.0
GOAL_LADDER_S = 60.0
GOAL_JACOBIAN_SPEEDUP = 3.0
GOAL_JACOBIAN_AGREEMENT = 1e-6
#: central-difference steps of the agreement check [rad/s] (the first is the module's)
FD_STEPS = (FD_STEP, 1e-7, 1e-8, 1e-9)
#: multiple-shooting segments of the five-link solves (as the ladder's)
SEGMENTS = 4


@dataclass(frozen=True)
class Mode:
    solve_rounds: int
    """repetitions of each solve; the minimum wall time is kept"""
    jac_rounds: int
    """interleaved repetitions of each Jacobian; the minimum is kept"""
    full: bool
    """items 1 (both steps), 2, 3 (5 and 14 DOF) and 4; else item 1's 2 degree solve and
    item 3 at 5 DOF"""


FULL = Mode(solve_rounds=3, jac_rounds=7, full=True)
QUICK = Mode(solve_rounds=1, jac_rounds=3, full=False)


@dataclass
class SolveRow:
    case: str
    dofs: int
    wall_s: float
    """minimum over the rounds"""
    rounds_s: list[float]
    iterations: int
    """LM Jacobian evaluations; continuation steps (accepted and failed); IPOPT iterations"""
    nfev: int
    njev: int
    rhs_evals: int | None
    residual: float
    """max |residual| [rad, rad/s]"""
    converged: bool
    note: str = ""


@dataclass
class JacobianRow:
    model: str
    dofs: int
    source: str
    exact_ms: float
    fd_ms: float
    exact_rhs: int
    fd_rhs: int
    rel_diff: float
    """max |J_fd - J_exact| / max |J_exact| at FD_STEP"""
    rel_diff_by_step: dict[str, float]
    max_singular_value: float

    @property
    def ratio(self) -> float:
        return self.fd_ms / self.exact_ms

    @property
    def best_step(self) -> tuple[float, float]:
        h, d = min(self.rel_diff_by_step.items(), key=lambda kv: kv[1])
        return float(h), d


# ---------------------------------------------------------------------------- problems
def five_link() -> StanceModel:
    return load_model("five_link").stance("left")


def five_link_problem(st: StanceModel, deg: float, T: float) -> StepProblem:
    """The thesis's five-link step (section 5.2.1): legs at -/+ ``deg``, torso upright."""
    a = np.radians(deg)
    q0 = np.array([-a, 0.0, a, a, 0.0])
    return StepProblem(st, q0, leg_swapped(st, q0), T)


def fallback_14dof() -> tuple[StepProblem, Array]:
    """A 14-DOF ROTTO step (the ladder's boundary posture) and ``v(0) = 0``, used when the
    ladder did not reach its last stage."""
    robot = load_model("rotto")
    st5, st14 = stage_stance(robot, "left", 5), stage_stance(robot, "left", 14)
    q0 = lift(st5, st14, sagittal_posture(st5, np.radians(8.0), np.radians(3.0)))
    # the ladder's boundary posture (its swing sole is under the ground: ballistic.ladder)
    p = StepProblem(st14, q0, leg_swapped(st14, q0), 0.5, check_posture=False)
    return p, np.zeros(p.n_unknowns)


# ---------------------------------------------------------------------------- timing
@contextmanager
def gc_disabled() -> Iterator[None]:
    """As ``timeit``: collect once, then no garbage collection while timing."""
    was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def timed(fn: Callable[[], Any]) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


# ---------------------------------------------------------------------------- item 1
def direct_solve(p: StepProblem) -> tuple[float, BVPResult]:
    """LM multiple shooting from the linearised guess; wall time includes the guess."""

    def run() -> BVPResult:
        v0 = LinearisedModel(p.body).initial_velocity(p.q0, p.qT, p.T)
        return solve_lm(p, p.pack(v0), ShootingSettings(segments=SEGMENTS))

    return timed(run)


def direct_row(case: str, walls: list[float], res: BVPResult) -> SolveRow:
    return SolveRow(
        case,
        res.v0.size,
        min(walls),
        walls,
        res.iterations,
        res.nfev,
        res.njev,
        res.rhs_evals,
        res.residual_norm,
        res.converged,
        res.message if not res.converged else "",
    )


def continuation_12deg(st: StanceModel, rounds: int) -> SolveRow:
    """The 12 degree step by continuation in T from the linearised 0.15 s step."""
    hom = Homotopy(five_link_problem(st, 12.0, 0.15), five_link_problem(st, 12.0, 0.5))
    settings = ShootingSettings(segments=SEGMENTS)

    def run() -> tuple[Array, ContinuationResult]:
        v0 = LinearisedModel(st).initial_velocity(hom.a.q0, hom.a.qT, hom.a.T)
        return v0, continue_branch(hom, v0, settings)

    walls, out = [], None
    for _ in range(rounds):
        wall, out = timed(run)
        walls.append(wall)
        print(f"  12 deg continuation: {wall:.3f} s", flush=True)
    assert out is not None
    v0, cont = out
    # the l = 0 solve's counts are not in ContinuationResult: the same solve, untimed
    first = solve_lm(hom.at(0.0), hom.a.pack(v0), settings)
    nfev, njev = cont.nfev + first.nfev, cont.njev + first.njev
    note = f"{cont.steps} steps ({cont.failed_steps} failed), turning points {cont.turning_points}"
    if cont.branch and cont.branch[0].corrector_jacobians != first.njev:
        note += "; l = 0 recount differs from the branch's"
    residual, rhs = float("inf"), None
    if cont.final is not None:
        nfev, njev = nfev + cont.final.nfev, njev + cont.final.njev
        residual = cont.final.residual_norm
    if not cont.converged:
        note += f"; {cont.message}"
    return SolveRow(
        "12°, T 0.15→0.5 s, continuation in T",
        st.nv,
        min(walls),
        walls,
        cont.steps,
        nfev,
        njev,
        rhs,
        residual,
        cont.converged,
        note,
    )


def lm_and_ipopt(st: StanceModel, rounds: int, with_ipopt: bool) -> dict[str, Any]:
    """Item 1's direct 2 degree solve and, interleaved with it, item 4's IPOPT solve."""
    p = five_link_problem(st, 2.0, 0.5)
    solve_ipopt: Callable[..., BVPResult] | None = None
    ipopt_settings: Any = None
    ipopt_note = ""
    if with_ipopt:
        try:
            from ballistic.ipopt import IpoptSettings
            from ballistic.ipopt import solve_ipopt as _solve_ipopt

            solve_ipopt, ipopt_settings = _solve_ipopt, IpoptSettings()
        except Exception as exc:  # being written concurrently: any failure skips item 4
            ipopt_note = f"ballistic.ipopt not usable ({type(exc).__name__}: {exc})"
    lm_walls: list[float] = []
    ip_walls: list[float] = []
    lm_res: BVPResult | None = None
    ip_res: BVPResult | None = None
    for r in range(rounds):
        order = ("lm", "ipopt") if r % 2 == 0 else ("ipopt", "lm")
        for which in order:
            if which == "lm":
                wall, lm_res = direct_solve(p)
                lm_walls.append(wall)
                print(f"  2 deg LM: {wall:.3f} s", flush=True)
            elif solve_ipopt is not None:
                try:
                    wall, ip_res = timed(partial(solve_ipopt, p, ipopt_settings))
                except Exception as exc:
                    ipopt_note = f"solve_ipopt raised {type(exc).__name__}: {exc}"
                    solve_ipopt, ip_res = None, None
                    continue
                ip_walls.append(wall)
                print(f"  2 deg IPOPT: {wall:.3f} s", flush=True)
    assert lm_res is not None
    lm_row = direct_row("2°, T 0.5 s, direct LM", lm_walls, lm_res)
    out: dict[str, Any] = {"lm": lm_row, "lm_result": lm_res, "ipopt": None, "note": ipopt_note}
    if ip_res is not None:
        ex = ip_res.extras
        out["ipopt"] = SolveRow(
            f"IPOPT {ip_res.solver}, N = {ipopt_settings.N}",
            ip_res.v0.size,
            min(ip_walls),
            ip_walls,
            ip_res.iterations,
            ip_res.nfev,
            ip_res.njev,
            ip_res.rhs_evals,
            ip_res.residual_norm,
            ip_res.converged,
            f"{ex.get('ipopt_status', '')}; max |tau| {ex.get('max_abs_tau', float('nan')):.2g}"
            f" N m; replay from v0 {ex.get('replay_residual', float('nan')):.2g} rad",
        )
        out["dv0"] = float(np.max(np.abs(ip_res.v0 - lm_res.v0)))
    return out


# ---------------------------------------------------------------------------- item 3
def central_difference(p: StepProblem, z: Array, h: float) -> Array:
    """Central differences of the single-shooting residual with step ``h``."""
    shoot = SingleShooting(p, ShootingSettings(jacobian="fd"))
    J = np.zeros((p.n_residuals, z.size))
    for i in range(z.size):
        e = np.zeros(z.size)
        e[i] = h
        J[:, i] = (shoot.residual(z + e) - shoot.residual(z - e)) / (2 * h)
    return J


def relative_difference(A: Array, B: Array) -> float:
    """``max |A - B| / max |B|``."""
    return float(np.abs(A - B).max() / np.abs(B).max())


def jacobian_row(label: str, source: str, p: StepProblem, z: Array, rounds: int) -> JacobianRow:
    best = {"exact": float("inf"), "fd": float("inf")}
    J: dict[str, Array] = {}
    rhs: dict[str, int] = {}
    with gc_disabled():
        for r in range(rounds + 1):  # round 0 warms up (first-call allocations)
            kinds: tuple[Jacobian, Jacobian] = ("exact", "fd") if r % 2 == 0 else ("fd", "exact")
            for kind in kinds:
                shoot = SingleShooting(p, ShootingSettings(jacobian=kind))
                wall, J[kind] = timed(partial(shoot.jacobian, z))
                rhs[kind] = shoot.count.rhs
                if r > 0:
                    best[kind] = min(best[kind], wall)
    by_step = {
        f"{h:g}": relative_difference(central_difference(p, z, h), J["exact"]) for h in FD_STEPS
    }
    row = JacobianRow(
        label,
        p.n,
        source,
        best["exact"] * 1e3,
        best["fd"] * 1e3,
        rhs["exact"],
        rhs["fd"],
        relative_difference(J["fd"], J["exact"]),
        by_step,
        float(np.linalg.svd(J["exact"], compute_uv=False)[0]),
    )
    print(f"  {label}: exact {row.exact_ms:.1f} ms, fd {row.fd_ms:.1f} ms", flush=True)
    return row


# ---------------------------------------------------------------------------- tables
SOLVE_HEADER = (
    "| case                                  | DOF | wall s | iters |  nfev |  njev |"
    "  max abs resid | converged |"
)
SOLVE_RULE = (
    "|---------------------------------------|----:|-------:|------:|------:|------:|"
    "---------------:|-----------|"
)


def format_solve(row: SolveRow) -> str:
    return (
        f"| {row.case:<37} | {row.dofs:>3} | {row.wall_s:6.3f} | {row.iterations:>5} | "
        f"{row.nfev:>5} | {row.njev:>5} | {row.residual:14.2e} | {str(row.converged):<9} |"
    )


LADDER_HEADER = (
    "| stage          | DOF | wall s | cont. steps |  nfev |  njev |  max abs resid |"
    " energy J | converged | limits+clear |"
)
LADDER_RULE = (
    "|----------------|----:|-------:|------------:|------:|------:|---------------:|"
    "---------:|-----------|--------------|"
)


def format_stage(s: Stage) -> str:
    r = s.result
    energy = s.energy if s.converged else float("nan")
    return (
        f"| {s.name:<14} | {s.dofs:>3} | {s.wall_s:6.2f} | {s.continuation_steps:>11} | "
        f"{r.nfev:>5} | {r.njev:>5} | {r.residual_norm:14.2e} | {energy:8.3f} | "
        f"{str(s.converged):<9} | {str(s.on_branch):<12} |"
    )


JAC_HEADER = (
    "| model                    | DOF | exact ms |   fd ms | fd/exact | exact rhs | fd rhs |"
    "     rel diff (fd) | best rel diff (h) |"
)
JAC_RULE = (
    "|--------------------------|----:|---------:|--------:|---------:|----------:|-------:|"
    "------------------:|------------------:|"
)


def format_jacobian(row: JacobianRow) -> str:
    h, d = row.best_step
    best = f"{d:.1e} ({h:g})"
    return (
        f"| {row.model:<24} | {row.dofs:>3} | {row.exact_ms:8.1f} | {row.fd_ms:7.1f} | "
        f"{row.ratio:8.2f} | {row.exact_rhs:>9} | {row.fd_rhs:>6} | {row.rel_diff:17.1e} | "
        f"{best:>17} |"
    )


IPOPT_HEADER = (
    "| solver                                | wall s | iters |  nfev |  njev |"
    "  max abs resid | converged | max abs dv0 rad/s |"
)
IPOPT_RULE = (
    "|---------------------------------------|-------:|------:|------:|------:|"
    "---------------:|-----------|------------------:|"
)


def format_ipopt(row: SolveRow, dv0: float | None) -> str:
    diff = "reference" if dv0 is None else f"{dv0:.2e}"
    return (
        f"| {row.case:<37} | {row.wall_s:6.3f} | {row.iterations:>5} | {row.nfev:>5} | "
        f"{row.njev:>5} | {row.residual:14.2e} | {str(row.converged):<9} | {diff:>17} |"
    )


def print_table(title: str, header: str, rule: str, lines: Sequence[str]) -> None:
    print(f"\n{title}")
    print(header)
    print(rule)
    for line in lines:
        print(line)


# ---------------------------------------------------------------------------- run
def environment() -> dict[str, object]:
    return {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "nproc": os.cpu_count(),
        "machine": platform.machine(),
        "platform": platform.platform(),
    }


def goal(value: float | None, target: float, met: bool | None, text: str) -> dict[str, Any]:
    return {"value": value, "goal": target, "met": met, "text": text}


def run(mode: Mode) -> dict[str, Any]:
    st = five_link()
    out: dict[str, Any] = {"goals": {}}
    goals = out["goals"]

    # 1 (and 4): five-link steps
    print("\n1. five-link steps (multiple shooting, 4 segments, from the linearised guess)")
    rows: list[SolveRow] = []
    if mode.full:
        rows.append(continuation_12deg(st, mode.solve_rounds))
    pair = lm_and_ipopt(st, mode.solve_rounds, with_ipopt=mode.full)
    rows.append(pair["lm"])
    out["five_link"] = [asdict(r) for r in rows]
    print_table(
        "Five-link steps (wall s: min over rounds)",
        SOLVE_HEADER,
        SOLVE_RULE,
        [format_solve(r) for r in rows],
    )
    for r in rows:
        if r.note:
            print(f"  {r.case}: {r.note}")
    if mode.full:
        c = rows[0]
        met = c.converged and c.wall_s < GOAL_CONTINUATION_S
        goals["continuation_12deg"] = goal(
            c.wall_s,
            GOAL_CONTINUATION_S,
            met,
            f"12° step by continuation: {c.wall_s:.2f} s (converged {c.converged}, "
            f"{c.njev} Jacobians) vs goal < {GOAL_CONTINUATION_S:g} s: "
            f"{'met' if met else 'NOT met'}",
        )

    # 2: the ladder
    z14: tuple[StepProblem, Array, str] | None = None
    if mode.full:
        print("\n2. DOF ladder on ROTTO (one run)")
        robot = load_model("rotto")
        total, stages = timed(
            lambda: run_ladder(
                robot, progress=lambda s: print(f"  {s.name}: {s.wall_s:.2f} s", flush=True)
            )
        )
        all_ok = len(stages) == len(stage_names(robot)) and all(s.converged for s in stages)
        print_table(
            "DOF ladder (counts: the stage's final LM solve)",
            LADDER_HEADER,
            LADDER_RULE,
            [format_stage(s) for s in stages]
            + [
                f"| total          |     | {total:6.2f} |             |       |       |"
                "                |          | "
                f"{str(all_ok):<9} | {str(all(s.on_branch for s in stages)):<12} |"
            ],
        )
        out["ladder"] = {
            "stages": [
                {
                    "name": s.name,
                    "dofs": s.dofs,
                    "wall_s": s.wall_s,
                    "continuation_steps": s.continuation_steps,
                    "turning_points": s.turning_points,
                    "nfev": s.result.nfev,
                    "njev": s.result.njev,
                    "residual": s.result.residual_norm,
                    "energy": s.energy if s.converged else None,
                    "converged": s.converged,
                    "message": s.result.message,
                    "kinematically_feasible": s.on_branch,
                    "failed_checks": [] if s.report is None else s.report.failed_checks,
                }
                for s in stages
            ],
            "total_s": total,
            "converged": all_ok,
        }
        met = all_ok and total < GOAL_LADDER_S
        goals["ladder"] = goal(
            total,
            GOAL_LADDER_S,
            met,
            f"ladder 5 -> 14 -> 15 DOF with every stage's feasibility report: {total:.1f} s (all "
            f"stages converged: {all_ok}; inside the joint limits with the swing foot above "
            f"the ground: {all(s.on_branch for s in stages)}) vs goal "
            f"< {GOAL_LADDER_S:g} s: {'met' if met else 'NOT met'}",
        )
        last = next((s for s in stages if s.dofs == 14), None)  # the thesis's 14-DOF step
        if last is not None and last.converged:
            z14 = (last.problem, last.problem.pack(last.result.v0), "ladder 3d-arms solution")
        else:
            p14, z = fallback_14dof()
            z14 = (p14, z, "ladder posture, v0 = 0 (ladder did not reach 14 DOF)")
    else:
        out["ladder"] = None

    # 3: Jacobians
    print("\n3. single-shooting Jacobian, exact vs finite differences")
    lm_res: BVPResult = pair["lm_result"]
    p2 = five_link_problem(st, 2.0, 0.5)
    jrows = [
        jacobian_row(
            "five_link left stance", "2° step solution", p2, p2.pack(lm_res.v0), mode.jac_rounds
        )
    ]
    if z14 is not None:
        p14, z, source = z14
        jrows.append(jacobian_row("rotto left stance 14-DOF", source, p14, z, mode.jac_rounds))
    out["jacobian"] = [
        {
            **asdict(r),
            "ratio": r.ratio,
            "best_step": r.best_step[0],
            "best_rel_diff": r.best_step[1],
        }
        for r in jrows
    ]
    print_table(
        f"Jacobian (ms: min of {mode.jac_rounds} interleaved rounds; fd: central differences, "
        f"h = FD_STEP = {FD_STEP:g}; rel diff = max|J_fd - J_exact| / max|J_exact|; best: "
        f"over h in {list(FD_STEPS)})",
        JAC_HEADER,
        JAC_RULE,
        [format_jacobian(r) for r in jrows],
    )
    for jr in jrows:
        steps = ", ".join(f"h={h}: {d:.1e}" for h, d in jr.rel_diff_by_step.items())
        print(
            f"  {jr.model} ({jr.source}; largest singular value "
            f"{jr.max_singular_value:.3g}): {steps}"
        )
    if z14 is not None:
        r14 = jrows[-1]
        met = r14.ratio >= GOAL_JACOBIAN_SPEEDUP
        goals["jacobian_speedup_14dof"] = goal(
            r14.ratio,
            GOAL_JACOBIAN_SPEEDUP,
            met,
            f"exact Jacobian at 14 DOF {r14.ratio:.1f}x faster than fd "
            f"({r14.exact_ms:.0f} vs {r14.fd_ms:.0f} ms) vs goal >= "
            f"{GOAL_JACOBIAN_SPEEDUP:g}x: {'met' if met else 'NOT met'}",
        )
    worst = max(r.rel_diff for r in jrows)
    worst_best = max(r.best_step[1] for r in jrows)
    met = worst <= GOAL_JACOBIAN_AGREEMENT
    goals["jacobian_agreement"] = goal(
        worst,
        GOAL_JACOBIAN_AGREEMENT,
        met,
        f"max rel diff exact vs fd (h = {FD_STEP:g}) {worst:.1e} vs goal <= "
        f"{GOAL_JACOBIAN_AGREEMENT:g}: {'met' if met else 'NOT met'}; with the best step of "
        f"{list(FD_STEPS)} it is {worst_best:.1e}",
    )

    # 4: LM vs IPOPT
    if mode.full:
        ip: SolveRow | None = pair["ipopt"]
        if ip is None:
            print(f"\n4. LM vs IPOPT skipped: {pair['note']}")
            out["lm_vs_ipopt"] = {"skipped": pair["note"]}
        else:
            print_table(
                "LM vs IPOPT, 2° five-link step (interleaved rounds)",
                IPOPT_HEADER,
                IPOPT_RULE,
                [format_ipopt(pair["lm"], None), format_ipopt(ip, pair["dv0"])],
            )
            print(f"  IPOPT: {ip.note}; its residual is the segment replay on its knots")
            out["lm_vs_ipopt"] = {
                "lm": asdict(pair["lm"]),
                "ipopt": asdict(ip),
                "max_abs_dv0": pair["dv0"],
                "wall_ratio_ipopt_over_lm": ip.wall_s / pair["lm"].wall_s,
            }
    else:
        out["lm_vs_ipopt"] = None
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="item 1's 2 degree solve and item 3 at 5 DOF only: a smoke test",
    )
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results here")
    args = parser.parse_args(argv)
    mode = QUICK if args.quick else FULL
    env = environment()
    print(
        f"rotto ballistic benchmark: python {env['python']}, pinocchio {env['pinocchio']}, "
        f"{env['nproc']} CPUs, {'quick' if args.quick else 'full'} mode "
        f"({mode.solve_rounds} rounds per solve, {mode.jac_rounds} per Jacobian, min kept)"
    )
    t0 = time.perf_counter()
    out = run(mode)
    elapsed = time.perf_counter() - t0
    print("\nGoals:")
    for g in out["goals"].values():
        print(f"  {g['text']}")
    print(f"benchmark wall time {elapsed:.1f} s")
    if args.json:
        payload = {
            "environment": env,
            "mode": {"quick": args.quick, **asdict(mode)},
            **out,
            "elapsed_s": elapsed,
        }
        args.json.write_text(json.dumps(payload, indent=2, default=_jsonable) + "\n")
    return 0


def _jsonable(obj: object) -> object:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


if __name__ == "__main__":
    sys.exit(main())
