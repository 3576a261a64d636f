"""Families of periodic orbits: pseudo-arclength continuation in a parameter, detection of
folds, period doublings and Neimark-Sacker points, and the switch to the period-2 family.

A family is a function ``p -> StepMap`` (the slope of a walker, a gain of its controller).
The branch is the curve ``F(x, p) = P_p(x) - x = 0`` in ``(x, p)``, followed by
pseudo-arclength steps: a predictor along the tangent (the null vector of
``[DP - I, dP/dp]``), then Newton on ``F = 0`` with ``t . (y - y_pred) = 0``, so a fold (where
``p`` turns back) is passed like any other point. ``DP`` is the exact monodromy
(:mod:`rotto_dyn.orbit`); ``dP/dp`` is a central difference in ``p`` (the parameter enters
through the model), taken once per point (a chord in that column).

Bifurcations are found from the multipliers of consecutive points: a real multiplier
crossing +1 (fold: ``det(DP - I)`` changes sign), crossing -1 (period doubling:
``det(DP + I)`` changes sign), a complex pair crossing the unit circle (Neimark-Sacker: the
count of multipliers outside it changes by two with a complex pair). Each is located on the
branch by the secant method in the arclength to ``|test| < locate_tol``. At a period
doubling, :func:`period_two_branch` starts the family of period-2 orbits (fixed points of
``P^2``) from the point along the critical eigenvector.

A branch can be kept as it grows: ``checkpoint`` receives the branch so far after each
accepted point, :func:`save_branches` writes it to a branch file (HDF5, format
``rotto.branch``: every point with its tangent and multipliers, the bifurcations located, the
step size the next point would take), and a branch read back with :func:`load_branches` is
given as ``resume`` to go on from its last point, exactly as if it had not stopped. The
branch's types are in :mod:`rotto_dyn.branch`, its files in :mod:`rotto_dyn.branch_file`; this
module exports both.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from rotto_dyn.branch import (
    FINAL,
    Bifurcation,
    Branch,
    BranchPoint,
    Kind,
    OrbitContinuationSettings,
    Status,
)
from rotto_dyn.branch_file import (
    BRANCH_FORMAT,
    BRANCH_FORMAT_VERSION,
    RESUMABLE,
    BranchFile,
    BranchRecord,
    FileStatus,
    Scalar,
    load_branches,
    save_branches,
)
from rotto_dyn.multibody import Array
from rotto_dyn.orbit import Floquet, OrbitError, StepError, StepMap, find_orbit, floquet

__all__ = [
    "BRANCH_FORMAT",
    "BRANCH_FORMAT_VERSION",
    "FINAL",
    "RESUMABLE",
    "Bifurcation",
    "Branch",
    "BranchFile",
    "BranchPoint",
    "BranchRecord",
    "OrbitContinuationSettings",
    "Family",
    "FileStatus",
    "Kind",
    "Scalar",
    "Status",
    "continue_orbits",
    "load_branches",
    "period_two_branch",
    "save_branches",
]

Family = Callable[[float], StepMap]

#: a multiplier whose imaginary part is below this counts as real
REAL_TOL = 1e-9


class _Tracker:
    """Evaluations of ``F(x, p)`` and its Jacobian, counting steps."""

    def __init__(self, family: Family, returns: int, dp: float) -> None:
        self.family = family
        self.returns = returns
        self.dp = dp
        self.steps = 0
        self._maps: dict[float, StepMap] = {}

    def map(self, p: float) -> StepMap:
        if p not in self._maps:
            if len(self._maps) > 8:
                self._maps.clear()
            base = self.family(p)
            self._maps[p] = base if self.returns == 1 else base.repeated(self.returns)
        return self._maps[p]

    def residual_and_monodromy(self, x: Array, p: float) -> tuple[Array, Array, float]:
        st = self.map(p).step(x, monodromy=True)
        self.steps += 1
        assert st.monodromy is not None
        return st.x - x, st.monodromy, st.duration

    def dP_dp(self, x: Array, p: float) -> Array:
        h = self.dp * max(1.0, abs(p))
        self.steps += 2
        return (self.map(p + h)(x) - self.map(p - h)(x)) / (2.0 * h)

    def point(self, x: Array, p: float, M: Array, period: float, res: float) -> BranchPoint:
        smap = self.map(p)
        fq = floquet(M, None if smap.period is not None else smap.vector_field(x))
        return BranchPoint(p, x.copy(), period, fq, res)


def _tangent(M: Array, Pp: Array, previous: Array | None, direction: float) -> Array:
    """Unit null vector of ``[DP - I, dP/dp]``, oriented along ``previous`` (or so that
    ``p`` moves in ``direction``)."""
    N = M.shape[0]
    J = np.column_stack([M - np.eye(N), Pp])
    _, _, Vt = np.linalg.svd(J)
    t = Vt[-1]
    ref = (t @ previous) if previous is not None else t[-1] * direction
    return t if ref >= 0 else -t


def _correct(
    tr: _Tracker, y_pred: Array, t: Array, s: OrbitContinuationSettings, Pp: Array | None = None
) -> tuple[Array, Array, float, float, Array, int]:
    """Newton on ``[P_p(x) - x; t . (y - y_pred)] = 0`` from ``y_pred``; returns the point,
    its monodromy, period, residual, the ``dP/dp`` used and the iterations."""
    y = y_pred.copy()
    N = y.size - 1
    for it in range(s.max_corrector + 1):
        x, p = y[:N], float(y[N])
        F, M, period = tr.residual_and_monodromy(x, p)
        res = float(np.max(np.abs(F)))
        if res <= s.tol:
            if Pp is None:
                Pp = tr.dP_dp(x, p)
            return y, M, period, res, Pp, it
        if it == s.max_corrector:
            break
        if Pp is None:
            Pp = tr.dP_dp(x, p)
        G = np.concatenate([F, [t @ (y - y_pred)]])
        JG = np.vstack([np.column_stack([M - np.eye(N), Pp]), t])
        y = y - np.linalg.solve(JG, G)
        if not np.all(np.isfinite(y)):
            break
    raise StepError(f"the corrector did not converge ({s.max_corrector} iterations)")


def _tests(fq: Floquet) -> dict[Kind, float]:
    """Test functions whose sign change marks each bifurcation."""
    lam = fq.multipliers
    outside_complex = int(np.sum((np.abs(lam) > 1.0) & (np.abs(lam.imag) > REAL_TOL)))
    return {
        "fold": float(np.real(np.prod(lam - 1.0))),
        "period_doubling": float(np.real(np.prod(lam + 1.0))),
        "neimark_sacker": float(outside_complex),
    }


def _critical(kind: Kind, fq: Floquet) -> tuple[int, float]:
    """The critical multiplier's index and its distance from the critical value."""
    lam = fq.multipliers
    if kind == "fold":
        d = np.abs(lam - 1.0)
    elif kind == "period_doubling":
        d = np.abs(lam + 1.0)
    else:
        d = np.where(np.abs(lam.imag) > REAL_TOL, np.abs(np.abs(lam) - 1.0), np.inf)
    i = int(np.argmin(d))
    return i, float(d[i])


