"""Perfectly inelastic impact of the swing foot and the change of support (section 4.2).

At the instant the swing foot touches the ground its velocity drops to zero (restitution
0, (3.65)); the old stance foot either stays on the ground or leaves it (the constraint is
unilateral). Both cases are solved with ``pin.impulseDynamics`` on the pelvis-rooted
free-flyer model:

* the swing foot alone constrained (the old stance foot free); if the old stance foot's
  vertical velocity after the impact is upward (>= 0) the old foot leaves the ground and
  this is the answer, as the thesis finds for its mechanisms;
* otherwise both feet constrained (the old foot stays; its vertical impulse is >= 0).

The double-support solution is always computed too: its vertical impulse at the old
stance foot is negative exactly when the old foot leaves, and is reported.
The state after the impact is expressed in the new stance model (the support swap).
Impulses are in the world's axes at the feet (``LOCAL_WORLD_ALIGNED``), [N s] for forces
and [N m s] for moments (6-D contacts of flat feet).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import ImpactError
from rotto_dyn.multibody import Array
from rotto_dyn.stance import StanceModel, sole_tilt


@dataclass(slots=True)
class ImpactResult:
    """Everything the impact map computes (see module docstring)."""

    q: Array
    """Configuration of the free-flyer model at the impact (unchanged by it)."""
    v_minus: Array
    """Free-flyer velocity just before the impact."""
    v_plus: Array
    """Free-flyer velocity just after the impact."""
    impulse_new: Array
    """Impulse of the ground on the striking (new stance) foot, (3,) or (6,)."""
    impulse_old: Array
    """Impulse on the old stance foot: zero when it leaves the ground."""
    old_foot_lifts: bool
    """True when the old stance foot leaves the ground at the impact."""
    old_vertical_impulse_double_support: float
    """Vertical impulse on the old foot if both feet were held: < 0 means it lifts."""
    old_foot_vertical_velocity: float
    """Vertical velocity [m/s] of the old foot after the impact with it free."""
    consistent: bool
    """True when the chosen case satisfies both unilateral conditions: the old foot lifts
    and would need a pulling impulse to stay, or it stays with a pushing impulse and would
    move down if free. With the horizontal impulses coupled in (two 3-D or 6-D contacts
    held without slip) the two tests can disagree; then the thesis's rule (the old foot's
    velocity with it free) decides and this flag is False."""
    energy_minus: float
    energy_plus: float
    q_new: Array
    """Configuration in the new stance model."""
    v_new: Array
    """Velocity in the new stance model."""
    new_foot_placement: pin.SE3
    """World placement (old stance frame) of the new stance foot: the new origin."""
    new_foot_tilt: float
    """Angle [rad] between the new stance foot's z axis and the vertical."""

    @property
    def energy_loss(self) -> float:
        """Kinetic energy lost in the impact [J] (>= 0 for an inelastic impact)."""
        return self.energy_minus - self.energy_plus


#: default distance [m] of the striking foot from the ground within which an impact is
#: evaluated: a guard locates touch-down to ~1e-10 m; 1 mm is far above that and far below
#: any posture with the foot in the air
GROUND_TOL = 1e-3


