"""3-D walking of ROTTO (section 5.4.2): the sagittal step paced by the frontal rocking.

The frontal plane leads: the robot rocks from sole to sole under a frontal energy law
(:mod:`walking.spatial.frontal`), and the sagittal step follows the synchronisation law
(4.21)-(4.22):

* ``alpha_sagittal = r f(phi_sagittal)``: the inter-leg angle, ``f`` a ballistic step's
  constraint (:mod:`walking.sagittal.constraint`, default the reduced five-mass biped's
  symmetric ballistic step scaled to the step amplitude ``A``), ``phi_sagittal`` the support
  leg's angle (sole to hip, from the vertical, positive with the hip ahead). It is read
  with ``f`` scaled to the step it paces, ``r f(phi / r)`` (the thesis notes that ``f``
  scales with the step, Fig. 5.13a; the two agree at ``r = 1``), and ``phi_sagittal`` is
  the angle commanded to the support leg, which its loop follows: with the measured angle
  the swing leg's set points jump at each support change by the loop's error, and the
  integrator cannot step over those jumps;
* ``r = k1 phi_f^2 + k2 phi_f'^2`` (4.22), low-pass filtered with the step's time
  (``tau_r r_f' = r - r_f``); ``k1 = 1/phi_0^2`` and ``k2 = 1/(omega_0 phi_0)^2`` make ``r``
  about 1 on a rocking of amplitude ``phi_0`` and angular frequency ``omega_0``
  (:class:`Pacing`; the thesis tunes them by experiment so that ``r`` is constant in steady
  walking).

The support leg is the one under the side the robot leans to (``phi > 0``: the right).
What the thesis leaves open, assumed here (:class:`StepShape`):

* the support changes side when ``phi`` passes a small angle beyond zero, after a shortest
  stance (a latch, :meth:`WalkController.support_guard`), and the frontal law's
  ``sign(phi)`` is latched the same way (:meth:`WalkController.lean_guard`);
* the support leg sweeps from ``-r_f A/2`` to ``+r_f A/2`` over its stance, paced by a
  clock: the time since the support changed over the stance time expected (the half
  rocking cycle, :data:`STANCE_WEIGHT`: a clock that followed the last stance made the walk
  unstable). Its ankle keeps the sole flat and the pelvis
  level: the robot's flat feet carry it forward as the legs sweep. Pacing by the frontal
  phase (the angle of ``(phi, phi'/omega_0)``) was tried first: where a landing stalls the
  rocking on both soles the phase jumps between a stance's start and its end, and so do
  the legs;
* the swing leg's knee bends by ``knee`` [rad] at mid-stance (:data:`KNEE`), its hip
  flexing by half of that, its ankle keeping the sole level;
* the support ankle damps the robot's pitch on its compliant soles (beyond the thesis,
  :data:`PITCH_DAMPING`).

Every leg joint follows its set point through the position loop of
:class:`walking.spatial.robot.LegGains`.

``f`` may also come from ROTTO's own ballistic step, the DOF ladder's 14- or 15-DOF one
(:func:`walking.sagittal.constraint.rotto_step_constraint`), or from any gait file of a
planar biped. A walk can be pushed (:class:`Push`): an impulse at the torso's centre of mass
changes the velocity through the robot's inertia at the push's instant (a time guard's
reset, so MuJoCo's run gets the same velocity change), and :func:`push_outcomes` says
whether the walk went on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from rotto_dyn.hybrid import Guard, Mode, Reset, SimLog, SimulationSettings, simulate
from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.pushes import push_problem
from walking.sagittal.constraint import StepConstraint, reduced_constraint
from walking.setpoints import StepSchedule
from walking.spatial.frontal import (
    GAMMA,
    HALF_SWING,
    FrontalLaw,
    default_settings,
    fall_guard,
    frontal_angle,
    frontal_law,
    frontal_rate,
    loop_torques,
    setpoint,
)
from walking.spatial.robot import KNEE_BENT, LegGains, Rotto3D, Sway

#: the thesis's step amplitude [rad]: a 9 cm step on ROTTO's 0.66 m hip-to-sole legs,
#: ``2 asin(0.045 / 0.66)``
THESIS_AMPLITUDE = 2.0 * math.asin(0.045 / 0.66)  # = step_angle(0.09)
#: the step amplitude ``A`` [rad]: 0.6 of the thesis's, a 5.4 cm step (measured, at 1.5 J:
#: with the thesis's 9 cm the steps grow to 8-10 cm, a landing stalls the rocking on both
#: soles and the robot falls over sideways after 8.4 s; at 0.6 it walked the 12 s run)
STEP_AMPLITUDE = 0.6 * THESIS_AMPLITUDE
#: a constant energy set point is reached along a ramp of this length from standing [s]
#: (assumed; the thesis's robot "starts to move from a vertical position slowly gaining
#: energy": a set point stepped to 1.5 J at once throws the robot onto one sole at 0.3 rad/s
#: and spins it 16 deg about the vertical)
RAMP = 3.0
#: the support changes side this far past ``phi = 0`` [rad] (assumed: 0.3 deg, a tenth of
#: the rocking's amplitude)
SWAP = math.radians(0.3)
#: the frontal law's side changes this far past ``phi = 0`` [rad] (assumed: 0.05 deg, a
#: centimetre of the body's lean on wood)
LEAN_SWAP = math.radians(0.05)
#: the stance times the step's clock accepts [s]
STANCE = (0.2, 1.0)
#: the stance time the step's clock expects moves this far towards the last stance's at
#: each support change; 0: it stays at :data:`walking.spatial.frontal.HALF_SWING`. Measured
#: at 1.5 J on the library's 9.3 cm step (``bench/floquet3d.py``): at 0.5 (the mean of the
#: last stance and the one expected) the walk's stride map has a multiplier of 1.65, its
#: stances grow long and short in turn and the robot fell at 22.3 s; at 0.2 it walked 30 s
#: with its stances drifting longer (0.52 to 0.60 s over the last 6 s); at 0 it walked 30 s
#: at 0.083 m/s, its stances 0.50-0.51 s
STANCE_WEIGHT = 0.0
#: the thesis's swing knee bend [rad]
THESIS_KNEE = math.radians(7.0)
#: the swing knee's bend at mid-stance [rad] (assumed: 35 deg. Measured at 1.5 J over 20 s:
#: with the thesis's 7 deg the swing sole clears the ground by 5 mm, the steps scuff, and the
#: robot fell at 13.0 s; with 25 deg and 35 deg it walked the 20 s, at 35 deg the more
#: regularly)
KNEE = math.radians(35.0)


@dataclass(frozen=True)
class Pacing:
    """(4.22) and its filter: ``r = (phi / phi_0)^2 + (phi' / (omega_0 phi_0))^2``,
    ``tau_r r_f' = r - r_f``."""

    phi_0: float = math.radians(3.5)
    """the rocking's amplitude at which ``r = 1`` [rad] (measured: 3.5-3.7 deg at 1.5 J)"""
    omega_0: float = 2 * math.pi / 1.0
    """the rocking's angular frequency [rad/s] (measured: a 1.0 s cycle at 1.5 J)"""
    tau_r: float = 0.5
    """the filter's time constant [s]: a step's time (half a rocking cycle)"""
    r_max: float = 1.5
    """``r`` is capped here (assumed: steps at most 1.5 times ``A``)"""
    r_min: float = 0.5
    """below this ``r`` the robot does not step; above it ``r`` is mapped to ``(r - r_min) /
    (1 - r_min)`` (assumed: at a third of the rocking's amplitude the swing sole is still on
    the ground, and a step then drags it: measured, a walk that steps from the start of the
    rocking turns 15 deg about the vertical and falls within 4 s)"""

    def __post_init__(self) -> None:
        if not (self.phi_0 > 0 and self.omega_0 > 0 and self.tau_r > 0 and self.r_max > 0):
            raise ControllerError(
                f"pacing phi_0 = {self.phi_0}, omega_0 = {self.omega_0}, tau_r = {self.tau_r}"
                f" and r_max = {self.r_max} must be positive"
            )
        if not 0 <= self.r_min < 1:
            raise ControllerError(f"pacing r_min = {self.r_min} must be in [0, 1)")

    def r(self, phi: float, rate: float) -> float:
        """(4.22) with its dead zone and cap, before the filter."""
        r = (phi / self.phi_0) ** 2 + (rate / (self.omega_0 * self.phi_0)) ** 2
        return min(max(r - self.r_min, 0.0) / (1.0 - self.r_min), self.r_max)


#: the support ankle's damping of the robot's pitch [s] (beyond the thesis; the pelvis's
#: pitch rate is an IMU's reading): the robot on its compliant soles rocks in pitch like an
#: underdamped spring (wood under one sole against gravity: about 460 N m/rad on the robot's
#: 8.7 kg m^2 about the ankle, 7 rad/s), and the ankle's set point moved by ``c theta'``
#: adds ``K_p c`` of damping, half the critical 127 N m s/rad at ``c = 0.04 s``. Measured:
#: a 3 N s forward push at 8 s, without it, pitches the robot onto its toes and it rebounds
#: onto its heels and topples backwards 1.8 s later; with it, the walk goes on (9 forward
#: steps in the 6 s after), and the unpushed 20 s walk is unchanged within 2.3 % in speed
#: (0.0682 against 0.0698 m/s)
PITCH_DAMPING = 0.04


#: the largest turn a step takes [rad] (assumed: 10 deg, a fifth of the hip yaw's 0.8 rad)
MAX_TURN = math.radians(10.0)
#: a walk commanded by speed steps its full step once ``r_f`` is above this (below, the
#: rocking is starting: a fraction ``r_f / STEPPING`` of it), and its speed loop runs only
#: above it (measured at 1.5 J: ``r_f`` settles at 0.66-0.70)
STEPPING = 0.5
#: the leg's length from hip to sole [m] that turns a step length into a step angle
LEG = 0.66


def step_angle(length: float) -> float:
    """The inter-leg angle [rad] of a step ``length`` [m] long on legs :data:`LEG` long."""
    return 2.0 * math.asin(min(max(length, 0.0) / (2.0 * LEG), 0.5))


@dataclass(frozen=True)
class StepShape:
    """What the step does beyond (4.21) (module docstring)."""

    amplitude: float = STEP_AMPLITUDE
    """``A`` [rad]"""
    knee: float = KNEE
    """[rad]"""
    crouch: float = KNEE_BENT
    """both knees' bend beneath the step's [rad] (:meth:`Rotto3D.bent`)"""
    pitch_damping: float = PITCH_DAMPING
    """[s] the support ankle's set point moved by this times the pelvis's pitch rate
    (:data:`PITCH_DAMPING`)"""
    turn: float = 0.0
    """[rad] the heading turned each step, to the left for a positive turn (beyond the
    thesis): the swing hip's yaw goes from 0 to ``turn`` over the stance and the support
    hip's back from ``turn`` to 0, its sole held, so the pelvis turns by ``turn``"""

    def __post_init__(self) -> None:
        if not (0 < self.amplitude < math.radians(40) and 0 <= self.knee < math.radians(60)):
            raise ControllerError(
                f"step amplitude {self.amplitude} rad in (0, 40 deg) and knee bend "
                f"{self.knee} rad in [0, 60 deg)"
            )
        if not 0 <= self.crouch < math.radians(30):
            raise ControllerError(f"crouch {self.crouch} rad in [0, 30 deg)")
        if not 0 <= self.pitch_damping < 1.0:
            raise ControllerError(f"pitch damping {self.pitch_damping} s in [0, 1)")
        if not (math.isfinite(self.turn) and abs(self.turn) <= MAX_TURN):
            raise ControllerError(
                f"turn {self.turn} rad a step: within +-{MAX_TURN:.3g} rad "
                f"({math.degrees(MAX_TURN):.3g} deg)"
            )

    def posture(self, robot: Rotto3D) -> Array:
        """The twelve leg set points the walk starts from: the crouch."""
        return robot.bent(self.crouch)


#: the speed loop sees the pelvis's forward speed low-passed over this [s] (a stride: the
#: speed within a step swings with the rocking)
SPEED_TIME = 1.0
#: the speed loop's integral rate [1/s] on the relative speed error (assumed: a 10 % error
#: moves the step by 3 % a second)
SPEED_RATE = 0.3
#: the step scale's range (the walked step within a factor of two of the command's)
SCALE_RANGE = (0.5, 2.0)
#: the speed loop runs from this time on [s]: the energy set point has ramped up
#: (:data:`RAMP`, 3 s) and the steps come in over the next 3 s (measured at 1.5 J: the
#: speed is within 10 % of its steady value from 6 s); before, the loop would wind up on
#: the start's slowness
LOOP_START = 6.0


class SpeedCommand(Protocol):
    """What the walk takes of a speed command through a library
    (:class:`walking.spatial.library_steps.SpeedPlan`): the segment at a time, the speed at
    a time [m/s], the segments' start times [s] and speeds [m/s], and per segment a library
    step (its ``constraint``, index ``row`` and ``step_length``)."""

    times: Sequence[float]
    speeds: Sequence[float]
    steps: Sequence[Any]

    def segment(self, t: float) -> int: ...

    def speed(self, t: float) -> float: ...


@dataclass
class WalkController:
    """The frontal law, (4.21)-(4.22) and the step shape through the leg position loops
    (:class:`rotto_dyn.hybrid.Controller`). States: the frontal law's (``R`` for the reaching
    law), then the speed loop's filtered speed ``v`` and step scale ``g``, the lean's side,
    ``r_f``, the support side, when it changed and the stance time expected."""

    robot: Rotto3D
    law: FrontalLaw
    constraint: StepConstraint
    pacing: Pacing = field(default_factory=Pacing)
    shape: StepShape = field(default_factory=StepShape)
    schedule_times: tuple[float, ...] = (0.0,)
    """when the energy set point changes [s] (a :class:`walking.setpoints.StepSchedule`'s)"""
    plan: SpeedCommand | None = None
    """a speed command through a library: its steps replace ``constraint`` and the shape's
    amplitude (:class:`walking.spatial.library_steps.SpeedPlan`)"""

    def __post_init__(self) -> None:
        self.sway = Sway.of(self.robot)
        self.n_states = self.law.n_states + 7
        names = self.robot.leg_names
        self.ref_index = {n: names.index(n) for n in names}
        self.sole = {s: self.robot.body.frame_id(f"{s}_sole") for s in ("left", "right")}
        self.hip = {s: self.robot.body.frame_id(f"{s}_hip_pitch") for s in ("left", "right")}
        if self.constraint.amplitude <= 0:
            raise ControllerError("the step constraint needs a positive amplitude")
        #: the constraint scaled to the step amplitude ``A``
        self.scale = self.shape.amplitude / self.constraint.amplitude

    def support_angle(self, q: Array, side: str) -> float:
        """``phi_sagittal`` [rad] of the leg on ``side``: the line from its sole to its hip,
        from the vertical in the robot's sagittal plane, positive with the hip ahead."""
        body = self.robot.body
        pin.framesForwardKinematics(body.model, body.data, q)
        d = body.data.oMf[self.hip[side]].translation - body.data.oMf[self.sole[side]].translation
        yaw = q[3]
        forward = d[0] * math.cos(yaw) + d[1] * math.sin(yaw)
        return math.atan2(forward, d[2])

    def step(self, z: Array) -> tuple[StepConstraint, float]:
        """The constraint in use and the step's inter-leg angle [rad]: with a speed plan,
        the shape of the command's step when the stance began and the command's length
        (times the speed loop's scale, :class:`walking.spatial.library_steps.SpeedPlan`);
        else ``constraint`` and the shape's amplitude (at ``r_f = 1``)."""
        if self.plan is None:
            return self.constraint, self.shape.amplitude
        k = self.plan.segment(float(z[-2]))
        length = self.plan.speed(float(z[-2])) * float(z[-1])  # over the stance expected
        return self.plan.steps[k].constraint, float(z[-6]) * step_angle(length)

    def setpoints(self, t: float, q: Array, v: Array, z: Array) -> Array:
        side = 1.0 if z[-3] > 0 else -1.0
        stance, swing = ("right", "left") if side > 0 else ("left", "right")
        r_f = min(max(float(z[-4]), 0.0), self.pacing.r_max)
        constraint, amplitude = self.step(z)
        # (4.22) sizes the step; a speed command sizes it itself, and r_f only brings it in
        A = r_f * amplitude if self.plan is None else min(1.0, r_f / STEPPING) * amplitude
        p = min(1.0, max(0.0, (t - float(z[-2])) / float(z[-1])))
        ref = np.zeros(len(self.robot.leg_names))
        k0 = self.shape.crouch
        # the support leg sweeps forward, its sole flat, the pelvis level
        phi1 = -A / 2 + A * p
        ref[self.ref_index[f"{stance}_hip_pitch"]] = phi1 - k0 / 2
        ref[self.ref_index[f"{stance}_knee_pitch"]] = k0
        ref[self.ref_index[f"{stance}_ankle_pitch"]] = (
            -phi1 - k0 / 2 + self.shape.pitch_damping * float(v[4])
        )
        # the swing leg: (4.21) on the support angle, its knee bent mid-stance
        k = r_f * amplitude / constraint.amplitude
        phi2 = k * constraint(phi1 / k)[0] if k > 0 else 0.0
        bend = k0 + self.shape.knee * math.sin(math.pi * p) * min(r_f, 1.0)
        hip = phi1 - phi2 - bend / 2
        ref[self.ref_index[f"{swing}_hip_pitch"]] = hip
        ref[self.ref_index[f"{swing}_knee_pitch"]] = bend
        ref[self.ref_index[f"{swing}_ankle_pitch"]] = -(hip + bend)
        if self.shape.turn:  # the swing foot placed turned, the support hip turning back
            ref[self.ref_index[f"{swing}_hip_yaw"]] = self.shape.turn * p
            ref[self.ref_index[f"{stance}_hip_yaw"]] = self.shape.turn * (1.0 - p)
        return self.sway.apply(ref, self.law.alpha(t, q, v, z, 1.0 if z[-5] > 0 else -1.0))

    @property
    def gains(self) -> LegGains:
        """The loops' gains (:class:`walking.spatial.robot.LoopController`): the robot's."""
        return self.robot.gains

    leg_setpoints = setpoints

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return loop_torques(self.robot, self.setpoints(t, q, v, z), q, v)

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        r = self.pacing.r(frontal_angle(q), frontal_rate(v))
        dr = (r - float(z[-4])) / self.pacing.tau_r
        return np.concatenate(
            [self.law.dz(t, q, v, z), self._speed_loop(t, q, v, z), [0.0, dr, 0.0, 0.0, 0.0]]
        )

    def _speed_loop(self, t: float, q: Array, v: Array, z: Array) -> list[float]:
        """``v'`` and ``g'`` of the plan's loop (:class:`walking.spatial.library_steps.SpeedPlan`);
        zeros without a plan."""
        if self.plan is None:
            return [0.0, 0.0]
        yaw = float(q[3])
        forward = float(v[0]) * math.cos(yaw) + float(v[1]) * math.sin(yaw)
        dv = (forward - float(z[-7])) / SPEED_TIME
        dg = 0.0
        if t >= LOOP_START and float(z[-4]) > STEPPING:  # the robot steps: the loop runs
            want = self.plan.speed(t)
            dg = SPEED_RATE * (want - float(z[-7])) / want
            g = float(z[-6])
            if (g <= SCALE_RANGE[0] and dg < 0) or (g >= SCALE_RANGE[1] and dg > 0):
                dg = 0.0
        return [dv, dg]

    def start(self, t: float = 0.0, H0: float = 0.0) -> Array:
        """The states at the start: the law's, ``r_f = 0``, the right side supporting since
        ``t``, a stance of :data:`walking.spatial.frontal.HALF_SWING` expected."""
        return np.concatenate([self.law.start(t, H0), [0.0, 1.0, 1.0, 0.0, 1.0, t, HALF_SWING]])

    def support_guard(self) -> Guard:
        """The support changes side when ``phi`` passes :data:`SWAP` beyond zero on the other
        side, a stance lasting at least ``STANCE[0]`` (a latch: near ``phi = 0`` the robot
        stands on both soles, and ``phi``'s sign alone would switch the legs' programs back
        and forth; measured without the shortest stance, a wobble on both soles swapped the
        support every 10-20 ms and the robot fell)."""

        def fn(t: float, q: Array, v: Array, z: Array) -> float:
            if t - float(z[-2]) < STANCE[0]:  # a stance lasts at least this
                return SWAP
            return (1.0 if z[-3] > 0 else -1.0) * frontal_angle(q) + SWAP

        def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
            z = np.asarray(z, float).copy()
            z[-3] = -1.0 if z[-3] > 0 else 1.0
            last = min(max(t - float(z[-2]), STANCE[0]), STANCE[1])
            z[-1] = float(z[-1]) + STANCE_WEIGHT * (last - float(z[-1]))
            z[-2] = t
            return Reset("walk", q, v, z)

        return Guard("support", fn, direction=-1.0, reset=reset)

    def guards(self) -> tuple[Guard, Guard]:
        """The latches the controller needs from the simulator."""
        return self.support_guard(), self.lean_guard()

    def lean_guard(self) -> Guard:
        """The side the frontal law takes for ``sign(phi)`` changes when ``phi`` passes
        :data:`LEAN_SWAP` beyond zero (a latch: where a landing stalls the rocking on both
        soles, ``phi``'s sign flips back and forth and with it the lean, faster than the
        integrator can follow)."""

        def fn(t: float, q: Array, v: Array, z: Array) -> float:
            return (1.0 if z[-5] > 0 else -1.0) * frontal_angle(q) + LEAN_SWAP

        def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
            z = np.asarray(z, float).copy()
            z[-5] = -1.0 if z[-5] > 0 else 1.0
            return Reset("walk", q, v, z)

        return Guard("lean", fn, direction=-1.0, reset=reset)


def controller(
    robot: Rotto3D,
    Hs: float | Callable[[float], float],
    law: str = "reaching",
    gamma: float = GAMMA,
    constraint: StepConstraint | None = None,
    pacing: Pacing | None = None,
    shape: StepShape | None = None,
    plan: SpeedCommand | None = None,
) -> WalkController:
    """The walk's controller, the frontal energy set point ``Hs`` [J] (a number, reached
    along a :data:`RAMP` from 0, or a function of time), the frontal ``law`` of
    :data:`walking.spatial.frontal.LAWS`. The default is the reaching law: measured on the
    20 s walk at 1.5 J, under the thesis's proportional laws the stepping feeds the rocking
    faster than their lean, bounded by the energy error, takes it out: the energy climbs to
    a mean of 1.86 J under (3.83) and 1.99 J under (3.80)-(3.81), and the robot falls
    sideways at 16.8 s and 16.6 s. With a speed ``plan`` its first step is the constraint
    (:class:`walking.spatial.library_steps.SpeedPlan`)."""
    shape = shape or StepShape()
    if plan is not None:
        constraint = plan.steps[0].constraint
    c = constraint or reduced_constraint(shape.amplitude)
    law_ = frontal_law(robot, setpoint(Hs, RAMP), law, gamma, shape.posture(robot))
    times = tuple(Hs.times) if isinstance(Hs, StepSchedule) else (0.0,)
    return WalkController(robot, law_, c, pacing or Pacing(), shape, times, plan)


@dataclass(frozen=True)
class Push:
    """A horizontal impulse [N s] at the torso's centre of mass at time ``t`` [s], in the
    direction ``direction`` [deg] from the robot's heading at that instant (0 forward, 90 to
    its left)."""

    t: float
    impulse: float
    direction: float = 0.0

    def __post_init__(self) -> None:
        if not (self.t > 0 and math.isfinite(self.t)):
            raise ControllerError(f"push at t = {self.t} s: the time must be positive, finite")
        if not (math.isfinite(self.impulse) and math.isfinite(self.direction)):
            raise ControllerError(
                f"push of {self.impulse} N s towards {self.direction} deg: must be finite"
            )

    def vector(self, yaw: float) -> Array:
        """The impulse in world axes [N s] for a robot heading ``yaw`` [rad]."""
        a = yaw + math.radians(self.direction)
        return self.impulse * np.array([math.cos(a), math.sin(a), 0.0])


def parse_push(text: str) -> Push:
    """``"T:N"`` (forward) or ``"T:N:DEG"``: ``N`` [N s] at ``T`` [s], ``DEG`` from the
    heading (90 to the robot's left)."""
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        values = [float(x) for x in parts]
    except ValueError:
        raise ControllerError(
            f"push {text!r}: write 'T:N' or 'T:N:DEG' (time [s], impulse [N s], direction "
            "[deg] from the heading, 90 to the left), e.g. '8:5' or '8:3:90'"
        ) from None
    return Push(*values)


def pushed(robot: Rotto3D, q: Array, v: Array, impulse: Array) -> Array:
    """The velocity after an impulse ``impulse`` [N s] (world axes) at the torso's centre
    of mass, through the robot's inertia: ``v + M^-1 J^T P``, ``J`` the point's linear
    Jacobian. The ground's reaction over the push's instant is left out (a compliant
    ground's forces are bounded, so they give no impulse)."""
    body = robot.body
    fid = body.frame_id("torso")
    J = pin.computeFrameJacobian(body.model, body.data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    R = body.data.oMf[fid].rotation
    a = R @ robot.robot.link_inertias["torso"].lever
    J_point = J[:3] - np.cross(a, J[3:].T).T  # v_point = v_frame + w x a
    return np.asarray(v + np.linalg.solve(body.mass_matrix(q), J_point.T @ impulse))


def push_guard(robot: Rotto3D, push: Push, k: int = 0) -> Guard:
    """A guard at ``push.t`` whose reset is the push (:func:`pushed`), named ``push<k>``; once
    fired it stays positive (the run restarts at ``push.t``, where ``push.t - t`` would fire
    again). Build one per run."""
    fired = [False]

    def fn(t: float, q: Array, v: Array, z: Array) -> float:
        return 1.0 if fired[0] else push.t - t

    def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
        fired[0] = True
        return Reset("walk", q, pushed(robot, q, v, push.vector(float(q[3]))), z)

    return Guard(f"push{k}", fn, direction=-1.0, reset=reset)


def check_pushes(pushes: Sequence[Push], duration: float, mass: float) -> None:
    """Pushes must fall inside the walk and be pushes, not crashes, on a robot of ``mass``
    [kg] (:data:`walking.pushes.MAX_PUSH_SPEED`)."""
    for p in pushes:
        if p.t >= duration:
            raise ControllerError(f"push at t = {p.t} s is after the walk's end ({duration} s)")
        why = push_problem(p.impulse, mass)
        if why is not None:
            raise ControllerError(why)


def walk(
    robot: Rotto3D,
    Hs: float | Callable[[float], float],
    duration: float,
    law: str = "reaching",
    gamma: float = GAMMA,
    constraint: StepConstraint | None = None,
    pacing: Pacing | None = None,
    shape: StepShape | None = None,
    settings: SimulationSettings | None = None,
    pushes: Sequence[Push] = (),
    progress: Callable[[float], None] | None = None,
    resume: SimLog | None = None,
    plan: SpeedCommand | None = None,
) -> WalkRun:
    """ROTTO walking in 3-D on rotto's ground for ``duration`` [s] from standing still
    (:func:`controller`), pushed by ``pushes``; simulated in pieces of :data:`CHUNK`
    seconds, ``progress(t)`` called after each.

    ``resume``: the log of an interrupted walk of the same request
    (:class:`~walking.sagittal.walk.WalkInterrupted` carries it), continued from its end
    and not walked again; the result is the uninterrupted walk's, sample for sample.

    Raises:
        WalkInterrupted: Ctrl-C or SIGTERM, with the pieces walked so far.
    """
    if not duration > 0:
        raise ControllerError(f"duration {duration} s must be positive")
    check_pushes(pushes, duration, robot.mass)
    ctrl = controller(robot, Hs, law, gamma, constraint, pacing, shape, plan)
    t0 = 0.0 if resume is None else float(resume.t[-1])
    # a push before the resumed piece is in its state already; the others keep their names
    kicks = tuple(push_guard(robot, p, k) for k, p in enumerate(pushes) if p.t > t0)
    mode = Mode(
        "walk",
        robot.body,
        ctrl,
        (fall_guard(robot), *ctrl.guards(), *kicks),
        external=robot.contact,
    )
    q = robot.equilibrium(ctrl.shape.posture(ctrl.robot))
    s = settings or default_settings()
    start = (q, np.zeros(robot.body.nv), ctrl.start())
    log = _in_pieces({"walk": mode}, start, duration, s, pushes, progress, resume)
    return measure(robot, log, ctrl, pushes)


#: a walk is simulated in pieces of this many seconds: where it can resume from [s]
CHUNK = 1.0
#: no piece ends closer than this to a push [s] (a push guard at a piece's very end)
CUT_CLEAR = 1e-3


def _in_pieces(
    modes: dict[str, Mode],
    start: tuple[Array, Array, Array],
    duration: float,
    s: SimulationSettings,
    pushes: Sequence[Push],
    progress: Callable[[float], None] | None,
    resume: SimLog | None,
) -> SimLog:
    """The walk simulated from ``start`` (or from the end of ``resume``) to ``duration`` in
    pieces ending every :data:`CHUNK` seconds, joined into one log."""
    from walking.sagittal.walk import WalkInterrupted

    grid = np.arange(CHUNK, duration, CHUNK).tolist()
    cuts = [c for c in grid if all(abs(c - p.t) > CUT_CLEAR for p in pushes)] + [duration]
    (q, v, z), mode, t0 = start, "walk", 0.0
    logs: list[SimLog] = []
    if resume is not None:
        t0 = float(resume.t[-1])
        if t0 not in cuts or resume.status != "completed":
            raise ControllerError(
                f"the walk to resume ends at t = {t0:g} s ({resume.status}), not at the end "
                f"of a piece of this walk (every {CHUNK:g} s)"
            )
        logs.append(resume)
        q, v, z, mode = resume.q[-1], resume.v[-1], resume.z[-1], resume.mode[-1]
        if progress is not None:
            progress(t0)
    try:
        for t_end in (c for c in cuts if c > t0):
            log = simulate(modes, mode, q, v, t_end, z0=z, settings=s, t0=t0)
            logs.append(log)
            if progress is not None:
                progress(float(log.t[-1]))
            if log.status != "completed":
                break
            q, v, z, mode = log.q[-1], log.v[-1], log.z[-1], log.mode[-1]
            t0 = t_end
    except KeyboardInterrupt as stop:
        raise WalkInterrupted(join_pieces(logs) if logs else None, stop) from None
    return join_pieces(logs)


def join_pieces(logs: Sequence[SimLog]) -> SimLog:
    """One log of consecutive pieces, each starting where the one before ended (its first
    sample, a repeat of that end, dropped); status and message of the last piece."""
    first, last = logs[0], logs[-1]
    keep = [slice(None), *[slice(1, None)] * (len(logs) - 1)]

    def cat(key: str) -> Array:
        return np.concatenate([getattr(lg, key)[k] for lg, k in zip(logs, keep, strict=True)])

    bodies = {name: b for lg in logs for name, b in lg.bodies.items()} or first.bodies
    return SimLog(
        t=cat("t"),
        q=cat("q"),
        v=cat("v"),
        tau=cat("tau"),
        z=cat("z"),
        energy=cat("energy"),
        mode=[m for lg, k in zip(logs, keep, strict=True) for m in lg.mode[k]],
        events=[e for lg in logs for e in lg.events],
        status=last.status,
        message=last.message,
        wall_s=sum(lg.wall_s for lg in logs),
        rhs_evals=sum(lg.rhs_evals for lg in logs),
        extras=dict(last.extras),
        bodies=bodies,
    )


@dataclass(frozen=True)
class Step:
    """One support change of a walk."""

    t: float
    """when [s]"""
    side: str
    """the new support foot"""
    x: float
    """where it stands [m], along x"""
    length: float
    """how far ahead of the previous support foot [m]"""
    lift: float
    """the swing sole's largest clearance over the stance before [m] (its lowest point)"""
    knee: float
    """the swing knee's largest bend over the stance before [rad]"""


@dataclass(frozen=True)
class WalkRun:
    """A 3-D walk and its measures (section 5.4.2's)."""

    log: SimLog
    steps: list[Step]
    setpoint: Callable[[float], float]
    """the energy set point [J] against time"""
    H: Array
    """[J] per sample"""
    normal: Array
    """vertical reactions [N], ``(samples, 2)``: left, right"""
    com: Array
    """centre of mass [m], ``(samples, 3)``"""
    cop: Array
    """centre of pressure of both soles (the ZMP on flat ground) [m], ``(samples, 2)``, NaN
    off the ground or where the forces come from another engine"""
    support_angle: Array
    """the support leg's sagittal angle [rad] per sample"""
    pushes: tuple[Push, ...] = ()
    constraint: str = ""
    """where the step's ``f`` comes from"""
    schedule_times: tuple[float, ...] = (0.0,)
    """when the energy set point changes [s]"""

    @property
    def forward_steps(self) -> list[Step]:
        """The steps that put the new support foot ahead: more than :data:`FORWARD` [m]."""
        return [s for s in self.steps if s.length > FORWARD]

    def speed(self, since: float = 0.0) -> float:
        """Mean forward speed of the centre of mass from ``since`` to the end [m/s]."""
        speed = self.window_speed(max(since, 0.0), float(self.log.t[-1]))
        return 0.0 if speed is None else speed

    def window_speed(self, a: float, b: float) -> float | None:
        """The centre of mass's mean forward speed from ``a`` to ``b`` [m/s] (None outside
        the run, or over no time)."""
        t = self.log.t
        if a < 0 or b > t[-1] or a > b:
            return None
        i, j = int(np.searchsorted(t, a)), int(np.searchsorted(t, b))
        return float((self.com[j, 0] - self.com[i, 0]) / (t[j] - t[i])) if t[j] > t[i] else None


#: a step moves the support foot forward by more than this [m]
FORWARD = 0.01


def measure(
    robot: Rotto3D, log: SimLog, controller: WalkController, pushes: Sequence[Push] = ()
) -> WalkRun:
    """The measures of a walk's log (pushed by ``pushes``); the vertical reactions are the
    log's own where it has them (``extras["normal"]``, another engine's ground), else rotto's
    ground's."""
    body = robot.body
    given = log.extras.get("normal")
    n = len(log.t)
    H = np.zeros(n)
    normal, com, cop = np.zeros((n, 2)), np.zeros((n, 3)), np.full((n, 2), np.nan)
    low = np.zeros((n, 2))
    support = np.zeros(n)
    for k, (q, v, z) in enumerate(zip(log.q, log.v, log.z, strict=True)):
        H[k] = robot.energy(q, v)
        feet = robot.contact.feet(q, v)
        for i, side in enumerate(("left", "right")):
            normal[k, i] = feet[side].force[2]
            low[k, i] = float(feet[side].points[:, 2].min())
        if given is not None:
            normal[k] = np.asarray(given)[k]
        elif normal[k].sum() > 0:
            pts = np.concatenate([feet[s].points for s in ("left", "right")])
            fz = np.concatenate([feet[s].forces[:, 2] for s in ("left", "right")])
            cop[k] = (fz @ pts[:, :2]) / fz.sum()
        com[k] = body.com(q)
        support[k] = controller.support_angle(q, "right" if z[-3] > 0 else "left")
    knees = {s: body.idx_q(f"{s}_knee_pitch") for s in ("left", "right")}
    steps: list[Step] = []
    changes = [e.t for e in log.events if e.guard == "support"]
    start, side = 0.0, "right"
    x_prev = float(body.frame_placement(log.q[0], "right_sole").translation[0])
    for tc in changes:
        new = "left" if side == "right" else "right"
        k = min(int(np.searchsorted(log.t, tc)), n - 1)
        x = float(body.frame_placement(log.q[k], f"{new}_sole").translation[0])
        span = (log.t >= start) & (log.t <= tc)
        i = 0 if new == "left" else 1
        lift = float(low[span, i].max()) if span.any() else 0.0
        knee = float(log.q[span, knees[new]].max()) if span.any() else 0.0
        steps.append(Step(tc, new, x, x - x_prev, lift, knee))
        start, side, x_prev = tc, new, x
    return WalkRun(
        log,
        steps,
        controller.law.Hs,
        H,
        normal,
        com,
        cop,
        support,
        tuple(pushes),
        controller.constraint.source,
        controller.schedule_times,
    )


#: a push's effect is measured over this long before and after it [s]
PUSH_WINDOW = 3.0


def push_outcomes(run: WalkRun) -> list[dict[str, Any]]:
    """Per push: its time [s], impulse [N s] and direction [deg]; whether the robot fell
    after it (and how long after); the forward steps taken after it; the heading at it
    [deg]; and the forward speed over :data:`PUSH_WINDOW` before it and over the window
    that starts one window after it [m/s] (None where the run does not cover it)."""
    rows = []
    t, log = run.log.t, run.log
    fell = log.status == "terminated"
    for p in run.pushes:
        row: dict[str, Any] = {"t_s": p.t, "impulse_N_s": p.impulse, "direction_deg": p.direction}
        if t[-1] <= p.t:
            row.update(outcome="not reached")
            rows.append(row)
            continue
        k = int(np.searchsorted(t, p.t))
        yaw = float(log.q[k, 3])
        row["steps_after"] = sum(1 for s in run.forward_steps if s.t > p.t)
        before = run.window_speed(p.t - PUSH_WINDOW, p.t)
        after = run.window_speed(p.t + PUSH_WINDOW, p.t + 2 * PUSH_WINDOW)
        row.update(speed_before_m_s=before, speed_after_m_s=after, heading_deg=math.degrees(yaw))
        if fell:
            row.update(outcome="fell", fell_after_s=float(t[-1] - p.t))
        else:
            row.update(outcome="walked on")
        rows.append(row)
    return rows


#: a schedule's segment is measured over its last this many seconds [s] (measured at 1.5 J
#: from standing: the steps reach their length about 6.5 s in, 3.5 s after the first step)
SEGMENT_WINDOW = 3.0


def segments(run: WalkRun) -> list[dict[str, Any]]:
    """Per energy set point of the schedule (from its time to the next one's, or the run's
    end): the set point [J], and over the segment's last :data:`SEGMENT_WINDOW` seconds (or
    its second half, if shorter; the walk has settled there) the forward speed [m/s], the
    mean energy [J] and the forward steps' mean length [m] (None without steps there)."""
    t_end = float(run.log.t[-1])
    edges = [*run.schedule_times, math.inf]
    rows = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if a >= t_end:
            break
        b = min(b, t_end)
        mid = max(0.5 * (a + b), b - SEGMENT_WINDOW)
        k = (run.log.t >= mid) & (run.log.t <= b)
        lengths = [s.length for s in run.forward_steps if mid <= s.t <= b]
        rows.append(
            {
                "from_s": a,
                "to_s": b,
                "window_s": mid,
                "setpoint_J": run.setpoint(mid),
                "speed_m_s": run.window_speed(mid, b),
                "mean_energy_J": float(run.H[k].mean()) if k.any() else None,
                "step_length_m": float(np.mean(lengths)) if lengths else None,
            }
        )
    return rows


#: a walk commanded by speed tracks it within this, relative (project issue 27)
TRACKING = 0.20


def speed_tracking(run: WalkRun, plan: SpeedCommand) -> list[dict[str, Any]]:
    """Per speed of ``plan``'s command (from its time to the next one's, or the run's end):
    the speed commanded and the one walked over the segment's last :data:`SEGMENT_WINDOW`
    seconds (or its second half, if shorter) [m/s], their relative difference and whether
    it is within :data:`TRACKING`; the library step the segment took."""
    t_end = float(run.log.t[-1])
    edges = [*plan.times, math.inf]
    rows = []
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        if a >= t_end:
            break
        b = min(b, t_end)
        mid = max(0.5 * (a + b), b - SEGMENT_WINDOW)
        walked = run.window_speed(mid, b)
        want = plan.speeds[k]
        error = None if walked is None else (walked - want) / want
        lengths = [s.length for s in run.forward_steps if mid <= s.t <= b]
        rows.append(
            {
                "from_s": a,
                "to_s": b,
                "window_s": mid,
                "commanded_m_s": want,
                "speed_m_s": walked,
                "error": error,
                "tracked": error is not None and abs(error) <= TRACKING,
                "step_length_m": float(np.mean(lengths)) if lengths else None,
                "library_step": plan.steps[k].row["key"],
                "library_step_length_m": plan.steps[k].step_length,
            }
        )
    return rows


#: section 5.4.2's figures of the robot: a 9 cm step, the swing foot 3 cm up, the knee bent
#: 7 deg, the support leg 3 deg from the vertical, up to 0.5 km/h
THESIS = {
    "step_length_m": 0.09,
    "foot_lift_m": 0.03,
    "knee_deg": math.degrees(THESIS_KNEE),
    "support_leg_deg": 3.0,
    "speed_km_h": 0.5,
}
#: the steady part of a walk: its second half
STEADY = 0.5


def _yaw_rate(log: SimLog, since: float) -> float:
    """The heading's mean rate from ``since`` to the end [deg/s] (0 over no time)."""
    if not len(log.t) or log.t[-1] <= since:
        return 0.0
    i = int(np.searchsorted(log.t, since))
    return math.degrees(float(log.q[-1, 3] - log.q[i, 3]) / float(log.t[-1] - log.t[i]))


def summary(run: WalkRun, engine: str, wall_s: float) -> dict[str, Any]:
    """The walk's measures (a fall is a status), over its steady second half."""
    log = run.log
    T = float(log.t[-1]) if len(log.t) else 0.0
    since = STEADY * T
    late = [s for s in run.forward_steps if s.t >= since]
    k = log.t >= since
    fell = log.status == "terminated"
    m: dict[str, Any] = {
        "engine": engine,
        "status": "fell" if fell else ("walking" if log.status == "completed" else log.status),
        "message": log.message,
        "duration_s": T,
        "wall_s": wall_s,
        "support_changes": len(run.steps),
        "forward_steps": len(run.forward_steps),
        "distance_m": float(run.com[-1, 0] - run.com[0, 0]) if len(log.t) else 0.0,
        "steady_from_s": since,
        "speed_m_s": run.speed(since),
        "yaw_end_deg": math.degrees(float(log.q[-1, 3])) if len(log.t) else 0.0,
        "yaw_rate_deg_s": _yaw_rate(log, since),
        "max_frontal_deg": math.degrees(float(np.max(np.abs(log.q[k, 5])))) if k.any() else 0.0,
        "support_leg_deg": math.degrees(float(np.max(np.abs(run.support_angle[k]))))
        if k.any()
        else 0.0,
        "mean_energy_J": float(run.H[k].mean()) if k.any() else math.nan,
        "peak_normal_N": float(run.normal.max()) if len(log.t) else 0.0,
    }
    if run.pushes:
        m["pushes"] = push_outcomes(run)
    if len(run.schedule_times) > 1:
        m["segments"] = segments(run)
    if late:
        m.update(
            step_length_m=float(np.mean([s.length for s in late])),
            step_time_s=float(np.mean(np.diff([s.t for s in late]))) if len(late) > 1 else None,
            foot_lift_m=float(np.mean([s.lift for s in late])),
            knee_deg=math.degrees(float(np.mean([s.knee for s in late]))),
        )
    return m


def thesis_rows(m: dict[str, Any]) -> list[dict[str, Any]]:
    """Ours beside section 5.4.2's figures, each with its relative difference."""
    ours = {
        "step_length_m": m.get("step_length_m"),
        "foot_lift_m": m.get("foot_lift_m"),
        "knee_deg": m.get("knee_deg"),
        "support_leg_deg": m.get("support_leg_deg"),
        "speed_km_h": 3.6 * m["speed_m_s"],
    }
    rows = []
    for key, ref in THESIS.items():
        value = ours[key]
        diff = None if value is None else (value - ref) / ref
        if diff is None:
            verdict = "not measured"
        elif key == "speed_km_h":  # the thesis gives the top of a range: "up to"
            verdict = "agrees" if abs(diff) <= AGREES else ("below" if diff < 0 else "above")
        else:
            verdict = "agrees" if abs(diff) <= AGREES else "differs"
        rows.append(
            {
                "quantity": key,
                "ours": value,
                "thesis": ref,
                "difference": diff,
                "verdict": verdict,
                "why": THESIS_WHY.get(key, "") if verdict != "agrees" else "",
            }
        )
    return rows


#: a walk's figure agrees with the thesis's within this, relative
AGREES = 0.30
#: why a figure may differ from the thesis's, where it is known (measured, see the constants)
THESIS_WHY = {
    "knee_deg": "the walk bends the swing knee 35 deg (KNEE): with the thesis's 7 deg the swing"
    " sole clears the ground by 5 mm, the steps scuff and the robot fell at 13.0 s",
}
