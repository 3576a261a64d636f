"""One entry point for a ballistic step: the solver strategies behind ``rotto ballistic solve``.

``lm``: single shooting with Levenberg-Marquardt from the linearised solution.
``ms``: multiple shooting (``segments`` segments) with LM from the same guess.
``ipopt``: direct collocation with IPOPT from the straight-line guess, then an LM
multiple-shooting polish from its ``v(0)`` so the result is an exact ballistic motion.
``continuation``: pseudo-arclength continuation in the step time from a quick step
(``T_start``), where the linearised solution is a good guess.
``auto``: ``ipopt``; if that fails, ``ms``; if that fails, ``continuation``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Literal

from ballistic.continuation import Homotopy, continue_branch
from ballistic.errors import ProblemError
from ballistic.linear import LinearisedModel
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm

Strategy = Literal["auto", "lm", "ms", "ipopt", "continuation"]
STRATEGIES: tuple[str, ...] = ("auto", "lm", "ms", "ipopt", "continuation")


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
) -> BVPResult:
    """Solve a step problem; the result's ``extras["attempts"]`` lists what was tried.

    ``timeout_s`` [s] bounds the whole solve: an attempt still running then stops (not
    converged, its message says so) and no further attempt starts.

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
    attempts: list[dict[str, object]] = []
    ms = ShootingSettings(
        jacobian=jacobian, segments=segments, max_nfev=max_nfev, timeout_s=timeout_s
    )

    def note(name: str, res: BVPResult) -> BVPResult:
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
            return note("lm", solve_lm(problem, problem.pack(v0), replace(ms, segments=1)))
        return note("ms", solve_lm(problem, problem.pack(v0), ms))

    def ipopt() -> BVPResult:
        from ballistic.ipopt import IpoptSettings, solve_ipopt

        settings = IpoptSettings(N=ipopt_intervals)
        if feasible:
            settings = replace(
                settings,
                joint_limits=True,
                foot_clearance=True,
                sole_clearance=True,
                h_min=clearance,
                ground_contact=contact,
            )
        coarse = note("ipopt", solve_ipopt(problem, settings))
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
        polished = note("ms-polish", solve_lm(problem, problem.pack(coarse.v0), ms))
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
        cont = continue_branch(Homotopy(quick, problem), v0, ms)
        if cont.final is None:
            res = solve_lm(problem, problem.pack(v0), ms)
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
    for attempt in order:
        left = timeout_s - (time.perf_counter() - t0)
        if res is not None and left <= 0:
            res.message = f"time budget of {timeout_s:g} s spent; {res.message}"
            break
        ms = replace(ms, timeout_s=max(left, 1e-3))
        res = attempt()
        if res.converged:
            break
    assert res is not None
    res.extras["attempts"] = attempts
    res.extras["strategy"] = strategy
    res.wall_s = time.perf_counter() - t0
    return res