class ImpactMap:
    """Impact of the swing foot of ``stance``, with the support swap to ``new_stance``.

    Args:
        stance: stance model before the impact.
        new_stance: stance model after it (default: the same robot's other side).
        ground_tol: how far [m] the striking foot may be from the ground (z = 0) for the
            impact to be evaluated (default :data:`GROUND_TOL`); ``None`` evaluates the map
            anywhere (the formula, not a physical impact).
    """

    def __init__(
        self,
        stance: StanceModel,
        new_stance: StanceModel | None = None,
        ground_tol: float | None = GROUND_TOL,
    ) -> None:
        self.stance = stance
        self.ground_tol = ground_tol
        robot = stance.floating
        self.new_stance = new_stance or robot.stance(
            stance.swing_side,
            pivot=stance.pivot_axes if stance.pivot else None,
        )
        if self.new_stance.floating is not robot:
            raise ImpactError("the new stance model must come from the same robot variant")
        self.model, self.data = robot.model, robot.data
        self.rows = 3 if stance.contact == "point" else 6
        self.fid_new = robot.frame_id(stance.swing_foot)
        self.fid_old = robot.frame_id(stance.foot)
        self._lower = np.tril_indices(robot.nv, -1)

    def _jacobian(self, fid: int) -> Array:
        J = pin.getFrameJacobian(self.model, self.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[: self.rows].copy()

    def _double_support(self, v: Array, J: Array) -> tuple[Array, Array]:
        """Both feet held. Two contacts on one rigid part (the frontal mechanism's welded
        legs, ROTTO's 5-DOF stage) are redundant, so ``J M^-1 J^T`` is singular and the
        impulses are only defined up to its null space: take the least-norm ones. The
        velocity after the impact (the M-orthogonal projection) is unique either way."""
        Minv = pin.computeMinverse(self.model, self.data, self._q)
        Minv[self._lower] = Minv.T[self._lower]
        MinvJt = Minv @ J.T
        w, U = np.linalg.eigh(J @ MinvJt)
        keep = w > 1e-10 * w[-1]
        impulse = -U[:, keep] @ ((U[:, keep].T @ (J @ v)) / w[keep])
        return v + MinvJt @ impulse, impulse

    def __call__(self, q: Array, v: Array) -> ImpactResult:
        """Impact at stance state (q, v): the swing foot is assumed to touch the ground."""
        q_ff, v_ff = self.stance.to_floating(q, v)
        assert v_ff is not None
        self._q = q_ff
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q_ff)
        pin.updateFramePlacements(model, data)
        height = float(data.oMf[self.fid_new].translation[2])
        if self.ground_tol is not None and not abs(height) <= self.ground_tol:
            raise ImpactError(
                f"{self.stance.name}: the striking foot {self.stance.swing_foot} is "
                f"{height:.4g} m from the ground (tolerance {self.ground_tol:g} m); an impact "
                "happens where the foot touches it"
            )
        J_new, J_old = self._jacobian(self.fid_new), self._jacobian(self.fid_old)
        energy_minus = float(pin.computeMechanicalEnergy(model, data, q_ff, v_ff))
        try:
            v_single = pin.impulseDynamics(model, data, q_ff, v_ff, J_new, 0.0).copy()
            impulse_single = data.impulse_c.copy()
            v_double, impulse_double = self._double_support(v_ff, np.vstack([J_new, J_old]))
        except (ValueError, RuntimeError) as exc:
            raise ImpactError(f"impulse dynamics failed for {self.stance.name}: {exc}") from None
        old_vz = float(J_old[2] @ v_single)
        old_imp_z = float(impulse_double[self.rows + 2])
        lifts = old_vz >= 0.0
        if lifts:
            v_plus, imp_new = v_single, impulse_single
            imp_old = np.zeros(self.rows)
        else:
            v_plus = v_double
            imp_new, imp_old = impulse_double[: self.rows], impulse_double[self.rows :]
        if not math.isfinite(v_plus @ v_plus):
            raise ImpactError(f"{self.stance.name}: singular contact at the impact")
        energy_plus = float(pin.computeMechanicalEnergy(model, data, q_ff, v_plus))
        q_new, v_new, foot = self.new_stance._from_floating(q_ff, v_plus)
        assert v_new is not None
        return ImpactResult(
            q=q_ff,
            v_minus=v_ff,
            v_plus=v_plus,
            impulse_new=imp_new,
            impulse_old=imp_old,
            old_foot_lifts=lifts,
            old_vertical_impulse_double_support=old_imp_z,
            old_foot_vertical_velocity=old_vz,
            consistent=(old_imp_z < 0.0) == lifts,
            energy_minus=energy_minus,
            energy_plus=energy_plus,
            q_new=q_new,
            v_new=v_new,
            new_foot_placement=foot,
            new_foot_tilt=sole_tilt(foot),
        )


def _weightless(model: pin.Model) -> tuple[pin.Model, pin.Data]:
    """A copy of ``model`` without gravity: its RNEA at ``v = 0`` is ``M(q) a``."""
    m = pin.Model(model)
    m.gravity = pin.Motion.Zero()
    return m, m.createData()


