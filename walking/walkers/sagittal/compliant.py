"""The sagittal walk on a compliant ground (wood, carpet: :mod:`rotto_dyn.compliant`).

The five-mass biped gets a floating base in the sagittal plane
(:func:`rotto_dyn.compliant.planar_floating`: ``q = [x, z, pitch, left hip, left knee,
right hip, right knee]``, the torso's origin at ``(x, z)``), and each foot point pressing
into the ground gets the spring-damper and the viscous grip of the chosen surface. There
is no impact map and no reset of the velocities at a touchdown: the ground's forces stop
the landing foot, and for a few milliseconds both feet carry the robot.

The controller is the rigid walk's
(:class:`~walking.walkers.sagittal.controller.SagittalController`),
fed with the stance coordinates of the leg that supports (:func:`to_stance`); its torques go
back to the joints with their signs. There are two modes, ``left`` and ``right`` (the leg that
supports): the swing foot reaching the ground surface ahead of the stance foot switches the
roles (the controller's states swap as in the rigid walk, and the integral law's step
update runs). On top of the rigid walk's falls (hip, torso, knee, stumble) a run ends when

* the stance foot leaves the ground: rises :data:`LIFT_HEIGHT` above the surface (``lift``);
* the stance foot slides :data:`SLIP_DISTANCE` from where it landed (``slip``).

The result is a :class:`~walking.walkers.sagittal.walk.WalkResult` in the rigid walk's stance
coordinates (the same measures, plots and comparison); its ``world_log`` is the floating
model's log (the one to save and play: the robot in the world, feet sinking and all), and
``metrics["ground"]`` gives the ground's figures (sink, creep of the stance foot, peak
forces, the friction used).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from rotto_dyn.compliant import Ground, PlanarFloating, planar_floating
from rotto_dyn.hybrid import Event, Guard, Mode, Reset, SimLog, SimulationSettings
from rotto_dyn.multibody import Array
from rotto_dyn.params import gravity
from walking.setpoints import StepSchedule
from walking.walkers.engines import RottoEngine
from walking.walkers.sagittal.constraint import StepConstraint
from walking.walkers.sagittal.controller import SagittalController, WalkParameters, swap_states
from walking.walkers.sagittal.walk import (
    ARM,
    FALL_HIP,
    FALL_TORSO,
    HYPEREXTENSION,
    MODE,
    STOP_DAMPING,
    STOP_STIFFNESS,
    STRIKE_ARM,
    STUMBLE,
    Walker,
    WalkResult,
    torso_push,
)
from walking.walkers.walker import Push, WalkError, WalkStart, check_walk

Side = Literal["left", "right"]
SURFACES = ("wood", "carpet")
#: the stance foot is off the ground when it is this far above the surface [m]
LIFT_HEIGHT = 1e-3
#: the stance foot has slipped when it is this far from where it landed [m] (assumed: the
#: viscous grip lets a loaded foot creep; a centimetre is a slip)
SLIP_DISTANCE = 0.01
#: the tangential stiffness [N/m] holding a stance foot at its landing place (assumed: the
#: surfaces' grip of ``urdf/parameters.toml`` is viscous only, and under a walk's horizontal
#: forces of about 40 N a viscous grip lets the stance foot creep 2 cm/s and takes about
#: 0.4 J a step; with this spring in parallel the foot sticks within half a millimetre)
GRIP_STIFFNESS = 1.0e5
#: integration tolerance (rtol = atol) and method of a walk on compliant ground: the
#: ground's grip is stiff (a loaded foot's tangential time constant is about a millisecond);
#: LSODA at 1e-7 puts a 2 s walk's touchdowns within 5e-6 s of DOP853's at 1e-8, with 37 %
#: of its right-hand sides (RK45 at 1e-7: 59 %)
COMPLIANT_TOL = 1e-7
COMPLIANT_METHOD = "LSODA"
#: floating coordinates of (stance hip, stance knee, swing hip, swing knee) per stance side
JOINTS: dict[str, tuple[int, int, int, int]] = {"left": (3, 4, 5, 6), "right": (5, 6, 3, 4)}
FEET = {"left": "left_foot", "right": "right_foot"}
OTHER: dict[str, Side] = {"left": "right", "right": "left"}


def to_stance(side: str, qf: Array, vf: Array) -> tuple[Array, Array]:
    """Floating ``(q, v)`` -> the five-mass stance coordinates ``[pivot, stance knee,
    stance hip, swing hip, swing knee]`` of the ``side`` leg (the pivot angle is the stance
    shank's from the vertical: the torso's pitch minus the stance leg's joint angles; the
    stance leg's joints count the other way, :mod:`rotto_dyn.stance`)."""
    h, k, hs, ks = JOINTS[side]
    q = np.array([qf[2] + qf[k] + qf[h], -qf[k], -qf[h], qf[hs], qf[ks]])
    v = np.array([vf[2] + vf[k] + vf[h], -vf[k], -vf[h], vf[hs], vf[ks]])
    return q, v


def torque_to_floating(side: str, tau: Array) -> Array:
    """Stance-coordinate joint torques -> floating generalized forces (the same power)."""
    h, k, hs, ks = JOINTS[side]
    out = np.zeros(7)
    out[k], out[h], out[hs], out[ks] = -tau[1], -tau[2], tau[3], tau[4]
    return out


class SideController:
    """The sagittal controller on the floating model with the ``side`` leg supporting
    (:class:`rotto_dyn.hybrid.Controller`); one more state than the controller's: the
    stance foot's landing place [m] (for the slip check)."""

    def __init__(
        self,
        ctrl: SagittalController,
        side: str,
        energy: Callable[[Array, Array], float] | None = None,
    ) -> None:
        self.ctrl, self.side, self.energy = ctrl, side, energy
        self.n_states = ctrl.n_states + 1

    def _H(self, q: Array, v: Array) -> float | None:
        return None if self.energy is None else self.energy(q, v)

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        qs, vs = to_stance(self.side, q, v)
        tau = self.ctrl.torque(t, qs, vs, z[:-1], self._H(q, v))
        return torque_to_floating(self.side, tau)

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        out = np.zeros(self.n_states)
        if self.ctrl.n_states:
            qs, vs = to_stance(self.side, q, v)
            out[:-1] = self.ctrl.dz(t, qs, vs, z[:-1], self._H(q, v))
        return out


class WalkGround:
    """The ground's forces on the feet of the floating five-mass model: a normal
    spring-damper ``F_n = max(0, -k z - c z')`` on a foot below the surface, and a tangential
    grip capped by Coulomb friction ``|F_t| <= mu F_n``; the stance foot's grip is a spring
    (:data:`GRIP_STIFFNESS`) to its landing place in parallel with the surface's viscous
    one, the other foot's the viscous one alone (a scuffing or landing foot)."""

    def __init__(self, body: PlanarFloating, ground: Ground, grip: float = GRIP_STIFFNESS) -> None:
        self.body, self.ground, self.grip = body, ground, float(grip)
        self.fids = {side: body.frame_id(name) for side, name in FEET.items()}
        self.data = body.model.createData()

    def forces(self, q: Array, v: Array, stance: str, anchor: float) -> dict[str, Array]:
        """World ``(F_x, F_z)`` [N] on each foot."""
        m, d, g = self.body.model, self.data, self.ground
        pin.forwardKinematics(m, d, q, v)
        out = {}
        for side, fid in self.fids.items():
            p = pin.updateFramePlacement(m, d, fid).translation
            f = np.zeros(2)
            if p[2] < 0.0:
                vel = pin.getFrameVelocity(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                lin = vel.linear
                fn = max(0.0, -g.stiffness * p[2] - g.damping * lin[2])
                ft = -g.tangential_damping * lin[0]
                if side == stance:
                    ft -= self.grip * (p[0] - anchor)
                cap = g.friction * fn
                f[0], f[1] = min(max(ft, -cap), cap), fn
            out[side] = f
        return out

    def __call__(self, q: Array, v: Array, stance: str, anchor: float) -> Array:
        """The generalized forces of :meth:`forces`."""
        m, d = self.body.model, self.data
        forces = self.forces(q, v, stance, anchor)
        tau = np.zeros(self.body.nv)
        jac = False
        for side, f in forces.items():
            if f.any():
                if not jac:
                    pin.computeJointJacobians(m, d, q)
                    jac = True
                J = pin.getFrameJacobian(
                    m, d, self.fids[side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                )
                tau += J[0] * f[0] + J[2] * f[1]
        return tau


class CompliantWalker:
    """The five-mass walk on ``surface`` (``"wood"`` or ``"carpet"``, or a
    :class:`~rotto_dyn.compliant.Ground`); the arguments of :class:`Walker` otherwise."""

    def __init__(
        self,
        setpoint: float | StepSchedule,
        surface: str | Ground = "wood",
        constraint: StepConstraint | None = None,
        params: WalkParameters | None = None,
    ) -> None:
        if isinstance(surface, Ground):
            self.ground, self.surface = surface, "custom"
        else:
            if surface not in SURFACES:
                raise WalkError(f"unknown ground {surface!r}; choose one of rigid, wood, carpet")
            self.ground, self.surface = Ground.surface(surface), surface  # type: ignore[arg-type]
        self.rigid = Walker(setpoint, constraint, params)
        self.params = self.rigid.params
        self.controller = self.rigid.controller
        self.schedule = self.rigid.schedule
        self.body: PlanarFloating = planar_floating(self.rigid.robot, "sagittal")
        self.contact = WalkGround(self.body, self.ground)
        self.anchor = {"left": 0.0, "right": 0.0}
        """each foot's landing place [m]: the grip's spring of the mode supported by it (the
        controller states' last entry holds it too, for the slip guard and the logs)"""
        self.mass = self.rigid.stance.total_mass
        self.weight = self.mass * gravity()
        if not self.ground.stiffness > 0:
            raise WalkError("a compliant ground needs a positive stiffness")
        self.sink = self.weight / self.ground.stiffness
        """the static sink of a foot carrying the whole robot [m]"""
        rest = np.zeros(7)
        rest[1] = self.rigid.leg - self.sink
        self.rest_energy = self.body.total_energy(rest, np.zeros(7))
        """standing upright at rest, the foot at its static sink [J]: the zero of ``H``"""
        self.modes = {s: self._mode(self.controller, s) for s in ("left", "right")}

    # ------------------------------------------------------------------ model
    def feet(self, q: Array, v: Array | None = None) -> dict[str, Array]:
        """World (x, z) of each foot, and with ``v`` also their rates: ``[x, z, x', z']``."""
        m, d = self.body.model, self.body.data
        if v is None:
            pin.framesForwardKinematics(m, d, q)
        else:
            pin.forwardKinematics(m, d, q, v)
        out = {}
        for side, name in FEET.items():
            fid = self.body.frame_id(name)
            p = pin.updateFramePlacement(m, d, fid).translation
            if v is None:
                out[side] = np.array([p[0], p[2]])
            else:
                lin = pin.getFrameVelocity(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
                out[side] = np.array([p[0], p[2], lin[0], lin[2]])
        return out

    def energy(self, q: Array, v: Array) -> float:
        """The energy above standing still [J] of the floating model (``T + V`` minus
        :attr:`rest_energy`; the ground springs' energy is not counted): the ``H`` of the
        walk on compliant ground, for the controller (with ``energy="full"``) and the
        measures. The stance coordinates alone would count the robot as turning about a
        foot held still at the surface: at each touchdown ``H`` would jump by the landing
        foot's motion and its sink (about -1.3 J measured on wood)."""
        return float(self.body.total_energy(q, v)) - self.rest_energy

    def external(self, side: str) -> Callable[[float, Array, Array], Array]:
        """The ground's forces (``side`` supporting) and the knees' stops (URDF knees:
        flexion positive)."""

        def fn(t: float, q: Array, v: Array) -> Array:
            tau = self.contact(q, v, side, self.anchor[side])
            for j in (4, 6):
                if q[j] < 0.0:
                    tau[j] += -STOP_STIFFNESS * q[j] - STOP_DAMPING * v[j]
            return tau

        return fn

    def _mode(self, ctrl: SagittalController, side: str) -> Mode:
        body, rigid = self.body, self.rigid
        sgn, armed = rigid.direction, ARM * rigid.leg
        stance_fid, swing_fid = body.frame_id(FEET[side]), body.frame_id(FEET[OTHER[side]])
        m, d = body.model, body.data

        def place(q: Array, fid: int) -> Array:
            pin.framesForwardKinematics(m, d, q)
            return np.asarray(d.oMf[fid].translation)

        def touchdown(t: float, q: Array, v: Array, z: Array) -> float:
            sw, stn = place(q, swing_fid), d.oMf[stance_fid].translation
            return float(sw[2] + max(0.0, armed - sgn * (sw[0] - stn[0])))

        def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
            zc = ctrl.step_update(t, swap_states(z[:-1], ctrl.n_lag))
            landing = float(place(q, swing_fid)[0])
            self.anchor[OTHER[side]] = landing
            return Reset(OTHER[side], q.copy(), v.copy(), np.append(zc, landing))

        def strike(j: int) -> Guard:
            def fn(t: float, q: Array, v: Array, z: Array) -> float:
                return float(q[j]) - STRIKE_ARM

            def lock(t: float, q: Array, v: Array, z: Array) -> Reset:
                q = q.copy()
                q[j] = 0.0
                w = v
                if v[j] < 0.0:  # an inelastic knee strike: the velocity closest to v
                    Minv_e = np.linalg.solve(body.mass_matrix(q), np.eye(7)[j])
                    w = v - Minv_e * (v[j] / Minv_e[j])
                return Reset(side, q, np.asarray(w), z.copy())

            return Guard(f"knee strike {j}", fn, -1.0, lock)

        def hip(t: float, q: Array, v: Array, z: Array) -> float:
            return float(q[1]) - FALL_HIP * rigid.leg

        def torso(t: float, q: Array, v: Array, z: Array) -> float:
            return FALL_TORSO - abs(float(q[2]))

        def knee(t: float, q: Array, v: Array, z: Array) -> float:
            return min(float(q[4]), float(q[6])) + HYPEREXTENSION

        def stumble(t: float, q: Array, v: Array, z: Array) -> float:
            return float(place(q, swing_fid)[2]) + STUMBLE + self.sink

        def lift(t: float, q: Array, v: Array, z: Array) -> float:
            return float(place(q, stance_fid)[2]) - LIFT_HEIGHT

        def slip(t: float, q: Array, v: Array, z: Array) -> float:
            return abs(float(place(q, stance_fid)[0]) - float(z[-1])) - SLIP_DISTANCE

        return Mode(
            side,
            body,
            SideController(ctrl, side, self.energy if self.params.energy == "full" else None),
            external=self.external(side),
            guards=(
                Guard("touchdown", touchdown, -1.0, reset),
                strike(4),
                strike(6),
                Guard("hip", hip, -1.0),
                Guard("torso", torso, -1.0),
                Guard("knee", knee, -1.0),
                Guard("stumble", stumble, -1.0),
                Guard("lift", lift, 1.0),
                Guard("slip", slip, 1.0),
            ),
        )

    # ------------------------------------------------------------------ states
    def standing(self, rate: float | None = None) -> tuple[Array, Array, Array]:
        """The rigid walk's standing start (:meth:`Walker.standing`) on the left foot, the
        foot pressed into the ground by the robot's weight (:attr:`sink`)."""
        q, v, z = self.rigid.standing(rate)
        return self.from_stance("left", q, v, z)

    def from_stance(self, side: str, q: Array, v: Array, z: Array) -> tuple[Array, Array, Array]:
        """Stance coordinates (the ``side`` foot at the origin, held) -> floating state with
        that foot at its static sink; the controller states get the landing place 0."""
        st = self.rigid.stance
        fid = st.frame_id(self.rigid.robot.root_link)
        pin.forwardKinematics(st.model, st.data, q, v)
        p = pin.updateFramePlacement(st.model, st.data, fid).translation
        lin = pin.getFrameVelocity(
            st.model, st.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).linear
        h, k, hs, ks = JOINTS[side]
        qf, vf = np.zeros(7), np.zeros(7)
        qf[0], qf[1], qf[2] = p[0], p[2] - self.sink, q[0] + q[1] + q[2]
        vf[0], vf[1], vf[2] = lin[0], lin[2], v[0] + v[1] + v[2]
        qf[k], qf[h], qf[hs], qf[ks] = -q[1], -q[2], q[3], q[4]
        vf[k], vf[h], vf[hs], vf[ks] = -v[1], -v[2], v[3], v[4]
        return qf, vf, np.append(z, 0.0)

    def push(self, q: Array, v: Array, impulse: float) -> Array:
        """The velocity after a horizontal impulse [N s] at the torso's centre of mass
        (nothing holds the feet but the ground's finite forces)."""
        rigid = self.rigid
        return torso_push(self.body, rigid.robot.root_link, rigid.torso_length, q, v, impulse)

    # ------------------------------------------------------------------ as a walker
    #: the walker's name (:class:`walking.walkers.walker.Walker`)
    name = "five-mass"

    def start(self) -> WalkStart:
        return WalkStart("left", *self.standing())

    def settings(self) -> SimulationSettings:
        return SimulationSettings(
            dt_log=2e-3,
            rtol=COMPLIANT_TOL,
            atol=COMPLIANT_TOL,
            max_events=100_000,
            method=COMPLIANT_METHOD,
        )

    def before_piece(self, t0: float, mode: str, z: Array) -> None:
        self.anchor[mode] = float(z[-1])  # the grip's spring where the foot landed

    def push_velocity(self, q: Array, v: Array, push: Push, mode: str) -> Array:
        return self.push(q, v, push.along_heading())

    # ------------------------------------------------------------------ runs
    def run(
        self,
        duration: float,
        pushes: Sequence[Push] = (),
        settings: SimulationSettings | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> WalkResult:
        """Walk for ``duration`` [s] from standing with the ``pushes``; the result in stance
        coordinates, its ``world_log`` the floating model's (module docstring)."""
        check_walk(duration, pushes, self.mass)
        for p in pushes:
            p.along_heading()  # a sideways push is refused before the walk
        world = RottoEngine(settings).run(self, duration, pushes, progress)
        H = None
        if self.params.energy == "full":
            H = np.array([self.energy(q, v) for q, v in zip(world.q, world.v, strict=True)])
        res = WalkResult.of(
            self.rigid, self.stance_log(world), pushes, check_ground=False, energy=H
        )
        res.world_log = world
        res.metrics["ground"] = self.ground_metrics(res, world)
        return res

    def stance_log(self, world: SimLog) -> SimLog:
        """The floating log in the stance coordinates of the supporting leg (one mode,
        :data:`~walking.walkers.sagittal.walk.MODE`, as a rigid walk's log; ``tau`` the joints'
        torques without the ground's forces)."""
        n = world.t.size
        q, v, tau = np.zeros((n, 5)), np.zeros((n, 5)), np.zeros((n, 5))
        for i in range(n):
            side = world.mode[i]
            q[i], v[i] = to_stance(side, world.q[i], world.v[i])
            h, k, hs, ks = JOINTS[side]
            # the joints' torques as in a rigid walk's log: the motors' and the knee stops',
            # without the ground's forces
            f = world.tau[i] - self.contact(world.q[i], world.v[i], side, float(world.z[i, -1]))
            tau[i, 1:] = (-f[k], -f[h], f[hs], f[ks])
        events = [
            Event(
                e.t,
                e.guard,
                MODE,
                None if e.mode_to is None else MODE,
                e.energy_before,
                e.energy_after,
            )
            for e in world.events
        ]
        return replace(
            world,
            q=q,
            v=v,
            tau=tau,
            z=world.z[:, :-1],
            mode=[MODE] * n,
            events=events,
            bodies={MODE: self.rigid.stance},
        )

    def ground_metrics(self, res: WalkResult, world: SimLog) -> dict[str, Any]:
        """The ground's figures over the walk: the surface, the static sink [m], the
        deepest a foot went [m], the stance foot's largest creep from where it landed [m],
        the peak normal force [N], the largest share of friction a loaded stance foot
        (more than a tenth of the weight on it) used (``|F_t| / (mu F_n)``, 1 is sliding),
        and how long it slid in all [s] (a landing foot skids for a moment)."""
        g = self.ground
        depth, creep, fn_max, used = 0.0, 0.0, 0.0, 0.0
        at_cap = np.zeros(world.t.size, bool)
        for i in range(world.t.size):
            side = world.mode[i]
            feet = self.feet(world.q[i])
            anchor = float(world.z[i, -1])
            forces = self.contact.forces(world.q[i], world.v[i], side, anchor)
            depth = max(depth, -min(f[1] for f in feet.values()))
            creep = max(creep, abs(float(feet[side][0]) - anchor))
            f = forces[side]
            fn_max = max(fn_max, float(max(ff[1] for ff in forces.values())))
            if f[1] > 0.1 * self.weight and g.friction > 0:
                share = abs(float(f[0])) / (g.friction * float(f[1]))
                used = max(used, share)
                at_cap[i] = share > 1.0 - 1e-9
        return {
            "surface": self.surface,
            "stiffness_N_m": g.stiffness,
            "damping_N_s_m": g.damping,
            "tangential_damping_N_s_m": g.tangential_damping,
            "friction": g.friction,
            "grip_stiffness_N_m": self.contact.grip,
            "static_sink_m": self.sink,
            "max_depth_m": depth,
            "max_creep_m": creep,
            "peak_normal_force_N": fn_max,
            "friction_used": used,
            "sliding_s": float(np.sum(np.diff(world.t)[at_cap[:-1]])) if world.t.size > 1 else 0.0,
        }
