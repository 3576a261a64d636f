"""A Pinocchio model and its data, with the dynamics a user asks of it.

:class:`MultiBody` is the common base of :class:`~rotto_dyn.model.RobotModel` (the robot
as described, pelvis-rooted, with a free-flyer for bipeds) and
:class:`~rotto_dyn.stance.StanceModel` (rooted at a stance foot). Its dynamics methods call
``pin`` directly and translate Pinocchio's size errors into :class:`DimensionError`
only when they occur, so they cost nothing over the raw calls (``bench/dynamics.py``).

Energy convention: kinetic energy ``T = 1/2 v^T M(q) v``; potential energy
``V = sum_i m_i g z_i`` with ``g = 9.81 m/s^2`` along ``-z`` and ``z`` the height of the
centre of mass of body ``i`` above the world origin. For stance models the world origin is
the stance foot's ground point, so ``V`` is measured from the ground; for the pendulums it
is the suspension point ``O``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import DimensionError, UnknownJointError

Array = np.ndarray
F = TypeVar("F", bound=Callable[..., Any])


def _f(x: Any) -> Array:
    """A float vector from any sequence (Pinocchio's bindings take arrays only)."""
    return np.asarray(x, dtype=np.float64)


class MultiBody:
    """Owns a ``pin.Model`` and a ``pin.Data``; exposes names, sizes and dynamics."""

    def __init__(self, model: pin.Model, name: str) -> None:
        self.model = model
        self.data = model.createData()
        self.name = name
        self.nq: int = model.nq
        self.nv: int = model.nv
        #: names of the joints with at least one DOF, in Pinocchio's order
        self.joint_names: list[str] = [
            model.names[j] for j in range(1, model.njoints) if model.joints[j].nv > 0
        ]
        self._jid = {n: model.getJointId(n) for n in self.joint_names}

    @property
    def coordinate_names(self) -> list[str]:
        """One name per velocity coordinate, in order: a one-DOF joint's name, ``name[k]``
        for the coordinates of a joint with several (``name[pitch]`` for a pivot's axes)."""
        out = []
        for name in self.joint_names:
            nv = self.model.joints[self._jid[name]].nv
            out += [name] if nv == 1 else [f"{name}[{a}]" for a in self._axis_labels(name, nv)]
        return out

    def _axis_labels(self, name: str, nv: int) -> list[str]:
        return [str(k) for k in range(nv)]

    # ------------------------------------------------------------------ names and indices
    def joint_id(self, name: str) -> int:
        """Pinocchio joint index of a joint name."""
        try:
            return self._jid[name]
        except KeyError:
            raise UnknownJointError(
                f"{self.name} has no joint {name!r}; its joints are {self.joint_names}"
            ) from None

    def idx_q(self, name: str) -> int:
        return int(self.model.idx_qs[self.joint_id(name)])

    def idx_v(self, name: str) -> int:
        return int(self.model.idx_vs[self.joint_id(name)])

    def set_joint(self, q: Array, name: str, value: float) -> None:
        """Set a one-DOF joint's value [rad or m] in ``q`` (in place); an unbounded revolute
        (URDF ``continuous``) joint stores it as ``(cos, sin)``."""
        jm = self.model.joints[self.joint_id(name)]
        if jm.nq == 1:
            q[jm.idx_q] = value
        elif jm.nq == 2 and jm.nv == 1:
            q[jm.idx_q : jm.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            raise DimensionError(f"{self.name}: joint {name!r} ({jm.shortname()}) has no one value")

    def joint_value(self, q: Array, name: str) -> float:
        """A one-DOF joint's value [rad or m] in ``q`` (the angle of an unbounded revolute
        joint's ``(cos, sin)``, in (-pi, pi])."""
        jm = self.model.joints[self.joint_id(name)]
        if jm.nq == 1:
            return float(q[jm.idx_q])
        if jm.nq == 2 and jm.nv == 1:
            return float(np.arctan2(q[jm.idx_q + 1], q[jm.idx_q]))
        raise DimensionError(f"{self.name}: joint {name!r} ({jm.shortname()}) has no one value")

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            frames = sorted({f.name for f in self.model.frames})
            raise UnknownJointError(f"{self.name} has no frame {name!r}; its frames are {frames}")
        return int(self.model.getFrameId(name))

    @property
    def total_mass(self) -> float:
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def neutral(self) -> Array:
        return pin.neutral(self.model)

    def random_configuration(self, rng: np.random.Generator, scale: float = 1.0) -> Array:
        """A configuration with every 1-DOF joint drawn uniformly in ``scale * [-1, 1]`` rad
        (or m), free-flyer placement drawn likewise, quaternion uniformly."""
        q = self.neutral()
        for j in range(1, self.model.njoints):
            jm = self.model.joints[j]
            iq = jm.idx_q
            if jm.nq == 1:
                q[iq] = rng.uniform(-scale, scale)
            elif jm.shortname() == "JointModelFreeFlyer":
                q[iq : iq + 3] = rng.uniform(-scale, scale, 3)
                quat = rng.normal(size=4)
                q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
            elif jm.nq > 1:
                raise DimensionError(f"random_configuration does not handle {jm.shortname()}")
        return q

    # ------------------------------------------------------------------ checks
    def check_q(self, q: Array) -> Array:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise DimensionError(f"{self.name}: q has shape {q.shape}, expected ({self.nq},)")
        return q

    def check_v(self, v: Array, what: str = "v") -> Array:
        v = np.asarray(v, dtype=float)
        if v.shape != (self.nv,):
            raise DimensionError(f"{self.name}: {what} has shape {v.shape}, expected ({self.nv},)")
        return v

    def _explain(self, exc: Exception, **vectors: Any) -> DimensionError:
        sizes = {"q": self.nq}
        parts = []
        for key, vec in vectors.items():
            want = sizes.get(key, self.nv)
            got = np.shape(vec)
            if got != (want,):
                parts.append(f"{key} has shape {got}, expected ({want},)")
        detail = "; ".join(parts) or str(exc).strip().splitlines()[-1]
        return DimensionError(f"{self.name}: {detail}")

    # ------------------------------------------------------------------ dynamics
    def rnea(self, q: Array, v: Array, a: Array) -> Array:
        """Inverse dynamics ``tau = M(q) a + C(q, v) v + g(q)`` [N m or N]."""
        try:
            return pin.rnea(self.model, self.data, _f(q), _f(v), _f(a))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q, v=v, a=a) from None

    def aba(self, q: Array, v: Array, tau: Array) -> Array:
        """Forward dynamics: joint accelerations [rad/s^2 or m/s^2] for torques ``tau``."""
        try:
            return pin.aba(self.model, self.data, _f(q), _f(v), _f(tau))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q, v=v, tau=tau) from None

    def crba(self, q: Array) -> Array:
        """Mass matrix as Pinocchio's CRBA leaves it: upper triangle only, in ``data.M``.

        Use :meth:`mass_matrix` for the full symmetric matrix.
        """
        try:
            return pin.crba(self.model, self.data, _f(q))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q) from None

    def mass_matrix(self, q: Array) -> Array:
        """Joint-space mass matrix ``M(q)``, a symmetric copy [kg m^2, kg m, kg]."""
        upper = np.triu(self.crba(q))
        return upper + np.triu(upper, 1).T

    def gravity(self, q: Array) -> Array:
        """Generalized gravity ``g(q) = dV/dq`` [N m or N]."""
        try:
            return pin.computeGeneralizedGravity(self.model, self.data, _f(q))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q) from None

    def nonlinear_effects(self, q: Array, v: Array) -> Array:
        """``C(q, v) v + g(q)``."""
        try:
            return pin.nonLinearEffects(self.model, self.data, _f(q), _f(v))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q, v=v) from None

    def kinetic_energy(self, q: Array, v: Array) -> float:
        """``T = 1/2 v^T M v`` [J]."""
        try:
            return float(pin.computeKineticEnergy(self.model, self.data, _f(q), _f(v)))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q, v=v) from None

    def potential_energy(self, q: Array) -> float:
        """``V = sum m_i g z_i`` [J], zero at the world origin's height (module docstring)."""
        try:
            return float(pin.computePotentialEnergy(self.model, self.data, _f(q)))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q) from None

    def total_energy(self, q: Array, v: Array) -> float:
        """``H = T + V`` [J]."""
        try:
            return float(pin.computeMechanicalEnergy(self.model, self.data, _f(q), _f(v)))
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q, v=v) from None

    def com(self, q: Array, v: Array | None = None) -> Array | tuple[Array, Array]:
        """Centre of mass position [m] in the world frame; with ``v`` also its velocity."""
        try:
            if v is None:
                return pin.centerOfMass(self.model, self.data, _f(q), False).copy()
            pin.centerOfMass(self.model, self.data, _f(q), _f(v), False)
            return self.data.com[0].copy(), self.data.vcom[0].copy()
        except (ValueError, TypeError, RuntimeError) as exc:
            raise self._explain(exc, q=q) from None

    def frame_placement(self, q: Array, frame: str) -> pin.SE3:
        """World placement of a frame."""
        fid = self.frame_id(frame)
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[fid].copy()

    def angular_momentum_about(self, q: Array, v: Array, point: Array) -> Array:
        """Angular momentum [kg m^2/s] about a world point, world axes."""
        q, v = self.check_q(q), self.check_v(v)
        hg = pin.computeCentroidalMomentum(self.model, self.data, q, v)
        c = self.data.com[0]
        return hg.angular + np.cross(c - np.asarray(point), hg.linear)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}: nq={self.nq} nv={self.nv}>"