def _signed(kind: Kind, fq: Floquet) -> float:
    """A smooth signed test for the secant search."""
    i, _ = _critical(kind, fq)
    lam = fq.multipliers[i]
    if kind == "fold":
        return float(lam.real - 1.0)
    if kind == "period_doubling":
        return float(lam.real + 1.0)
    return float(abs(lam) - 1.0)


def _locate(
    tr: _Tracker, kind: Kind, a: BranchPoint, b: BranchPoint, s: OrbitContinuationSettings
) -> Bifurcation:
    """Secant search in the arclength between the branch points ``a`` and ``b``."""
    N = a.x.size
    ya = np.concatenate([a.x, [a.p]])
    yb = np.concatenate([b.x, [b.p]])
    span = float(np.linalg.norm(yb - ya))
    t = (yb - ya) / span
    s0, s1 = 0.0, span
    f0, f1 = _signed(kind, a.floquet), _signed(kind, b.floquet)
    best = b if abs(f1) < abs(f0) else a
    for _ in range(30):
        if f1 == f0:
            break
        sm = s1 - f1 * (s1 - s0) / (f1 - f0)
        if not (min(s0, s1) < sm < max(s0, s1)) and not (0.0 < sm < span):
            sm = 0.5 * (s0 + s1)
        y, M, period, res, _, _ = _correct(tr, ya + sm * t, t, s, Pp=None)
        pt = tr.point(y[:N], float(y[N]), M, period, res)
        fm = _signed(kind, pt.floquet)
        best = pt
        if abs(fm) < s.locate_tol:
            break
        s0, f0, s1, f1 = s1, f1, sm, fm
    i, dist = _critical(kind, best.floquet)
    vec = best.floquet.vectors[:, i]
    if kind != "neimark_sacker":
        vec = np.real(vec * np.exp(-1j * np.angle(vec[np.argmax(np.abs(vec))])))
        vec = vec / np.linalg.norm(vec)
    return Bifurcation(kind, best.p, best.x, best.period, best.multipliers, vec, dist)


