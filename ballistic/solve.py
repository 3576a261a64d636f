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
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Literal

from ballistic.budget import Budget
from ballistic.continuation import Homotopy, continue_branch
from ballistic.errors import ProblemError
from ballistic.linear import LinearisedModel
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm

if TYPE_CHECKING:
    from ballistic.ipopt import IpoptSettings

Strategy = Literal["auto", "lm", "ms", "ipopt", "continuation"]
STRATEGIES: tuple[str, ...] = ("auto", "lm", "ms", "ipopt", "continuation")
#: the stages of each strategy, in the order they are tried (:func:`solve_step`)
_ORDER: dict[str, tuple[str, ...]] = {
    "lm": ("linear",),
    "ms": ("linear",),
    "ipopt": ("ipopt",),
    "continuation": ("continuation",),
    "auto": ("ipopt", "linear", "continuation"),
}
#: the strategies of ``auto`` by the name of their stage in :func:`solve_step`
_NAMES = {"ipopt": "ipopt", "linear": "ms", "continuation": "continuation"}


@dataclass(frozen=True)
class SolveSettings:
    """How :func:`solve_step` solves a step."""

    segments: int = 4
    """multiple-shooting segments (``ms``, the polish after IPOPT, the continuation)"""
    jacobian: Literal["exact", "fd"] = "exact"
    """the shooting Jacobians: exact sensitivities or finite differences"""
    T_start: float = 0.15
    """step time [s] of the quick step a continuation starts from"""
    ipopt_intervals: int = 80
    """collocation intervals of IPOPT's transcription"""
    max_nfev: int = 200
    """evaluation budget of each LM solve"""
    timeout_s: float = 600.0
    """wall-clock budget of the whole solve [s]"""
    feasible: bool = False
    """only IPOPT, with the joint limits as bounds and the swing foot held clear"""
    clearance: float = 0.01
    """with ``feasible``: the swing-foot frame's least height [m] between 10 % and 90 % of
    the step"""
    contact: bool = False
    """with ``feasible``: the stance foot's ground wrench constrained as well"""

    def shooting(self) -> ShootingSettings:
        """The settings of the multiple-shooting LM solves."""
        return ShootingSettings(
            jacobian=self.jacobian,
            segments=self.segments,
            max_nfev=self.max_nfev,
            timeout_s=self.timeout_s,
        )


@dataclass
class _Log:
    """What a solve tried: one record per stage, and the wall time [s] of every iteration
    of every stage."""

    attempts: list[dict[str, object]] = field(default_factory=list)
    iterations: list[float] = field(default_factory=list)

    def note(self, name: str, res: BVPResult) -> BVPResult:
        self.iterations.extend(res.extras.get("iteration_s", []))
        self.attempts.append(
            {
                "strategy": name,
                "converged": res.converged,
                "residual_norm": res.residual_norm,
                "wall_s": res.wall_s,
                "message": res.message,
            }
        )
        return res


@dataclass
class _Solve:
    """One call of :func:`solve_step`: its problem, settings, budget and log."""

    problem: StepProblem
    strategy: str
    settings: SolveSettings
    budget: Budget
    ms: ShootingSettings
    log: _Log = field(default_factory=_Log)

    def linear(self) -> BVPResult:
        """LM (single shooting for ``lm``, else multiple) from the linearised solution."""
        p = self.problem
        v0 = LinearisedModel(p.body).initial_velocity(p.q0, p.qT, p.T)
        if self.strategy == "lm":
            single = replace(self.ms, segments=1)
            return self.log.note("lm", solve_lm(p, p.pack(v0), single, budget=self.budget))
        return self.log.note("ms", solve_lm(p, p.pack(v0), self.ms, budget=self.budget))

    def ipopt(self) -> BVPResult:
        """IPOPT, then the LM polish from its ``v(0)`` (not run for a ``feasible`` optimum
        that needs torque)."""
        from ballistic.ipopt import solve_ipopt

        st, p = self.settings, self.problem
        ipopt = _ipopt_settings(st)
        coarse = self.log.note("ipopt", solve_ipopt(p, ipopt, budget=self.budget))
        if not coarse.converged:
            return coarse
        tau = float(coarse.extras["max_abs_tau"])
        if st.feasible and tau > ipopt.ballistic_tau_tol:
            coarse.converged = False
            coarse.message = (
                f"no ballistic step within the joint limits and {st.clearance:g} m of clearance"
                + (", with the ground wrench inside the sole and friction," if st.contact else "")
                + f" near IPOPT's guess: the least-torque step needs max |tau| = {tau:.3g} N m"
            )
            self.log.attempts[-1].update(converged=False, message=coarse.message)
            return coarse
        polished = self.log.note(
            "ms-polish", solve_lm(p, p.pack(coarse.v0), self.ms, budget=self.budget)
        )
        polished.extras["ipopt"] = {
            "v0": coarse.v0.tolist(),
            "wall_s": coarse.wall_s,
            "iterations": coarse.iterations,
            "max_abs_tau": tau,
        }
        return polished

    def continuation(self) -> BVPResult:
        """Pseudo-arclength continuation in ``T`` from the quick step of ``T_start``."""
        p = self.problem
        quick = replace(p, T=min(self.settings.T_start, p.T))
        v0 = LinearisedModel(p.body).initial_velocity(quick.q0, quick.qT, quick.T)
        cont = continue_branch(Homotopy(quick, p), v0, self.ms, budget=self.budget)
        self.log.iterations.extend(cont.iteration_s)
        if cont.final is None:
            res = solve_lm(p, p.pack(v0), self.ms, budget=self.budget)
            res.message = f"continuation in T: {cont.message}"
            return self.log.note("continuation", res)
        cont.final.extras["continuation"] = {
            "steps": cont.steps,
            "turning_points": cont.turning_points,
            "wall_s": cont.wall_s,
        }
        return self.log.note("continuation", cont.final)

    def stage(self, name: str) -> Callable[[], BVPResult]:
        stages: dict[str, Callable[[], BVPResult]] = {
            "linear": self.linear,
            "ipopt": self.ipopt,
            "continuation": self.continuation,
        }
        return stages[name]


