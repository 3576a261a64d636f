"""Periodic orbits of step (Poincare) maps and their Floquet multipliers.

The step map ``P`` of a hybrid system (:class:`StepMap`, :mod:`rotto_dyn.step_map`, whose
names this module exports too) is defined on the whole state space around an orbit, so no
chart of the section is needed and none can be singular. Its Jacobian ``DP`` (the monodromy
of the step) has the flow direction ``f(x)`` in its kernel -- starting a little further along
the orbit reaches the same impact -- and, in the basis ``[f, Q]`` with ``Q`` an orthonormal
basis of ``f``'s complement, it is block triangular with the blocks ``0`` and ``Q^T DP Q``:
the eigenvalues of ``Q^T DP Q`` are the orbit's Floquet multipliers, exactly, with no trivial
or spurious one among them (a step that starts on the guard of its own section is not
special: its first crossing is the next impact). ``P(x) - x = 0`` is regular at an isolated
orbit: ``DP - I`` has the eigenvalues ``-1`` and ``lambda_i - 1``. A fixed-period map of a
clocked system has no flow direction in its kernel: its multipliers are all the eigenvalues
of its monodromy.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from rotto_dyn.multibody import Array
from rotto_dyn.step_map import (
    OrbitError,
    StepError,
    StepEvent,
    StepMap,
    StepResult,
    StepSettings,
)

__all__ = [
    "CHORD_REFRESH",
    "Floquet",
    "Monodromy",
    "Orbit",
    "OrbitError",
    "OrbitStatus",
    "StepResult",
    "StepError",
    "StepEvent",
    "StepMap",
    "StepSettings",
    "WithMultipliers",
    "find_orbit",
    "floquet",
]

#: the differenced monodromy is taken again at the orbit when it lies farther than this
#: from where Newton took it
CHORD_REFRESH = 1e-6


# -------------------------------------------------------------------- multipliers
@dataclass
class Floquet:
    """The Floquet (Poincare) multipliers of a periodic orbit and their eigenvectors."""

    multipliers: Array
    """complex, by decreasing modulus (size N - 1)"""
    vectors: Array
    """the eigenvectors (N x (N - 1), columns, unit norm), orthogonal to the flow"""
    flow_residual: float
    """``|DP f| / |f|`` at the orbit's start: 0 up to the integration error (the flow
    direction is in the monodromy's kernel)"""

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.multipliers))) if self.multipliers.size else 0.0

    @property
    def stable(self) -> bool:
        """Orbitally (asymptotically) stable: every multiplier inside the unit circle."""
        return self.spectral_radius < 1.0

    @property
    def margin(self) -> float:
        """``1 - max |lambda|``: positive when stable."""
        return 1.0 - self.spectral_radius


def floquet(monodromy: Array, flow: Array | None) -> Floquet:
    """The multipliers of a step map's monodromy ``DP`` at an orbit whose start has the
    vector field ``flow`` (see the module docstring: ``eig(Q^T DP Q)``); with ``flow`` None
    (a fixed-period map of a clocked system, whose flow direction is not in the kernel)
    all the eigenvalues of ``DP``."""
    M = np.asarray(monodromy, float)
    if flow is None:
        w, V = np.linalg.eig(M)
        order = np.argsort(-np.abs(w), kind="stable")
        return Floquet(w[order], V[:, order], 0.0)
    f = np.asarray(flow, float)
    norm = float(np.linalg.norm(f))
    if M.shape != (f.size, f.size) or norm == 0.0:
        raise OrbitError(
            f"floquet needs a square monodromy of the state's size and a nonzero flow; got "
            f"{M.shape} and |f| = {norm}"
        )
    basis, _ = np.linalg.qr(np.column_stack([f / norm, np.eye(f.size)]))
    Q = basis[:, 1 : f.size]
    w, V = np.linalg.eig(Q.T @ M @ Q)
    order = np.argsort(-np.abs(w), kind="stable")
    vectors = Q @ V[:, order]
    vectors /= np.linalg.norm(vectors, axis=0)
    return Floquet(w[order], vectors, float(np.linalg.norm(M @ f)) / norm)


# ------------------------------------------------------------------------- orbits
Monodromy = Literal["exact", "fd"]
OrbitStatus = Literal["converged", "max_iterations", "step_failed", "singular"]


class WithMultipliers:
    """An orbit's multipliers and stability, from its :class:`Floquet` attribute."""

    floquet: Floquet

    @property
    def multipliers(self) -> Array:
        return self.floquet.multipliers

    @property
    def stable(self) -> bool:
        return self.floquet.stable


@dataclass
class Orbit(WithMultipliers):
    """A periodic orbit: the fixed point of a step map, its period and multipliers.

    The result convention of rotto: ``status``, :attr:`converged`, ``message``,
    ``wall_s``, ``extras``.
    """

    x: Array
    """the state at the orbit's start (right after its section's reset) ``[q, v, z]``"""
    mode: str
    section: str | None
    returns: int
    period: float
    """time of the orbit [s] (its ``returns`` steps)"""
    residual: float
    """``|P(x) - x|`` (max norm) at the returned ``x``"""
    iterations: int
    monodromy: Array
    floquet: Floquet
    monodromy_method: str
    """"exact" (variational equations, saltation, the resets' Jacobians), "exact flow"
    (some guard or controller derivative differenced) or "fd" (the whole map differenced)"""
    events: list[StepEvent]
    status: OrbitStatus
    message: str
    wall_s: float
    steps: int = 0
    """step-map evaluations (each with its monodromy for the exact method)"""
    extras: dict[str, object] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return self.status == "converged"