def continue_orbits(
    family: Family,
    x0: Array,
    p0: float,
    p_end: float,
    returns: int = 1,
    settings: OrbitContinuationSettings | None = None,
    progress: Callable[[BranchPoint], None] | None = None,
    checkpoint: Callable[[Branch], None] | None = None,
    resume: Branch | None = None,
) -> Branch:
    """Follow the family of orbits through ``(x0, p0)`` towards ``p = p_end``.

    Args:
        family: ``p -> StepMap``.
        x0: a guess of the orbit at ``p0`` (corrected first by :func:`find_orbit`).
        returns: follow fixed points of ``P^returns`` (2: a period-2 family).
        progress: called with each accepted point.
        checkpoint: called with the branch so far (status ``"running"``) after each
            accepted point.
        resume: a branch of this request stopped before its end (a checkpoint read back):
            followed on from its last point, its points kept as they are.

    The branch ends when it passes ``p_end`` (status ``"completed"``), after
    ``max_points`` points, or when the step size falls below ``ds_min`` (``"failed"``:
    the message says where and why).
    """
    s = settings or OrbitContinuationSettings()
    wall0 = time.perf_counter()
    tr = _Tracker(family, returns, s.dp)
    if resume is not None and resume.points:
        if resume.returns != returns or resume.points[0].p != p0:
            raise OrbitError(
                f"the branch to resume starts at p = {resume.points[0].p:g} with "
                f"{resume.returns} step(s) per orbit, not at p = {p0:g} with {returns}"
            )
        return _follow(tr, resume, p_end, s, wall0, progress, checkpoint, fresh=False)
    start = find_orbit(tr.map(p0), x0, tol=s.tol)
    tr.steps += start.steps
    if not start.converged:
        raise OrbitError(f"no orbit at p = {p0:g} near the guess: {start.message}")
    direction = 1.0 if p_end >= p0 else -1.0
    pt = BranchPoint(p0, start.x, start.period, start.floquet, start.residual)
    Pp = tr.dP_dp(pt.x, p0)
    pt.tangent = _tangent(start.monodromy, Pp, None, direction)
    first = Branch(returns, [pt], [], "running", "", 0.0, ds=s.ds)
    return _follow(tr, first, p_end, s, wall0, progress, checkpoint, fresh=True)


def _follow(
    tr: _Tracker,
    branch: Branch,
    p_end: float,
    s: OrbitContinuationSettings,
    wall0: float,
    progress: Callable[[BranchPoint], None] | None,
    checkpoint: Callable[[Branch], None] | None,
    fresh: bool,
) -> Branch:
    """Step on from the last point of ``branch`` (its points, bifurcations, step size and
    counts carried on); ``fresh``: its one point is new and reported first."""
    points = list(branch.points)
    bifurcations = list(branch.bifurcations)
    N = points[0].x.size
    ds = branch.ds or s.ds
    direction = 1.0 if p_end >= points[0].p else -1.0

    def so_far(status: Status, message: str) -> Branch:
        return Branch(
            returns=tr.returns,
            points=list(points),
            bifurcations=list(bifurcations),
            status=status,
            message=message,
            wall_s=branch.wall_s + time.perf_counter() - wall0,
            steps=branch.steps + tr.steps,
            ds=ds,
        )

    def accepted(pt: BranchPoint) -> None:
        if progress is not None:
            progress(pt)
        if checkpoint is not None:
            checkpoint(so_far("running", f"{len(points)} points, at p = {pt.p:.8g}"))

    def past(pt: BranchPoint) -> bool:
        return (pt.p - p_end) * direction >= 0.0

    status: Status = "max_points"
    message = f"{s.max_points} points"
    if fresh:
        accepted(points[-1])
    elif len(points) > 1 and past(points[-1]):  # stopped after its last point
        return so_far("completed", f"reached p = {points[-1].p:.8g} past {p_end:g}")
    while len(points) < s.max_points:
        last = points[-1]
        y = np.concatenate([last.x, [last.p]])
        try:
            y_new, M, period, res, Pp, its = _correct(tr, y + ds * last.tangent, last.tangent, s)
        except (StepError, np.linalg.LinAlgError) as exc:
            ds /= 2.0
            if ds < s.ds_min:
                status = "failed"
                message = (
                    f"the branch could not be continued beyond p = {last.p:.8g} "
                    f"(step {ds * 2:.2g} < ds_min after halving): {exc}"
                )
                break
            continue
        pt = tr.point(y_new[:N], float(y_new[N]), M, period, res)
        pt.tangent = _tangent(M, Pp, last.tangent, direction)
        bifurcations += _located(tr, last, pt, s)
        points.append(pt)
        if not past(pt) and its <= 3:
            ds = min(ds * 1.5, s.ds_max)
        accepted(pt)
        if past(pt):
            status, message = "completed", f"reached p = {pt.p:.8g} past {p_end:g}"
            break
    return so_far(status, message)


