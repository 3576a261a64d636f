"""Energy laws for the frontal two-link mechanism (sections 4.3 and 4.5).

Each law returns the set point ``alpha_s`` of the body roll (the body's angle relative to
the lower part, 0 = body perpendicular to the pelvis) for the position loop of
:mod:`walking.actuators`.

Conventions:

* ``phi`` (the pivot) and ``body_roll`` are physical angles about the world +x axis in both
  stance models; the right stance lives at ``phi >= 0``, the left at ``phi <= 0``, so the
  sign of ``phi`` changes at each impact as in the thesis's single model (section 4.2).
* The thesis's coordinates are those of the right stance: ``phi_t = phi``,
  ``alpha_t = body_roll + gamma1``; the left stance is the mirror image
  (``phi_t = -phi``, ``alpha_t = -body_roll + gamma1``).
* The energy ``H`` is that of the oscillation: the total energy minus that of the
  mechanism at rest in double support (``phi = body_roll = 0``, 57.79 J with the ground at
  the stance foot). With it the blocked mechanism released at 3 deg has ``H = 0.28 J``, the
  size of the thesis's 0.25-0.45 J.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from rotto_dyn.analytic.lagrangian import TwoLinkPendulum
from rotto_dyn.multibody import Array, MultiBody
from walking.actuators import PositionLoop, TorqueLoop
from walking.errors import ControllerError

#: gain of the intuitive law (3.83) [rad/J], section 4.6
GAMMA = 0.14


def oscillation_energy(body: MultiBody) -> Callable[[Array, Array], float]:
    """``H(q, v)`` [J]: total energy above the rest posture in double support."""
    rest = body.total_energy(np.zeros(body.nq), np.zeros(body.nv))

    def H(q: Array, v: Array) -> float:
        return body.total_energy(q, v) - rest

    return H


@dataclass(frozen=True)
class IntuitiveLaw:
    """(3.83) ``alpha_s = -gamma (H_s - H) sign(phi)``: at each impact the body leans by an
    angle proportional to the energy deficit, towards the side of the fall."""

    H: Callable[[Array, Array], float]
    Hs: Callable[[float], float]
    gamma: float = GAMMA
    """[rad/J]"""
    side: float = 1.0
    """+1 in the right stance, -1 in the left: the sign of ``phi`` there (used at
    ``phi = 0``, the impact instant)"""

    def __call__(self, t: float, q: Array, v: Array) -> float:
        s = float(np.sign(q[0])) or self.side
        return -self.gamma * (self.Hs(t) - self.H(q, v)) * s


@dataclass(frozen=True)
class OptimalLaw:
    """(3.80)-(3.81): ``alpha_s`` maximizes (energy deficit) or minimizes (excess)
    ``f(p, alpha) j1(alpha)`` over ``|alpha| <= alpha*``,
    ``alpha* = min(alpha0, gamma |H_s - H|)``.

    ``f`` is (3.78), ``p = phi + F(alpha)`` (3.21)-(3.22), ``j1`` (3.77), in the thesis's
    coordinates (module docstring); ``alpha`` is the body roll (``alpha_t - gamma1``).
    As printed, without the sign of the momentum ``K``: (3.26) suggests
    ``argmax sign(K) f j1`` (pump ``K^2`` on both half-swings), but in the hybrid model
    with impacts that variant settles at about half the energy of the literal law (0.064 J
    against 0.118 J for a 0.25 J set point, gamma = 0.14). The maximum is taken over
    ``n_grid`` candidates.
    """

    H: Callable[[Array, Array], float]
    Hs: Callable[[float], float]
    side: float = 1.0
    gamma: float = GAMMA
    alpha0: float = math.radians(10.0)
    n_grid: int = 21

    def __post_init__(self) -> None:
        if self.gamma <= 0 or self.alpha0 <= 0 or self.n_grid < 3:
            raise ControllerError("OptimalLaw needs gamma > 0, alpha0 > 0, n_grid >= 3")

    def __call__(self, t: float, q: Array, v: Array) -> float:
        dH = self.Hs(t) - self.H(q, v)
        if dH == 0.0:
            return 0.0
        a_star = min(self.alpha0, self.gamma * abs(dH))
        s = self.side
        tp = _PENDULUM
        phi, alpha = s * q[0], s * q[1] + tp.gamma1
        p = phi + _F(alpha)
        cand = a_star * _unit_grid(self.n_grid)
        a_c = cand + tp.gamma1
        x = p - _F(a_c)
        f = (
            tp.b11 * np.sin(x - tp.gamma0)
            + tp.b12 * np.sin(x - tp.gamma1)
            + tp.b13 * np.sin(x + a_c - tp.gamma1)
        )
        gain = f * (tp.a11 + tp.a22 + 2 * tp.a12 * np.cos(a_c))
        best = int(np.argmax(gain) if dH > 0 else np.argmin(gain))
        return float(s * cand[best])


_PENDULUM = TwoLinkPendulum.frontal()


@cache
def _unit_grid(n: int) -> Array:
    """``n`` points evenly over ``[-1, 1]`` (the law's candidates, scaled; built once: it
    is evaluated at every right-hand side)."""
    grid = np.linspace(-1.0, 1.0, n)
    grid.flags.writeable = False
    return grid


def _F(alpha: Array | float) -> Array:
    """(3.22) ``F(alpha) = int_0^alpha j2/j1``, closed form (``a12 < a11 + a22``)."""
    tp = _PENDULUM
    a, b = tp.a11 + tp.a22, 2 * tp.a12
    # j2/j1 = 1/2 + (a22 - a11) / (2 (a + b cos))
    c = (tp.a22 - tp.a11) / 2.0
    r = math.sqrt(a * a - b * b)
    al = np.asarray(alpha, float)
    return al / 2.0 + c * 2.0 / r * np.arctan(math.sqrt((a - b) / (a + b)) * np.tan(al / 2.0))


#: the per-swing gain of :class:`ReachingController` [-] (assumed: (3.83) holds about half
#: its set point, so the reference moves by about k / 2 of the error a swing)
STEP_GAIN = 0.3


class ReachingController:
    """The set-point-reaching law (beyond the thesis): (3.83) on a reference ``R`` in place
    of ``H_s``, ``alpha_s = -gamma (R - H) sign(phi)``, and ``R`` moved once a swing, at each
    impact, by integral action on the swing's mean energy, ``R <- R + k (H_s - mean H)``
    (:meth:`step_update`), from ``R = H_s`` at the start. (3.83) is proportional: with the
    impact losses it settles where the injection per swing equals the loss, about half its
    set point; at a periodic rocking ``R`` is constant, so the swing's mean energy is the
    set point. Through the same position loop and torque lag as
    :class:`walking.actuators.ActuatedController`.

    ``n_states = 5``: the torque lag's ``(M, dM/dt)``, ``R`` [J], and the integrals of ``H``
    [J s] and of time [s] over the current swing (physical angles: continuous through the
    support swap, where :meth:`step_update` moves ``R`` and restarts the integrals).
    """

    n_states = 5

    def __init__(
        self,
        H: Callable[[Array, Array], float],
        Hs: Callable[[float], float],
        side: float = 1.0,
        gamma: float = GAMMA,
        step_gain: float = STEP_GAIN,
        position: PositionLoop | None = None,
        torque_loop: TorqueLoop | None = None,
        joint: int = 1,
        nv: int = 2,
    ) -> None:
        if not (gamma > 0 and 0 < step_gain <= 1):
            raise ControllerError(f"gamma = {gamma} > 0 and step_gain = {step_gain} in (0, 1]")
        self.H, self.Hs, self.side = H, Hs, side
        self.gamma, self.step_gain = gamma, step_gain
        self.position = position or PositionLoop()
        self.torque_loop = torque_loop or TorqueLoop()
        self.joint, self.nv = joint, nv

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        tau = np.zeros(self.nv)
        tau[self.joint] = self.torque_loop.applied(z[:2])
        return tau

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        H = self.H(q, v)
        s = float(np.sign(q[0])) or self.side
        alpha_s = -self.gamma * (float(z[2]) - H) * s
        cmd = self.position.command(alpha_s, float(q[self.joint]), float(v[self.joint]))
        lag = self.torque_loop.dz(z[:2], cmd)
        return np.array([lag[0], lag[1], 0.0, H, 1.0])

    def start(self, t: float = 0.0) -> Array:
        """The controller states at the start: no torque, ``R = H_s(t)``."""
        return np.array([0.0, 0.0, self.Hs(t), 0.0, 0.0])

    def step_update(self, t: float, z: Array) -> Array:
        """At an impact: ``R <- R + k (H_s - mean H over the swing)``; the integrals restart."""
        z = np.asarray(z, float).copy()
        if z[4] > 0:
            z[2] += self.step_gain * (self.Hs(t) - z[3] / z[4])
        z[3:] = 0.0
        return z
