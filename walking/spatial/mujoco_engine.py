"""ROTTO's 3-D dynamics on MuJoCo's contact model: a cross-check of rotto's own simulator.

:class:`MujocoRotto` builds a MuJoCo model of the robot of
:class:`walking.spatial.robot.Rotto3D` from the same URDF and runs any
:class:`rotto_dyn.hybrid.Controller` on it. The controller sees rotto's coordinates (the
18 numbers of :func:`rotto_dyn.contact3d.spatial_floating`) and its torques drive MuJoCo's
leg joints, so a controller written for rotto's simulator runs here unchanged. What differs
is the ground (MuJoCo's soft contact constraints on two sole boxes, not rotto's
spring-damper points of :class:`rotto_dyn.contact3d.SoleContact`) and the time stepping
(MuJoCo's fixed step, not an adaptive ODE solver).

The model (:func:`mujoco_model`):

* the robot's URDF (``urdf/rotto.urdf``) with the joints rotto locks
  (:data:`walking.spatial.robot.UPPER_BODY`, at 0) turned into fixed joints before
  compiling: a fixed joint holds its child at the joint's origin, the placement at 0;
* masses and inertias from ``<inertial>`` only, every link its own body, the URDF's visual
  geometry dropped (the compiler options of ``tests/test_urdf_simulators.py``);
* a free joint on the root link (the pelvis);
* joint limits off: rotto's dynamics has none;
* rotto's gravity (``rotto_dyn.params.gravity()`` along ``-z``, tilted on a slope:
  :class:`walking.spatial.robot.Rotto3D`); no armature, damping or joint friction;
* a ground plane ``z = 0`` and, on each sole frame, a box over the sole of
  :func:`rotto_dyn.contact3d.sole_points` (``foot_length`` by ``foot_width``, centred
  ``foot_forward`` ahead of the ankle), its bottom face the sole plane, reaching
  ``2 SOLE_HALF_THICKNESS`` up into the foot. Only sole-plane pairs can collide
  (``contype``/``conaffinity``): the soles pass through each other, as in rotto. MuJoCo
  puts a contact at each box corner below the plane, the points rotto's sole uses;
* Coulomb friction ``mu`` on an elliptic cone (:data:`CONE`), the one departure from
  MuJoCo's defaults: rotto's friction cap ``|F_t| <= mu F_n`` is a circle in the ground
  plane, which the elliptic cone is and MuJoCo's default pyramidal cone only
  approximates;
* everything else MuJoCo's defaults: ``solref = (0.02, 1)`` (a contact time constant of
  20 ms, critically damped), ``solimp = (0.9, 0.95, 0.001, 0.5, 2)``, ``impratio = 1``,
  the Newton solver. They are left alone on purpose: this engine cross-checks rotto's
  ground with a contact model that owes it nothing, so none of its numbers is tuned to
  rotto's. Measured on the standing robot: the soles sink 3.7 mm at the heel and 1.6 mm
  at the toe, where rotto's wood sinks them 3.0 and 1.3 mm.

Measured with the pyramidal cone (``cone="pyramidal"``), everything else the same: the
contact is stiffer (the soles sink 1.9 and 0.9 mm), the frontal rocking of
``tests/test_spatial_mujoco.py`` has a period of 0.885 s against 1.03 s with the elliptic
cone and 1.02-1.05 s in rotto, the robot hops (both feet off) twice in the first 0.35 s,
and it turns by 3.5 deg and creeps 77 mm backwards in 6 s (elliptic cone 0.1 deg and
16 mm, rotto 0.02 deg and 10 mm).

A run (:meth:`MujocoRotto.run`) calls the controller on the state mapped to rotto's
coordinates and advances its states ``z`` by explicit Euler between calls. A controller of
the leg loops' set points (:class:`walking.spatial.robot.LoopController`, the gains of the
robot: the frontal swing's and the walk's) hands MuJoCo its twelve set points every
:data:`CONTROL_STEP`, and MuJoCo's own position servos (3.74)-(3.75) run the loops at every
step; any other controller is called at every MuJoCo step and its torques are held over
the step (``qfrc_applied`` on the twelve leg dofs). The step, the control step and the
integrator were chosen by measurement (:data:`TIMESTEP`, :data:`CONTROL_STEP`).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import mujoco
import numpy as np

from rotto_dyn.contact3d import sole_points
from rotto_dyn.hybrid import Controller, Event, Guard, SimLog, Status
from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.spatial.frontal import FALL_HEIGHT, FALL_TILT, loop_torques
from walking.spatial.robot import FEET, SIDES, LoopController, Rotto3D

if TYPE_CHECKING:
    from walking.spatial.walk import Push, WalkRun

#: MuJoCo's URDF extension: every link a body of its own, masses and inertias from
#: ``<inertial>`` alone and unaltered, the visual geometry dropped
COMPILER = (
    '<mujoco><compiler discardvisual="true" fusestatic="false" inertiafromgeom="false"'
    ' balanceinertia="false"/></mujoco>'
)
#: the name of the free joint on the root link
ROOT_JOINT = "root"
#: half the thickness of the sole boxes [m] (only the bottom face meets the ground; 5 mm
#: keeps the top face above any sinking)
SOLE_HALF_THICKNESS = 5e-3
#: the sole boxes' torsional and rolling friction, MuJoCo's defaults (unused: the contacts
#: have three dimensions, normal and two tangential)
SPIN_ROLL = (0.005, 0.0001)
#: MuJoCo's step [s]. The leg loops enter as forces held over a step, so their damping is
#: explicit: on a foot off the ground (0.5 kg, 9.2e-4 kg m^2 about the ankle roll axis) a
#: step above ``2 J / K_D = 9.2e-5 s`` is unstable. Measured on the frontal rocking from
#: standing, logging every step: at 9e-5, 1e-4 and 1.2e-4 s the lifted foot's loops fall
#: into a two-step cycle (torques jumping between +100 and -100 N m at every step), with
#: Euler and RK4 alike (RK4 evaluates MuJoCo's forces four times a step, but the loops'
#: torque stays the one of the step's start); at 8e-5 s stable, at 6e-5 and 5e-5 s clean
#: (the torques' second differences below 0.01 N m in 99 % of the steps). Six seconds of
#: rocking at 2.5e-5, 5e-5 and 8e-5 s agreed to 2 ms in the period, 0.01 deg in the
#: amplitude and 5 mJ in the cycles' mean energy. 5e-5 s keeps a factor 1.8 from the
#: limit.
TIMESTEP = 5e-5
#: how often a controller of the leg loops' set points is called [s]: MuJoCo runs the
#: loops themselves at every step (:func:`mujoco_model`'s position servos) on set points held
#: between calls. Measured on 6 s of frontal rocking at 1.5 J (the reaching law): called
#: every 0.25 and 0.5 ms, the last 2 s's amplitude and mean energy are those of a call at
#: every step (5e-5 s) within 0.003 deg and 3 mJ, at a quarter of the wall time; every 1 ms
#: the robot hops (both soles off the ground) 45 ms after the start
CONTROL_STEP = 5e-4
#: MuJoCo's integrator: Euler (MuJoCo's semi-implicit default). Implicitfast gave the same
#: states (to 3e-8 rad over 2 s of rocking: it treats implicitly only velocity-dependent
#: forces MuJoCo knows of, and there are none here); RK4 the same figures at 1.4 times the
#: wall time, with the same step limit (:data:`TIMESTEP`). Wall time at 5e-5 s on one
#: core: about 1.0-1.2 s per simulated second standing, 2-3 s rocking (the controller's Python,
#: mostly its energy, costs more than MuJoCo's 27 us a step).
INTEGRATOR = "euler"
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
#: the friction cone (module docstring)
CONE = "elliptic"
CONES = {
    "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
    "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
}
#: the time MuJoCo's contacts get to settle under the standing robot [s]. Measured: from
#: :meth:`MujocoRotto.standing_start` the pelvis drops 3.7 mm within 0.1 s, then the robot
#: rocks fore and aft on its soles (the pelvis 0.3 mm from its final place at 2 s, 0.1 mm
#: at 3 s, 2e-3 mm at 5 s)
SETTLE = 3.0


class MujocoEngineError(ControllerError):
    """A MuJoCo run that cannot be set up: a bad step, friction, cone, integrator, duration
    or log interval, states of the wrong size, a controller that pushes on the base."""


def mujoco_model(
    robot: Rotto3D,
    timestep: float = TIMESTEP,
    friction: float | None = None,
    integrator: str = INTEGRATOR,
    cone: str = CONE,
) -> mujoco.MjModel:
    """MuJoCo's model of ``robot`` (module docstring), compiled.

    Raises:
        MujocoEngineError: a step or friction that is not finite and positive, an unknown
            integrator or cone, a locked joint not held at 0 or missing from the URDF.
    """
    if not (isinstance(timestep, int | float) and math.isfinite(timestep) and timestep > 0):
        raise MujocoEngineError(f"MuJoCo time step {timestep!r} s must be finite and positive")
    mu = robot.ground.friction if friction is None else friction
    if not (isinstance(mu, int | float) and math.isfinite(mu) and mu > 0):
        raise MujocoEngineError(f"contact friction {mu!r} must be finite and positive")
    if integrator not in INTEGRATORS:
        raise MujocoEngineError(
            f"unknown MuJoCo integrator {integrator!r}; choose one of {list(INTEGRATORS)}"
        )
    if cone not in CONES:
        raise MujocoEngineError(f"unknown friction cone {cone!r}; choose one of {list(CONES)}")
    text = robot.robot.urdf_text
    for name, value in robot.robot.locked.items():
        if value != 0.0:
            raise MujocoEngineError(f"{name} is locked at {value}, a fixed joint holds it at 0")
        text, n = re.subn(
            rf'(<joint\s+name="{re.escape(name)}"\s+type=")(revolute|continuous|prismatic)(")',
            r"\1fixed\3",
            text,
        )
        if n != 1:
            raise MujocoEngineError(f"the URDF has no movable joint {name!r} to fix")
    text = re.sub(r"(<robot[^>]*>)", lambda m: m.group(1) + COMPILER, text, count=1)
    spec = mujoco.MjSpec.from_string(text)
    spec.option.timestep = float(timestep)
    spec.option.integrator = INTEGRATORS[integrator]
    spec.option.cone = CONES[cone]
    spec.option.gravity = [float(x) for x in robot.body.model.gravity.linear]  # a slope's tilt
    for joint in spec.joints:
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    spec.body(robot.robot.root_link).add_freejoint(name=ROOT_JOINT)
    spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 1.0],
        friction=[mu, *SPIN_ROLL],
        contype=0,
        conaffinity=1,
    )
    g = robot.gains
    for name in robot.leg_names:  # the leg loops (3.74)-(3.75) as position servos
        spec.add_actuator(
            name=f"{name}_loop",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            gainprm=[g.K_p] + [0.0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            biasprm=[0.0, -g.K_p, -g.K_D] + [0.0] * 7,
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcerange=[-g.M_max, g.M_max],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE,
        )
    corners = sole_points()
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    half, centre = 0.5 * (hi - lo), 0.5 * (hi + lo)
    for side in SIDES:
        spec.body(FEET[side]).add_geom(
            name=f"{side}_sole_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half[0], half[1], SOLE_HALF_THICKNESS],
            pos=[centre[0], centre[1], SOLE_HALF_THICKNESS],
            friction=[mu, *SPIN_ROLL],
            contype=1,
            conaffinity=0,
        )
    return spec.compile()


def _quat_zyx(yaw: float, pitch: float, roll: float) -> tuple[float, float, float, float]:
    """The unit quaternion ``(w, x, y, z)`` of ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    return (
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    )