def _ipopt_settings(settings: SolveSettings) -> IpoptSettings:
    """IPOPT's settings for a solve: ``feasible`` adds the joint limits, the swing foot's
    clearance and (``contact``) the ground wrench."""
    from ballistic.ipopt import IpoptSettings

    ipopt = IpoptSettings(N=settings.ipopt_intervals, timeout_s=settings.timeout_s)
    if settings.feasible:
        ipopt = replace(
            ipopt,
            joint_limits=True,
            foot_clearance=True,
            sole_clearance=True,
            h_min=settings.clearance,
            ground_contact=settings.contact,
        )
    return ipopt


def solve_step(
    problem: StepProblem,
    strategy: Strategy = "auto",
    settings: SolveSettings | None = None,
    budget: Budget | None = None,
) -> BVPResult:
    """Solve a step problem; the result's ``extras["attempts"]`` lists what was tried.

    ``settings.timeout_s`` [s] bounds the whole solve, every stage of every attempt: a
    stage still running then stops within one evaluation (of IPOPT's Pinocchio callbacks,
    of a right-hand side of the shooting integrators), the result is not converged and its
    message says so, and no further attempt starts. ``extras["iteration_s"]``: the wall
    time [s] of every iteration of every stage; ``extras["budget"]``: ``timeout_s``,
    ``wall_s``, ``spent`` (the budget ran out before a solution was found) and
    ``longest_iteration_s`` (what one more iteration would have cost). ``budget``: the
    budget of a larger job this solve is part of (a command that started before it), when
    it ends first.

    ``settings.feasible``: only IPOPT, with the joint limits as bounds and the swing-foot
    frame at least ``clearance`` [m] above the ground between 10 % and 90 % of the step;
    when its least-torque optimum needs torque, no ballistic step meets those constraints
    near IPOPT's guess and the result is not converged (the shooting polish, which knows no
    constraints, is not run then). The clearance holds the corners of a flat swing sole
    (the foot frame of a point foot). ``contact`` (with ``feasible``): the stance foot's
    ground wrench as well (normal force, friction, centre of pressure inside the sole;
    :class:`~ballistic.ipopt.IpoptSettings` ``ground_contact``).
    """
    t0 = time.perf_counter()
    settings = settings or SolveSettings()
    run = _Solve(
        problem,
        _checked_strategy(strategy, settings),
        settings,
        Budget.of(settings.timeout_s, budget),
        settings.shooting(),
    )
    order = _ORDER[run.strategy]
    res: BVPResult | None = None
    tried = 0
    for name in order:
        if res is not None and run.budget.spent:
            break
        res = run.stage(name)()
        tried += 1
        if res.converged:
            break
    assert res is not None
    _report(res, run, order[tried:], time.perf_counter() - t0)
    return res


def _checked_strategy(strategy: str, settings: SolveSettings) -> str:
    """The strategy a solve runs: ``ipopt`` for a ``feasible`` one.

    Raises:
        ProblemError: ``contact`` without ``feasible``, or ``feasible`` with a strategy
            other than ``ipopt`` or ``auto``.
    """
    if settings.contact and not settings.feasible:
        raise ProblemError("contact=True constrains the IPOPT route of feasible=True; set both")
    if settings.feasible and strategy not in ("auto", "ipopt"):
        raise ProblemError(
            f"feasible=True needs the IPOPT route (strategy 'ipopt' or 'auto'), not {strategy!r}"
        )
    return "ipopt" if settings.feasible else strategy


def _report(res: BVPResult, run: _Solve, left: tuple[str, ...], wall_s: float) -> None:
    """Write into the final result what was tried, the iterations' times and the budget
    (a message that says what the spent budget left untried)."""
    budget, iterations = run.budget, run.log.iterations
    spent = not res.converged and budget.spent
    if spent:
        left_out = [_NAMES[name] for name in left]
        parts = [] if "time budget" in res.message else [budget.message()]
        parts.append(res.message)
        if left_out:
            parts.append(f"{' and '.join(left_out)} not tried")
        res.message = "; ".join(parts)
    res.extras["attempts"] = run.log.attempts
    res.extras["iteration_s"] = iterations
    res.extras["strategy"] = run.strategy
    res.wall_s = wall_s
    res.extras["budget"] = {
        "timeout_s": budget.timeout_s,
        "wall_s": res.wall_s,
        "spent": spent,
        "longest_iteration_s": max(iterations, default=0.0),
    }
