"""Stance models: the robot rooted at one foot, the foot fixed to the ground.

Built with ``pinocchio.graph`` from the same graph as the pelvis-rooted model. For a
flat-foot robot (ROTTO) the sole is welded to the world, so the stance ankle joints are the
first joints of the tree; for a point-foot model (the thesis's planar models) the foot
point is a revolute pivot about the model's pivot axis, named ``<side>_foot_pivot``.
Joints traversed from child to parent change sign (``pinocchio.graph`` keeps the
physical joint and reverses its coordinate): a knee angle in the stance model is
minus the knee angle of the pelvis-rooted model when it lies between the foot and the
pelvis. :meth:`StanceModel.to_floating` and :meth:`StanceModel.from_floating` convert.

The world frame of a stance model has its origin at the stance foot's ground point and
the world's axes; the ground is ``z = 0``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import RottoError
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.spec import PIVOT_AXES
from rotto_dyn.urdf_graph import copy_armature, rebuild_inertias, set_limits

if TYPE_CHECKING:
    from rotto_dyn.model import RobotModel

G = pin.graph

#: how far [m] a foot may be below the ground (z = 0) and still count as on or above it
CONTACT_TOL = 1e-6
#: slack [rad or m] on the URDF's joint limits (a configuration on a limit is inside)
LIMIT_TOL = 1e-9


class StanceModel(MultiBody):
    """The robot ``floating`` rooted at its ``side`` foot.

    Attributes:
        floating: the pelvis-rooted (free-flyer) :class:`RobotModel` it converts to/from.
        side: stance side; ``swing_side`` is the other.
        foot: stance foot frame; ``swing_foot`` the other foot's frame.
        pivot: name of the root pivot joint (point feet) or ``None`` (flat feet).
    """

    def __init__(
        self, floating: RobotModel, side: str, pivot: tuple[str, ...] | None = None
    ) -> None:
        if not floating.is_biped or floating.spec.base != "free_flyer":
            raise RottoError(
                f"{floating.name} is a fixed-base model; stance models need a robot standing on "
                "two feet (base = 'free_flyer' and its feet)"
            )
        self.floating = floating
        self.side = side
        self.foot = floating.foot_frame(side)
        sides = sorted(floating.spec.feet or {})
        self.swing_side = next(s for s in sides if s != side)
        self.swing_foot = floating.foot_frame(self.swing_side)
        contact = floating.spec.foot_contact(side)
        self.pivot_axes: tuple[str, ...] = tuple(pivot if pivot is not None else contact.pivot)
        """the pivot's axes (names of :data:`~rotto_dyn.spec.PIVOT_AXES`), () for a flat foot"""
        if contact.kind == "flat" and self.pivot_axes:
            raise RottoError(f"{floating.name}: a flat foot has no pivot axes")
        if contact.kind == "point" and not self.pivot_axes:
            raise RottoError(f"{floating.name}: a point foot's stance model needs a pivot axis")
        self.axes = np.array([PIVOT_AXES[a] for a in self.pivot_axes], dtype=float).reshape(-1, 3)
        """(k, 3) the pivot's axes in the world frame, in the order of its coordinates"""
        self.axis = self.axes[0] if len(self.axes) else np.zeros(3)
        """the first pivot axis (the planar models' one)"""
        # continuous joints as angles (RobotModel.chart): one coordinate per DOF
        chart_graph, chart_ff, chart_info = floating.chart()
        self.pivot: str | None = f"{side}_foot_pivot" if contact.kind == "point" else None
        model, info = _rooted(chart_graph, self.foot, self.axes, self.pivot)
        rebuild_inertias(model, floating.link_inertias)
        copy_armature(model, floating.model)
        model.gravity = floating.model.gravity
        model.name = f"{floating.name}/{side}_stance"
        super().__init__(model, model.name)
        self.build_info = info
        fixed = _welded_inertia(model, floating.link_inertias)
        self.fixed_mass = float(fixed.mass)
        self.fixed_com = np.array(fixed.lever)
        self._fixed_potential = -self.fixed_mass * float(model.gravity.linear @ self.fixed_com)
        self._to_ff = G.createConverter(model, chart_ff, info, chart_info)
        self._from_ff = G.createConverter(chart_ff, model, chart_info, info)
        self._root_fid = self.frame_id(floating.root_link)
        self._foot_fid_ff = floating.frame_id(self.foot)
        self._swing_fid = self.frame_id(self.swing_foot)
        if self.pivot is not None:
            self._pivot_iq, self._pivot_iv = self.idx_q(self.pivot), self.idx_v(self.pivot)
            self._pivot_q = slice(self._pivot_iq, self._pivot_iq + len(self.axes))
            self._pivot_v = slice(self._pivot_iv, self._pivot_iv + len(self.axes))
        limits = floating.limits
        set_limits(
            self.model,
            {
                name: (*limits[target], sign)
                for name, (target, sign) in self.joint_map().items()
                if target in limits
            },
        )

    def _axis_labels(self, name: str, nv: int) -> list[str]:
        return list(self.pivot_axes) if name == self.pivot else super()._axis_labels(name, nv)

    @property
    def moving_mass(self) -> float:
        """Mass [kg] of the links that move (all but the welded stance foot)."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    @property
    def total_mass(self) -> float:
        return self.moving_mass + self.fixed_mass

    def potential_energy(self, q: Array) -> float:
        """``V`` of the whole robot, the welded stance foot included [J]."""
        return super().potential_energy(q) + self._fixed_potential

    def total_energy(self, q: Array, v: Array) -> float:
        return super().total_energy(q, v) + self._fixed_potential

    def com(self, q: Array, v: Array | None = None) -> Array | tuple[Array, Array]:
        """Centre of mass of the whole robot (welded stance foot included)."""
        moving = self.moving_mass
        share = moving / (moving + self.fixed_mass)
        if v is None:
            c = super().com(q)
            assert isinstance(c, np.ndarray)
            return share * c + (1.0 - share) * self.fixed_com
        c, vc = super().com(q, v)
        return share * c + (1.0 - share) * self.fixed_com, share * vc

    @property
    def contact(self) -> str:
        """``flat`` or ``point``: how the stance foot touches the ground."""
        return self.floating.spec.foot_contact(self.side).kind

    # -------------------------------------------------------------- conversion
    def to_floating(self, q: Array, v: Array | None = None) -> tuple[Array, Array | None]:
        """(q, v) of this stance model -> (q, v) of the pelvis-rooted free-flyer model.

        The free-flyer placement is the root link's world placement (stance foot at the
        origin); its velocity is the root link's twist in the root link's frame.
        """
        q = self.check_q(q)
        q_ff = self._to_ff.convertConfigurationVector(q)  # in the chart's coordinates
        pin.forwardKinematics(self.model, self.data, q, *(() if v is None else (v,)))
        pin.updateFramePlacements(self.model, self.data)
        q_ff[:7] = pin.SE3ToXYZQUAT(self.data.oMf[self._root_fid])
        q_ff = self.floating.from_chart(q_ff)
        if v is None:
            return q_ff, None
        v = self.check_v(v)
        v_ff = self._to_ff.convertTangentVector(q, v)
        v_ff[:6] = pin.getFrameVelocity(
            self.model, self.data, self._root_fid, pin.ReferenceFrame.LOCAL
        ).vector
        return q_ff, v_ff

    def from_floating(
        self, q_ff: Array, v_ff: Array | None = None
    ) -> tuple[Array, Array | None, pin.SE3]:
        """(q, v) of the free-flyer model -> (q, v) of this stance model, and the stance
        foot's world placement in the free-flyer model's world (the new origin).

        For a point foot the pivot angle is the foot's rotation about the pivot axis; a
        rotation about any other axis means the motion left the model's plane and is
        reported as an error. For a flat foot the sole's tilt is dropped: the stance model
        assumes the sole flat on the ground (check :func:`sole_tilt`).
        """
        fl = self.floating
        q_ff = fl.check_q(q_ff)
        return self._from_floating(q_ff, None if v_ff is None else fl.check_v(v_ff))

    def _from_floating(
        self, q_ff: Array, v_ff: Array | None
    ) -> tuple[Array, Array | None, pin.SE3]:
        """:meth:`from_floating` without the size checks (inputs already checked)."""
        fl = self.floating
        q = self._from_ff.convertConfigurationVector(fl.to_chart(q_ff))
        if v_ff is None:
            pin.forwardKinematics(fl.model, fl.data, q_ff)
        else:
            pin.forwardKinematics(fl.model, fl.data, q_ff, v_ff)
        foot = pin.updateFramePlacement(fl.model, fl.data, self._foot_fid_ff).copy()
        if self.pivot is not None:
            angles = self.pivot_angles(foot.rotation)
            q[self._pivot_q] = angles
        if v_ff is None:
            return q, None, foot
        v = self._from_ff.convertTangentVector(fl.to_chart(q_ff), v_ff)
        if self.pivot is not None:
            omega = pin.getFrameVelocity(
                fl.model, fl.data, self._foot_fid_ff, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            ).angular
            v[self._pivot_v] = np.linalg.lstsq(self.pivot_rates_map(angles), omega, rcond=None)[0]
        return q, v, foot

    def pivot_angles(self, R: Array) -> Array:
        """The pivot's coordinates [rad] for the stance foot's world rotation ``R``:
        ``R = R_a1(t1) R_a2(t2) ...`` about the pivot's axes in order.

        Raises:
            RottoError: ``R`` turns the foot about an axis the pivot does not have (the
                state leaves the model's plane, for a planar model).
        """
        letters = {"pitch": "Y", "roll": "X", "yaw": "Z"}
        if len(self.axes) == 1:
            rotvec = pin.log3(R)
            angle = float(rotvec @ self.axis)
            # |rotvec - angle axis|^2 = |rotvec|^2 - angle^2 for a unit axis
            off_axis = math.sqrt(max(float(rotvec @ rotvec) - angle * angle, 0.0))
            angles = np.array([angle])
        else:
            from scipy.spatial.transform import Rotation

            seq = "".join(letters[a] for a in self.pivot_axes)
            full = seq + "".join(c for c in "YXZ" if c not in seq)
            euler = Rotation.from_matrix(R).as_euler(full)
            angles = euler[: len(seq)]
            off_axis = float(np.max(np.abs(euler[len(seq) :]), initial=0.0))
        if off_axis > 1e-7:
            raise RottoError(
                f"{self.foot} is rotated {off_axis:.3g} rad about an axis other than the "
                f"pivot's {list(self.pivot_axes)}: the state is not one of this stance model's"
            )
        return angles

    def pivot_rates_map(self, angles: Array) -> Array:
        """``A`` (3 x k) with the foot's world angular velocity ``omega = A(angles) rates``:
        columns ``a1, R1 a2, R1 R2 a3`` for the pivot's axes ``a_i`` and rotations ``R_i``."""
        A = np.empty((3, len(self.axes)))
        R = np.eye(3)
        for k, (axis, angle) in enumerate(zip(self.axes, angles, strict=True)):
            A[:, k] = R @ axis
            R = R @ pin.exp3(axis * float(angle))
        return A

    def floating_tangent(self, q: Array, v: Array | None = None) -> tuple[Array, Array | None]:
        """``B = d v_ff / d v`` at ``q``: the free-flyer velocity this model's velocity
        gives (:meth:`to_floating` is ``v_ff = B(q) v``); it also maps a change of ``q`` to
        the free-flyer tangent. With ``v``, also ``D = d (B(q) v) / d q`` (only the root
        link's twist depends on ``q``; the joint rates are a signed permutation)."""
        q = self.check_q(q)
        model, data = self.model, self.data
        nff = self.floating.nv
        B = np.zeros((nff, self.nv))
        eye = np.eye(self.nv)
        for i in range(self.nv):
            B[6:, i] = self._to_ff.convertTangentVector(q, eye[i])[6:]
        if v is None:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            B[:6] = np.reshape(
                pin.getFrameJacobian(model, data, self._root_fid, pin.ReferenceFrame.LOCAL), (6, -1)
            )
            return B, None
        v = self.check_v(v)
        pin.computeForwardKinematicsDerivatives(model, data, q, v, np.zeros(self.nv))
        pin.updateFramePlacements(model, data)
        dq, dv = pin.getFrameVelocityDerivatives(
            model, data, self._root_fid, pin.ReferenceFrame.LOCAL
        )
        B[:6] = np.reshape(dv, (6, -1))
        D = np.zeros((nff, self.nv))
        D[:6] = np.reshape(dq, (6, -1))
        return B, D

    def from_floating_tangent(self, q_ff: Array) -> Array:
        """``C = d v / d v_ff``: this model's velocity from a free-flyer velocity that keeps
        its stance foot on the ground (:meth:`from_floating` is ``v = C(q_ff) v_ff``); it also
        maps a change of the free-flyer configuration to a change of ``q``."""
        fl = self.floating
        q_ff = fl.check_q(q_ff)
        C = np.zeros((self.nv, fl.nv))
        eye = np.eye(fl.nv)
        for i in range(fl.nv):
            C[:, i] = self._from_ff.convertTangentVector(fl.to_chart(q_ff), eye[i])
        if self.pivot is None:
            return C
        pin.computeJointJacobians(fl.model, fl.data, q_ff)
        foot = pin.updateFramePlacement(fl.model, fl.data, self._foot_fid_ff)
        J = pin.getFrameJacobian(
            fl.model, fl.data, self._foot_fid_ff, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        A = self.pivot_rates_map(self.pivot_angles(foot.rotation))
        C[self._pivot_v] = np.linalg.pinv(A) @ np.reshape(J, (6, -1))[3:]
        return C

    def swing_foot_placement(self, q: Array) -> pin.SE3:
        """World placement of the swing foot (its height is ``translation[2]``)."""
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self._swing_fid].copy()

    def sole_polygon(self) -> Array:
        """Outline (k x 3) [m] of the stance foot on the ground, in the stance world frame (the
        foot frame on the ground): the sole of a flat foot (the spec's contact), the single
        point of a point foot."""
        contact = self.floating.spec.foot_contact(self.side)
        if contact.kind != "flat":
            return np.zeros((1, 3))
        P = contact.polygon
        return np.column_stack([P, np.zeros(len(P))])

    def posture_problems(self, q: Array, tol: float = CONTACT_TOL) -> list[str]:
        """What makes ``q`` a posture the robot cannot take (empty when it can): joints
        outside their URDF limits, the swing foot below the ground (by more than ``tol``
        [m]), the root link (pelvis) not above the ground."""
        q = self.check_q(q)
        out = []
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for name in self.joint_names:
            i = self.idx_q(name)
            if not lo[i] - LIMIT_TOL <= q[i] <= hi[i] + LIMIT_TOL:
                out.append(
                    f"{name} = {math.degrees(q[i]):.4g} deg is outside its limits "
                    f"[{math.degrees(lo[i]):.4g}, {math.degrees(hi[i]):.4g}] deg"
                )
        pin.framesForwardKinematics(self.model, self.data, q)
        swing = float(self.data.oMf[self._swing_fid].translation[2])
        if swing < -tol:
            out.append(f"the swing foot {self.swing_foot} is {-swing:.4g} m below the ground")
        root = float(self.data.oMf[self._root_fid].translation[2])
        if root <= 0.0:
            out.append(
                f"the root link {self.floating.root_link} is at z = {root:.4g} m, not above "
                "the ground"
            )
        return out

    def joint_map(self) -> dict[str, tuple[str, float]]:
        """Stance joint -> (pelvis-rooted joint, sign) for the joints both models share.

        The two models name a joint alike; the sign is measured, not assumed: a unit rate of
        each stance joint is converted to the pelvis-rooted model's velocity.
        """
        out: dict[str, tuple[str, float]] = {}
        q0 = self.neutral()
        fl = self.floating
        eye = np.eye(self.nv)
        for name in self.joint_names:
            if name == self.pivot:
                continue
            v_ff = self._to_ff.convertTangentVector(q0, eye[self.idx_v(name)])
            out[name] = (name, float(np.sign(v_ff[fl.idx_v(name)])))
        return out


def _rooted(graph: object, foot: str, axes: Array, pivot: str | None) -> tuple[pin.Model, object]:
    """The model of ``graph`` rooted at the frame ``foot``: through a pivot joint ``pivot``
    about ``axes`` (one revolute joint, or a composite of one per axis) for a point foot,
    welded to the world for a flat one (``pivot`` None); with its build info."""
    if pivot is None:
        return G.buildModelWithBuildInfo(graph, foot, pin.SE3.Identity())
    if len(axes) == 1:
        root_joint = G.JointRevolute(axes[0])
    else:
        root_joint = G.JointComposite(
            [G.JointRevolute(a) for a in axes], [pin.SE3.Identity()] * len(axes)
        )
    return G.buildModelWithBuildInfo(graph, foot, pin.SE3.Identity(), root_joint, pivot)


def _welded_inertia(model: pin.Model, link_inertias: dict[str, pin.Inertia]) -> pin.Inertia:
    """The inertia of the links welded to the world (the stance foot of a flat-foot robot):
    they move with the universe, which Pinocchio's energies and centre of mass leave out, so
    their mass and centre of mass are kept to add the constant they contribute."""
    fixed = pin.Inertia.Zero()
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == 0:
            fixed += frame.placement.act(link_inertias.get(frame.name, pin.Inertia.Zero()))
    return fixed


def sole_tilt(placement: pin.SE3) -> float:
    """Angle [rad] between a frame's z axis and the world's z axis."""
    return math.acos(max(-1.0, min(1.0, float(placement.rotation[2, 2]))))
