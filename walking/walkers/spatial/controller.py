"""The controller of ROTTO's 3-D walk (section 5.4.2): the sagittal step paced by the
frontal rocking.

The frontal plane leads: the robot rocks from sole to sole under a frontal energy law
(:mod:`walking.walkers.spatial.frontal`), and the sagittal step follows the synchronisation law
(4.21)-(4.22):

* ``alpha_sagittal = r f(phi_sagittal)``: the inter-leg angle, ``f`` a ballistic step's
  constraint (:mod:`walking.walkers.sagittal.constraint`, default the reduced five-mass biped's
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
:class:`walking.walkers.spatial.robot.LegGains`.

``f`` may also come from ROTTO's own ballistic step, the DOF ladder's 14- or 15-DOF one
(:func:`walking.walkers.sagittal.constraint.rotto_step_constraint`), or from any gait file of a
planar biped.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from rotto_dyn.hybrid import Guard, Reset
from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.setpoints import StepSchedule
from walking.walkers.sagittal.constraint import StepConstraint, reduced_constraint
from walking.walkers.spatial.frontal import (
    GAMMA,
    HALF_SWING,
    FrontalLaw,
    frontal_angle,
    frontal_law,
    frontal_rate,
    loop_torques,
    setpoint,
)
from walking.walkers.spatial.robot import KNEE_BENT, LegGains, Rotto3D, Sway

#: the thesis's step amplitude [rad]: a 9 cm step on ROTTO's 0.66 m hip-to-sole legs,
#: ``2 asin(0.045 / 0.66)``
THESIS_AMPLITUDE = 2.0 * math.asin(0.045 / 0.66)  # = step_angle(0.09)
#: the step amplitude ``A`` [rad]: 0.6 of the thesis's, a 5.4 cm step (the thesis's 9 cm
#: made the robot fall sideways: BENCHMARKS.md, "The walks' constants: the measurements behind
#: them")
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
#: each support change; 0: it stays at :data:`walking.walkers.spatial.frontal.HALF_SWING`
#: (a clock that follows the last stance makes the stride map unstable:
#: BENCHMARKS.md, "The walks' constants: the measurements behind them")
STANCE_WEIGHT = 0.0
#: the thesis's swing knee bend [rad]
THESIS_KNEE = math.radians(7.0)
#: the swing knee's bend at mid-stance [rad] (assumed: 35 deg; with the thesis's 7 deg the
#: steps scuff: BENCHMARKS.md, "The walks' constants: the measurements behind them")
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
#: adds ``K_p c`` of damping, half the critical 127 N m s/rad at ``c = 0.04 s`` (what it
#: does to a push and to the unpushed walk: BENCHMARKS.md, "The walks' constants: the measurements
#: behind them")
PITCH_DAMPING = 0.04


#: the largest turn a step takes [rad] (assumed: 10 deg, a fifth of the hip yaw's 0.8 rad)
MAX_TURN = math.radians(10.0)
#: a walk commanded by speed steps its full step once ``r_f`` is above this (below, the
#: rocking is starting: a fraction ``r_f / STEPPING`` of it), and its speed loop runs only
#: above it (below where ``r_f`` settles: BENCHMARKS.md, "The walks' constants: the measurements
#: behind them")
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
#: (:data:`RAMP`, 3 s) and the steps come in over the next 3 s; before, the loop would wind
#: up on the start's slowness (BENCHMARKS.md, "The walks' constants: the measurements behind them")
LOOP_START = 6.0


class SpeedCommand(Protocol):
    """What the walk takes of a speed command through a library
    (:class:`walking.walkers.spatial.library_steps.SpeedPlan`): the segment at a time, the speed at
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
    amplitude (:class:`walking.walkers.spatial.library_steps.SpeedPlan`)"""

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
        (times the speed loop's scale, :class:`walking.walkers.spatial.library_steps.SpeedPlan`);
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
        """The loops' gains (:class:`walking.walkers.spatial.robot.LoopController`): the robot's."""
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
        """``v'`` and ``g'`` of the plan's loop
        (:class:`walking.walkers.spatial.library_steps.SpeedPlan`);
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
        ``t``, a stance of :data:`walking.walkers.spatial.frontal.HALF_SWING` expected."""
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
    :data:`walking.walkers.spatial.frontal.LAWS`. The default is the reaching law: measured on the
    20 s walk at 1.5 J, under the thesis's proportional laws the stepping feeds the rocking
    faster than their lean, bounded by the energy error, takes it out: the energy climbs to
    a mean of 1.86 J under (3.83) and 1.99 J under (3.80)-(3.81), and the robot falls
    sideways at 16.8 s and 16.6 s. With a speed ``plan`` its first step is the constraint
    (:class:`walking.walkers.spatial.library_steps.SpeedPlan`)."""
    shape = shape or StepShape()
    if plan is not None:
        constraint = plan.steps[0].constraint
    c = constraint or reduced_constraint(shape.amplitude)
    law_ = frontal_law(robot, setpoint(Hs, RAMP), law, gamma, shape.posture(robot))
    times = tuple(Hs.times) if isinstance(Hs, StepSchedule) else (0.0,)
    return WalkController(robot, law_, c, pacing or Pacing(), shape, times, plan)
