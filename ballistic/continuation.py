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
from dataclasses import dataclass, field, replace

import numpy as np

from ballistic.errors import IntegrationError, ProblemError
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


@dataclass
class ContinuationResult:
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


class _ArclengthSystem:
    """``F(w, l)`` of multiple shooting along a homotopy, with exact ``[F_w, F_l]`` from one
    set of sensitivity integrations (one per segment)."""

    def __init__(self, hom: Homotopy, s: ShootingSettings) -> None:
        self.hom = hom
        self.s = s
        self.ms = MultipleShooting(hom.a, s)
        self.n = hom.a.n

    def F(self, w: Array, lam: float) -> Array:
        self.ms.p = self.hom.at(lam)
        return self.ms.residual(w)

    def evaluate(self, w: Array, lam: float) -> tuple[Array, Array, Array]:
        """Residual, ``dF/dw`` and ``dF/dl`` at ``(w, l)``."""
        ms = self.ms
        ms.p = p = self.hom.at(lam)
        n, N, k = self.n, ms.N, ms.k
        ms.count.njev += 1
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


def continue_branch(
    hom: Homotopy,
    v0_start: Array,
    settings: ShootingSettings | None = None,
    ds: float = 0.3,
    ds_min: float = 1e-4,
    ds_max: float = 3.0,
    max_steps: int = 200,
    lam_scale: float = 10.0,
    max_newton: int = 7,
    path_rtol: float | None = 1e-10,
    progress: Callable[[BranchPoint], None] | None = None,
) -> ContinuationResult:
    """Follow the branch of solutions from ``l = 0`` (seeded with ``v0_start``) to ``l = 1``.

    Args:
        hom: the homotopy.
        v0_start: initial velocities at l = 0 (a guess; it is corrected first).
        settings: shooting settings; ``segments`` >= 2 recommended (default 4).
        ds: first arclength step, in the scaled variables ``(w, lam_scale * l)``.
        lam_scale: weight of l in the arclength (w holds velocities of order 1 rad/s).
        path_rtol: integrator tolerance while following the branch (the points on the way
            are only guesses; ``None`` keeps the settings' tolerance). The end problem is
            solved with ``settings`` as given. Measured on the 12 deg five-link step: 2.7x
            faster than following the branch at 1e-12, same final residual.
        progress: called with every accepted branch point.
    """
    final_settings = settings or ShootingSettings(segments=4)
    if final_settings.segments < 2:
        final_settings = replace(final_settings, segments=2)
    s = final_settings
    if path_rtol is not None:
        s = replace(s, rtol=max(path_rtol, s.rtol), atol=max(path_rtol, s.atol))
    t_start = time.perf_counter()
    sys_ = _ArclengthSystem(hom, s)
    ms = sys_.ms
    first = solve_lm(hom.at(0.0), hom.a.pack(v0_start), s)
    if not first.converged:
        return ContinuationResult(
            False,
            first,
            [],
            [],
            0,
            0,
            ms.count.nfev,
            ms.count.njev,
            time.perf_counter() - t_start,
            f"no solution at l = 0: {first.message}",
            s.as_dict(),
        )
    w = first.extras["nodes"]
    lam = 0.0
    D = np.ones(w.size + 1)
    D[-1] = lam_scale
    _, Jw, Jl = sys_.evaluate(w, lam)
    t = _tangent(Jw, Jl / lam_scale, None)  # tangent in scaled variables
    branch = [BranchPoint(lam, first.v0, w, first.residual_norm, first.njev, float(t[-1]))]
    turning: list[float] = []
    failed = 0
    steps = 0
    y = np.append(w, lam * lam_scale)
    prev_y: Array | None = None
    message = "reached l = 1"
    done = False
    while steps < max_steps:
        steps += 1
        direction = t if prev_y is None else (y - prev_y) / np.linalg.norm(y - prev_y)
        y_pred = y + ds * direction
        njev0 = ms.count.njev

        y_new = y_pred.copy()
        ok = False
        res = np.full(1, np.inf)
        try:
            for _ in range(max_newton):
                lam_new = float(y_new[-1] / lam_scale)
                res, Jw_, Jl_ = sys_.evaluate(y_new[:-1], lam_new)
                if float(np.max(np.abs(res))) <= s.tol:
                    ok = True
                    break
                G = np.append(res, direction @ (y_new - y_pred))
                JG = np.vstack([np.column_stack([Jw_, Jl_ / lam_scale]), direction])
                y_new = y_new - np.linalg.solve(JG, G)
        except (IntegrationError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            failed += 1
            ds /= 2
            if ds < ds_min:
                message = f"step size below {ds_min} at l = {y[-1] / lam_scale:.4g}"
                break
            continue
        lam_new = float(y_new[-1] / lam_scale)
        t_new = _tangent(Jw_, Jl_ / lam_scale, y_new - y)
        if np.sign(t_new[-1]) != np.sign(t[-1]) and t[-1] != 0.0:
            turning.append(0.5 * (lam_new + y[-1] / lam_scale))
        prev_y, y, t = y, y_new, t_new
        v0, _ = ms.unpack(y[:-1])
        point = BranchPoint(
            lam_new,
            v0,
            y[:-1].copy(),
            float(np.max(np.abs(res))),
            ms.count.njev - njev0,
            float(t[-1]),
        )
        branch.append(point)
        if progress is not None:
            progress(point)
        used = ms.count.njev - njev0
        ds = min(ds_max, ds * (1.6 if used <= 3 else 1.0 if used <= 5 else 0.7))
        if lam_new >= 1.0:
            done = True
            break
    final = None
    if done:
        # land exactly on l = 1 from the two points around it (linear in l)
        a, b = branch[-2], branch[-1]
        frac = (1.0 - a.lam) / (b.lam - a.lam) if b.lam != a.lam else 1.0
        guess = a.v0 + frac * (b.v0 - a.v0)
        final = solve_lm(hom.at(1.0), hom.b.pack(guess), final_settings)
        if not final.converged:
            message = f"branch passed l = 1 but the final solve failed: {final.message}"
    elif steps >= max_steps:
        message = f"no l = 1 after {max_steps} steps (l = {y[-1] / lam_scale:.4g})"
    return ContinuationResult(
        converged=bool(final is not None and final.converged),
        final=final,
        branch=branch,
        turning_points=turning,
        steps=steps,
        failed_steps=failed,
        nfev=ms.count.nfev,
        njev=ms.count.njev,
        wall_s=time.perf_counter() - t_start,
        message=message,
        settings={**s.as_dict(), "ds_max": ds_max, "lam_scale": lam_scale},
    )
