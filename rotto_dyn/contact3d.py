"""3-D compliant contact of flat soles: ROTTO standing, rocking and walking on wood or carpet.

:func:`spatial_floating` frees the robot's root link in space with six 1-DOF joints (slides
``base_x``, ``base_y``, ``base_z``, then hinges ``base_yaw``, ``base_pitch``, ``base_roll``:
the root's attitude is ``R = Rz(yaw) Ry(pitch) Rx(roll)``), so every coordinate is a plain
number and :func:`rotto_dyn.hybrid.simulate` integrates the robot like any other model (the
attitude is singular only at a pitch of 90 deg, far from any walk). The robot's locked joints
stay locked.

:class:`SoleContact` puts each sole on the ground as a grid of points in the sole frame (the
corners by default, :func:`sole_points`). A point ``i`` pressing ``d_i = -z_i > 0`` into the
ground gets

* a normal spring-damper ``F_n = max(0, k d - c z')``;
* a tangential grip, the surface's viscous one ``F_t = -c_t v_t``, capped by Coulomb
  friction ``|F_t| <= mu F_n`` with its direction kept (regularised Coulomb friction: the
  law of the planar :class:`~rotto_dyn.compliant.CompliantGround`, in the ground plane).

The surface's numbers (:class:`~rotto_dyn.compliant.Ground`: wood, carpet) describe a whole
foot, as for the planar models' point feet: each of a sole's ``n`` points gets ``1/n`` of its
stiffness, damping and grip (a sole flat on the ground sinks as a point foot would). The law
is passive: with ``c = c_t = 0`` the ground stores what it takes (the springs' energy,
:meth:`SoleContact.elastic_energy`), and otherwise it only dissipates. A viscous grip has no
memory: a sole under a lasting tangential load creeps at ``F_t / c_t`` (a standing robot
carries none). With a ``slip_speed`` ``v_s`` the grip of a point is at least
``mu F_n / v_s``: a point below its friction cap then creeps slower than ``v_s`` (the usual
regularisation of Coulomb's law). A walking robot needs it: its swing leg's reaction turns
the support sole about the vertical, and the surface's grip alone (2000 N s/m a foot) lets it
turn at 10 deg/s under 5 N m. A bristle model with sticking (a deflection state
per point) was tried and dropped: at a touchdown, where the friction cap starts at zero,
the direction of a bristle's slip is singular and the integrators' steps fell to 1e-6 s.

A :class:`SoleContact` is a mode's ``external`` forces (:class:`rotto_dyn.hybrid.Mode`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rotto_dyn.compliant import Ground, floating_model
from rotto_dyn.contact import ContactModel
from rotto_dyn.errors import RottoError
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.params import parameters

G = pin.graph
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: the base coordinates of :func:`spatial_floating`, in ``q`` order
BASE = ("base_x", "base_y", "base_z", "base_yaw", "base_pitch", "base_roll")


class ContactError(RottoError):
    """A contact that cannot be built: a bad point grid, no foot to put on the ground."""


class SpatialFloating(MultiBody):
    """A :func:`spatial_floating` model: it keeps the ``robot`` it was built from."""

    def __init__(self, model: pin.Model, robot: RobotModel) -> None:
        super().__init__(model, model.name)
        self.robot = robot
        self.plane = "spatial"

    def root_placement(self, q: Array) -> pin.SE3:
        """World placement of the robot's root link at ``q``."""
        return self.frame_placement(q, self.robot.root_link)

    def joint_index(self, names: Sequence[str]) -> list[int]:
        """``q`` (= ``v``) indices of joints by name."""
        return [self.idx_q(n) for n in names]


