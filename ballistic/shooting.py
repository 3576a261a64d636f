"""Single and multiple shooting with Levenberg-Marquardt (section 5.2.1, Fig. 5.7).

The residual ``r(z)`` of a :class:`~ballistic.problem.StepProblem` is evaluated by
integrating the zero-torque flow; its Jacobian comes from the variational equations
(``jacobian="exact"``, :mod:`ballistic.flow`) or from central finite differences
(``jacobian="fd"``, the baseline). LM is MINPACK's ``lmder`` through
``scipy.optimize.least_squares(method="lm")``.

Multiple shooting splits ``[0, T]`` into ``N`` segments; the unknowns are the free
initial velocities and the states at the inner nodes, the residuals the state defects at
the nodes and the boundary residual at ``T``; each segment's block of the Jacobian comes
from its own variational integration.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import OptimizeResult, least_squares

from ballistic.budget import Budget
from ballistic.errors import IntegrationError, ProblemError, SolveTimeoutError
from ballistic.flow import FlowResult, ZeroTorqueFlow
from ballistic.problem import RESIDUAL_TOL, BVPResult, StepProblem
from rotto_dyn.multibody import Array

Jacobian = Literal["exact", "fd"]
#: central-difference step for the finite-difference Jacobian [rad/s]: measured best for
#: these steps (bench/ballistic.py sweeps it): the Jacobians reach 1e5, so 1e-6 is already
#: outside the linear range (4 % error)
FD_STEP = 1e-8


#: most multiple-shooting segments (the Jacobian has (2n)^2 entries per segment pair)
MAX_SEGMENTS = 200


@dataclass(frozen=True)
class ShootingSettings:
    """Settings of a shooting solve (recorded in results and gait files)."""

    jacobian: Jacobian = "exact"
    rtol: float = 1e-12
    """integrator relative tolerance"""
    atol: float = 1e-12
    method: str = "DOP853"
    tol: float = RESIDUAL_TOL
    """converged when max |residual| <= tol [rad]"""
    max_nfev: int = 200
    segments: int = 1
    """1 = single shooting; N > 1 = multiple shooting"""
    timeout_s: float = 600.0
    """wall-clock budget [s]: a solve still running then stops, not converged, and says so
    (within one right-hand-side evaluation of the flow); a :class:`~ballistic.budget.Budget`
    handed to the solve that ends earlier wins"""
    stop_at: float = 0.0
    """stop LM as soon as max |residual| <= stop_at [rad] (0: run MINPACK to its own
    tolerances, at rounding level, which spends several Jacobians below 1e-12 rad)"""

    def __post_init__(self) -> None:
        if not 0.0 <= self.stop_at <= self.tol:
            raise ProblemError(f"stop_at = {self.stop_at} must be in [0, tol = {self.tol}]")
        if not (self.rtol > 0 and self.atol > 0 and self.tol > 0 and self.timeout_s > 0):
            raise ProblemError(
                f"shooting settings need positive rtol, atol, tol and timeout_s, got "
                f"{self.rtol}, {self.atol}, {self.tol}, {self.timeout_s}"
            )
        if self.max_nfev < 1 or not 1 <= self.segments <= MAX_SEGMENTS:
            raise ProblemError(
                f"max_nfev = {self.max_nfev} must be >= 1 and segments = {self.segments} "
                f"in [1, {MAX_SEGMENTS}]"
            )

    def as_dict(self) -> dict[str, object]:
        return dict(self.__dict__)


class _Counter:
    def __init__(self) -> None:
        self.nfev = 0
        self.njev = 0
        self.rhs = 0
        self.times = [time.perf_counter()]
        """``time.perf_counter()`` at the start and at each Jacobian evaluation"""
        self.best: tuple[float, Array, Array] | None = None
        """``(max |r|, unknowns, r)`` of the best residual evaluated: what a solve stopped
        by its budget returns"""

    def saw(self, z: Array, r: Array) -> Array:
        norm = float(np.max(np.abs(r))) if r.size else 0.0
        if np.isfinite(norm) and (self.best is None or norm < self.best[0]):
            self.best = (norm, np.array(z, copy=True), np.array(r, copy=True))
        return r

    def jacobian(self) -> None:
        """One more Jacobian evaluation: one iteration of LM (or of a Newton correction)."""
        self.njev += 1
        self.times.append(time.perf_counter())

    def iteration_s(self) -> list[float]:
        """Wall time [s] of each iteration: from the start (or the Jacobian before) to
        each Jacobian evaluation."""
        return np.diff(self.times).tolist()

    def fallback(
        self, exc: IntegrationError, guess: Callable[[], Array], size: int
    ) -> tuple[Array, Array, str]:
        """Unknowns, residual and message of a solve that an integration error stopped:
        the best point seen when it was the budget (a warm start for a longer one), else
        the guess with an infinite residual."""
        if isinstance(exc, SolveTimeoutError) and self.best is not None:
            return self.best[1], self.best[2], str(exc)
        return guess(), np.full(size, np.inf), str(exc)


class SingleShooting:
    """Residual and Jacobian of a step problem by one integration over ``[0, T]``; the
    integrations stop when ``settings.timeout_s`` or ``budget``, whichever ends first, is
    spent."""

    def __init__(
        self, problem: StepProblem, settings: ShootingSettings, budget: Budget | None = None
    ) -> None:
        self.p = problem
        self.s = settings
        self.flow = ZeroTorqueFlow(problem.body, settings.rtol, settings.atol, settings.method)
        self.flow.budget = Budget.of(settings.timeout_s, budget)
        self.count = _Counter()
        n = problem.n
        seeds = np.zeros((2 * n, int(problem.free.sum())))
        seeds[n + np.flatnonzero(problem.free), np.arange(seeds.shape[1])] = 1.0
        self.seeds = seeds
        self._cache: tuple[bytes, FlowResult] | None = None

    def _run(self, z: Array, sens: bool) -> tuple[FlowResult, Array, float]:
        v0, T = self.p.split(z)
        key = z.tobytes()
        if self._cache and self._cache[0] == key and (self._cache[1].Phi is not None or not sens):
            return self._cache[1], v0, T
        res = self.flow.integrate(np.concatenate([self.p.q0, v0]), T, self.seeds if sens else None)
        self.count.rhs += res.nfev
        self._cache = (key, res)
        return res, v0, T

    def residual(self, z: Array) -> Array:
        self.count.nfev += 1
        res, v0, _ = self._run(z, False)
        n = self.p.n
        return self.count.saw(z, self.p.residual_from(res.xT[:n], res.xT[n:], v0))

    def jacobian(self, z: Array) -> Array:
        self.count.jacobian()
        if self.s.jacobian == "fd":
            return self._fd_jacobian(z)
        res, v0, T = self._run(z, True)
        assert res.Phi is not None
        return self._assemble(res, v0)

    def _assemble(self, res: FlowResult, v0: Array) -> Array:
        p, n = self.p, self.p.n
        Phi = res.Phi
        assert Phi is not None
        dq, dv = Phi[:n], Phi[n:]  # d q(T)/d v0_free, d v(T)/d v0_free
        k = dq.shape[1]
        cols = k + int(p.free_T)
        J = np.zeros((p.n_residuals, cols))
        J[:n, :k] = dq
        row = n
        free = np.flatnonzero(p.free)
        for c in p.conditions:
            m = c.d.size
            J[row : row + m, :k] = c.Cq @ dq + c.Cv @ dv + c.C0[:, free]
            row += m
        if p.free_T:
            f = self.flow.f(0.0, res.xT)
            J[:n, k] = f[:n]
            row = n
            for c in p.conditions:
                m = c.d.size
                J[row : row + m, k] = c.Cq @ f[:n] + c.Cv @ f[n:]
                row += m
        return J

    def _fd_jacobian(self, z: Array) -> Array:
        J = np.zeros((self.p.n_residuals, z.size))
        for i in range(z.size):
            e = np.zeros(z.size)
            e[i] = FD_STEP
            J[:, i] = (self.residual(z + e) - self.residual(z - e)) / (2 * FD_STEP)
        return J


def solve_lm(
    problem: StepProblem,
    z0: Array,
    settings: ShootingSettings | None = None,
    nodes: Array | None = None,
    budget: Budget | None = None,
) -> BVPResult:
    """Levenberg-Marquardt on the shooting residual from the guess ``z0`` (unknowns of
    ``problem``: free ``v(0)`` components, then ``T`` if free); with multiple shooting,
    ``nodes`` (``(segments - 1, 2n)``: the states at ``t = k T / segments``) guesses the
    inner nodes instead of integrating ``z0``. ``budget``: the wall-clock budget of a
    larger solve this one is a stage of (``settings.timeout_s`` still applies)."""
    s = settings or ShootingSettings()
    if s.segments > 1:
        return solve_multiple_shooting(problem, z0, s, nodes, budget)
    shoot = SingleShooting(problem, s, budget)
    t0 = time.perf_counter()
    z0 = np.asarray(z0, float)
    if z0.shape != (problem.n_unknowns,):
        raise ProblemError(f"initial guess has shape {z0.shape}, expected ({problem.n_unknowns},)")
    try:
        out = _lm(shoot.residual, z0, shoot.jacobian, s.max_nfev, s.stop_at)
        z, message = out.x, str(out.message)
        r = shoot.residual(z)
    except IntegrationError as exc:
        z, r, message = shoot.count.fallback(exc, lambda: z0, problem.n_residuals)
    return _result(
        problem, z, r, shoot.count, time.perf_counter() - t0, message, "lm-single-shooting", s
    )


class _ReachedError(Exception):
    """Raised from the residual to stop MINPACK at ``stop_at``."""

    def __init__(self, x: Array) -> None:
        self.x = x


def _lm(
    fun: Callable[[Array], Array],
    x0: Array,
    jac: Callable[[Array], Array],
    max_nfev: int,
    stop_at: float = 0.0,
) -> OptimizeResult:
    """MINPACK's LM with tolerances at rounding level: convergence is judged on the
    residual afterwards (``ShootingSettings.tol``); with ``stop_at > 0`` it stops at the
    first point whose max |residual| is at most that."""

    def watched(x: Array) -> Array:
        r = fun(x)
        if stop_at > 0.0 and r.size and float(np.max(np.abs(r))) <= stop_at:
            raise _ReachedError(np.array(x, copy=True))
        return r

    try:
        return least_squares(
            watched,
            x0,
            jac=jac,
            method="lm",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
            max_nfev=max_nfev,
            x_scale="jac",
        )
    except _ReachedError as hit:
        return OptimizeResult(x=hit.x, message=f"max |residual| <= stop_at = {stop_at:g}")


def _result(
    problem: StepProblem,
    z: Array,
    r: Array,
    count: _Counter,
    wall: float,
    message: str,
    solver: str,
    s: ShootingSettings,
) -> BVPResult:
    v0, T = problem.split(z)
    norm = float(np.max(np.abs(r))) if r.size else 0.0
    converged = bool(np.isfinite(norm) and norm <= s.tol)
    if not converged and np.isfinite(norm):
        message = f"residual {norm:.3g} rad > {s.tol:g}: {message}"
    return BVPResult(
        converged=converged,
        v0=v0,
        T=T,
        residual=r,
        residual_norm=norm,
        iterations=count.njev,
        nfev=count.nfev,
        njev=count.njev,
        rhs_evals=count.rhs,
        wall_s=wall,
        message=message,
        solver=solver,
        settings=s.as_dict(),
        extras={"iteration_s": count.iteration_s()},
    )


# ---------------------------------------------------------------------- multiple shooting
class MultipleShooting:
    """Unknowns ``[v0_free, x_1, ..., x_{N-1}, (T)]`` on equal segments of ``[0, T]``."""

    def __init__(
        self, problem: StepProblem, settings: ShootingSettings, budget: Budget | None = None
    ) -> None:
        if problem.free_T:
            raise ProblemError(
                "multiple shooting with a free step time is not supported; "
                "use single shooting or continuation in T"
            )
        self.p, self.s = problem, settings
        self.N = settings.segments
        self.flow = ZeroTorqueFlow(problem.body, settings.rtol, settings.atol, settings.method)
        self.flow.budget = Budget.of(settings.timeout_s, budget)
        self.count = _Counter()
        self.k = int(problem.free.sum())
        n = problem.n
        self.first_seeds = np.zeros((2 * n, self.k))
        self.first_seeds[n + np.flatnonzero(problem.free), np.arange(self.k)] = 1.0

    def unpack(self, w: Array) -> tuple[Array, list[Array]]:
        n = self.p.n
        v0, _ = self.p.split(w[: self.k])
        nodes = [np.concatenate([self.p.q0, v0])]
        for i in range(self.N - 1):
            nodes.append(w[self.k + 2 * n * i : self.k + 2 * n * (i + 1)])
        return v0, nodes

    def initial(self, z0: Array) -> Array:
        """Nodes from a single-shooting guess (integrating it; runaway segments clipped)."""
        v0, _ = self.p.split(z0)
        x = np.concatenate([self.p.q0, v0])
        h = self.p.T / self.N
        w = [np.asarray(z0, float)[: self.k]]
        for _ in range(self.N - 1):
            try:
                x = self.flow.integrate(x, h).xT
            except IntegrationError:
                pass
            w.append(x)
        return np.concatenate(w)

    def _segments(self, w: Array, sens: bool) -> tuple[Array, list[FlowResult]]:
        v0, nodes = self.unpack(w)
        h = self.p.T / self.N
        n = self.p.n
        out = []
        for i, x in enumerate(nodes):
            seeds = None
            if sens:
                seeds = self.first_seeds if i == 0 else np.eye(2 * n)
            res = self.flow.integrate(x, h, seeds)
            self.count.rhs += res.nfev
            out.append(res)
        return v0, out

    def residual(self, w: Array) -> Array:
        self.count.nfev += 1
        v0, segs = self._segments(w, False)
        return self.count.saw(w, self._stack(w, v0, segs))

    def _stack(self, w: Array, v0: Array, segs: list[FlowResult]) -> Array:
        n = self.p.n
        _, nodes = self.unpack(w)
        defects = [segs[i].xT - nodes[i + 1] for i in range(self.N - 1)]
        xT = segs[-1].xT
        return np.concatenate(defects + [self.p.residual_from(xT[:n], xT[n:], v0)])

    def jacobian(self, w: Array) -> Array:
        self.count.jacobian()
        n, k, N = self.p.n, self.k, self.N
        _, segs = self._segments(w, True)
        rows = 2 * n * (N - 1) + self.p.n_residuals
        J = np.zeros((rows, w.size))
        free = np.flatnonzero(self.p.free)
        for i, seg in enumerate(segs):
            Phi = seg.Phi
            assert Phi is not None
            col = slice(0, k) if i == 0 else slice(k + 2 * n * (i - 1), k + 2 * n * i)
            if i < N - 1:
                r = slice(2 * n * i, 2 * n * (i + 1))
                J[r, col] = Phi
                J[r, k + 2 * n * i : k + 2 * n * (i + 1)] = -np.eye(2 * n)
            else:
                r0 = 2 * n * (N - 1)
                J[r0 : r0 + n, col] = Phi[:n]
                row = r0 + n
                for c in self.p.conditions:
                    m = c.d.size
                    J[row : row + m, col] = c.Cq @ Phi[:n] + c.Cv @ Phi[n:]
                    J[row : row + m, :k] += c.C0[:, free]
                    row += m
        return J


def solve_multiple_shooting(
    problem: StepProblem,
    z0: Array,
    settings: ShootingSettings,
    nodes: Array | None = None,
    budget: Budget | None = None,
) -> BVPResult:
    ms = MultipleShooting(problem, settings, budget)
    t0 = time.perf_counter()
    if nodes is not None:
        nodes = np.asarray(nodes, float)
        if nodes.shape != (ms.N - 1, 2 * problem.n):
            raise ProblemError(
                f"node guess has shape {nodes.shape}, expected ({ms.N - 1}, {2 * problem.n})"
            )
    try:
        if nodes is None:
            w0 = ms.initial(np.asarray(z0, float))
        else:
            w0 = np.concatenate([np.asarray(z0, float)[: ms.k], nodes.ravel()])
        out = _lm(ms.residual, w0, ms.jacobian, settings.max_nfev, settings.stop_at)
        w, message = out.x, str(out.message)
        r = ms.residual(w)
    except IntegrationError as exc:
        w, r, message = ms.count.fallback(exc, lambda: ms.initial(np.asarray(z0, float)), 1)
    z = w[: ms.k]
    res = _result(
        problem,
        z,
        r,
        ms.count,
        time.perf_counter() - t0,
        message,
        f"lm-multiple-shooting-{settings.segments}",
        settings,
    )
    res.extras["nodes"] = w
    return res