def _monodromy(
    smap: StepMap, x: Array, method: Monodromy, fd_step: float, fd_order: Literal[2, 4] = 4
) -> tuple[StepResult, Array, str, int]:
    """A step from ``x`` and its monodromy by ``method``; the method's name; steps used."""
    if method == "exact":
        st = smap.step(x, monodromy=True)
        assert st.monodromy is not None
        return st, st.monodromy, "exact" if st.exact else "exact flow", 1
    st = smap.step(x)
    return st, smap.monodromy_fd(x, fd_step, fd_order), "fd", 1 + fd_order * smap.size


@dataclass(frozen=True)
class _Newton:
    """How :func:`find_orbit` takes a step and its monodromy."""

    smap: StepMap
    monodromy: Monodromy
    fd_step: float
    fd_order: Literal[2, 4]

    @property
    def chord(self) -> bool:
        """The differenced monodromy costs 2-4 N steps: it is kept (a chord method) and taken
        again at the end only if the orbit lies far from where it was taken."""
        return self.monodromy == "fd"

    def at(self, x: Array) -> tuple[StepResult, Array, str, int]:
        return _monodromy(self.smap, x, self.monodromy, self.fd_step, self.fd_order)


@dataclass
class _Iterate:
    """Newton's current point: the state, the step from it, the monodromy in use (and its
    method's name), and the steps spent so far."""

    x: Array
    step: StepResult
    M: Array
    method: str
    steps: int

    @property
    def r(self) -> Array:
        return self.step.x - self.x

    @property
    def res(self) -> float:
        """``|P(x) - x|`` (max norm)"""
        return float(np.max(np.abs(self.r)))


def _damped_step(newton: _Newton, it: _Iterate, dx: Array) -> bool:
    """Move ``it`` by ``dx``, halved while the step fails or raises the residual (at most
    12 times; at 1/1024 of it the step is taken whatever the residual); False if none was
    taken."""
    lam, res = 1.0, it.res
    for _ in range(12):
        trial = it.x + lam * dx
        try:
            if newton.chord:
                st, M, used = newton.smap.step(trial), it.M, 1
            else:
                st, M, it.method, used = newton.at(trial)
        except StepError:
            lam /= 2.0
            it.steps += 1
            continue
        it.steps += used
        if float(np.max(np.abs(st.x - trial))) < res or lam < 1.0 / 1024:
            it.x, it.step, it.M = trial, st, M
            return True
        lam /= 2.0
    return False


def _iterate(
    newton: _Newton, it: _Iterate, tol: float, max_iterations: int
) -> tuple[OrbitStatus, str, int]:
    """Newton on ``P(x) - x`` from ``it`` until the residual is below ``tol``: the status,
    its message and the iterations taken."""
    status: OrbitStatus = "max_iterations"
    message = ""
    k = 0
    while it.res > tol:
        if k >= max_iterations:
            message = f"|P(x) - x| = {it.res:.3g} after {k} Newton iterations (tol {tol:g})"
            break
        k += 1
        try:
            dx = np.linalg.solve(it.M - np.eye(newton.smap.size), -it.r)
        except np.linalg.LinAlgError:
            status, message = "singular", "DP - I is singular: a multiplier is 1 (a fold)"
            break
        if not _damped_step(newton, it, dx):
            status = "step_failed"
            message = f"no Newton step from |P(x) - x| = {it.res:.3g} could be taken"
            break
    if it.res <= tol:
        status = "converged"
        message = f"|P(x) - x| = {it.res:.3g} after {k} Newton iterations"
    return status, message, k


def find_orbit(
    smap: StepMap,
    x0: Array,
    tol: float = 1e-12,
    max_iterations: int = 30,
    monodromy: Monodromy = "exact",
    fd_step: float = 1e-4,
    fd_order: Literal[2, 4] = 4,
    chord_refresh: float = CHORD_REFRESH,
) -> Orbit:
    """The fixed point of ``smap`` nearest ``x0``: Newton on ``P(x) - x`` with the exact
    monodromy (or the differenced one, ``monodromy="fd"``, the baseline: taken once, at
    ``x0``, and again at the orbit when that lies more than ``chord_refresh`` away),
    halving a step that fails or raises the residual.

    Args:
        tol: stop when ``|P(x) - x|`` (max norm) is below this (rad, rad/s).
        fd_step, fd_order: the difference step and order of ``monodromy="fd"``.
        chord_refresh: the differenced monodromy is taken again at the orbit when that lies
            farther than this from where it was taken.

    Returns an :class:`Orbit` (check :attr:`Orbit.converged`); raises :class:`StepError`
    only when no step can be taken from ``x0`` at all.
    """
    if monodromy not in ("exact", "fd"):
        raise OrbitError(f"monodromy = {monodromy!r}: 'exact' or 'fd'")
    if not (tol > 0 and max_iterations >= 1):
        raise OrbitError(f"tol = {tol} and max_iterations = {max_iterations} must be positive")
    wall0 = time.perf_counter()
    x = smap._check(x0).copy()
    newton = _Newton(smap, monodromy, fd_step, fd_order)
    it = _Iterate(x, *newton.at(x))
    status, message, iterations = _iterate(newton, it, tol, max_iterations)
    if newton.chord and float(np.max(np.abs(it.x - x))) > chord_refresh:
        _, it.M, it.method, used = newton.at(it.x)
        it.steps += used
    fq = floquet(it.M, None if smap.period is not None else smap.vector_field(it.x))
    return Orbit(
        x=it.x,
        mode=smap.mode,
        section=smap.section,
        returns=smap.returns,
        period=it.step.duration,
        residual=it.res,
        iterations=iterations,
        monodromy=it.M,
        floquet=fq,
        monodromy_method=it.method,
        events=it.step.events,
        status=status,
        message=message,
        wall_s=time.perf_counter() - wall0,
        steps=it.steps,
    )
