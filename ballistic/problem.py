"""Ballistic step problems and their results.

A step problem asks for the zero-torque motion of a stance model that starts at ``q(0)``
and reaches ``q(T)`` at time ``T`` (section 5.2.1, (4.8)): the unknowns are the initial
velocities ``v(0)`` (all or some of them) and optionally ``T``; the residual is
``q(T) - q_T``, extended by linear conditions on ``q(T)``, ``v(T)`` and ``v(0)`` such as a
zero inter-link velocity at the impact (section 5.2.3).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ballistic.errors import ProblemError
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel

#: a gait is ballistic when its boundary residual is below this [rad]
RESIDUAL_TOL = 1e-9
#: longest step time [s] a step problem accepts (the thesis's steps take 0.3-0.8 s)
MAX_STEP_TIME = 10.0
#: largest |angle| [rad] in a boundary configuration (two turns either way)
MAX_ANGLE = 4 * np.pi


@dataclass(frozen=True)
class LinearCondition:
    """``Cq q(T) + Cv v(T) + C0 v(0) = d`` (m rows)."""

    name: str
    Cq: Array
    Cv: Array
    C0: Array
    d: Array

    @classmethod
    def zero_velocity_at_end(cls, body: MultiBody, joints: list[str]) -> LinearCondition:
        """``v_j(T) = 0`` for the named joints (the knee "frozen" at the impact, 5.2.3)."""
        n, m = body.nv, len(joints)
        Cv = np.zeros((m, n))
        for i, name in enumerate(joints):
            Cv[i, body.idx_v(name)] = 1.0
        z = np.zeros((m, n))
        return cls(f"v({','.join(joints)})(T) = 0", z, Cv, z.copy(), np.zeros(m))

    def residual(self, qT: Array, vT: Array, v0: Array) -> Array:
        return self.Cq @ qT + self.Cv @ vT + self.C0 @ v0 - self.d


#: a step's swing foot travels at least this far [m]: less is no step
MIN_STEP_LENGTH = 1e-6


@dataclass(frozen=True)
class StepProblem:
    """Find ``v(0)`` (the ``free`` components; the others are ``v0_fixed``) and optionally
    ``T`` such that the zero-torque motion from ``(q0, v(0))`` reaches ``qT`` at ``T``.

    Attributes:
        body: the stance model (only 1-DOF joints).
        q0, qT: boundary configurations [rad] in the model's coordinates.
        T: step time [s] (the initial guess when ``free_T``).
        free: mask of the unknown components of ``v(0)`` (default all).
        v0_fixed: values of the known components [rad/s] (default 0).
        free_T: whether ``T`` is an unknown too.
        conditions: extra linear conditions.
        check_posture: refuse boundary configurations the robot cannot take (joints
            outside their URDF limits, the swing foot below the ground, the pelvis under
            it; :meth:`~rotto_dyn.stance.StanceModel.posture_problems`). ``False`` is the
            explicit opt-out for models without meaningful limits.
    """

    body: MultiBody
    q0: Array
    qT: Array
    T: float
    free: Array = field(default=None)  # type: ignore[arg-type]
    v0_fixed: Array = field(default=None)  # type: ignore[arg-type]
    free_T: bool = False
    conditions: tuple[LinearCondition, ...] = ()
    check_posture: bool = True

    def __post_init__(self) -> None:
        n = self.body.nv
        for name in ("q0", "qT"):
            val = np.asarray(getattr(self, name), dtype=float)
            if val.shape != (n,):
                raise ProblemError(f"{name} has shape {val.shape}; {self.body.name} has nv = {n}")
            if not np.all(np.isfinite(val)) or np.any(np.abs(val) > MAX_ANGLE):
                raise ProblemError(
                    f"{name} = {val.tolist()}: boundary angles must be finite and within "
                    f"+-{MAX_ANGLE:.4g} rad"
                )
            object.__setattr__(self, name, val)
        free = np.ones(n, bool) if self.free is None else np.asarray(self.free, bool)
        fixed = np.zeros(n) if self.v0_fixed is None else np.asarray(self.v0_fixed, float)
        if free.shape != (n,) or fixed.shape != (n,):
            raise ProblemError(f"free and v0_fixed must have shape ({n},)")
        object.__setattr__(self, "free", free)
        object.__setattr__(self, "v0_fixed", fixed)
        if not np.all(np.isfinite(fixed)):
            raise ProblemError(f"v0_fixed = {fixed.tolist()} must be finite")
        if not 0.0 < self.T <= MAX_STEP_TIME:
            raise ProblemError(f"step time T = {self.T} s: must be in (0, {MAX_STEP_TIME:g}] s")
        if self.check_posture and isinstance(self.body, StanceModel):
            for name in ("q0", "qT"):
                problems = self.body.posture_problems(getattr(self, name))
                if problems:
                    raise ProblemError(
                        f"{name} is not a posture {self.body.floating.name} can take: "
                        + "; ".join(problems)
                        + " (StepProblem(check_posture=False) skips this check)"
                    )
        if isinstance(self.body, StanceModel):
            travel = self.step_length
            if travel < MIN_STEP_LENGTH:
                raise ProblemError(
                    f"the step has no length: the swing foot {self.body.swing_foot} ends "
                    f"{travel:.3g} m from where it starts (q0 and qT are "
                    f"{float(np.max(np.abs(self.qT - self.q0))):.3g} rad apart); a boundary pair "
                    "whose end is its start is no step (a mirror map that maps the legs onto "
                    "themselves gives one: check `rotto robot show`)"
                )
        if self.n_unknowns > self.n_residuals:
            raise ProblemError(f"{self.n_unknowns} unknowns but only {self.n_residuals} conditions")

    @property
    def n(self) -> int:
        return self.body.nv

    @property
    def step_length(self) -> float:
        """How far [m] the swing foot travels between ``q0`` and ``qT`` (a stance model's)."""
        assert isinstance(self.body, StanceModel)
        a = self.body.swing_foot_placement(self.q0).translation
        b = self.body.swing_foot_placement(self.qT).translation
        return float(np.linalg.norm(b - a))

    @property
    def n_unknowns(self) -> int:
        return int(self.free.sum()) + int(self.free_T)

    @property
    def n_residuals(self) -> int:
        return self.n + sum(c.d.size for c in self.conditions)

    def split(self, z: Array) -> tuple[Array, float]:
        """Unknown vector -> (v(0), T)."""
        v0 = self.v0_fixed.copy()
        k = int(self.free.sum())
        v0[self.free] = z[:k]
        return v0, (float(z[k]) if self.free_T else self.T)

    def pack(self, v0: Array, T: float | None = None) -> Array:
        z = np.asarray(v0, float)[self.free]
        return np.append(z, T if T is not None else self.T) if self.free_T else z.copy()

    def residual_from(self, qT: Array, vT: Array, v0: Array) -> Array:
        parts = [qT - self.qT] + [c.residual(qT, vT, v0) for c in self.conditions]
        return np.concatenate(parts)

    def with_boundary(self, q0: Array, qT: Array, T: float | None = None) -> StepProblem:
        from dataclasses import replace

        return replace(self, q0=q0, qT=qT, T=self.T if T is None else T)

    def describe(self) -> dict[str, Any]:
        return {
            "model": self.body.name,
            "n": self.n,
            "T": self.T,
            "q0": self.q0.tolist(),
            "qT": self.qT.tolist(),
            "free": self.free.tolist(),
            "v0_fixed": self.v0_fixed.tolist(),
            "free_T": self.free_T,
            "conditions": [c.name for c in self.conditions],
        }


@dataclass
class BVPResult:
    """Outcome of a boundary-value solve (the qpsolvers ``Solution`` shape)."""

    converged: bool
    """residual below the tolerance"""
    v0: Array
    T: float
    residual: Array
    residual_norm: float
    """max |residual| [rad]"""
    iterations: int
    nfev: int
    """residual evaluations (integrations without sensitivities)"""
    njev: int
    """Jacobian evaluations (integrations with sensitivities, or FD sweeps)"""
    rhs_evals: int
    """right-hand-side evaluations of the ODE, all integrations together"""
    wall_s: float
    message: str
    solver: str
    settings: dict[str, Any] = field(default_factory=dict)
    extras: dict[str, Any] = field(default_factory=dict)

    def is_ballistic(self, tol: float = RESIDUAL_TOL) -> bool:
        return bool(self.residual_norm <= tol)
