"""The walking controller of section 5.3: position loops on every joint but the passive
support, the knee function (4.16), the step constraint (4.17), the body set point (4.18)
and an energy law on it ((4.19)-(4.20), or the set-point-reaching law of this module).

Coordinates: the five-mass stance model's ``q = [pivot, stance knee, stance hip, swing
hip, swing knee]``. Angles of lines and links from the vertical are positive with their
upper end ahead (x forward); the stance shank's is ``q0``, the stance thigh's ``q0 + q1``,
the torso's ``q0 + q1 + q2``, the swing thigh's ``+ q3`` more and the swing shank's
``+ q4`` more. Knee flexion (a bent knee, the knee ahead of the hip-foot line) is
``kappa1 = -q1`` on the stance leg and ``kappa2 = q4`` on the swing leg; the thesis's knee
angle is ``phi_k = pi - kappa`` (``pi``: straight). A knee with ``kappa < 0`` is
hyper-extended.

The thesis's quantities in these coordinates:

* ``phi1``, the support-leg angle (foot to hip), and its rate ``omega1``;
* ``phi2 = -(q2 + q3)``, the inter-link angle between the thighs, positive with the swing
  thigh ahead;
* (4.16) ``kappa1s = 0`` (``phi_k1s = pi``); ``kappa2s = kappa_max`` while
  ``omega1 phi2 <= 0`` (the swing leg behind on a forward step), else
  ``kappa_max (A - |phi2|) / A``, straight again at ``|phi2| = A``. Here ``phi2`` is read as
  the inter-leg angle the constraint asks for, ``f_sri(phi1)``: with the measured
  inter-thigh angle, which (4.17) itself moves with the knee, (4.16) and (4.17) would form
  an algebraic loop (at mid-step (4.17) puts the thighs ``1.1 kappa_max / 2 = 22 deg``
  apart, beyond ``A = 20 deg``, where (4.16) straightens the knee, which closes them
  again);
* (4.17) ``phi2s = f_sri(phi1) + c kappa2s / 2`` with ``c = 1.1`` forward and ``0.9``
  backward: with equal thigh and shank the thigh leads the hip-foot line by half the
  knee flexion, so ``f_sri`` (an angle between leg lines) becomes one between thighs;
* (4.18) the torso relative to the stance thigh, ``q2s = -phi2 / 2 + u``: at ``u = 0`` it
  bisects the thighs; ``u`` leans it forward (the thesis's ``-Delta phi_4s``, its
  ``phi_4`` counted the other way);
* (4.20) ``u = -gamma (H - H_s) Delta_max sign(omega1)`` (the sign smoothed:
  :data:`SIGN_WIDTH`), limited to ``+-Delta_max``: a
  forward lean while the energy is short on a forward step.

The swing hip's set point is the inter-thigh one, ``q3s = -phi2s - q2`` (measured ``q2``),
so the swing leg follows the constraint whatever the torso does. Each actuated joint has a
PD loop (3.74) with the set point's rate in its D term, a torque limit (3.75) and the torque
lag of section 4.4 (:class:`walking.actuators.TorqueLoop`): controller states
``z = [M, dM/dt]`` per actuated joint in the order stance knee, stance hip, swing hip,
swing knee, then the energy law's integral.

The energy ``H`` (:attr:`WalkParameters.energy`). The reduced mechanism of Fig. 5.14 b is
this one with the knees slaved to (4.16); its total energy ``H = T + V`` is taken as the
five-mass mechanism's (the default, ``"full"``: every link's motion, the knees' too), with
``V`` counted from standing upright at rest (all joints at 0), so ``H = 0`` standing still.
The thesis states the energy's zero nowhere. The swing leg's motion, which the loops
drive, is part of it: ``H`` swings by about 8 J within a 0.47 s step. The alternative,
``"reduced"``, freezes the posture: ``H = I_O(q) omega1^2 / 2 + V(q) - V_standing``
(``I_O`` the frozen robot's inertia about the foot); measured, with it the thesis's law at
1 J walks 9 steps and falls at 4.9 s (a slow drift of the step).

The set-point-reaching law (``law="integral"``, beyond the thesis): with impact losses
and the loops' own work a proportional law settles wherever the energy put in over a step
equals what the step loses, away from its set point (here above it: the swing leg's motion
is part of ``H``). This one keeps (4.20) but on a reference ``R`` in place of ``H_s``, and
moves ``R`` once a step, at each touchdown, by integral action on the step's mean energy,
``R <- R + k (H_s - mean H)`` (:meth:`SagittalController.step_update`), from ``R = H_s / 2``
at the start (:data:`walking.walkers.sagittal.walk.START_REFERENCE`). At a periodic gait
``R`` is constant, so the mean energy over a step equals the set point. Its controller
states are ``[R, integral of H, integral of t]`` over the current step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pinocchio as pin

from rotto_dyn.multibody import Array
from rotto_dyn.params import parameters
from rotto_dyn.stance import StanceModel
from walking.actuators import TorqueLoop
from walking.errors import ControllerError
from walking.walkers.sagittal.constraint import StepConstraint

Law = Literal["thesis", "integral"]
Direction = Literal["forward", "backward"]
#: the actuated joints' indices in the stance model's q, in the order of the lag states
ACTUATED = (1, 2, 3, 4)
#: the lag states after the support swap: old index -> new index (stance knee <-> swing
#: knee, stance hip <-> swing hip), each negated (the stance leg's joints count the other way)
SWAP = (3, 2, 1, 0)
#: the thesis's knee factors of (4.17)
KNEE_FACTOR = {"forward": 1.1, "backward": 0.9}
#: the swing knee's largest flexion ``phi_kmax`` [rad] by direction (assumed: section 5.3
#: gives none). Measured at 1 J on rigid ground (BENCHMARKS.md, "Five-mass walk: backward"):
#: backward, at 40 deg the stance foot slips in the first step (|f_x| / f_z = 0.97 against
#: mu = 0.8), at 15, 20 and 25 deg the robot falls within 5 s, at 10 deg it walks (30 s,
#: 40 steps, a stable cycle)
KNEE_MAX = {"forward": math.radians(40.0), "backward": math.radians(10.0)}


#: ``sign(omega1)`` of (4.19)-(4.20), and the branch of (4.16) on the sign of ``omega1
#: phi2``, are smoothed to ``tanh(omega1 / SIGN_WIDTH)`` [rad/s]: the relays chatter at a
#: standing start (``omega1`` near 0 flips the full lean, and the swing knee's set point,
#: from one branch to the other at every turn, and the loops ring); walking, ``omega1``
#: stays above 0.3 rad/s, where the two differ by less than 1e-5
SIGN_WIDTH = 0.2


def _require(ok: bool, what: str) -> None:
    if not ok:
        raise ControllerError(what)


@dataclass(frozen=True)
class JointGains:
    """PD gains of one position loop (3.74) [N m/rad, N m s/rad] and its torque limit
    [N m] (3.75). Section 5.3 gives none: all assumed (see :class:`WalkParameters`)."""

    K_p: float
    K_D: float
    M_max: float

    def __post_init__(self) -> None:
        _require(self.K_p > 0 and self.K_D >= 0, f"gains K_p = {self.K_p}, K_D = {self.K_D}")
        _require(self.M_max > 0, f"torque limit M_max = {self.M_max} N m must be > 0")


@dataclass(frozen=True)
class WalkParameters:
    """Everything the controller needs besides the constraint and the set point. Section
    5.3 gives the amplitude (20 deg) and the knee factors (1.1 / 0.9); the rest is
    assumed, and said so."""

    amplitude: float = math.radians(20.0)
    """``A = phi_2max`` [rad] (section 5.3: 20 deg)"""
    knee_max: float = KNEE_MAX["forward"]
    """``phi_kmax`` [rad], the swing knee's largest flexion (assumed: about 4 cm of swing
    clearance on the 0.7 m leg; backward, :data:`KNEE_MAX`'s)"""
    lean_max: float = math.radians(3.0)
    """``Delta phi_4max`` [rad] (assumed)"""
    lean_offset: float = 0.0
    """a constant forward lean of the torso added to the law's [rad] (0: the thesis's)"""
    gamma: float = 1.0
    """``gamma`` of (4.20) [1/J] (assumed: the full lean at 1 J of error)"""
    knee_preload: float = math.radians(3.0)
    """the stance knee's set point beyond straight [rad] (in q1, hyper-extension positive):
    (4.16) holds it at ``pi``, straight, which is the knee's mechanical stop; set there
    exactly, the loop holds the knee straight only by bending it (a buckled knee straightens
    with a snap later in the step); set a little beyond, the loop presses the knee on its
    stop (``K_p * preload`` of pressure), which holds it straight (assumed)"""
    law: Law = "thesis"
    energy: Literal["full", "reduced"] = "full"
    """the energy (4.20) tracks: the whole mechanism's ``T + V`` or the reduced one's
    (module docstring)"""
    step_gain: float = 0.05
    """``k`` of the set-point-reaching law [-] (assumed: the proportional law's mean energy
    moves about 2-4 J per J of its set point and settles over several steps; 0.1 and 0.2
    make the reference overshoot until a step slips, 0.05 settles in ~20 s)"""
    direction: Direction = "forward"
    knee_in_hip: Literal["measured", "setpoint"] = "measured"
    """which swing-knee flexion (4.17) adds to the hip's set point: the measured one
    (default: the leg line follows ``f_sri`` whatever the knee does) or the set point
    ``kappa2s`` as printed (then the swing hip's set point jumps by ``1.1 kappa_max / 2 = 22
    deg`` at every lift-off, where (4.16) bends the knee at once)"""
    hip: JointGains = field(default_factory=lambda: JointGains(300.0, 10.0, 40.0))
    """the stance hip's loop, which holds the torso (assumed)"""
    swing_hip: JointGains = field(default_factory=lambda: JointGains(200.0, 10.0, 30.0))
    """the swing hip's loop (assumed)"""
    knee: JointGains = field(default_factory=lambda: JointGains(300.0, 5.0, 60.0))
    """the stance knee's loop (assumed)"""
    swing_knee: JointGains = field(default_factory=lambda: JointGains(60.0, 2.0, 20.0))
    """the swing knee's loop (assumed)"""
    lag: TorqueLoop | None = None
    """the torque lag of section 4.4 (its limit unused here: each joint has its own), or
    None: the commanded torque acts at once. The default has none: the section-5.3 torso
    (12 kg, J_4 = 0.001 kg m^2 about its centre of mass) leaves the mechanism a mode of tiny
    effective inertia, and behind section 4.4's 9 ms lag the linearised closed loop with the
    default gains is unstable (eigenvalues +27 +- 132j in single support, measured); a 3 ms
    lag is stable there, but the walk then slips in its first steps"""

    def __post_init__(self) -> None:
        _require(
            0 < self.amplitude < math.radians(80), f"amplitude {self.amplitude} rad: (0, 80 deg)"
        )
        _require(0 <= self.knee_max < math.radians(120), f"knee_max {self.knee_max} rad")
        _require(0 <= self.lean_max < math.radians(60), f"lean_max {self.lean_max} rad")
        _require(self.gamma >= 0 and math.isfinite(self.gamma), f"gamma = {self.gamma} 1/J")
        _require(self.law in ("thesis", "integral"), f"law {self.law!r}: 'thesis' or 'integral'")
        _require(0 < self.step_gain <= 1, f"step_gain {self.step_gain}: in (0, 1]")
        _require(
            self.direction in KNEE_FACTOR, f"direction {self.direction!r}: forward or backward"
        )


