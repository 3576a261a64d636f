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
given as ``resume`` to go on from its last point, exactly as if it had not stopped.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal, cast

import h5py
import numpy as np

from rotto_dyn.files import atomic, package_version
from rotto_dyn.multibody import Array
from rotto_dyn.orbit import (
    Floquet,
    OrbitError,
    StepError,
    StepMap,
    StepSettings,
    WithMultipliers,
    find_orbit,
    floquet,
)

Family = Callable[[float], StepMap]
Kind = Literal["fold", "period_doubling", "neimark_sacker"]
Status = Literal["completed", "max_points", "failed", "running", "interrupted"]
#: a branch with one of these statuses is final; the others go on when resumed
FINAL: tuple[Status, ...] = ("completed", "max_points", "failed")

#: a multiplier whose imaginary part is below this counts as real
REAL_TOL = 1e-9


@dataclass(frozen=True)
class ContinuationSettings:
    """Step-size and accuracy rules of :func:`continue_orbits`."""

    ds: float = 0.02
    """first arclength step (in the units of ``(x, p)``: rad, rad/s and the parameter's)"""
    ds_min: float = 1e-5
    ds_max: float = 0.1
    max_points: int = 200
    tol: float = 1e-11
    """corrector tolerance on ``|P(x) - x|`` (max norm)"""
    max_corrector: int = 8
    dp: float = 1e-6
    """difference step of ``dP/dp`` (in the parameter's unit)"""
    locate_tol: float = 1e-9
    """a bifurcation is located when its test multiplier is this close to the critical value"""

    def __post_init__(self) -> None:
        if not (0 < self.ds_min <= self.ds <= self.ds_max):
            raise OrbitError(
                f"step sizes ds_min = {self.ds_min}, ds = {self.ds}, ds_max = {self.ds_max}: "
                "need 0 < ds_min <= ds <= ds_max"
            )
        if self.max_points < 2 or self.max_corrector < 1 or not self.tol > 0 or not self.dp > 0:
            raise OrbitError("max_points >= 2, max_corrector >= 1, tol > 0 and dp > 0 needed")


@dataclass
class BranchPoint(WithMultipliers):
    """One orbit of a family."""

    p: float
    x: Array
    period: float
    floquet: Floquet
    residual: float
    tangent: Array = field(repr=False, default_factory=lambda: np.zeros(0))


@dataclass
class Bifurcation:
    """A point of a branch where the orbit changes its stability."""

    kind: Kind
    p: float
    x: Array
    period: float
    multipliers: Array
    vector: Array
    """the critical multiplier's eigenvector (full state; real for a fold or a doubling)"""
    test: float
    """distance of the critical multiplier(s) from their critical value at the located point"""

    def describe(self, parameter: str = "p", unit: str = "", scale: float = 1.0) -> str:
        names = {
            "fold": "fold (a multiplier at +1)",
            "period_doubling": "period doubling (a multiplier at -1)",
            "neimark_sacker": "Neimark-Sacker (a complex pair on the unit circle)",
        }
        return (
            f"{names[self.kind]} at {parameter} = {self.p * scale:.8g}{unit} "
            f"(|test| = {self.test:.2g})"
        )


@dataclass
class Branch:
    """A followed family of orbits (the result convention: ``status``, :attr:`converged`,
    ``message``, ``wall_s``)."""

    returns: int
    points: list[BranchPoint]
    bifurcations: list[Bifurcation]
    status: Status
    """final (:data:`FINAL`), or ``"running"`` (a checkpoint), ``"interrupted"``"""
    message: str
    wall_s: float
    steps: int = 0
    """step-map evaluations"""
    ds: float = 0.0
    """the arclength step the next point is sought with (where a resumed branch goes on)"""

    @property
    def converged(self) -> bool:
        return self.status in ("completed", "max_points")

    @property
    def finished(self) -> bool:
        return self.status in FINAL

    @property
    def p(self) -> Array:
        return np.array([pt.p for pt in self.points])

    @property
    def x(self) -> Array:
        return np.array([pt.x for pt in self.points])

    @property
    def period(self) -> Array:
        return np.array([pt.period for pt in self.points])

    @property
    def stable(self) -> Array:
        return np.array([pt.stable for pt in self.points])

    def spectral_radius(self) -> Array:
        return np.array([pt.floquet.spectral_radius for pt in self.points])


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
    tr: _Tracker, y_pred: Array, t: Array, s: ContinuationSettings, Pp: Array | None = None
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
    tr: _Tracker, kind: Kind, a: BranchPoint, b: BranchPoint, s: ContinuationSettings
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
    settings: ContinuationSettings | None = None,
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
    s = settings or ContinuationSettings()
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
    s: ContinuationSettings,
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
        before, after = _tests(last.floquet), _tests(pt.floquet)
        kinds: tuple[Kind, ...] = ("fold", "period_doubling", "neimark_sacker")
        for k in kinds:
            changed = (
                before[k] != after[k]
                if k == "neimark_sacker"
                else math.copysign(1.0, before[k]) != math.copysign(1.0, after[k])
            )
            if changed:
                try:
                    bifurcations.append(_locate(tr, k, last, pt, s))
                except (StepError, np.linalg.LinAlgError):
                    pass
        points.append(pt)
        if not past(pt) and its <= 3:
            ds = min(ds * 1.5, s.ds_max)
        accepted(pt)
        if past(pt):
            status, message = "completed", f"reached p = {pt.p:.8g} past {p_end:g}"
            break
    return so_far(status, message)