def spatial_floating(robot: RobotModel) -> SpatialFloating:
    """``robot`` with its root link free in space through six 1-DOF joints (:data:`BASE`):
    ``q = [x, y, z, yaw, pitch, roll, joints...]``, the root link's origin at ``(x, y, z)``."""
    x, y, z = np.eye(3)
    base = [
        ("base_x", G.JointPrismatic(x)),
        ("base_y", G.JointPrismatic(y)),
        ("base_z", G.JointPrismatic(z)),
        ("base_yaw", G.JointRevolute(z)),
        ("base_pitch", G.JointRevolute(y)),
        ("base_roll", G.JointRevolute(x)),
    ]
    model = floating_model(robot, base, "spatial")
    if list(model.names[1:7]) != list(BASE):
        raise ContactError(f"the base joints came out as {list(model.names[1:7])}")
    return SpatialFloating(model, robot)


def sole_points(nx: int = 2, ny: int = 2, model: str = "rotto") -> Array:
    """A ``nx`` by ``ny`` grid of points over the sole, in the sole frame [m], shape
    ``(nx ny, 3)``: the corners for 2 by 2. The sole is the foot box of
    ``urdf/parameters.toml`` (``foot_length`` by ``foot_width``, its centre ``foot_forward``
    ahead of the ankle; the sole frame is under the ankle)."""
    if nx < 2 or ny < 2:
        raise ContactError(f"a sole grid needs at least 2 by 2 points, got {nx} by {ny}")
    p = parameters(model)
    xs = p["foot_forward"] + np.linspace(-0.5, 0.5, nx) * p["foot_length"]
    ys = np.linspace(-0.5, 0.5, ny) * p["foot_width"]
    return np.array([[x, y, 0.0] for x in xs for y in ys])


@dataclass(frozen=True)
class FootContact:
    """The ground's action on one sole at a state (world axes)."""

    points: Array
    """world positions of the sole's points, ``(n, 3)`` [m]"""
    velocities: Array
    """their velocities, ``(n, 3)`` [m/s]"""
    forces: Array
    """force on each point, ``(n, 3)`` [N]"""
    touching: Array
    """which points press into the ground, ``(n,)`` bool"""
    slipping: Array
    """which touching points' grip is at the friction cap, ``(n,)`` bool"""

    @property
    def force(self) -> Array:
        """The resultant [N]."""
        return self.forces.sum(axis=0)

    @property
    def cop(self) -> Array | None:
        """Centre of pressure on the ground [m] (``None`` off the ground)."""
        fz = self.forces[:, 2]
        total = float(fz.sum())
        if total <= 0.0:
            return None
        return (fz @ self.points) / total