Setpoint = Callable[[float], float]


class SagittalController:
    """The controller of the module docstring (:class:`rotto_dyn.hybrid.Controller`)."""

    def __init__(
        self,
        stance: StanceModel,
        constraint: StepConstraint,
        setpoint: Setpoint,
        params: WalkParameters | None = None,
    ) -> None:
        self.stance = stance
        self.params = p = params or WalkParameters()
        self.constraint = constraint
        self.setpoint = setpoint
        prm = parameters("five_mass")
        self.l_shank, self.l_thigh = float(prm["l_shank"]), float(prm["l_thigh"])
        self.V_standing = float(stance.potential_energy(stance.neutral()))
        self.factor = KNEE_FACTOR[p.direction]
        self.gains = (p.knee, p.hip, p.swing_hip, p.swing_knee)
        self._limits = np.array([g.M_max for g in self.gains])
        self.model, self.data = stance.model, stance.data
        self._key: tuple[object, ...] | None = None
        self._cached: tuple[Array, float] = (np.zeros(4), 0.0)
        #: the lag states, and the integral for the set-point-reaching law only (the
        #: thesis's law would carry it as a neutral state: a multiplier 1 of every orbit)
        self.n_lag = 2 * len(ACTUATED) if p.lag is not None else 0
        self.n_states = self.n_lag + 3 * (p.law == "integral")

    # ------------------------------------------------------------------ measured quantities
    def support(self, q: Array, v: Array) -> tuple[float, float]:
        """``(phi1, omega1)``: the foot-to-hip line's angle [rad] and rate [rad/s]."""
        a, b = q[0], q[0] + q[1]
        da, db = v[0], v[0] + v[1]
        x = self.l_shank * math.sin(a) + self.l_thigh * math.sin(b)
        z = self.l_shank * math.cos(a) + self.l_thigh * math.cos(b)
        dx = self.l_shank * math.cos(a) * da + self.l_thigh * math.cos(b) * db
        dz = -self.l_shank * math.sin(a) * da - self.l_thigh * math.sin(b) * db
        return math.atan2(x, z), (z * dx - x * dz) / (x * x + z * z)

    def energy(self, q: Array, v: Array) -> float:
        """The energy the law tracks [J]: :meth:`full_energy` or :meth:`reduced_energy`
        (:attr:`WalkParameters.energy`)."""
        if self.params.energy == "full":
            return self.full_energy(q, v)
        return self.reduced_energy(q, v)

    def reduced_energy(self, q: Array, v: Array) -> float:
        """``H`` [J] of the reduced mechanism (module docstring): the robot frozen in its
        posture, turning about the stance foot at ``omega1``, ``H = I_O omega1^2 / 2 + V -
        V_standing`` with ``I_O = M_00(q)``, the pivot's entry of the mass matrix."""
        model, data = self.model, self.data
        _, omega1 = self.support(q, v)
        M = pin.crba(model, data, q)
        V = pin.computePotentialEnergy(model, data, q)
        return float(0.5 * M[0, 0] * omega1 * omega1 + V) - self.V_standing

    def full_energy(self, q: Array, v: Array) -> float:
        """The five-mass mechanism's total energy ``T + V - V_standing`` [J]."""
        model, data = self.model, self.data
        T = pin.computeKineticEnergy(model, data, q, v)
        V = pin.computePotentialEnergy(model, data, q)
        return float(T + V) - self.V_standing

    def lean(self, t: float, q: Array, v: Array, z: Array) -> tuple[float, float]:
        """``(u, H)``: the torso lean [rad] and the energy [J] it was computed from."""
        return self._lean(t, q, v, z, self.support(q, v)[1])

    def _lean(
        self, t: float, q: Array, v: Array, z: Array, omega1: float, H: float | None = None
    ) -> tuple[float, float]:
        p = self.params
        if H is None:
            H = self.energy(q, v)
        # (4.20) on the set point, or (ours) on the reference the per-step integral sets
        ref = float(z[-3]) if p.law == "integral" else self.setpoint(t)
        sgn = math.tanh(omega1 / SIGN_WIDTH)
        raw = -p.gamma * (H - ref) * p.lean_max * sgn
        u = min(max(raw, -p.lean_max), p.lean_max)
        return u + p.lean_offset, H

    def setpoints(self, t: float, q: Array, v: Array, z: Array) -> tuple[Array, Array, float]:
        """Set points and their rates of the actuated joints (stance knee, stance hip,
        swing hip, swing knee) [rad, rad/s], and the energy ``H`` [J]."""
        qs, dqs, H = self._setpoints(t, q, v, z)
        return np.array(qs), np.array(dqs), H

    def _setpoints(
        self, t: float, q: Array, v: Array, z: Array, H: float | None = None
    ) -> tuple[tuple[float, ...], tuple[float, ...], float]:
        """Set points, their rates, and the energy ``H`` [J] (given, or :meth:`energy`)."""
        p = self.params
        phi1, omega1 = self.support(q, v)
        q2, q3, q4 = float(q[2]), float(q[3]), float(q[4])
        v2, v3 = float(v[2]), float(v[3])
        phi2 = -(q2 + q3)
        dphi2 = -(v2 + v3)
        A = p.amplitude
        f, df = self.constraint(phi1)
        # (4.16) on the constraint's inter-leg angle (module docstring), its branch on the
        # sign of omega1 * f smoothed like sign(omega1): continuous at a standing start
        reach = min(abs(f), A) / A
        w = 0.5 * (1.0 + math.tanh(omega1 * math.copysign(1.0, f) / SIGN_WIDTH))
        k2 = p.knee_max * (1.0 - w * reach)
        dk2 = -p.knee_max * w * math.copysign(1.0, f) * df * omega1 / A if abs(f) < A else 0.0
        if p.knee_in_hip == "measured":
            phi2s = f + 0.5 * self.factor * q4
            dphi2s = df * omega1 + 0.5 * self.factor * float(v[4])
        else:
            phi2s = f + 0.5 * self.factor * k2
            dphi2s = df * omega1 + 0.5 * self.factor * dk2
        u, H = self._lean(t, q, v, z, omega1, H)
        return (
            (p.knee_preload, -0.5 * phi2 + u, -phi2s - q2, k2),
            (0.0, -0.5 * dphi2, -dphi2s - v2, dk2),
            H,
        )

    # ------------------------------------------------------------------ Controller protocol
    def commands(
        self, t: float, q: Array, v: Array, z: Array, H: float | None = None
    ) -> tuple[Array, float]:
        """The loops' torque commands [N m] (saturated, (3.75)) and the energy ``H`` [J]
        (given: a walk on compliant ground measures it on its own model; default
        :meth:`energy`); the last evaluation is kept (the simulator asks for the torques and
        ``dz`` at the same state)."""
        key = (t, q.tobytes(), v.tobytes(), z.tobytes(), H) if self.n_states else None
        if key is not None and key == self._key:
            return self._cached
        qs, dqs, H = self._setpoints(t, q, v, z, H)
        cmd = np.empty(4)
        for k, (j, g) in enumerate(zip(ACTUATED, self.gains, strict=True)):
            c = g.K_p * (qs[k] - float(q[j])) + g.K_D * (dqs[k] - float(v[j]))
            cmd[k] = min(max(c, -g.M_max), g.M_max)
        self._key, self._cached = key, (cmd, H)
        return cmd, H

    def torque(self, t: float, q: Array, v: Array, z: Array, H: float | None = None) -> Array:
        tau = np.zeros(5)
        if self.n_lag:
            tau[1:] = np.clip(z[0 : self.n_lag : 2], -self._limits, self._limits)
        else:
            tau[1:] = self.commands(t, q, v, z, H)[0]
        return tau

    def dz(self, t: float, q: Array, v: Array, z: Array, H: float | None = None) -> Array:
        out = np.empty(self.n_states)
        if not self.n_states:
            return out
        cmd, H = self.commands(t, q, v, z, H)
        if self.n_lag:
            lag = self.params.lag
            assert lag is not None
            M, dM = z[0:8:2], z[1:8:2]
            out[0:8:2] = dM
            out[1:8:2] = (cmd - M - 2.0 * lag.xi * lag.T * dM) / lag.T**2
        if self.n_states > self.n_lag:  # the step's reference (changed at touchdowns only),
            out[-3:] = (0.0, H, 1.0)  # the integrals of H and of time over the step
        return out

    def step_update(self, t: float, z: Array) -> Array:
        """The set-point-reaching law's update at a touchdown (``t`` [s] of the walk):
        ``R <- R + k (H_s - mean H over the step)``; the step's integrals restart."""
        z = np.asarray(z, float).copy()
        if self.params.law != "integral":
            return z
        R, area, span = z[-3:]
        if span > 0:
            z[-3] = R + self.params.step_gain * (self.setpoint(t) - area / span)
        z[-2:] = 0.0
        return z


def swap_states(z: Array, n_lag: int) -> Array:
    """The controller states after the support swap: each joint's lag (the first
    ``n_lag`` states) goes with its joint, which changes role (and sign: :data:`SWAP`); the
    integral stays."""
    z = np.asarray(z, float)
    out = z.copy()
    if n_lag:
        for old, new in enumerate(SWAP):
            out[2 * new : 2 * new + 2] = -z[2 * old : 2 * old + 2]
    return out