def period_two_branch(
    family: Family,
    doubling: Bifurcation,
    p_end: float,
    settings: ContinuationSettings | None = None,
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
    s = settings or ContinuationSettings()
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


# ------------------------------------------------------------------------- branch files
BRANCH_FORMAT = "rotto.branch"
BRANCH_FORMAT_VERSION = 1
#: a value of a request (what the caller asked for, in its own terms)
Scalar = str | float | int | bool | None
#: ``running``: a checkpoint (the run was still going when it was written, or was killed);
#: ``interrupted``: stopped on purpose (Ctrl-C, SIGTERM); ``completed``/``failed``: the request
#: ran to its end (each branch's own status says how it ended)
FileStatus = Literal["running", "interrupted", "completed", "failed"]
RESUMABLE: tuple[FileStatus, ...] = ("running", "interrupted")


@dataclass(frozen=True)
class BranchRecord:
    """What a branch file was computed for: a rerun with an equal record resumes it."""

    model: str
    parameters_hash: str
    """:attr:`~rotto_dyn.model.RobotModel.parameters_hash` of the family's model"""
    parameter: str
    """the family's parameter with its unit, e.g. ``"slope [rad]"``"""
    request: Mapping[str, Scalar]
    """the request as its caller states it (``rotto orbit continue``: its options)"""
    settings: ContinuationSettings
    step_settings: StepSettings

    def differences(self, other: BranchRecord) -> list[str]:
        """What differs from ``other`` (the file's record first), one phrase each."""
        out = []
        if self.model != other.model:
            out.append(f"model {self.model} in the file, {other.model} asked")
        if self.parameters_hash != other.parameters_hash:
            out.append(
                f"parameters hash {self.parameters_hash} in the file, {other.parameters_hash} "
                "now (the model changed since)"
            )
        if self.parameter != other.parameter:
            out.append(f"parameter {self.parameter} in the file, {other.parameter} asked")
        for key in dict.fromkeys([*self.request, *other.request]):
            a, b = self.request.get(key), other.request.get(key)
            if a != b:
                out.append(f"{key} {_shown(a)} in the file, {_shown(b)} asked")
        for what, mine, theirs in (
            ("setting", asdict(self.settings), asdict(other.settings)),
            ("step setting", asdict(self.step_settings), asdict(other.step_settings)),
        ):
            for key in mine:
                if mine[key] != theirs[key]:
                    out.append(f"{what} {key} {mine[key]!r} in the file, {theirs[key]!r} now")
        return out


def _shown(value: Scalar) -> str:
    if value is None or value is False:
        return "not given"
    return "given" if value is True else str(value)


@dataclass
class BranchFile:
    """A branch file read back (:func:`load_branches`)."""

    record: BranchRecord
    branches: list[tuple[str, Branch]]
    """each branch with its label (``"period 1"``, ``"period 2"``), in the order followed"""
    status: FileStatus
    message: str
    package_version: str
    created: str

    @property
    def resumable(self) -> bool:
        return self.status in RESUMABLE

    def branch(self, label: str) -> Branch | None:
        return next((br for name, br in self.branches if name == label), None)


def save_branches(
    path: str | Path,
    record: BranchRecord,
    branches: Sequence[tuple[str, Branch]],
    status: FileStatus,
    message: str,
) -> Path:
    """Write ``branches`` (labelled) to a branch file, atomically: a temporary file renamed
    over ``path``, so a write that is itself interrupted leaves the previous file. The
    caller claims ``path`` first (:func:`rotto_dyn.files.claim_output`)."""
    path = Path(path)
    with atomic(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = BRANCH_FORMAT
        f.attrs["format_version"] = BRANCH_FORMAT_VERSION
        f.attrs["status"] = status
        f.attrs["message"] = message
        f.attrs["model"] = record.model
        f.attrs["parameters_hash"] = record.parameters_hash
        f.attrs["parameter"] = record.parameter
        f.attrs["request"] = json.dumps(dict(record.request))
        f.attrs["settings"] = json.dumps(asdict(record.settings))
        f.attrs["step_settings"] = json.dumps(asdict(record.step_settings))
        f.attrs["package_version"] = package_version()
        f.attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        f.attrs["branches"] = len(branches)
        for k, (label, br) in enumerate(branches):
            _write_branch(f.create_group(f"branch_{k}"), label, br)
    return path


def _write_branch(g: h5py.Group, label: str, br: Branch) -> None:
    for key, value in (
        ("label", label),
        ("returns", br.returns),
        ("status", br.status),
        ("message", br.message),
        ("wall_s", br.wall_s),
        ("steps", br.steps),
        ("ds", br.ds),
        ("points", len(br.points)),
    ):
        g.attrs[key] = value
    pts = br.points
    if pts:
        for name, data, unit in (
            ("p", [pt.p for pt in pts], "the parameter's"),
            ("x", [pt.x for pt in pts], "rad, rad/s"),
            ("period", [pt.period for pt in pts], "s"),
            ("residual", [pt.residual for pt in pts], "rad, rad/s"),
            ("tangent", [pt.tangent for pt in pts], ""),
            ("multipliers", [pt.floquet.multipliers.astype(complex) for pt in pts], ""),
            ("vectors", [pt.floquet.vectors.astype(complex) for pt in pts], ""),
            ("flow_residual", [pt.floquet.flow_residual for pt in pts], ""),
        ):
            g.create_dataset(name, data=np.array(data))
            g[name].attrs["unit"] = unit
    bif = g.create_group("bifurcations")
    bif.attrs["kinds"] = json.dumps([b.kind for b in br.bifurcations])
    if br.bifurcations:
        for name, values in (
            ("p", [b.p for b in br.bifurcations]),
            ("x", [b.x for b in br.bifurcations]),
            ("period", [b.period for b in br.bifurcations]),
            ("multipliers", [b.multipliers.astype(complex) for b in br.bifurcations]),
            ("vector", [b.vector.astype(complex) for b in br.bifurcations]),
            ("test", [b.test for b in br.bifurcations]),
        ):
            bif.create_dataset(name, data=np.array(values))


def _as_computed(z: Array) -> Array:
    """A stored complex array as :func:`numpy.linalg.eig` returned it: real when every
    imaginary part is zero (eig returns a real array then, a complex one otherwise)."""
    return z.real.copy() if not np.any(z.imag) else z


def _read_branch(g: h5py.Group) -> tuple[str, Branch]:
    a = g.attrs
    n = int(a["points"])
    points = []
    if n:
        p, x, period, res, tangent = (g[k][()] for k in ("p", "x", "period", "residual", "tangent"))
        lam, vec, flow = (g[k][()] for k in ("multipliers", "vectors", "flow_residual"))
        for i in range(n):
            fq = Floquet(_as_computed(lam[i]), _as_computed(vec[i]), float(flow[i]))
            points.append(
                BranchPoint(float(p[i]), x[i], float(period[i]), fq, float(res[i]), tangent[i])
            )
    bifurcations = []
    b = g["bifurcations"]
    for i, kind in enumerate(json.loads(b.attrs["kinds"])):
        vector = b["vector"][i]
        bifurcations.append(
            Bifurcation(
                kind,
                float(b["p"][i]),
                b["x"][i],
                float(b["period"][i]),
                _as_computed(b["multipliers"][i]),
                vector if kind == "neimark_sacker" else vector.real.copy(),
                float(b["test"][i]),
            )
        )
    branch = Branch(
        returns=int(a["returns"]),
        points=points,
        bifurcations=bifurcations,
        status=cast(Status, str(a["status"])),
        message=str(a["message"]),
        wall_s=float(a["wall_s"]),
        steps=int(a["steps"]),
        ds=float(a["ds"]),
    )
    return str(a["label"]), branch


def load_branches(path: str | Path) -> BranchFile:
    """Read a file written by :func:`save_branches`: its points as they were computed (the
    same numbers, bit for bit), so that a resumed branch goes on exactly.

    Raises:
        OrbitError: not a readable branch file, or one of a newer format.
    """
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != BRANCH_FORMAT:
                raise OrbitError(f"{path} is not a rotto branch file (format {BRANCH_FORMAT})")
            found = int(f.attrs["format_version"])
            if found > BRANCH_FORMAT_VERSION:
                raise OrbitError(
                    f"{path} has branch format version {found}; this rotto reads up to "
                    f"{BRANCH_FORMAT_VERSION}: upgrade rotto"
                )
            a = f.attrs
            record = BranchRecord(
                model=str(a["model"]),
                parameters_hash=str(a["parameters_hash"]),
                parameter=str(a["parameter"]),
                request=json.loads(a["request"]),
                settings=ContinuationSettings(**json.loads(a["settings"])),
                step_settings=StepSettings(**json.loads(a["step_settings"])),
            )
            branches = [_read_branch(f[f"branch_{k}"]) for k in range(int(a["branches"]))]
            return BranchFile(
                record=record,
                branches=branches,
                status=cast(FileStatus, str(a["status"])),
                message=str(a["message"]),
                package_version=str(a["package_version"]),
                created=str(a["created"]),
            )
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise OrbitError(f"{path} is not a readable rotto branch file: {exc}") from None