def _body_rates(
    pitch: float, roll: float, rates: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The root's angular velocity in its own axes from the Euler rates
    ``(yaw', pitch', roll')``: ``w = Rx^T Ry^T e_z yaw' + Rx^T e_y pitch' + e_x roll'``."""
    dyaw, dpitch, droll = rates
    sp, cp = math.sin(pitch), math.cos(pitch)
    sr, cr = math.sin(roll), math.cos(roll)
    return (droll - sp * dyaw, cr * dpitch + sr * cp * dyaw, -sr * dpitch + cr * cp * dyaw)


def _euler_rates(
    pitch: float, roll: float, w: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The inverse of :func:`_body_rates`: ``(yaw', pitch', roll')`` from the root's
    angular velocity ``w`` in its own axes (singular at a pitch of 90 deg)."""
    p, q, r = w
    sr, cr = math.sin(roll), math.cos(roll)
    dyaw = (q * sr + r * cr) / math.cos(pitch)
    return dyaw, q * cr - r * sr, p + math.sin(pitch) * dyaw


@dataclass
class _Log:
    t: list[float] = field(default_factory=list)
    q: list[Array] = field(default_factory=list)
    v: list[Array] = field(default_factory=list)
    tau: list[Array] = field(default_factory=list)
    z: list[Array] = field(default_factory=list)
    energy: list[float] = field(default_factory=list)
    normal: list[Array] = field(default_factory=list)


class MujocoRotto:
    """``robot`` in MuJoCo (module docstring): the state mapping, energies, contact forces
    and runs.

    Args:
        robot: the rotto model whose coordinates, energy and controllers are used.
        timestep: MuJoCo's step [s] (:data:`TIMESTEP`).
        friction: the contacts' Coulomb coefficient (default the robot's ground's).
        integrator: one of :data:`INTEGRATORS` (:data:`INTEGRATOR`).
        cone: the friction cone, one of :data:`CONES` (:data:`CONE`).
        control_step: how often a controller of the leg loops' set points is called [s]
            (:data:`CONTROL_STEP`, rounded to whole MuJoCo steps; :meth:`run`).
    """

    def __init__(
        self,
        robot: Rotto3D,
        timestep: float = TIMESTEP,
        friction: float | None = None,
        integrator: str = INTEGRATOR,
        cone: str = CONE,
        control_step: float = CONTROL_STEP,
    ) -> None:
        self.robot = robot
        self.model = mujoco_model(robot, timestep, friction, integrator, cone)
        if not (
            isinstance(control_step, int | float)
            and math.isfinite(control_step)
            and control_step > 0
        ):
            raise MujocoEngineError(f"control step {control_step!r} s must be finite and positive")
        #: MuJoCo steps per call of a :class:`walking.spatial.robot.LoopController`
        self.substeps = max(1, round(control_step / self.timestep))
        self.data = mujoco.MjData(self.model)
        m, n = self.model, robot.body.nq
        if robot.body.nv != n or m.nv != n:
            raise MujocoEngineError(
                f"rotto has nq = {n}, nv = {robot.body.nv}, MuJoCo nv = {m.nv}: they must agree"
            )
        self._legs = np.asarray(robot.legs, dtype=int)
        if sorted(self._legs.tolist()) != list(range(6, n)):
            raise MujocoEngineError("rotto's leg joints are not q[6:]: the base is not q[0:6]")
        root = m.joint(ROOT_JOINT)
        self._root_q, self._root_v = int(root.qposadr[0]), int(root.dofadr[0])
        self._leg_q = np.array([int(m.joint(j).qposadr[0]) for j in robot.leg_names])
        self._leg_v = np.array([int(m.joint(j).dofadr[0]) for j in robot.leg_names])
        self._soles = [int(m.geom(f"{side}_sole_box").id) for side in SIDES]
        #: MuJoCo's total mass [kg]
        self.mass = float(m.body_mass.sum())
        self._standing: dict[tuple[float, ...], tuple[Array, Array]] = {}

    @property
    def timestep(self) -> float:
        """MuJoCo's step [s]."""
        return float(self.model.opt.timestep)

    # ------------------------------------------------------------ state mapping
    def from_rotto(self, q: Array, v: Array, data: mujoco.MjData | None = None) -> None:
        """Set ``qpos`` and ``qvel`` of ``data`` (default the engine's) to rotto's
        ``(q, v)``: the root's position, its quaternion from the ZYX Euler angles, its
        linear velocity ``(x', y', z')`` in world axes and its angular velocity in its own
        axes from the Euler rates (MuJoCo's free joint: checked against
        ``mj_integratePos`` in the tests), the leg joints by name."""
        d = self.data if data is None else data
        q, v = self._check(q, "q"), self._check(v, "v")
        a, b = self._root_q, self._root_v
        d.qpos[a : a + 3] = q[0:3]
        d.qpos[a + 3 : a + 7] = _quat_zyx(q[3], q[4], q[5])
        d.qvel[b : b + 3] = v[0:3]
        d.qvel[b + 3 : b + 6] = _body_rates(q[4], q[5], (v[3], v[4], v[5]))
        d.qpos[self._leg_q] = q[self._legs]
        d.qvel[self._leg_v] = v[self._legs]

    def to_rotto(
        self, data: mujoco.MjData | None = None, yaw_near: float | None = None
    ) -> tuple[Array, Array]:
        """Rotto's ``(q, v)`` of the state of ``data`` (default the engine's), the inverse
        of :meth:`from_rotto`: the ZYX Euler angles of the root's quaternion (normalised
        first; the pitch in [-90, 90] deg), the yaw in (-180, 180] deg or, given
        ``yaw_near`` [rad], on the branch nearest it (a run keeps its yaw continuous so)."""
        d = self.data if data is None else data
        a, b = self._root_q, self._root_v
        x, y, z, qw, qx, qy, qz = d.qpos[a : a + 7].tolist()
        s = qw * qw + qx * qx + qy * qy + qz * qz
        s = 2.0 / s if s > 0 else 0.0
        yaw = math.atan2(s * (qw * qz + qx * qy), 1.0 - s * (qy * qy + qz * qz))
        pitch = math.asin(max(-1.0, min(1.0, s * (qw * qy - qx * qz))))
        roll = math.atan2(s * (qw * qx + qy * qz), 1.0 - s * (qx * qx + qy * qy))
        if yaw_near is not None:
            yaw += 2 * math.pi * round((yaw_near - yaw) / (2 * math.pi))
        dx, dy, dz, wx, wy, wz = d.qvel[b : b + 6].tolist()
        n = self.robot.body.nq
        q, v = np.empty(n), np.empty(n)
        q[0:6] = x, y, z, yaw, pitch, roll
        v[0:6] = (dx, dy, dz, *_euler_rates(pitch, roll, (wx, wy, wz)))
        q[self._legs] = d.qpos[self._leg_q]
        v[self._legs] = d.qvel[self._leg_v]
        return q, v

    def _check(self, x: Any, what: str) -> Array:
        arr = np.asarray(x, dtype=float)
        n = self.robot.body.nq
        if arr.shape != (n,):
            raise MujocoEngineError(f"{what} must have shape ({n},), got {arr.shape}")
        return arr

    # ------------------------------------------------------------ energies and forces
    def energies(self, q: Array, v: Array) -> tuple[float, float]:
        """MuJoCo's (kinetic, potential) energy [J] at rotto's state ``(q, v)``, computed on
        a scratch ``MjData`` (gravity's potential is zero at ``z = 0``, as rotto's)."""
        m = self.model
        d = mujoco.MjData(m)
        self.from_rotto(q, v, d)
        flags = m.opt.enableflags
        m.opt.enableflags = flags | mujoco.mjtEnableBit.mjENBL_ENERGY
        try:
            mujoco.mj_forward(m, d)
        finally:
            m.opt.enableflags = flags
        return float(d.energy[1]), float(d.energy[0])

    def sole_forces(self, data: mujoco.MjData | None = None) -> Array:
        """The ground's vertical force on each sole [N], ``[left, right]``: the world ``z``
        components of ``mj_contactForce`` over the contacts of ``data`` (default the
        engine's) on each sole box. After ``mj_step`` these are the contacts and forces of
        the step's start."""
        m = self.model
        d = self.data if data is None else data
        out = np.zeros(2)
        f = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            for k, g in enumerate(self._soles):
                if g == c.geom1 or g == c.geom2:
                    mujoco.mj_contactForce(m, d, i, f)
                    # f is geom1's force on geom2 in the contact frame, whose rows are its
                    # axes in world coordinates (the first one the normal, from 1 to 2)
                    fz = float(c.frame[2] * f[0] + c.frame[5] * f[1] + c.frame[8] * f[2])
                    out[k] += fz if c.geom2 == g else -fz
        return out

    # ------------------------------------------------------------ standing
    def standing_start(self, ref: Array | None = None) -> Array:
        """Rotto's standing equilibrium (:meth:`Rotto3D.equilibrium` at the leg set points
        ``ref``, default straight legs) lifted so that its lowest sole corner touches
        ``z = 0``: rotto's ground and MuJoCo's contacts sink differently, and a start sunk
        deeper than MuJoCo's contacts take throws the robot up."""
        q = self.robot.equilibrium(ref)
        d = mujoco.MjData(self.model)
        self.from_rotto(q, np.zeros_like(q), d)
        mujoco.mj_kinematics(self.model, d)
        q[2] -= min(self._lowest_corner(d, g) for g in self._soles)
        return q

    def standing(self, ref: Array | None = None) -> tuple[Array, Array]:
        """MuJoCo's standing state at the leg set points ``ref`` (default straight legs),
        rotto's ``(q, v)``: from :meth:`standing_start`, :data:`SETTLE` seconds of the loops
        at ``ref`` (:meth:`Rotto3D.loops`, the loops :meth:`Rotto3D.equilibrium` stands
        with). Computed once per engine and posture."""
        ref = self.robot.posture() if ref is None else np.asarray(ref, float)
        key = tuple(np.round(ref, 12))
        if key not in self._standing:
            loops = self.robot.loops(lambda t, q, v: ref)
            q0 = self.standing_start(ref)
            log = self.run(loops, SETTLE, q0=q0, dt_log=SETTLE, fall=False)
            if log.status != "completed":
                raise MujocoEngineError(f"the robot did not settle standing: {log.message}")
            self._standing[key] = (log.q[-1].copy(), log.v[-1].copy())
        q, v = self._standing[key]
        return q.copy(), v.copy()

    def _lowest_corner(self, d: mujoco.MjData, geom: int) -> float:
        """Height [m] of the lowest bottom corner of a sole box (kinematics of ``d``)."""
        size = self.model.geom_size[geom]
        R = d.geom_xmat[geom].reshape(3, 3)
        signs = np.array([[sx, sy, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
        return float(np.min(d.geom_xpos[geom][2] + (signs * size) @ R[2]))

    # ------------------------------------------------------------ runs
    def run(
        self,
        controller: Controller,
        duration: float,
        q0: Array | None = None,
        v0: Array | None = None,
        z0: Array | None = None,
        dt_log: float = 5e-3,
        fall: bool = True,
        *,
        guards: Sequence[Guard] = (),
    ) -> SimLog:
        """``controller`` driving the robot in MuJoCo for ``duration`` [s].

        Starts at ``(q0, v0)`` in rotto's coordinates: by default MuJoCo's standing state
        (:meth:`standing`: rotto's equilibrium let settle on MuJoCo's contacts); ``v0``
        defaults to rest when ``q0`` is given. The controller's states start at ``z0``,
        else ``controller.start()`` if it has one, else zeros. Each call maps MuJoCo's
        state to rotto's, sets a :class:`walking.spatial.robot.LoopController`'s set points
        on MuJoCo's servos for the next :attr:`substeps` steps, or any other controller's
        twelve leg torques (the base entries must be exactly zero) for the next step, and
        advances ``z`` by explicit Euler with ``controller.dz`` over those steps.

        Logs every ``dt_log`` [s] (rounded to a whole number of calls) and the final
        state: ``t``, ``q``, ``v``, ``tau``, ``z``, ``energy`` (:meth:`Rotto3D.energy`,
        rotto's ``H`` at MuJoCo's state) and in ``extras["normal"]`` the vertical ground
        force on each sole ``(N, 2)`` [N], left then right (:meth:`sole_forces`, MuJoCo's
        own). ``extras`` also holds ``mj_steps``, ``timestep``, ``integrator`` and
        ``cone``; ``rhs_evals`` is the number of steps. Ends ``terminated`` on a fall
        (with ``fall``: the pelvis below :data:`walking.spatial.frontal.FALL_HEIGHT` or its
        pitch or roll beyond :data:`walking.spatial.frontal.FALL_TILT`), ``diverged`` on a
        non-finite state or MuJoCo's bad-acceleration warning (MuJoCo then resets its
        state), else ``completed``.

        ``guards`` are rotto's :class:`rotto_dyn.hybrid.Guard` that a controller needs (the
        latches of :class:`walking.spatial.walk.WalkController`): each is checked after
        every step, a crossing in its direction found at the step (no root finding), then
        its reset's ``z`` replaces the controller's states and its ``q``, ``v`` MuJoCo's
        state where they differ (its mode is ignored: MuJoCo has one model); a guard
        without a reset ends the run ``terminated``. Each crossing goes into ``events``.

        Raises:
            MujocoEngineError: a duration or log interval that is not finite and positive,
                states of the wrong size, torques of the wrong size or on the base.
        """
        if not (math.isfinite(duration) and duration > 0):
            raise MujocoEngineError(f"duration {duration} s must be finite and positive")
        if not (math.isfinite(dt_log) and dt_log > 0):
            raise MujocoEngineError(f"log interval {dt_log} s must be finite and positive")
        robot, m, d, h = self.robot, self.model, self.data, self.timestep
        servo = self._servo(controller)
        sub = self.substeps if servo else 1  # MuJoCo steps per controller call
        if servo:
            m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        else:
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        every = max(1, round(dt_log / (sub * h)))
        n_ticks = max(1, round(duration / (sub * h)))
        if q0 is None:
            q, v = self.standing()
        else:
            q, v = self._check(q0, "q0").copy(), np.zeros(robot.body.nv)
        if v0 is not None:
            v = self._check(v0, "v0").copy()
        z = _initial_states(controller, z0)
        mujoco.mj_resetData(m, d)
        self.from_rotto(q, v, d)
        mujoco.mj_forward(m, d)
        bad = mujoco.mjtWarning.mjWARN_BADQACC
        warned = int(d.warning[bad].number)
        log = _Log()
        events: list[Event] = []
        last = [float(g.fn(0.0, q, v, z)) for g in guards]
        status: Status = "completed"
        message = f"ran {duration} s"
        steps = 0
        start = time.perf_counter()
        for k in range(n_ticks):
            t = k * sub * h
            tau = self._drive(controller, servo, t, q, v, z, log=k % every == 0)
            dz = np.asarray(controller.dz(t, q, v, z), dtype=float)
            mujoco.mj_step(m, d)
            if k % every == 0:  # the sample at the step's start, with that step's forces
                log.t.append(t)
                log.q.append(q)
                log.v.append(v)
                log.tau.append(tau)
                log.z.append(z)
                log.energy.append(robot.energy(q, v))
                log.normal.append(self.sole_forces(d))
            for _ in range(sub - 1):
                mujoco.mj_step(m, d)
            steps += sub
            z = z + sub * h * dz
            t_next = (k + 1) * sub * h
            if int(d.warning[bad].number) > warned:
                status, message = "diverged", f"MuJoCo's accelerations blew up at t = {t:.5f} s"
                break
            q, v = self.to_rotto(d, yaw_near=float(q[3]))
            if not (np.isfinite(q).all() and np.isfinite(v).all() and np.isfinite(z).all()):
                status, message = "diverged", f"non-finite state at t = {t_next:.5f} s"
                break
            if fall and (q[2] < FALL_HEIGHT or max(abs(q[4]), abs(q[5])) > FALL_TILT):
                status, message = "terminated", f"fell at t = {t_next:.4f} s"
                break
            if guards:
                q, v, z, ended = self._guards(guards, last, t_next, q, v, z, events)
                if ended is not None:
                    status, message = "terminated", f"guard {ended} at t = {t_next:.5f} s"
                    break
        wall = time.perf_counter() - start
        if status != "diverged":
            self._log_final(log, controller, steps * h, q, v, z)
        n, nv = len(log.t), robot.body.nv
        return SimLog(
            t=np.array(log.t),
            q=np.array(log.q).reshape(n, nv),
            v=np.array(log.v).reshape(n, nv),
            tau=np.array(log.tau).reshape(n, nv),
            z=np.array(log.z).reshape(n, len(z)),
            energy=np.array(log.energy),
            mode=["mujoco"] * n,
            events=events,
            status=status,
            message=message,
            wall_s=wall,
            rhs_evals=steps,
            extras={
                "normal": np.array(log.normal).reshape(n, 2),
                "mj_steps": steps,
                "timestep": h,
                "integrator": _name(INTEGRATORS, m.opt.integrator),
                "cone": _name(CONES, m.opt.cone),
            },
            bodies={"mujoco": self.robot.body},
        )

    def _servo(self, controller: Controller) -> bool:
        """Whether MuJoCo runs ``controller``'s loops itself: a
        :class:`walking.spatial.robot.LoopController` with the gains the model's servos
        were built with."""
        gains = getattr(controller, "gains", None)
        return callable(getattr(controller, "leg_setpoints", None)) and gains == self.robot.gains

    def _drive(
        self,
        controller: Controller,
        servo: bool,
        t: float,
        q: Array,
        v: Array,
        z: Array,
        log: bool,
    ) -> Array:
        """Set MuJoCo's inputs for the coming steps: the servos' set points, or the
        controller's torques held on the leg dofs. Returns the torques at ``(t, q, v, z)``
        (with servos, the loops' on the set points, computed only for a ``log`` sample:
        zeros otherwise)."""
        nv = self.robot.body.nv
        if servo:
            loops = cast("LoopController", controller)
            ref = np.asarray(loops.leg_setpoints(t, q, v, z), dtype=float)
            if ref.shape != (len(self._legs),):
                raise MujocoEngineError(
                    f"the controller's set points have shape {ref.shape}, not ({len(self._legs)},)"
                )
            self.data.ctrl[:] = ref
            # the servos' torques at the call: the loops on these set points (not the
            # controller's torque, which would compute its set points again)
            return loop_torques(self.robot, ref, q, v) if log else np.zeros(nv)
        tau = np.asarray(controller.torque(t, q, v, z), dtype=float)
        if tau.shape != (nv,):
            raise MujocoEngineError(f"the controller's torque has shape {tau.shape}, not ({nv},)")
        if np.any(tau[:6] != 0.0):
            raise MujocoEngineError(
                f"the controller puts {tau[:6].tolist()} on the base coordinates; "
                "ROTTO's base is not actuated"
            )
        self.data.qfrc_applied[self._leg_v] = tau[self._legs]
        return tau

    def _guards(
        self,
        guards: Sequence[Guard],
        last: list[float],
        t: float,
        q: Array,
        v: Array,
        z: Array,
        events: list[Event],
    ) -> tuple[Array, Array, Array, str | None]:
        """Check ``guards`` at the state after a step (``last``: their values before it,
        updated in place); apply the resets of those crossed. Returns the state and the
        name of a terminal guard crossed, if any."""
        for i, g in enumerate(guards):
            value = float(g.fn(t, q, v, z))
            before, last[i] = last[i], value
            down, up = before > 0.0 >= value, before < 0.0 <= value
            crossed = down if g.direction < 0 else up if g.direction > 0 else down or up
            if not crossed:
                continue
            energy = self.robot.energy(q, v)
            if g.reset is None:
                events.append(Event(t, g.name, "mujoco", None, energy, energy))
                return q, v, z, g.name
            r = g.reset(t, q, v, z)
            if r.z is not None:
                z = np.array(r.z, dtype=float).reshape(z.shape)
            q_new, v_new = self._check(r.q, "reset q"), self._check(r.v, "reset v")
            if not (np.array_equal(q_new, q) and np.array_equal(v_new, v)):
                q, v = q_new.copy(), v_new.copy()
                self.from_rotto(q, v, self.data)
            events.append(Event(t, g.name, "mujoco", "mujoco", energy, self.robot.energy(q, v)))
            last[i] = float(g.fn(t, q, v, z))
        return q, v, z, None

    def _log_final(
        self, log: _Log, controller: Controller, t: float, q: Array, v: Array, z: Array
    ) -> None:
        """Append the state a run ended in, with its torque and the contact forces of a
        forward pass there (the engine's data stays as the run left it)."""
        tau = np.asarray(controller.torque(t, q, v, z), dtype=float)
        scratch = mujoco.MjData(self.model)
        scratch.qpos[:], scratch.qvel[:] = self.data.qpos, self.data.qvel
        scratch.ctrl[:] = self.data.ctrl
        scratch.qfrc_applied[:] = self.data.qfrc_applied
        mujoco.mj_forward(self.model, scratch)
        log.t.append(t)
        log.q.append(q)
        log.v.append(v)
        log.tau.append(tau.reshape(self.robot.body.nv))
        log.z.append(z)
        log.energy.append(self.robot.energy(q, v))
        log.normal.append(self.sole_forces(scratch))


def _name(table: dict[str, Any], value: Any) -> str:
    for name, item in table.items():
        if int(item) == int(value):
            return name
    return str(value)


def _initial_states(controller: Controller, z0: Array | None) -> Array:
    """``z0``, else ``controller.start()`` if the controller has one, else zeros; of the
    controller's ``n_states``."""
    n = int(controller.n_states)
    start = getattr(controller, "start", None)
    if z0 is not None:
        z = np.array(z0, dtype=float)
    elif callable(start):
        z = np.array(start(), dtype=float)
    else:
        z = np.zeros(n)
    if z.shape != (n,):
        raise MujocoEngineError(f"controller states must have shape ({n},), got {z.shape}")
    return z


def walk(
    engine: MujocoRotto,
    Hs: float | Callable[[float], float],
    duration: float,
    pushes: Sequence[Push] = (),
    **options: Any,
) -> WalkRun:
    """The 3-D walk of :func:`walking.spatial.walk.walk` on MuJoCo: the same controller
    (``options`` as there), latches and pushes (the velocity change computed on rotto's
    model, set into MuJoCo's state), MuJoCo's ground; measured with
    :func:`walking.spatial.walk.measure` on MuJoCo's own vertical reactions."""
    from walking.spatial.walk import check_pushes, controller, measure, push_guard

    if not duration > 0:
        raise MujocoEngineError(f"duration {duration} s must be positive")
    check_pushes(pushes, duration, engine.robot.mass)
    ctrl = controller(engine.robot, Hs, **options)
    q0, v0 = engine.standing(ctrl.shape.posture(engine.robot))
    kicks = tuple(push_guard(engine.robot, p, k) for k, p in enumerate(pushes))
    log = engine.run(ctrl, duration, q0=q0, v0=v0, guards=(*ctrl.guards(), *kicks))
    return measure(engine.robot, log, ctrl, pushes)
