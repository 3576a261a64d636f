"""Continuation of ballistic steps: pseudo-arclength on the multiple-shooting system.

A :class:`Homotopy` joins two step problems (same model, same unknowns) by
``q0(l) = (1 - l) q0_a + l q0_b``, likewise ``qT`` and ``T``, for ``l`` in [0, 1]: the
step length, the step time or the body bending can be grown from a problem that is easy
(its linearised solution is good) to the one wanted (section 5.2.2: "the desired length of
the step can be obtained using the stepwise increasing of it").

Natural-parameter continuation (solve at l + dl from the previous solution) stops at a
fold, where the branch turns back in l; pseudo-arclength continuation parameterises the
branch by its arclength ``s`` instead: the predictor steps along the tangent of the
solution curve ``F(w, l) = 0`` (the secant of the last two points once there are two), the
corrector solves ``F(w, l) = 0`` together with ``t . (y - y_pred) = 0``. Turning points are
where the l-component of the tangent changes sign; they are reported.
All Jacobians are exact: ``dF/dw`` from the variational equations of every segment,
``dF/dl`` from the same integrations seeded with ``dx0/dl`` and the vector field at the
segment ends (for ``dT/dl``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ballistic.budget import Budget
from ballistic.errors import IntegrationError, ProblemError, SolveTimeoutError
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import MultipleShooting, ShootingSettings, solve_lm
from rotto_dyn.multibody import Array


@dataclass(frozen=True)
class Homotopy:
    """Problems ``a`` (l = 0) and ``b`` (l = 1) joined linearly in q0, qT and T."""

    a: StepProblem
    b: StepProblem

    def __post_init__(self) -> None:
        if self.a.body is not self.b.body or self.a.n_unknowns != self.b.n_unknowns:
            raise ProblemError("a homotopy joins two problems of the same model and unknowns")
        if self.a.free_T:
            raise ProblemError("continuation treats T as the parameter; free_T must be False")

    def at(self, lam: float) -> StepProblem:
        a, b = self.a, self.b
        return replace(
            a,
            q0=(1 - lam) * a.q0 + lam * b.q0,
            qT=(1 - lam) * a.qT + lam * b.qT,
            T=(1 - lam) * a.T + lam * b.T,
        )

    @property
    def dq0(self) -> Array:
        return self.b.q0 - self.a.q0

    @property
    def dqT(self) -> Array:
        return self.b.qT - self.a.qT

    @property
    def dT(self) -> float:
        return self.b.T - self.a.T


@dataclass
class BranchPoint:
    lam: float
    v0: Array
    w: Array
    residual_norm: float
    corrector_jacobians: int
    tangent_lam: float
    """l-component of the unit tangent (its sign flips at a fold)"""


@dataclass(frozen=True)
class StepContinuationSettings:
    """How :func:`continue_branch` steps along the branch (arclength in the scaled
    variables ``(w, lam_scale * l)``)."""

    ds: float = 0.3
    """first arclength step"""
    ds_min: float = 1e-4
    """the run stops when a step must shrink below this"""
    ds_max: float = 3.0
    """largest arclength step"""
    max_steps: int = 200
    """predictor-corrector steps allowed"""
    lam_scale: float = 10.0
    """weight of l in the arclength (w holds velocities of order 1 rad/s)"""
    max_newton: int = 7
    """corrector iterations per step"""
    path_rtol: float | None = 1e-10
    """integrator tolerance while following the branch (the points on the way are only
    guesses; None keeps the shooting settings' tolerance). The end problem is solved with
    the shooting settings as given. Measured on the 12 deg five-link step: 2.7x faster than
    following the branch at 1e-12, same final residual."""

    def __post_init__(self) -> None:
        if not (0 < self.ds_min <= self.ds <= self.ds_max) or not np.isfinite(self.ds_max):
            raise ProblemError(
                f"continuation steps need 0 < ds_min <= ds <= ds_max < inf, got "
                f"{self.ds_min}, {self.ds}, {self.ds_max}"
            )
        if self.max_steps < 1 or self.max_newton < 1 or not self.lam_scale > 0:
            raise ProblemError(
                "continuation needs max_steps >= 1, max_newton >= 1 and lam_scale > 0"
            )

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


@dataclass
class ContinuationResult:
    """The result convention of rotto: ``converged``, ``message``, ``wall_s``, ``extras``."""

    converged: bool
    """the end problem (l = 1) was solved"""
    final: BVPResult | None
    branch: list[BranchPoint]
    turning_points: list[float]
    """values of l where the branch folded back"""
    steps: int
    failed_steps: int
    nfev: int
    njev: int
    wall_s: float
    message: str
    settings: dict[str, object] = field(default_factory=dict)
    extras: dict[str, object] = field(default_factory=dict)
    iteration_s: list[float] = field(default_factory=list)
    """the wall time [s] of each iteration of the solve at l = 0 and of the branch's
    Newton corrections (those of ``final`` are in its ``extras``)"""


class _ArclengthSystem:
    """``F(w, l)`` of multiple shooting along a homotopy, with exact ``[F_w, F_l]`` from one
    set of sensitivity integrations (one per segment)."""

    def __init__(self, hom: Homotopy, s: ShootingSettings, budget: Budget) -> None:
        self.hom = hom
        self.s = s
        self.ms = MultipleShooting(hom.a, s, budget)
        self.n = hom.a.n

    def F(self, w: Array, lam: float) -> Array:
        self.ms.p = self.hom.at(lam)
        return self.ms.residual(w)

    def evaluate(self, w: Array, lam: float) -> tuple[Array, Array, Array]:
        """Residual, ``dF/dw`` and ``dF/dl`` at ``(w, l)``."""
        ms = self.ms
        ms.p = p = self.hom.at(lam)
        n, N, k = self.n, ms.N, ms.k
        ms.count.jacobian()
        ms.count.nfev += 1
        v0, nodes = ms.unpack(w)
        h = p.T / N
        dx0 = np.concatenate([self.hom.dq0, np.zeros(n)])[:, None]
        segs = []
        for i, x in enumerate(nodes):
            seeds = np.hstack([ms.first_seeds, dx0]) if i == 0 else np.eye(2 * n)
            seg = ms.flow.integrate(x, h, seeds)
            ms.count.rhs += seg.nfev
            segs.append(seg)
        F = ms._stack(w, v0, segs)
        Jw = np.zeros((F.size, w.size))
        Jl = np.zeros(F.size)
        free = np.flatnonzero(p.free)
        dT = self.hom.dT / N
        for i, seg in enumerate(segs):
            Phi = seg.Phi
            assert Phi is not None
            if i == 0:
                Phi, dend = Phi[:, :k], Phi[:, k]
            else:
                dend = np.zeros(2 * n)
            dend = dend + ms.flow.f(0.0, seg.xT) * dT
            col = slice(0, k) if i == 0 else slice(k + 2 * n * (i - 1), k + 2 * n * i)
            if i < N - 1:
                r = slice(2 * n * i, 2 * n * (i + 1))
                Jw[r, col] = Phi
                Jw[r, k + 2 * n * i : k + 2 * n * (i + 1)] = -np.eye(2 * n)
                Jl[r] = dend
            else:
                r0 = 2 * n * (N - 1)
                Jw[r0 : r0 + n, col] = Phi[:n]
                Jl[r0 : r0 + n] = dend[:n] - self.hom.dqT
                row = r0 + n
                for c in p.conditions:
                    m = c.d.size
                    Jw[row : row + m, col] = c.Cq @ Phi[:n] + c.Cv @ Phi[n:]
                    Jw[row : row + m, :k] += c.C0[:, free]
                    Jl[row : row + m] = c.Cq @ dend[:n] + c.Cv @ dend[n:]
                    row += m
        return F, Jw, Jl


def _tangent(Jw: Array, Jl: Array, prev: Array | None) -> Array:
    """Unit null vector of [Jw Jl], oriented like ``prev`` (or with dl > 0)."""
    A = np.column_stack([Jw, Jl])
    _, _, Vt = np.linalg.svd(A)
    t = Vt[-1]
    if prev is not None:
        if t @ prev < 0:
            t = -t
    elif t[-1] < 0:
        t = -t
    return t / np.linalg.norm(t)


class _Tracker:
    """The state of a branch being followed: the current point ``y = (w, lam_scale l)``,
    its tangent, the last point, and what was accepted so far."""

    def __init__(
        self, sys_: _ArclengthSystem, c: StepContinuationSettings, first: BVPResult
    ) -> None:
        self.sys = sys_
        self.c = c
        w = first.extras["nodes"]
        _, Jw, Jl = sys_.evaluate(w, 0.0)
        self.t = _tangent(Jw, Jl / c.lam_scale, None)  # tangent in scaled variables
        self.y = np.append(w, 0.0)
        self.prev_y: Array | None = None
        self.ds = c.ds
        self.branch = [
            BranchPoint(0.0, first.v0, w, first.residual_norm, first.njev, float(self.t[-1]))
        ]
        self.turning: list[float] = []
        self.failed = 0

    @property
    def lam(self) -> float:
        return float(self.y[-1] / self.c.lam_scale)

    def direction(self) -> Array:
        if self.prev_y is None:
            return self.t
        d = self.y - self.prev_y
        return d / np.linalg.norm(d)

    def correct(self, y_pred: Array, direction: Array) -> tuple[Array, Array, Array, Array] | None:
        """Newton on ``F(w, l) = 0`` and ``direction . (y - y_pred) = 0``; None if it fails."""
        c, tol = self.c, self.sys.s.tol
        y = y_pred.copy()
        try:
            for _ in range(c.max_newton):
                res, Jw, Jl = self.sys.evaluate(y[:-1], float(y[-1] / c.lam_scale))
                if float(np.max(np.abs(res))) <= tol:
                    return y, res, Jw, Jl
                G = np.append(res, direction @ (y - y_pred))
                JG = np.vstack([np.column_stack([Jw, Jl / c.lam_scale]), direction])
                y = y - np.linalg.solve(JG, G)
        except SolveTimeoutError:
            raise
        except (IntegrationError, np.linalg.LinAlgError):
            return None
        return None

    def accept(self, y_new: Array, res: Array, Jw: Array, Jl: Array, used: int) -> BranchPoint:
        c = self.c
        lam_new = float(y_new[-1] / c.lam_scale)
        t_new = _tangent(Jw, Jl / c.lam_scale, y_new - self.y)
        if np.sign(t_new[-1]) != np.sign(self.t[-1]) and self.t[-1] != 0.0:
            self.turning.append(0.5 * (lam_new + self.lam))
        self.prev_y, self.y, self.t = self.y, y_new, t_new
        v0, _ = self.sys.ms.unpack(y_new[:-1])
        point = BranchPoint(
            lam_new, v0, y_new[:-1].copy(), float(np.max(np.abs(res))), used, float(t_new[-1])
        )
        self.branch.append(point)
        self.ds = min(c.ds_max, self.ds * (1.6 if used <= 3 else 1.0 if used <= 5 else 0.7))
        return point


def continue_branch(
    hom: Homotopy,
    v0_start: Array,
    settings: ShootingSettings | None = None,
    continuation: StepContinuationSettings | None = None,
    progress: Callable[[BranchPoint], None] | None = None,
    budget: Budget | None = None,
) -> ContinuationResult:
    """Follow the branch of solutions from ``l = 0`` (seeded with ``v0_start``) to ``l = 1``.

    Args:
        hom: the homotopy.
        v0_start: initial velocities at l = 0 (a guess; it is corrected first).
        settings: shooting settings; ``segments`` >= 2 recommended (default 4). Its
            ``timeout_s`` bounds the whole run: the solve at l = 0, the branch and the
            final solve at l = 1 share it.
        continuation: step sizes and limits (:class:`StepContinuationSettings`).
        progress: called with every accepted branch point.
        budget: the budget of a larger solve this run is a stage of (the one that ends
            first applies).
    """
    c = continuation or StepContinuationSettings()
    final_settings, s = _branch_settings(settings, c)
    t_start = time.perf_counter()
    budget = Budget.of(s.timeout_s, budget)
    record = {**s.as_dict(), **c.as_dict()}
    first = solve_lm(hom.at(0.0), hom.a.pack(v0_start), s, budget=budget)
    # made after the first solve: its counter times the branch's Newton iterations only
    sys_ = _ArclengthSystem(hom, s, budget)
    ms = sys_.ms

    def iteration_s() -> list[float]:
        return list(first.extras.get("iteration_s", [])) + ms.count.iteration_s()

    def stopped(final: BVPResult | None, message: str) -> ContinuationResult:
        return ContinuationResult(
            False, final, [], [], 0, 0, ms.count.nfev, ms.count.njev,
            time.perf_counter() - t_start, message, record, iteration_s=iteration_s(),
        )  # fmt: skip

    if not first.converged:
        return stopped(first, f"no solution at l = 0: {first.message}")
    try:
        tr = _Tracker(sys_, c, first)
    except SolveTimeoutError as exc:
        return stopped(None, f"stopped at l = 0: {exc}")
    message, done, steps = _follow(tr, c, progress)
    final = None
    if done:
        final = _land(hom, tr.branch[-2], tr.branch[-1], final_settings, budget)
        message = (
            "reached l = 1"
            if final.converged
            else f"branch passed l = 1 but the final solve failed: {final.message}"
        )
    elif steps >= c.max_steps:
        message = f"no l = 1 after {c.max_steps} steps (l = {tr.lam:.4g})"
    return ContinuationResult(
        converged=bool(final is not None and final.converged),
        final=final,
        branch=tr.branch,
        turning_points=tr.turning,
        steps=steps,
        failed_steps=tr.failed,
        nfev=ms.count.nfev,
        njev=ms.count.njev,
        wall_s=time.perf_counter() - t_start,
        message=message,
        settings=record,
        iteration_s=iteration_s(),
    )


def _branch_settings(
    settings: ShootingSettings | None, c: StepContinuationSettings
) -> tuple[ShootingSettings, ShootingSettings]:
    """The settings of the final solve at ``l = 1`` (at least 2 segments) and of the
    branch (integration tolerances no tighter than ``c.path_rtol``)."""
    final_settings = settings or ShootingSettings(segments=4)
    if final_settings.segments < 2:
        final_settings = replace(final_settings, segments=2)
    s = final_settings
    if c.path_rtol is not None:
        s = replace(s, rtol=max(c.path_rtol, s.rtol), atol=max(c.path_rtol, s.atol))
    return final_settings, s


def _follow(
    tr: _Tracker, c: StepContinuationSettings, progress: Callable[[BranchPoint], None] | None
) -> tuple[str, bool, int]:
    """Predict and correct along the branch until it passes ``l = 1``, the step size falls
    below ``c.ds_min``, the budget is spent or ``c.max_steps`` are taken: returns the
    message, whether ``l = 1`` was passed, and the steps taken."""
    ms = tr.sys.ms
    message, done, steps = f"no l = 1 after {c.max_steps} steps", False, 0
    while steps < c.max_steps:
        steps += 1
        direction = tr.direction()
        y_pred = tr.y + tr.ds * direction
        njev0 = ms.count.njev
        try:
            corrected = tr.correct(y_pred, direction)
        except SolveTimeoutError as exc:
            message = f"stopped at l = {tr.lam:.4g}: {exc}"
            break
        if corrected is None:
            tr.failed += 1
            tr.ds /= 2
            if tr.ds < c.ds_min:
                message = f"step size below {c.ds_min} at l = {tr.lam:.4g}"
                break
            continue
        point = tr.accept(*corrected, used=ms.count.njev - njev0)
        if progress is not None:
            progress(point)
        if point.lam >= 1.0:
            done = True
            break
    return message, done, steps


def _land(
    hom: Homotopy, a: BranchPoint, b: BranchPoint, settings: ShootingSettings, budget: Budget
) -> BVPResult:
    """Solve the end problem exactly at l = 1 from the two points around it (linear in l)."""
    frac = (1.0 - a.lam) / (b.lam - a.lam) if b.lam != a.lam else 1.0
    guess = a.v0 + frac * (b.v0 - a.v0)
    return solve_lm(hom.at(1.0), hom.b.pack(guess), settings, budget=budget)
