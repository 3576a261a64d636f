"""One entry point for a ballistic step: the solver strategies behind ``rotto ballistic solve``.

``lm``: single shooting with Levenberg-Marquardt from the linearised solution.
``ms``: multiple shooting (``segments`` segments) with LM from the same guess.
``ipopt``: direct collocation with IPOPT from the straight-line guess, then an LM
multiple-shooting polish from its ``v(0)`` so the result is an exact ballistic motion.
``continuation``: pseudo-arclength continuation in the step time from a quick step
(``T_start``), where the linearised solution is a good guess.
``auto``: ``ipopt``; if that fails, ``ms``; if that fails, ``continuation``.

One wall-clock budget (``timeout_s``, :class:`~ballistic.budget.Budget`) holds for all of
it: every stage (IPOPT, its replays and polish, each fallback, each solve of a
continuation) gets what the stages before it left, and a solve whose budget ran out is a
result, not converged, with ``extras["budget"]["spent"]`` set and a message that says so.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Literal

from ballistic.budget import Budget
from ballistic.continuation import Homotopy, continue_branch
from ballistic.errors import ProblemError
from ballistic.linear import LinearisedModel
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm

Strategy = Literal["auto", "lm", "ms", "ipopt", "continuation"]
STRATEGIES: tuple[str, ...] = ("auto", "lm", "ms", "ipopt", "continuation")
#: the strategies of ``auto`` by the name of their step in :func:`solve_step`
_NAMES = {"ipopt": "ipopt", "linear": "ms", "continuation": "continuation"}


def solve_step(
    problem: StepProblem,
    strategy: Strategy = "auto",
    segments: int = 4,
    jacobian: Literal["exact", "fd"] = "exact",
    T_start: float = 0.15,
    ipopt_intervals: int = 80,
    max_nfev: int = 200,
    timeout_s: float = 600.0,
    feasible: bool = False,
    clearance: float = 0.01,
    contact: bool = False,
    budget: Budget | None = None,
) -> BVPResult:
    """Solve a step problem; the result's ``extras["attempts"]`` lists what was tried.

    ``timeout_s`` [s] bounds the whole solve, every stage of every attempt: a stage still
    running then stops within one evaluation (of IPOPT's Pinocchio callbacks, of a
    right-hand side of the shooting integrators), the result is not converged and its
    message says so, and no further attempt starts. ``extras["iteration_s"]``: the wall
    time [s] of every iteration of every stage; ``extras["budget"]``: ``timeout_s``,
    ``wall_s``, ``spent`` (the budget ran out before a solution was found) and
    ``longest_iteration_s`` (what one more iteration would have cost). ``budget``: the
    budget of a larger job this solve is part of (a command that started before it), when
    it ends first.

    ``feasible``: only IPOPT, with the joint limits as bounds and the swing-foot frame at
    least ``clearance`` [m] above the ground between 10 % and 90 % of the step; when its
    least-torque optimum needs torque, no ballistic step meets those constraints near
    IPOPT's guess and the result is not converged (the shooting polish, which knows no
    constraints, is not run then). The clearance holds the corners of a flat swing sole
    (the foot frame of a point foot). ``contact`` (with ``feasible``): the stance foot's
    ground wrench as well (normal force, friction, centre of pressure inside the sole;
    :class:`~ballistic.ipopt.IpoptSettings` ``ground_contact``).
    """
    t0 = time.perf_counter()
    budget = Budget.of(timeout_s, budget)
    attempts: list[dict[str, object]] = []
    iterations: list[float] = []
    """the wall time [s] of every iteration of every stage"""
    ms = ShootingSettings(
        jacobian=jacobian, segments=segments, max_nfev=max_nfev, timeout_s=timeout_s
    )

    def note(name: str, res: BVPResult) -> BVPResult:
        iterations.extend(res.extras.get("iteration_s", []))
        attempts.append(
            {
                "strategy": name,
                "converged": res.converged,
                "residual_norm": res.residual_norm,
                "wall_s": res.wall_s,
                "message": res.message,
            }
        )
        return res

    def linear() -> BVPResult:
        v0 = LinearisedModel(problem.body).initial_velocity(problem.q0, problem.qT, problem.T)
        if strategy == "lm":
            single = replace(ms, segments=1)
            return note("lm", solve_lm(problem, problem.pack(v0), single, budget=budget))
        return note("ms", solve_lm(problem, problem.pack(v0), ms, budget=budget))

    def ipopt() -> BVPResult:
        from ballistic.ipopt import IpoptSettings, solve_ipopt

        settings = IpoptSettings(N=ipopt_intervals, timeout_s=timeout_s)
        if feasible:
            settings = replace(
                settings,
                joint_limits=True,
                foot_clearance=True,
                sole_clearance=True,
                h_min=clearance,
                ground_contact=contact,
            )
        coarse = note("ipopt", solve_ipopt(problem, settings, budget=budget))
        if not coarse.converged:
            return coarse
        tau = float(coarse.extras["max_abs_tau"])
        if feasible and tau > settings.ballistic_tau_tol:
            coarse.converged = False
            coarse.message = (
                f"no ballistic step within the joint limits and {clearance:g} m of clearance"
                + (", with the ground wrench inside the sole and friction," if contact else "")
                + f" near IPOPT's guess: the least-torque step needs max |tau| = {tau:.3g} N m"
            )
            attempts[-1].update(converged=False, message=coarse.message)
            return coarse
        polished = note("ms-polish", solve_lm(problem, problem.pack(coarse.v0), ms, budget=budget))
        polished.extras["ipopt"] = {
            "v0": coarse.v0.tolist(),
            "wall_s": coarse.wall_s,
            "iterations": coarse.iterations,
            "max_abs_tau": tau,
        }
        return polished

    def continuation() -> BVPResult:
        quick = replace(problem, T=min(T_start, problem.T))
        v0 = LinearisedModel(problem.body).initial_velocity(quick.q0, quick.qT, quick.T)
        cont = continue_branch(Homotopy(quick, problem), v0, ms, budget=budget)
        iterations.extend(cont.iteration_s)
        if cont.final is None:
            res = solve_lm(problem, problem.pack(v0), ms, budget=budget)
            res.message = f"continuation in T: {cont.message}"
            return note("continuation", res)
        cont.final.extras["continuation"] = {
            "steps": cont.steps,
            "turning_points": cont.turning_points,
            "wall_s": cont.wall_s,
        }
        return note("continuation", cont.final)

    if contact and not feasible:
        raise ProblemError("contact=True constrains the IPOPT route of feasible=True; set both")
    if feasible and strategy not in ("auto", "ipopt"):
        raise ProblemError(
            f"feasible=True needs the IPOPT route (strategy 'ipopt' or 'auto'), not {strategy!r}"
        )
    if feasible:
        strategy = "ipopt"
    order = {
        "lm": [linear],
        "ms": [linear],
        "ipopt": [ipopt],
        "continuation": [continuation],
        "auto": [ipopt, linear, continuation],
    }[strategy]
    res: BVPResult | None = None
    tried = 0
    for attempt in order:
        if res is not None and budget.spent:
            break
        res = attempt()
        tried += 1
        if res.converged:
            break
    assert res is not None
    spent = not res.converged and budget.spent
    if spent:
        left_out = [_NAMES[a.__name__] for a in order[tried:]]
        parts = [] if "time budget" in res.message else [budget.message()]
        parts.append(res.message)
        if left_out:
            parts.append(f"{' and '.join(left_out)} not tried")
        res.message = "; ".join(parts)
    res.extras["attempts"] = attempts
    res.extras["iteration_s"] = iterations
    res.extras["strategy"] = strategy
    res.wall_s = time.perf_counter() - t0
    res.extras["budget"] = {
        "timeout_s": budget.timeout_s,
        "wall_s": res.wall_s,
        "spent": spent,
        "longest_iteration_s": max(iterations, default=0.0),
    }
    return res
