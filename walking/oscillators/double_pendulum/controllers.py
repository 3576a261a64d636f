"""Oscillation control of the double pendulum through its interlink torque (section 3.2-3.3).

q = [phi, alpha]: phi the first link from the downward vertical, alpha the second link
relative to the first; the control is the interlink torque ``M_c`` (the second generalized
force), the pivot O is passive. The laws take the planar coefficients a11, a12, a22, b1, b2
of (3.1)-(3.5) from :class:`rotto_dyn.analytic.lagrangian.TwoLinkPendulum` (thesis convention,
``g = -9.81``, so ``b1, b2 < 0`` and ``V = b1 cos phi + b2 cos(phi + alpha)``).

Energy convention: every energy here (``H`` and the set point ``H_s``) is measured from the
hanging rest ``q = 0``, i.e. ``H = T + V - V(0)``. The thesis's (3.11) has its zero at O
(hanging rest at ``b1 + b2 < 0``); its set points 3.8 J ... and 0.05 J ... 2 J only make sense
as energies above the hanging rest (an absolute 3.8 J would be a swing past the horizontal,
27 J above the rest, for (3.17)).

The controllers are plain (not frozen) dataclasses because the
:class:`rotto_dyn.hybrid.Controller` protocol declares ``n_states`` as a settable attribute.

Two families:

* :class:`SpeedGradientControl`: the speed-gradient law (3.15) with the saturation (3.16), a
  torque law. Its bracket reduces exactly to ``alpha'`` (the power of ``M_c`` is
  ``M_c alpha'``), so ``dH/dt = -gamma (H - H_s) alpha'^2`` while unsaturated.
* :class:`AdjustedAngleControl`: the optimal swinging (3.27), damping (3.28) and
  energy-tracking (3.29)-(3.30) laws on the adjusted angle ``p = phi + F(alpha)`` (3.21),
  (3.22). These prescribe an interlink *angle* ``alpha_s``; it is realised by the linear
  feedback of section 3.3.2, ``M_c = K_p (alpha_s - alpha) - K_D alpha'`` with
  ``K = [50.5, 5.02]``, saturated at ``M_max = 5 N m``. The thesis's torque loop (a
  second-order lag, T = 9 ms) is not modelled here: ``M_c`` is applied ideally.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from rotto_dyn.analytic.lagrangian import TwoLinkPendulum
from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.setpoints import Setpoint

AngleLaw = Literal["swing", "damp", "energy"]


def _check_nonneg(name: str, value: float | None, positive: bool = False) -> None:
    if value is None:
        return
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        need = "positive" if positive else "non-negative"
        raise ControllerError(f"{name} = {value!r}: must be finite and {need}")


def _check_state(q: Array, v: Array) -> None:
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        raise ControllerError(f"non-finite state q = {q}, v = {v}: the simulation has diverged")


def saturate(u: float, m_max: float | None) -> float:
    """(3.16): clip ``u`` to ``[-M_max, M_max]`` (no limit when ``m_max`` is None)."""
    return u if m_max is None else min(max(u, -m_max), m_max)


def b_coefficients(model: TwoLinkPendulum) -> tuple[float, float]:
    """``b1 = b11 + b12``, ``b2 = b13`` of (3.1) [N m] (a symmetric model: no gammas)."""
    if model.gamma0 or model.gamma1 or model.gamma2 or model.eps:
        raise ControllerError(
            "the chapter-3 laws need centres of mass on the link axes (gamma = eps = 0); "
            "use TwoLinkPendulum.double_pendulum(...)"
        )
    return model.b11 + model.b12, model.b13


def energy_above_rest(model: TwoLinkPendulum, q: Array, v: Array) -> float:
    """(3.11) minus its value at the hanging rest q = 0 [J]."""
    return model.total_energy(q, v) - model.potential_energy(np.zeros(2))


def j_inertias(model: TwoLinkPendulum, alpha: Array | float) -> tuple[Array, Array]:
    """``j1(alpha)`` (3.4), ``j2(alpha)`` (3.5) [kg m^2], vectorised over ``alpha``."""
    c = np.cos(alpha)
    return model.a11 + model.a22 + 2 * model.a12 * c, model.a22 + model.a12 * c


def speed_gradient_direction(model: TwoLinkPendulum, q: Array, v: Array) -> float:
    """``G^T dH/dx`` of (3.13)-(3.15), the factor multiplying ``gamma (H_s - H)``:

    ``[(j1 - j2)(a22 (alpha' + phi') + a12 phi' cos alpha)
    - j2 (a11 phi' + a12 cos alpha (alpha' + phi'))] / (a22 j1 - j2^2)``, which equals
    ``alpha'`` [rad/s] identically.
    """
    alpha, (dphi, dalpha) = q[1], v
    a11, a12, a22 = model.a11, model.a12, model.a22
    j1, j2 = j_inertias(model, alpha)
    c = math.cos(alpha)
    num = (j1 - j2) * (a22 * (dalpha + dphi) + a12 * dphi * c) - j2 * (
        a11 * dphi + a12 * c * (dalpha + dphi)
    )
    return float(num / (a22 * j1 - j2**2))


@dataclass
class SpeedGradientControl:
    """(3.15)-(3.16): ``M_c = sat(gamma (H_s - H) G^T dH/dx)`` on the interlink joint.

    Args:
        model: planar coefficients (3.1)-(3.5).
        gamma: speed-gradient gain [N m / (J rad/s)].
        setpoint: ``H_s(t)`` [J] above the hanging rest.
        m_max: torque limit (3.16) [N m]; None: unsaturated.
    """

    model: TwoLinkPendulum
    gamma: float
    setpoint: Setpoint
    m_max: float | None = None
    n_states: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        _check_nonneg("gamma", self.gamma, positive=True)
        _check_nonneg("m_max", self.m_max, positive=True)

    @property
    def smooth(self) -> bool:
        """Differentiable in the state (no saturation): orbits take the exact monodromy
        (:mod:`walking.orbits`)."""
        return self.m_max is None

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        _check_state(q, v)
        err = self.setpoint(t) - energy_above_rest(self.model, q, v)
        u = saturate(self.gamma * err * speed_gradient_direction(self.model, q, v), self.m_max)
        return np.array([0.0, u])

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return np.zeros(0)


def adjustment(model: TwoLinkPendulum, alpha: Array | float) -> Array:
    """``F(alpha) = alpha/2 - A arctan(B tan(alpha/2))`` (3.22), the integral of ``j2/j1``
    with ``F(0) = 0`` [rad]; valid for ``|alpha| < pi``."""
    a11, a12, a22 = model.a11, model.a12, model.a22
    A = (a11 - a22) / math.sqrt((a11 + a22) ** 2 - 4 * a12**2)
    B = math.sqrt((a11 + a22 - 2 * a12) / (a11 + a22 + 2 * a12))
    return np.asarray(alpha) / 2 - A * np.arctan(B * np.tan(np.asarray(alpha) / 2))


def adjusted_state(model: TwoLinkPendulum, q: Array, v: Array) -> tuple[float, float]:
    """The adjusted angle ``p = phi + F(alpha)`` (3.21) [rad] and the angular momentum
    about O ``K = j1 phi' + j2 alpha'`` (3.19) [kg m^2/s]."""
    j1, j2 = j_inertias(model, q[1])
    return float(q[0] + adjustment(model, q[1])), float(j1 * v[0] + j2 * v[1])


def momentum_rate(model: TwoLinkPendulum, p: float, alpha: Array) -> Array:
    """``f(p, alpha) j1(alpha)`` of (3.25)-(3.26) [N m kg m^2], vectorised over alpha."""
    b1, b2 = b_coefficients(model)
    phi = p - adjustment(model, alpha)
    return (b1 * np.sin(phi) + b2 * np.sin(phi + alpha)) * j_inertias(model, alpha)[0]


def optimal_angle(
    model: TwoLinkPendulum, p: float, K: float, bound: float, swing: bool, n_grid: int = 41
) -> float:
    """(3.27) (``swing``) or (3.28): the interlink angle in ``[-bound, bound]`` that
    maximises (minimises) ``d(K^2/2)/dp = f(p, alpha) j1(alpha)`` per unit of travel of p.

    The thesis writes the law for a half-period with ``K > 0`` (p increasing). While
    ``K < 0`` p decreases, so the same gain of ``K^2`` needs the opposite extremum; the
    law is therefore applied to ``sign(K) f j1`` (the odd symmetry
    ``(p, K, alpha) -> (-p, -K, -alpha)`` of (3.23), (3.25)). The extremum is taken on a
    uniform grid of ``n_grid`` angles (it lies at ``+-bound`` for small angles).
    """
    if bound <= 0 or K == 0:
        return 0.0
    grid = np.linspace(-bound, bound, n_grid)
    score = math.copysign(1.0, K) * momentum_rate(model, p, grid)
    return float(grid[np.argmax(score) if swing else np.argmin(score)])


@dataclass
class AdjustedAngleControl:
    """Interlink-angle laws on the adjusted angle: (3.27) swing, (3.28) damp, or the energy
    law (3.29) with the shrinking bound (3.30) ``alpha* = min(alpha_0, gamma |H_s - H|)``;
    realised by ``M_c = sat(K_p (alpha_s - alpha) - K_D alpha', M_max)``.

    Args:
        model: planar coefficients (3.1)-(3.5).
        law: ``"swing"``, ``"damp"`` or ``"energy"``.
        alpha_0: largest interlink angle ``a_0`` [rad] (10 deg in section 3.3.2).
        gamma: (3.30) gain [rad/J] (``"energy"`` only).
        setpoint: ``H_s(t)`` [J] above the hanging rest (``"energy"`` only).
        k_p, k_d: angle loop [N m/rad], [N m s/rad] (``K = [50.5, 5.02]``, section 3.3.2).
        m_max: interlink torque limit [N m] (5 N m in section 3.3.2); None: unsaturated.
        n_grid: angles searched for the extremum.
    """

    model: TwoLinkPendulum
    law: AngleLaw = "energy"
    alpha_0: float = math.radians(10.0)
    gamma: float = 2.0
    setpoint: Setpoint | None = None
    k_p: float = 50.5
    k_d: float = 5.02
    m_max: float | None = 5.0
    n_grid: int = 41
    n_states: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if self.law not in ("swing", "damp", "energy"):
            raise ControllerError(f"law = {self.law!r}: use 'swing', 'damp' or 'energy'")
        _check_nonneg("alpha_0", self.alpha_0, positive=True)
        if self.alpha_0 >= math.pi:
            raise ControllerError(f"alpha_0 = {self.alpha_0}: (3.22) needs |alpha| < pi")
        _check_nonneg("gamma", self.gamma, positive=True)
        _check_nonneg("k_p", self.k_p, positive=True)
        _check_nonneg("k_d", self.k_d)
        _check_nonneg("m_max", self.m_max, positive=True)
        if self.n_grid < 3:
            raise ControllerError(f"n_grid = {self.n_grid}: need at least 3 angles")
        if self.law == "energy" and self.setpoint is None:
            raise ControllerError("the energy law (3.29) needs a setpoint H_s(t)")
        b_coefficients(self.model)

    def alpha_setpoint(self, t: float, q: Array, v: Array) -> float:
        """``alpha_s`` [rad] of (3.27), (3.28) or (3.29)-(3.30)."""
        _check_state(q, v)
        p, K = adjusted_state(self.model, q, v)
        if self.law != "energy":
            return optimal_angle(self.model, p, K, self.alpha_0, self.law == "swing", self.n_grid)
        assert self.setpoint is not None
        err = self.setpoint(t) - energy_above_rest(self.model, q, v)
        bound = min(self.alpha_0, self.gamma * abs(err))  # (3.30)
        return optimal_angle(self.model, p, K, bound, err > 0, self.n_grid)

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        a_s = self.alpha_setpoint(t, q, v)
        u = self.k_p * (a_s - q[1]) - self.k_d * v[1]
        return np.array([0.0, saturate(u, self.m_max)])

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return np.zeros(0)
