"""ROTTO's 3-D dynamics on MuJoCo's contact model: a cross-check of rotto's own simulator.

:class:`MujocoRotto` builds a MuJoCo model of the robot of
:class:`walking.walkers.spatial.robot.Rotto3D` from the same URDF and runs any
:class:`rotto_dyn.hybrid.Controller` on it. The controller sees rotto's coordinates (the
18 numbers of :func:`rotto_dyn.contact3d.spatial_floating`) and its torques drive MuJoCo's
leg joints, so a controller written for rotto's simulator runs here unchanged. What differs
is the ground (MuJoCo's soft contact constraints on two sole boxes, not rotto's
spring-damper points of :class:`rotto_dyn.contact3d.SoleContact`) and the time stepping
(MuJoCo's fixed step, not an adaptive ODE solver).

The model is :func:`walking.walkers.spatial.mujoco_model.mujoco_model`'s.

A run (:meth:`MujocoRotto.run`) calls the controller on the state mapped to rotto's
coordinates and advances its states ``z`` by explicit Euler between calls. A controller of
the leg loops' set points (:class:`walking.walkers.spatial.robot.LoopController`, the gains of the
robot: the frontal swing's and the walk's) hands MuJoCo its twelve set points every
:data:`CONTROL_STEP`, and MuJoCo's own position servos (3.74)-(3.75) run the loops at every
step; any other controller is called at every MuJoCo step and its torques are held over
the step (``qfrc_applied`` on the twelve leg dofs). The step, the control step and the
integrator were chosen by measurement (:data:`TIMESTEP`, :data:`CONTROL_STEP`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import mujoco
import numpy as np

from rotto_dyn.hybrid import Controller, Event, Guard, Reset, SimLog, Status
from rotto_dyn.multibody import Array
from walking.walkers.spatial.frontal import FALL_HEIGHT, FALL_TILT, loop_torques
from walking.walkers.spatial.mujoco_model import (
    CONE,
    CONES,
    INTEGRATOR,
    INTEGRATORS,
    ROOT_JOINT,
    TIMESTEP,
    MujocoEngineError,
    body_rates,
    euler_rates,
    mujoco_model,
    quat_zyx,
)
from walking.walkers.spatial.robot import SIDES, LoopController, Rotto3D

if TYPE_CHECKING:
    from walking.walkers.spatial.measures import WalkRun
    from walking.walkers.walker import Push

#: how often a controller of the leg loops' set points is called [s]: MuJoCo runs the
#: loops themselves at every step (:func:`mujoco_model`'s position servos) on set points held
#: between calls (every 1 ms the robot hops: BENCHMARKS.md, "The walks' constants: the measurements
#: behind them")
CONTROL_STEP = 5e-4
#: the time MuJoCo's contacts get to settle under the standing robot [s] (BENCHMARKS.md, "The
#: walks' constants: the measurements behind them")
SETTLE = 3.0


@dataclass
class _Log:
    t: list[float] = field(default_factory=list)
    q: list[Array] = field(default_factory=list)
    v: list[Array] = field(default_factory=list)
    tau: list[Array] = field(default_factory=list)
    z: list[Array] = field(default_factory=list)
    energy: list[float] = field(default_factory=list)
    normal: list[Array] = field(default_factory=list)

    def add(
        self, t: float, q: Array, v: Array, tau: Array, z: Array, energy: float, normal: Array
    ) -> None:
        self.t.append(t)
        self.q.append(q)
        self.v.append(v)
        self.tau.append(tau)
        self.z.append(z)
        self.energy.append(energy)
        self.normal.append(normal)


def _stopped(q: Array, v: Array, z: Array, t: float, fall: bool) -> tuple[Status, str] | None:
    """Why a run ends at the state after a step at ``t`` [s] (None: it goes on): a
    non-finite state, or with ``fall`` the robot fallen (module docstring of
    :meth:`MujocoRotto.run`)."""
    if not (np.isfinite(q).all() and np.isfinite(v).all() and np.isfinite(z).all()):
        return "diverged", f"non-finite state at t = {t:.5f} s"
    if fall and (q[2] < FALL_HEIGHT or max(abs(q[4]), abs(q[5])) > FALL_TILT):
        return "terminated", f"fell at t = {t:.4f} s"
    return None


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
        #: MuJoCo steps per call of a :class:`walking.walkers.spatial.robot.LoopController`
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
        d.qpos[a + 3 : a + 7] = quat_zyx(q[3], q[4], q[5])
        d.qvel[b : b + 3] = v[0:3]
        d.qvel[b + 3 : b + 6] = body_rates(q[4], q[5], (v[3], v[4], v[5]))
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
        v[0:6] = (dx, dy, dz, *euler_rates(pitch, roll, (wx, wy, wz)))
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
        state to rotto's, sets a :class:`walking.walkers.spatial.robot.LoopController`'s set points
        on MuJoCo's servos for the next :attr:`substeps` steps, or any other controller's
        twelve leg torques (the base entries must be exactly zero) for the next step, and
        advances ``z`` by explicit Euler with ``controller.dz`` over those steps.

        Logs every ``dt_log`` [s] (rounded to a whole number of calls) and the final
        state: ``t``, ``q``, ``v``, ``tau``, ``z``, ``energy`` (:meth:`Rotto3D.energy`,
        rotto's ``H`` at MuJoCo's state) and in ``extras["normal"]`` the vertical ground
        force on each sole ``(N, 2)`` [N], left then right (:meth:`sole_forces`, MuJoCo's
        own). ``extras`` also holds ``mj_steps``, ``timestep``, ``integrator`` and
        ``cone``; ``rhs_evals`` is the number of steps. Ends ``terminated`` on a fall
        (with ``fall``: the pelvis below :data:`walking.walkers.spatial.frontal.FALL_HEIGHT` or its
        pitch or roll beyond :data:`walking.walkers.spatial.frontal.FALL_TILT`), ``diverged`` on a
        non-finite state or MuJoCo's bad-acceleration warning (MuJoCo then resets its
        state), else ``completed``.

        ``guards`` are rotto's :class:`rotto_dyn.hybrid.Guard` that a controller needs (the
        latches of :class:`walking.walkers.spatial.controller.WalkController`): each is checked
        after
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
        h = self.timestep
        servo = self._servo(controller)
        sub = self.substeps if servo else 1  # MuJoCo steps per controller call
        every = max(1, round(dt_log / (sub * h)))
        q, v, z = self._begin(controller, servo, q0, v0, z0)
        d = self.data
        bad = mujoco.mjtWarning.mjWARN_BADQACC
        warned = int(d.warning[bad].number)
        log, events = _Log(), list[Event]()
        last = [float(g.fn(0.0, q, v, z)) for g in guards]
        status: Status = "completed"
        message = f"ran {duration} s"
        steps = 0
        start = time.perf_counter()
        for k in range(max(1, round(duration / (sub * h)))):
            t = k * sub * h
            z = self._call(controller, servo, sub, t, q, v, z, log if k % every == 0 else None)
            steps += sub
            t_next = (k + 1) * sub * h
            if int(d.warning[bad].number) > warned:
                status, message = "diverged", f"MuJoCo's accelerations blew up at t = {t:.5f} s"
                break
            q, v = self.to_rotto(d, yaw_near=float(q[3]))
            stop = _stopped(q, v, z, t_next, fall)
            if stop is None and guards:
                q, v, z, ended = self._guards(guards, last, t_next, q, v, z, events)
                if ended is not None:
                    stop = "terminated", f"guard {ended} at t = {t_next:.5f} s"
            if stop is not None:
                status, message = stop
                break
        wall = time.perf_counter() - start
        if status != "diverged":
            self._log_final(log, controller, steps * h, q, v, z)
        return self._sim_log(log, len(z), events, status, message, wall, steps)

    def _call(
        self,
        controller: Controller,
        servo: bool,
        sub: int,
        t: float,
        q: Array,
        v: Array,
        z: Array,
        log: _Log | None,
    ) -> Array:
        """One controller call at ``t``: MuJoCo's inputs set, ``sub`` steps taken, the
        sample at the call's start logged (with the first step's forces) into ``log`` if
        given; the controller's states after the steps (explicit Euler)."""
        tau = self._drive(controller, servo, t, q, v, z, log=log is not None)
        dz = np.asarray(controller.dz(t, q, v, z), dtype=float)
        mujoco.mj_step(self.model, self.data)
        if log is not None:
            log.add(t, q, v, tau, z, self.robot.energy(q, v), self.sole_forces(self.data))
        for _ in range(sub - 1):
            mujoco.mj_step(self.model, self.data)
        return z + sub * self.timestep * dz

    def _begin(
        self,
        controller: Controller,
        servo: bool,
        q0: Array | None,
        v0: Array | None,
        z0: Array | None,
    ) -> tuple[Array, Array, Array]:
        """The run's start (:meth:`run`'s defaults), set into MuJoCo's data; the servos
        on for a controller of the loops' set points, off for one of torques."""
        m, d = self.model, self.data
        if servo:
            m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        else:
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        if q0 is None:
            q, v = self.standing()
        else:
            q, v = self._check(q0, "q0").copy(), np.zeros(self.robot.body.nv)
        if v0 is not None:
            v = self._check(v0, "v0").copy()
        z = _initial_states(controller, z0)
        mujoco.mj_resetData(m, d)
        self.from_rotto(q, v, d)
        mujoco.mj_forward(m, d)
        return q, v, z

    def _sim_log(
        self,
        log: _Log,
        nz: int,
        events: list[Event],
        status: Status,
        message: str,
        wall: float,
        steps: int,
    ) -> SimLog:
        """The run's samples as rotto's log (:meth:`run`)."""
        m, n, nv = self.model, len(log.t), self.robot.body.nv
        return SimLog(
            t=np.array(log.t),
            q=np.array(log.q).reshape(n, nv),
            v=np.array(log.v).reshape(n, nv),
            tau=np.array(log.tau).reshape(n, nv),
            z=np.array(log.z).reshape(n, nz),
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
                "timestep": self.timestep,
                "integrator": _name(INTEGRATORS, m.opt.integrator),
                "cone": _name(CONES, m.opt.cone),
            },
            bodies={"mujoco": self.robot.body},
        )

    def _servo(self, controller: Controller) -> bool:
        """Whether MuJoCo runs ``controller``'s loops itself: a
        :class:`walking.walkers.spatial.robot.LoopController` with the gains the model's servos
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
        tau = tau.reshape(self.robot.body.nv)
        log.add(t, q, v, tau, z, self.robot.energy(q, v), self.sole_forces(scratch))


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


def push_guard(walker: Any, push: Push, k: int = 0, mode: str = "walk") -> Guard:
    """A guard at ``push.t`` whose reset is the walker's push
    (:meth:`walking.walkers.walker.Walker.push_velocity`), named ``push<k>``; once fired it stays
    positive. MuJoCo's engine checks guards once a control step, so the push lands within a
    step of its instant. Build one per run."""
    fired = [False]

    def fn(t: float, q: Array, v: Array, z: Array) -> float:
        return 1.0 if fired[0] else push.t - t

    def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
        fired[0] = True
        return Reset(mode, q, walker.push_velocity(q, v, push, mode), z)

    return Guard(f"push{k}", fn, direction=-1.0, reset=reset)


class MujocoEngine:
    """MuJoCo's engine as a :class:`walking.walkers.walker.Engine`: runs a walker of ROTTO in 3-D
    (:class:`walking.walkers.spatial.walk.RottoWalker`: one mode, a ``posture`` to stand in) on
    ``sim``, standing first on MuJoCo's ground; the walker's guards (its fall, its latches)
    and its pushes checked once a control step, its contact model replaced by MuJoCo's."""

    name = "mujoco"

    def __init__(self, sim: MujocoRotto) -> None:
        self.sim = sim

    @classmethod
    def for_walker(cls, walker: Any) -> MujocoEngine:
        """The engine on the walker's own robot.

        Raises:
            MujocoEngineError: the walker is not ROTTO in 3-D.
        """
        robot = getattr(walker, "robot", None)
        if not isinstance(robot, Rotto3D) or not hasattr(walker, "posture"):
            raise MujocoEngineError(
                f"MuJoCo's engine walks ROTTO in 3-D; walker {getattr(walker, 'name', walker)!r}"
                " is not: run it on rotto's engine"
            )
        return cls(MujocoRotto(robot))

    def run(
        self,
        walker: Any,
        duration: float,
        pushes: Sequence[Push] = (),
        progress: Callable[[float], None] | None = None,
    ) -> SimLog:
        """The walker's walk from MuJoCo's standing (rotto's equilibrium in the walker's
        posture let settle on MuJoCo's contacts) for ``duration`` [s]; ``progress`` is
        called once, at the end (a MuJoCo walk is one run)."""
        from walking.walkers.walker import check_walk

        check_walk(duration, pushes, walker.mass)
        if walker.robot is not self.sim.robot:
            raise MujocoEngineError("the walker's robot is not this engine's")
        modes = list(walker.modes.values())
        if len(modes) != 1 or modes[0].controller is None:
            raise MujocoEngineError(
                f"MuJoCo's engine runs a walker of one mode with a controller; "
                f"{walker.name!r} has modes {list(walker.modes)}"
            )
        mode = modes[0]
        q0, v0 = self.sim.standing(walker.posture())
        kicks = tuple(push_guard(walker, p, k, mode.name) for k, p in enumerate(pushes))
        # the walker's own guards, its fall among them (MuJoCo's own fall check off: one
        # fall rule, the walker's); its contact model is MuJoCo's ground here
        guards = (*mode.guards, *kicks)
        log = self.sim.run(mode.controller, duration, q0=q0, v0=v0, fall=False, guards=guards)
        if progress is not None:
            progress(float(log.t[-1]))
        return log


def walk(
    engine: MujocoRotto,
    Hs: float | Callable[[float], float],
    duration: float,
    pushes: Sequence[Push] = (),
    **options: Any,
) -> WalkRun:
    """The 3-D walk of :func:`walking.walkers.spatial.walk.walk` on MuJoCo: the same walker
    (:class:`~walking.walkers.spatial.walk.RottoWalker`, ``options`` as its arguments), latches and
    pushes (the velocity change computed on rotto's model, set into MuJoCo's state),
    MuJoCo's ground; measured with :func:`walking.walkers.spatial.measures.measure` on MuJoCo's own
    vertical reactions."""
    from walking.walkers.spatial.walk import RottoWalker

    walker = RottoWalker.of(engine.robot, Hs, **options)
    log = MujocoEngine(engine).run(walker, duration, pushes)
    return walker.measure(log, pushes)
