"""ROTTO on the ground in 3-D: the robot the frontal swinging and 3-D walking of section 5.4
drive.

The model is ROTTO with its upper body (torso, neck, arms) locked at its zero posture
(:data:`UPPER_BODY`, assumed: section 5.4 drives the legs only), free in space
(:func:`rotto_dyn.contact3d.spatial_floating`: ``q = [x, y, z, yaw, pitch, roll, left leg,
right leg]``, each leg hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll), its
soles on a compliant ground (:class:`rotto_dyn.contact3d.SoleContact`). Every leg joint has
a position loop (3.74) with its torque limit (3.75) (:class:`LegGains`).

The energy ``H`` is the total energy of the robot and the ground springs above the robot
standing still in its posture (:meth:`Rotto3D.energy`): chapter 4's oscillation energy for
the whole robot.

A ``slope`` tilts gravity by that angle about the ``y`` axis, the ground's plane staying
``z = 0``: the robot stands on a ground rising along ``+x`` (uphill ahead for a positive
slope), in the ground's own axes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin
from scipy.optimize import root

from rotto_dyn.compliant import Ground
from rotto_dyn.contact3d import SoleContact, SpatialFloating, spatial_floating
from rotto_dyn.hybrid import Mode, SimLog, SimulationSettings, simulate
from rotto_dyn.model import load_model, load_robot
from rotto_dyn.multibody import Array
from rotto_dyn.params import gravity
from walking.errors import ControllerError

SIDES = ("left", "right")
FEET = {"left": "left_sole", "right": "right_sole"}
LEG = ("hip_yaw", "hip_roll", "hip_pitch", "knee_pitch", "ankle_pitch", "ankle_roll")
#: the joints held at zero (assumed: section 5.4 drives the legs)
UPPER_BODY = (
    "torso_yaw",
    "torso_pitch",
    "neck_yaw",
    "neck_pitch",
    *(f"{s}_{j}" for s in SIDES for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw")),
    *(f"{s}_elbow_pitch" for s in SIDES),
)
SURFACES = ("wood", "carpet")
#: each leg motor's rotor inertia through its gearbox [kg m^2] (assumed: 0, the thesis gives
#: none; ``Rotto3D(armature=...)`` sets it, both engines honour it)
ARMATURE = 0.0
#: the knees' bend when the robot rocks and walks [rad] (assumed, 3 deg: with straight legs
#: the rocking robot's knees were pushed 0.13 deg past their straight stop)
KNEE_BENT = 0.05
#: the soles' creep below the friction cap is at most this [m/s]
#: (:class:`rotto_dyn.contact3d.SoleContact`; assumed: 5 mm/s, 2.5 mm over a half-second
#: stance at the cap)
SLIP_SPEED = 5e-3
#: the steepest ground :class:`Rotto3D` takes [rad] (a bound on the input, assumed: five
#: times the 2 deg slopes walked; not a measured limit of the robot)
MAX_SLOPE = math.radians(10.0)
#: integration of a 3-D run: the ankles' loops on the light feet make the system stiff
#: (``K_D / J_foot`` is about 2e4 1/s). Measured on 10 s of standing from the straight
#: posture: LSODA at 1e-7 took 4,498 right-hand sides (0.84 s of wall time), RK45 640,448,
#: and the two ended with the pelvis 3.2e-8 m apart
TOL = 1e-7
METHOD = "LSODA"


@dataclass(frozen=True)
class LegGains:
    """The leg joints' position loops: ``sat(K_p (q_s - q) - K_D q')`` (3.74)-(3.75)."""

    K_p: float = 1500.0
    """stiffness [N m/rad] (assumed: at 300 N m/rad the standing robot is barely stable on
    wood: the ground's tilt stiffness under both soles, about 1200 N m/rad, in series with
    three joints per leg leaves about 170 N m/rad against gravity's 170)"""
    K_D: float = 20.0
    """damping [N m s/rad] (assumed)"""
    M_max: float = 100.0
    """torque limit [N m] (the URDF's joint effort)"""

    def __post_init__(self) -> None:
        if not (self.K_p > 0 and self.K_D >= 0 and self.M_max > 0):
            raise ControllerError(
                f"leg gains K_p = {self.K_p} > 0, K_D = {self.K_D} >= 0, M_max = {self.M_max} > 0"
            )


SetpointFn = Callable[[float, Array, Array], Array]
"""``q_s = law(t, q, v)``: the set points of the twelve leg joints [rad]."""


class LoopController(Protocol):
    """A :class:`rotto_dyn.hybrid.Controller` whose torques are the leg loops (3.74)-(3.75)
    with ``gains`` on the set points ``leg_setpoints``: an engine may run the loops itself
    (MuJoCo's position actuators, :mod:`walking.walkers.spatial.mujoco_engine`) and ask only for
    the set points."""

    @property
    def gains(self) -> LegGains: ...

    def leg_setpoints(self, t: float, q: Array, v: Array, z: Array) -> Array: ...


@dataclass
class LegLoops:
    """Position loops on the twelve leg joints (:class:`rotto_dyn.hybrid.Controller`)."""

    setpoints: SetpointFn
    legs: Array
    nv: int
    gains: LegGains = field(default_factory=LegGains)
    n_states: int = 0

    def leg_setpoints(self, t: float, q: Array, v: Array, z: Array) -> Array:
        """The twelve set points the loops track [rad] (:class:`LoopController`)."""
        return self.setpoints(t, q, v)

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        g, j = self.gains, self.legs
        tau = np.zeros(self.nv)
        cmd = g.K_p * (self.setpoints(t, q, v) - q[j]) - g.K_D * v[j]
        tau[j] = np.clip(cmd, -g.M_max, g.M_max)
        return tau

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return np.zeros(0)


class Rotto3D:
    """ROTTO's legs on a compliant ground (module docstring)."""

    def __init__(
        self,
        surface: str | Ground = "wood",
        gains: LegGains | None = None,
        slope: float = 0.0,
        armature: float | Mapping[str, float] = ARMATURE,
    ) -> None:
        if isinstance(surface, Ground):
            self.ground, self.surface = surface, "custom"
        elif surface in SURFACES:
            self.ground, self.surface = Ground.surface(surface), surface  # type: ignore[arg-type]
        else:
            raise ControllerError(f"unknown ground {surface!r}; choose one of {SURFACES}")
        if not self.ground.stiffness > 0:
            raise ControllerError("a compliant ground needs a positive stiffness")
        self.gains = gains or LegGains()
        leg_names = [f"{s}_{j}" for s in SIDES for j in LEG]
        rotors = (
            {n: float(armature) for n in leg_names}
            if isinstance(armature, int | float)
            else dict(armature)
        )
        self.armature = rotors
        """each leg motor's rotor inertia through its gearbox [kg m^2] (:data:`ARMATURE`)"""
        robot = (
            load_robot("rotto", armature=rotors) if any(rotors.values()) else load_model("rotto")
        )
        self.robot = robot.locked_variant({j: 0.0 for j in UPPER_BODY})
        self.body: SpatialFloating = spatial_floating(self.robot)
        self.contact = SoleContact(self.body, FEET, self.ground, slip_speed=SLIP_SPEED)
        self.leg_names = leg_names
        self.legs = np.array(self.body.joint_index(self.leg_names))
        self.mass = self.body.total_mass
        if not (math.isfinite(slope) and abs(slope) <= MAX_SLOPE):
            raise ControllerError(
                f"slope {slope} rad: within +-{MAX_SLOPE:g} rad ({math.degrees(MAX_SLOPE):.3g} deg)"
            )
        self.slope = float(slope)
        """the ground's rise along ``+x`` [rad] (module docstring): gravity tilted by it"""
        g = gravity()
        self.body.model.gravity.linear = np.array(
            [-g * math.sin(self.slope), 0.0, -g * math.cos(self.slope)]
        )
        self._com_data = self.body.model.createData()
        self._rest: float | None = None

    def joint(self, side: str, name: str) -> int:
        """Index in ``q`` of a leg joint (``name`` one of :data:`LEG`)."""
        return self.body.idx_q(f"{side}_{name}")

    def posture(self, values: Mapping[str, float] | None = None) -> Array:
        """The twelve leg set points [rad] from joint values by name (others 0)."""
        ref = np.zeros(len(self.leg_names))
        for name, value in (values or {}).items():
            if name not in self.leg_names:
                raise ControllerError(f"{name!r} is not a leg joint; they are {self.leg_names}")
            ref[self.leg_names.index(name)] = float(value)
        return ref

    def leg_limits(self) -> tuple[Array, Array]:
        """The URDF's ranges of the twelve leg joints [rad]: lower and upper bounds."""
        m, r = self.robot.model, self.robot
        lo = np.array([m.lowerPositionLimit[r.idx_q(n)] for n in self.leg_names])
        hi = np.array([m.upperPositionLimit[r.idx_q(n)] for n in self.leg_names])
        return lo, hi

    def outside_limits(self, q: Array) -> list[str]:
        """The leg joints outside their URDF range anywhere in ``q`` (samples x nq)."""
        lo, hi = self.leg_limits()
        legs = np.atleast_2d(q)[:, self.legs]
        bad = np.asarray((legs < lo).any(axis=0) | (legs > hi).any(axis=0))
        return [n for n, b in zip(self.leg_names, bad.tolist(), strict=True) if b]

    def bent(self, knee: float | None = None) -> Array:
        """The twelve leg set points of a slight crouch: both knees at ``knee`` [rad]
        (default :data:`KNEE_BENT`), the hips and ankles pitched by half of it the other way
        (the soles flat under a level pelvis). The knee's range starts at 0: straight legs
        under load are pushed past it by the loops' deflection."""
        k = KNEE_BENT if knee is None else float(knee)
        if not 0 <= k < 1.0:
            raise ControllerError(f"knee bend {k} rad must be in [0, 1)")
        values = {}
        for side in SIDES:
            values[f"{side}_hip_pitch"] = -k / 2
            values[f"{side}_knee_pitch"] = k
            values[f"{side}_ankle_pitch"] = -k / 2
        return self.posture(values)

    def loops(self, setpoints: SetpointFn) -> LegLoops:
        return LegLoops(setpoints, self.legs, self.body.nv, self.gains)

    def mode(self, controller: LegLoops, name: str = "ground") -> Mode:
        return Mode(name, self.body, controller, external=self.contact)

    def equilibrium(self, ref: Array | None = None) -> Array:
        """The configuration in which the robot stands still with its loops at ``ref``
        (default: straight legs): the pelvis over the origin, facing +x, its height, pitch
        and roll and the joints' deflections such that every acceleration vanishes
        (Newton on ABA with the loops' torques and the ground's forces)."""
        ref = np.zeros(len(self.legs)) if ref is None else np.asarray(ref, float)
        loops = self.loops(lambda t, q, v: ref)
        body, zero = self.body, np.zeros(self.body.nv)
        free = np.array([2, 4, 5, *self.legs])
        q = np.zeros(body.nq)
        q[self.legs] = ref
        sole = body.frame_placement(q, FEET["left"]).translation[2]
        q[2] = -sole - self.mass * gravity() / (2 * self.ground.stiffness)

        def residual(u: Array) -> Array:
            qq = q.copy()
            qq[free] = u
            tau = loops.torque(0.0, qq, zero, np.zeros(0)) + self.contact(0.0, qq, zero)
            return pin.aba(body.model, body.data, qq, zero, tau)[free]

        sol = root(residual, q[free], method="hybr", options={"xtol": 1e-13})
        out = q.copy()
        out[free] = sol.x
        if not sol.success or np.max(np.abs(residual(sol.x))) > 1e-8:
            raise ControllerError(f"no standing equilibrium found: {sol.message}")
        return out

    def energy(self, q: Array, v: Array) -> float:
        """``H`` [J]: robot and ground-spring energy above standing still straight. On a
        slope the potential is the height above the ground's plane only (gravity's normal
        part): what the robot gains by climbing is not the oscillation's energy."""
        if self._rest is None:
            qe = self.equilibrium()
            self._rest = self._total(qe, np.zeros(self.body.nv)) + float(
                self.contact.elastic_energy(qe)
            )
        return self._total(q, v) + self.contact.elastic_energy(q) - self._rest

    def _total(self, q: Array, v: Array) -> float:
        total = self.body.total_energy(q, v)
        if self.slope == 0.0:
            return total
        # the model's potential holds m g sin(slope) x_com: take it out
        com = pin.centerOfMass(self.body.model, self._com_data, q)
        return total - self.mass * gravity() * math.sin(self.slope) * float(com[0])


@dataclass(frozen=True)
class Sway:
    """The joints that lean ROTTO's body (:mod:`walking.walkers.spatial.frontal`): both hip rolls at
    ``alpha`` and both ankle rolls at ``-alpha``; their indices in ``q`` and in the twelve
    leg set points."""

    hips: tuple[int, int]
    ankles: tuple[int, int]
    ref_hips: tuple[int, int]
    ref_ankles: tuple[int, int]

    @classmethod
    def of(cls, robot: Rotto3D) -> Sway:
        names = robot.leg_names
        hips = tuple(robot.joint(s, "hip_roll") for s in ("left", "right"))
        ankles = tuple(robot.joint(s, "ankle_roll") for s in ("left", "right"))
        return cls(
            hips,  # type: ignore[arg-type]
            ankles,  # type: ignore[arg-type]
            (names.index("left_hip_roll"), names.index("right_hip_roll")),
            (names.index("left_ankle_roll"), names.index("right_ankle_roll")),
        )

    def apply(self, ref: Array, alpha: float) -> Array:
        """Add the lean ``alpha`` [rad] to twelve leg set points (in place; returned)."""
        ref[list(self.ref_hips)] += alpha
        ref[list(self.ref_ankles)] -= alpha
        return ref


def stand(
    robot: Rotto3D,
    duration: float,
    q0: Array | None = None,
    v0: Array | None = None,
    settings: SimulationSettings | None = None,
) -> SimLog:
    """The robot standing with straight legs for ``duration`` [s], from its equilibrium
    (or from ``(q0, v0)``)."""
    ref = robot.posture()
    mode = robot.mode(robot.loops(lambda t, q, v: ref), "stand")
    q = robot.equilibrium(ref) if q0 is None else q0
    v = np.zeros(robot.body.nv) if v0 is None else v0
    s = settings or SimulationSettings(rtol=TOL, atol=TOL, method=METHOD, dt_log=1e-2)
    return simulate({"stand": mode}, "stand", q, v, duration, settings=s)