class SwingImpact:
    """The impact of :class:`ImpactMap` when the old stance foot leaves the ground, written
    in the stance models' coordinates, with its exact Jacobian (for step maps and orbits).

    The generalized momentum of the new stance model is conserved through the impact:
    ``M'(q') v' = B'(q')^T M_ff(q_ff) B(q) v``, where ``B``, ``B'`` map the old and new stance
    velocities to the free flyer's (:meth:`StanceModel.floating_tangent`). It is the
    impulse-dynamics answer (the free-flyer velocity closest to the one before in the
    kinetic-energy metric among those that hold the new foot), restricted to the motions
    the new stance model has: all of them for a flat foot; for a point foot, the motions in
    the pivot's plane, which is all of them for a planar model. It needs only ``M'`` to be
    invertible, so it also serves models whose free-flyer mass matrix is singular (a point
    mass on massless spokes: the rimless wheel). The old foot must leave the ground
    (:meth:`__call__` says whether it does).

    The Jacobian is exact: Pinocchio's RNEA derivatives (``d(M u)/dq`` and, with an
    external wrench, ``d(J^T f)/dq``) and its kinematic derivatives, no finite differences.
    """

    def __init__(self, stance: StanceModel, new_stance: StanceModel | None = None) -> None:
        self.stance = stance
        robot = stance.floating
        self.new_stance = new_stance or robot.stance(
            stance.swing_side,
            pivot=stance.pivot_axes if stance.pivot else None,
        )
        if self.new_stance.floating is not robot:
            raise ImpactError("the new stance model must come from the same robot variant")
        self.robot = robot
        self._ff = _weightless(robot.model)
        self._new = _weightless(self.new_stance.model)
        new = self.new_stance
        root = new.model.frames[new._root_fid]
        self._root_joint, self._root_placement = root.parentJoint, root.placement
        self._old_foot_fid = new.frame_id(stance.foot)

    def _mass_ff(self, q_ff: Array) -> Array:
        model, data = self.robot.model, self.robot.data
        M = pin.crba(model, data, q_ff).copy()
        return np.triu(M) + np.triu(M, 1).T

    def __call__(self, q: Array, v: Array) -> tuple[Array, Array, float]:
        """``(q', v')`` after the impact in the new stance model, and the vertical velocity
        [m/s] of the old stance foot after it (>= 0: the foot leaves the ground)."""
        st, new = self.stance, self.new_stance
        q_ff, v_ff = st.to_floating(q, v)
        assert v_ff is not None
        q_new, _, _ = new._from_floating(q_ff, None)
        B_new, _ = new.floating_tangent(q_new)
        v_new = np.linalg.solve(new.mass_matrix(q_new), B_new.T @ (self._mass_ff(q_ff) @ v_ff))
        pin.forwardKinematics(new.model, new.data, q_new, v_new)
        lift = pin.getFrameVelocity(
            new.model, new.data, self._old_foot_fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).linear[2]
        return q_new, v_new, float(lift)

    def jacobian(self, q: Array, v: Array) -> Array:
        """``d(q', v') / d(q, v)`` (2n' x 2n) at the impact state ``(q, v)``."""
        st, new = self.stance, self.new_stance
        n, n_new = st.nv, new.nv
        B, D = st.floating_tangent(q, v)
        assert D is not None
        q_ff, v_ff = st.to_floating(q, v)
        assert v_ff is not None
        q_new, v_new, _ = self(q, v)
        C = new.from_floating_tangent(q_ff)
        B_new, _ = new.floating_tangent(q_new)
        M_ff = self._mass_ff(q_ff)
        p = M_ff @ v_ff
        zero_ff, zero_new = np.zeros(self.robot.nv), np.zeros(n_new)
        # d(M_ff u)/dq_ff at u = v_ff, and d(M' u)/dq' at u = v'
        R_ff = pin.computeRNEADerivatives(*self._ff, q_ff, zero_ff, v_ff)[0].copy()
        R_new = pin.computeRNEADerivatives(*self._new, q_new, zero_new, v_new)[0].copy()
        # d(J_root'(q')^T f)/dq' for the free-flyer momentum's wrench f on the root link:
        # Pinocchio's RNEA subtracts external wrenches, tau = -J^T f at rest without gravity
        model_new = self._new[0]
        fext = [pin.Force.Zero() for _ in range(model_new.njoints)]
        fext[self._root_joint] = self._root_placement.act(pin.Force(p[:6]))
        W = -pin.computeRNEADerivatives(*self._new, q_new, zero_new, zero_new, fext)[0]
        CB = C @ B
        M_new = new.mass_matrix(q_new)
        J = np.zeros((2 * n_new, 2 * n))
        J[:n_new, :n] = CB
        J[n_new:, :n] = np.linalg.solve(M_new, B_new.T @ (M_ff @ D + R_ff @ B) + (W - R_new) @ CB)
        J[n_new:, n:] = np.linalg.solve(M_new, B_new.T @ M_ff @ B)
        return J


def impact(stance: StanceModel, q: Array, v: Array) -> ImpactResult:
    """One-shot impact map (builds an :class:`ImpactMap`; keep one for repeated use)."""
    return ImpactMap(stance)(q, v)
