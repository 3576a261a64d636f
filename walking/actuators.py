"""The actuator chain of section 4.4 as controller building blocks.

Fig. 4.10: an energy law gives the set point ``alpha_s`` of the inter-link angle; the
position loop (3.74) turns it into a commanded torque, saturated at ``M_max`` (3.75); the
torque loop, a second-order lag with time constant ``T`` and damping ``xi``, turns the
command into the torque applied at the body joint:

.. math::

    T^2 \\ddot M + 2 \\xi T \\dot M + M = \\mathrm{sat}_{M_{max}}(K_p (\\mathrm{sat}_{\\alpha_{max}}
    (\\alpha_s) - \\alpha) - K_D \\dot\\alpha).

The lag's state ``z = (M, dM/dt)`` integrates with the mechanism (the hybrid simulator's
controller states); the applied torque is ``M`` clipped to ``+-M_max`` too (a motor cannot
exceed its limit even while the lag overshoots). All angles are physical, about the world
+x axis, so the torque and ``z`` are continuous through the support swap.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rotto_dyn.multibody import Array
from walking.errors import ControllerError


def _require(ok: bool, what: str) -> None:
    if not ok:
        raise ControllerError(what)


def _clip(x: float, lo: float, hi: float) -> float:
    """``float(np.clip(x, lo, hi))`` of one number, without NumPy's overhead on a scalar
    (these run at every right-hand side: a tenth of a frontal run's time went to it)."""
    return float(min(max(float(x), lo), hi))


@dataclass(frozen=True)
class TorqueLoop:
    """Second-order lag from the commanded to the applied torque (section 4.4)."""

    T: float = 0.009
    """time constant [s]"""
    xi: float = 0.707
    """damping ratio [-]"""
    M_max: float = 5.0
    """torque limit [N m] of the command and of the applied torque (3.75)"""

    def __post_init__(self) -> None:
        _require(self.T > 0 and math.isfinite(self.T), f"time constant T = {self.T} s must be > 0")
        _require(self.xi > 0, f"damping xi = {self.xi} must be > 0 (an undamped lag rings)")
        _require(self.M_max > 0, f"torque limit M_max = {self.M_max} N m must be > 0")

    def dz(self, z: Array, command: float) -> Array:
        """``d/dt (M, dM/dt)`` for the (saturated) command [N m]."""
        u = _clip(command, -self.M_max, self.M_max)
        return np.array([z[1], (u - z[0] - 2.0 * self.xi * self.T * z[1]) / self.T**2])

    def applied(self, z: Array) -> float:
        """The torque acting on the joint [N m]."""
        return _clip(z[0], -self.M_max, self.M_max)

    def step_response(self, t: Array, step: float = 1.0) -> Array:
        """Closed-form response to an unsaturated step from rest (``xi < 1``) [N m]."""
        _require(self.xi < 1.0, "the closed-form step response is for xi < 1")
        wn = 1.0 / self.T
        wd = wn * math.sqrt(1.0 - self.xi**2)
        phase = math.acos(self.xi)
        t = np.asarray(t, float)
        return step * (
            1.0 - np.exp(-self.xi * wn * t) * np.sin(wd * t + phase) / math.sqrt(1 - self.xi**2)
        )

    @property
    def overshoot(self) -> float:
        """Relative overshoot of the step response, ``exp(-pi xi / sqrt(1 - xi^2))``."""
        return math.exp(-math.pi * self.xi / math.sqrt(1.0 - self.xi**2))


@dataclass(frozen=True)
class PositionLoop:
    """PD loop (3.74) on the inter-link angle with the set point saturated at
    ``alpha_max``."""

    K_p: float = 200.0
    """stiffness [N m / rad]"""
    K_D: float = 10.0
    """damping [N m s / rad]"""
    alpha_max: float = math.radians(10.0)
    """set-point limit [rad]"""

    def __post_init__(self) -> None:
        _require(self.K_p >= 0, f"K_p = {self.K_p} N m/rad must be >= 0")
        _require(self.K_D >= 0, f"K_D = {self.K_D} N m s/rad must be >= 0")
        _require(self.alpha_max > 0, f"alpha_max = {self.alpha_max} rad must be > 0")

    def command(self, alpha_s: float, alpha: float, dalpha: float) -> float:
        """Commanded torque [N m] (3.74), before the torque saturation (3.75)."""
        a = _clip(alpha_s, -self.alpha_max, self.alpha_max)
        return self.K_p * (a - alpha) - self.K_D * dalpha


SetpointLaw = Callable[[float, Array, Array], float]
"""``alpha_s = law(t, q, v)`` [rad] in the coordinates of the mode it is used in."""


@dataclass
class ActuatedController:
    """Controller (:class:`rotto_dyn.hybrid.Controller`) driving joint ``joint`` through the
    position loop and the torque loop; every other joint (the pivot) is unactuated.

    ``n_states = 2``: the torque lag's ``(M, dM/dt)``.
    """

    setpoint_law: SetpointLaw
    position: PositionLoop = field(default_factory=PositionLoop)
    torque_loop: TorqueLoop = field(default_factory=TorqueLoop)
    joint: int = 1
    """index of the actuated joint in ``q`` (the body roll of the frontal stance models)"""
    nv: int = 2

    n_states: int = 2

    def __post_init__(self) -> None:
        _require(0 <= self.joint < self.nv, f"actuated joint {self.joint} not in 0..{self.nv - 1}")

    def command(self, t: float, q: Array, v: Array) -> float:
        """Commanded torque [N m] before saturation."""
        alpha_s = self.setpoint_law(t, q, v)
        return self.position.command(alpha_s, float(q[self.joint]), float(v[self.joint]))

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        tau = np.zeros(self.nv)
        tau[self.joint] = self.torque_loop.applied(z)
        return tau

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return self.torque_loop.dz(z, self.command(t, q, v))


def constant_setpoint(alpha_s: float = 0.0) -> SetpointLaw:
    """The set point of Fig. 4.8: a fixed inter-link angle [rad]."""

    def law(t: float, q: Array, v: Array) -> float:
        return alpha_s

    return law