class SoleContact(ContactModel):
    """The ground under the soles of a :class:`SpatialFloating` model (module docstring):
    use as ``Mode(external=SoleContact(...))`` (:class:`rotto_dyn.contact.ContactModel`,
    its derivatives analytic)."""

    def __init__(
        self,
        body: MultiBody,
        feet: Mapping[str, str],
        ground: Ground,
        points: Array | None = None,
        slip_speed: float | None = None,
    ) -> None:
        pts = sole_points() if points is None else np.asarray(points, float)
        if slip_speed is not None and not slip_speed > 0:
            raise ContactError(f"slip speed {slip_speed} m/s must be positive")
        self.slip_speed = slip_speed
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 1:
            raise ContactError(f"sole points must have shape (n, 3), got {pts.shape}")
        if not feet:
            raise ContactError("a sole contact needs at least one foot")
        self.body, self.ground, self.points = body, ground, pts
        self.sides = list(feet)
        self.fids = [body.frame_id(feet[s]) for s in self.sides]
        n = len(pts)
        self.k, self.c, self.c_t = (
            ground.stiffness / n,
            ground.damping / n,
            ground.tangential_damping / n,
        )
        self.mu = ground.friction
        self.n_points = n
        self.data = body.model.createData()
        #: the configuration of the last :meth:`_points` and its points' heights: the
        #: spring energy at the same ``q`` (a controller's, right after the forces) reuses them
        self._last: tuple[Array, Array] | None = None
        #: the sole points' offsets from their sole frames' origins at the last
        #: :meth:`_points`, world axes ``(n f, 3)`` [m]
        self._arms = np.zeros((0, 3))

    def _points(self, q: Array, v: Array) -> tuple[Array, Array]:
        """World positions and velocities of every sole point, feet stacked ``(n f, 3)``;
        keeps the points' offsets from their sole frames (:attr:`_arms`)."""
        m, d = self.body.model, self.data
        pin.forwardKinematics(m, d, q, v)
        Ps, Vs, arms = [], [], []
        for fid in self.fids:
            oMf = pin.updateFramePlacement(m, d, fid)
            vel = pin.getFrameVelocity(m, d, fid, LWA)
            r = self.points @ oMf.rotation.T
            Ps.append(oMf.translation + r)
            Vs.append(vel.linear + r @ _skew(vel.angular).T)
            arms.append(r)
        P = np.concatenate(Ps)
        self._arms = np.concatenate(arms)
        self._last = np.array(q, float), P[:, 2].copy()
        return P, np.concatenate(Vs)

    def _law(self, P: Array, V: Array) -> tuple[Array, Array, Array]:
        """Forces on points at ``P`` moving at ``V`` (module docstring), which touch, which
        slip. Written on whole columns: off the ground the normal force is zero, so is the
        cap, and the grip scaled to it."""
        z, vz = P[:, 2], V[:, 2]
        touching = z < 0.0
        fn = np.maximum(0.0, -self.k * z - self.c * vz) * touching
        cap = self.mu * fn
        grip: float | Array = self.c_t
        if self.slip_speed is not None:
            grip = np.maximum(self.c_t, cap / self.slip_speed)
        tx, ty = -grip * V[:, 0], -grip * V[:, 1]
        size = np.hypot(tx, ty)
        slipping = (size > cap) & touching  # then size > 0: the cap is never negative
        scale = np.where(size > cap, cap / np.where(size > 0.0, size, 1.0), 1.0)
        return np.column_stack((tx * scale, ty * scale, fn)), touching, slipping

    def feet(self, q: Array, v: Array) -> dict[str, FootContact]:
        """Side -> the contact of that sole at ``(q, v)``."""
        P, V = self._points(q, v)
        F, touching, slipping = self._law(P, V)
        n = self.n_points
        return {
            side: FootContact(
                P[i : i + n], V[i : i + n], F[i : i + n], touching[i : i + n], slipping[i : i + n]
            )
            for side, i in zip(self.sides, range(0, len(P), n), strict=True)
        }

    def __call__(self, t: float, q: Array, v: Array) -> Array:
        """The ground's generalized forces [N, N m] on the model: each sole's resultant and
        moment about its frame's origin, through the sole frame's Jacobian."""
        P, V = self._points(q, v)
        if not (P[:, 2] < 0.0).any():
            return np.zeros(self.body.nv)
        F, _, _ = self._law(P, V)
        m, d, n = self.body.model, self.data, self.n_points
        pin.computeJointJacobians(m, d)  # on the kinematics _points computed
        k = len(self.fids)
        arms, forces = self._arms.reshape(k, n, 3), F.reshape(k, n, 3)
        # each sole's sum of r_i f_i^T: its moment sum r_i x f_i is the skew part
        A = arms.transpose(0, 2, 1) @ forces
        moments = np.stack(
            (A[:, 1, 2] - A[:, 2, 1], A[:, 2, 0] - A[:, 0, 2], A[:, 0, 1] - A[:, 1, 0]), axis=1
        )
        wrench = np.concatenate((forces.sum(axis=1), moments), axis=1)
        J = np.concatenate([pin.getFrameJacobian(m, d, fid, LWA) for fid in self.fids])
        return J.T @ wrench.ravel()

    def law_derivatives(self, P: Array, V: Array) -> tuple[Array, Array]:
        """The law's derivatives at points ``P`` moving at ``V``: ``d f_i / d p_i`` and
        ``d f_i / d v_i``, each ``(n, 3, 3)`` (zero off the ground and where the normal force
        is clipped to zero). Exact, where the law is smooth: sticking (viscous grip), slipping
        (the grip at its cap ``mu F_n``, along the slip), the grip ``mu F_n / v_s`` of a
        :attr:`slip_speed` following the normal force."""
        n = len(P)
        Dp, Dv = np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
        fn = -self.k * P[:, 2] - self.c * V[:, 2]
        on = np.flatnonzero((P[:, 2] < 0.0) & (fn > 0.0))
        if not on.size:
            return Dp, Dv
        fn, vt = fn[on], V[on, :2]
        # d F_n / d(p_z, v_z); the cap mu F_n follows it
        dn = np.array([-self.k, -self.c])
        grip = np.full(on.size, self.c_t)
        dgrip = np.zeros((on.size, 2))
        if self.slip_speed is not None:
            by_cap = self.mu * fn / self.slip_speed > self.c_t
            grip[by_cap] = self.mu * fn[by_cap] / self.slip_speed
            dgrip[by_cap] = self.mu / self.slip_speed * dn
        speed = np.hypot(vt[:, 0], vt[:, 1])
        slip = grip * speed > self.mu * fn
        dft_dvt = -grip[:, None, None] * np.eye(2)
        dft_dn = -vt[:, :, None] * dgrip[:, None, :]  # (m, 2, 2): d f_t / d(p_z, v_z)
        if slip.any():
            u = vt[slip] / speed[slip, None]
            cap = self.mu * fn[slip]
            dft_dvt[slip] = -(cap / speed[slip])[:, None, None] * (
                np.eye(2) - u[:, :, None] * u[:, None, :]
            )
            dft_dn[slip] = -self.mu * u[:, :, None] * dn[None, None, :]
        Dv[on, :2, :2] = dft_dvt
        Dp[on, :2, 2] = dft_dn[:, :, 0]
        Dv[on, :2, 2] = dft_dn[:, :, 1]
        Dp[on, 2, 2] = dn[0]
        Dv[on, 2, 2] = dn[1]
        return Dp, Dv

    def derivatives(self, t: float, q: Array, v: Array) -> tuple[Array, Array]:
        """``d tau / d q`` and ``d tau / d v`` of the generalized forces :meth:`__call__`
        gives, for an implicit integrator's Newton iteration (:mod:`rotto_dyn.hybrid`,
        ``jacobian="model"``): each touching point's ``J_i^T (d f / d p) J_i`` and
        ``J_i^T (d f / d v) J_i``, with ``J_i`` the point's linear Jacobian and the law
        differentiated exactly (:meth:`law_derivatives`). The terms of the soles' geometry
        changing under a force (``d J_i / d q`` times the force, and times the velocity in
        the damping) are left out: against the ground's stiffness they are small (measured
        in tests/test_contact3d.py), and the integrator's error control, not its Jacobian,
        sets the result's accuracy."""
        nv = self.body.nv
        dq, dv = np.zeros((nv, nv)), np.zeros((nv, nv))
        P, V = self._points(q, v)
        if not (P[:, 2] < 0.0).any():
            return dq, dv
        Dp, Dv = self.law_derivatives(P, V)
        m, d, n = self.body.model, self.data, self.n_points
        pin.computeJointJacobians(m, d)
        for k, fid in enumerate(self.fids):
            rows = np.arange(k * n, (k + 1) * n)
            rows = rows[P[rows, 2] < 0.0]
            if not rows.size:
                continue
            J = pin.getFrameJacobian(m, d, fid, LWA)
            for i in rows:
                Ji = J[:3] - _skew(self._arms[i]) @ J[3:]
                dq += Ji.T @ Dp[i] @ Ji
                dv += Ji.T @ Dv[i] @ Ji
        return dq, dv

    def elastic_energy(self, q: Array) -> float:
        """Energy stored in the ground springs [J]: ``1/2 k d^2`` per pressed point."""
        if self._last is not None and np.array_equal(q, self._last[0]):
            z = self._last[1]
        else:
            m, d = self.body.model, self.data
            pin.framesForwardKinematics(m, d, q)
            z = np.concatenate(
                [d.oMf[f].translation[2] + self.points @ d.oMf[f].rotation[2] for f in self.fids]
            )
        return 0.5 * self.k * float(np.sum(np.minimum(z, 0.0) ** 2))


def _skew(w: Array) -> Array:
    """``[w]x``: ``_skew(w) @ r = w x r``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