def _located(
    tr: _Tracker, last: BranchPoint, pt: BranchPoint, s: OrbitContinuationSettings
) -> list[Bifurcation]:
    """The bifurcations whose test changes sign (or, for Neimark-Sacker, count) between the
    consecutive points ``last`` and ``pt``, each located between them (one that cannot be
    located is left out)."""
    before, after = _tests(last.floquet), _tests(pt.floquet)
    kinds: tuple[Kind, ...] = ("fold", "period_doubling", "neimark_sacker")
    found = []
    for k in kinds:
        changed = (
            before[k] != after[k]
            if k == "neimark_sacker"
            else math.copysign(1.0, before[k]) != math.copysign(1.0, after[k])
        )
        if changed:
            try:
                found.append(_locate(tr, k, last, pt, s))
            except (StepError, np.linalg.LinAlgError):
                pass
    return found


def period_two_branch(
    family: Family,
    doubling: Bifurcation,
    p_end: float,
    settings: OrbitContinuationSettings | None = None,
    progress: Callable[[BranchPoint], None] | None = None,
    checkpoint: Callable[[Branch], None] | None = None,
    resume: Branch | None = None,
) -> Branch:
    """The family of period-2 orbits born at a period doubling: a fixed point of ``P^2``
    is sought at the distance ``ds`` from the doubling point along its critical eigenvector
    (Newton with ``p`` free and that distance held), then followed towards ``p_end``.
    ``checkpoint`` and ``resume`` as in :func:`continue_orbits`."""
    if doubling.kind != "period_doubling":
        raise OrbitError(f"a period-2 family starts at a period doubling, not at a {doubling.kind}")
    s = settings or OrbitContinuationSettings()
    wall0 = time.perf_counter()
    tr = _Tracker(family, 2, s.dp)
    if resume is not None and resume.points:
        if resume.returns != 2:
            raise OrbitError(f"a period-2 branch to resume, not one of {resume.returns} step(s)")
        return _follow(tr, resume, p_end, s, wall0, progress, checkpoint, fresh=False)
    N = doubling.x.size
    w = np.concatenate([doubling.vector, [0.0]])
    base = np.concatenate([doubling.x, [doubling.p]])
    ds = s.ds
    while True:
        try:
            y, M, period, res, Pp, _ = _correct(tr, base + ds * w, w, s)
            # a period-2 orbit, not the period-1 orbit it was born from
            if float(np.max(np.abs(tr.family(float(y[N]))(y[:N]) - y[:N]))) < 1e-8:
                raise StepError("the corrector fell back onto the period-1 branch")
            break
        except (StepError, np.linalg.LinAlgError) as exc:
            ds /= 2.0
            if ds < s.ds_min:
                raise OrbitError(
                    f"no period-2 orbit found near the period doubling at p = {doubling.p:.8g}: "
                    f"{exc}"
                ) from None
    pt = tr.point(y[:N], float(y[N]), M, period, res)
    away = np.concatenate([pt.x - doubling.x, [pt.p - doubling.p]])
    direction = 1.0 if p_end >= pt.p else -1.0
    pt.tangent = _tangent(M, Pp, away, direction)
    first = Branch(2, [pt], [], "running", "", 0.0, ds=s.ds)
    return _follow(tr, first, p_end, s, wall0, progress, checkpoint, fresh=True)
