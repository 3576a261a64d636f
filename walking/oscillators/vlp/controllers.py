"""Energy control of the variable-length pendulum (thesis section 2.4).

* :func:`energy_gain_per_period`: the energy gained by the swinging relay (2.39) over one
  semi-oscillation, (2.16)-(2.19).
* :class:`EnergyFeedback`: the saturated feedback (2.44)-(2.46) on the energy error.
* :func:`feedback_modes` / :func:`run_energy_feedback`: that feedback as a hybrid system.
  The slide length is piecewise constant and re-chosen from (2.44)-(2.46) with the current
  energy at the switching instants (``phi = phi_eq`` and ``phi' = 0``, with ``phi_eq`` the
  hanging angle: 0 for the point mass); between switches the
  2-DOF model flows with its slide held still by :class:`SlideHold`. A switch is
  instantaneous and its force acts on the slide only, so the generalized momentum
  ``p_phi = M_00(l) phi'`` is conserved: ``phi'_new = phi'_old M_00(l_old) / M_00(l_new)``,
  which for the point-mass pendulum is (2.12), ``(l_old / l_new)^2``.

Energy zero: the pivot O, ``H = 1/2 m l^2 phi'^2 - m g l cos(phi)`` (the thesis's (2.42)
with its ``g = -9.81``); the set points are in the same convention.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rotto_dyn.hybrid import Guard, Mode, Reset, SimLog, SimulationSettings, simulate
from rotto_dyn.multibody import Array, MultiBody
from walking.errors import ControllerError
from walking.setpoints import Setpoint


def _check_limits(l_min: float, l_max: float) -> None:
    if not (math.isfinite(l_min) and math.isfinite(l_max) and l_min < l_max):
        raise ControllerError(
            f"need finite l_min < l_max, got l_min = {l_min}, l_max = {l_max}; "
            "swap them or widen the stroke"
        )


def energy_gain_per_period(
    m: float, g: float, l_min: float, l_max: float, phi01: float, phi04: float | None = None
) -> float:
    """Energy gained by the swinging relay (2.39) from one extreme to the next [J], (2.19).

    From rest at ``phi01`` with ``l = l_max``: the mass is raised to ``l_min`` at the
    vertical (2.16) and lowered back to ``l_max`` at the next extreme ``phi04`` (2.17);
    ``Delta H = H_up + H_down`` (2.18):

    .. math::

        \\Delta H = m g (l_{max} - l_{min}) (1 - \\cos\\varphi_{04})
                  + m g l_{max} (1 - \\cos\\varphi_{01})
                    \\left[\\left(\\frac{l_{max}}{l_{min}}\\right)^2 - 1\\right]

    The thesis prints the second term of (2.19) with the factor ``1/2 m l_max`` instead of
    ``m g l_max``. That is a slip: the term is copied from (2.16), where it is
    ``m g l_max``; ``1/2 m l_max`` has units kg m, not J; and the printed version disagrees
    with the energy jumps of a simulation of (2.39), while this one agrees to 1e-9
    (``tests/test_vlp_scenarios.py``). The thesis calls the interval 1-5 (from one extreme
    to the next, i.e. half a swing) both "semi-oscillation" (2.18) and "oscillation period"
    (2.19); this is the gain over that interval.

    Args:
        m: mass [kg]. g: gravity magnitude [m/s^2] (positive).
        l_min, l_max: length limits (2.1) [m].
        phi01: the starting extreme [rad].
        phi04: the next extreme [rad]; default from (2.13),
            ``l_max^3 (1 - cos phi01) = l_min^3 (1 - cos phi04)``.
    """
    _check_limits(l_min, l_max)
    if not (m > 0 and g > 0 and math.isfinite(phi01)):
        raise ControllerError(f"need m > 0, g > 0 and a finite phi01, got {m}, {g}, {phi01}")
    one_minus_cos01 = 1.0 - math.cos(phi01)
    if phi04 is None:
        one_minus_cos04 = (l_max / l_min) ** 3 * one_minus_cos01  # (2.14)
    elif math.isfinite(phi04):
        one_minus_cos04 = 1.0 - math.cos(phi04)
    else:
        raise ControllerError(f"phi04 must be finite, got {phi04}")
    return m * g * (l_max - l_min) * one_minus_cos04 + m * g * l_max * one_minus_cos01 * (
        (l_max / l_min) ** 2 - 1.0
    )


@dataclass(frozen=True)
class EnergyFeedback:
    """The energy feedback (2.44)-(2.46) on a slide coordinate ``x`` in ``[x_min, x_max]``.

    ``u* = x0 - s (Hs - H) gamma dx`` while moving away from the vertical
    (``phi phi' > 0``) and ``x0 + s (Hs - H) gamma dx`` while moving towards it, saturated
    to ``[x_min, x_max]`` (2.46), with ``x0, dx`` the mid-point and half-range (2.45) and
    ``s = +1`` if ``x`` is the distance of the mass from O (``-1`` if it moves the mass
    towards O).

    Sign: (2.44) is printed with ``+dl`` for ``phi phi' > 0``, which for ``H < Hs`` gives
    the long pendulum while moving outwards: the damping law (2.40), which removes energy.
    The text of Fig. 2.9 (energy rising: ``l_max -> l_min`` at ``phi = 0``) and (2.39)
    need the opposite sign, used here; with the printed sign the energy runs away from the
    set point.
    """

    x_min: float
    """lower slide limit [m] (``l_min`` for the point-mass pendulum)"""
    x_max: float
    """upper slide limit [m]"""
    gamma: float
    """gain [1/J]: the error at which the law saturates is ``1/gamma``"""
    distance: bool = True
    """True: a larger ``x`` puts the mass further from O"""

    def __post_init__(self) -> None:
        _check_limits(self.x_min, self.x_max)
        if not (math.isfinite(self.gamma) and self.gamma >= 0):
            raise ControllerError(f"gain gamma must be finite and >= 0 [1/J], got {self.gamma}")

    @property
    def x0(self) -> float:
        """(2.45) [m]"""
        return 0.5 * (self.x_max + self.x_min)

    @property
    def dx(self) -> float:
        """(2.45) [m]"""
        return 0.5 * (self.x_max - self.x_min)

    def length(self, H: float, Hs: float, outward: bool) -> float:
        """Slide position (2.44)-(2.46) [m] for energy ``H`` and set point ``Hs`` [J]."""
        s = 1.0 if self.distance else -1.0
        u = self.x0 + (-1.0 if outward else 1.0) * s * (Hs - H) * self.gamma * self.dx
        return min(max(u, self.x_min), self.x_max)


class SlideHold:
    """Slide force that keeps the slide still: solves ``M a + h = tau`` with ``a_l = 0``
    and ``tau_phi = -c phi'`` (the pivot friction the mode applies) for ``tau_l``."""

    n_states = 0
    smooth = True
    """differentiable in the state: orbits take the exact monodromy (:mod:`walking.orbits`)"""

    def __init__(self, body: MultiBody, pivot_friction: float = 0.0) -> None:
        self.body = body
        self.c = pivot_friction

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        M = self.body.mass_matrix(q)
        h = self.body.nonlinear_effects(q, v)
        a_phi = (-self.c * v[0] - h[0]) / M[0, 0]
        return np.array([0.0, M[1, 0] * a_phi + h[1]])

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return np.zeros(0)


def hanging_angle(body: MultiBody, x: float) -> float:
    """Angle of stable rest with the slide at ``x`` [rad]: 0 for the point-mass pendulum,
    about 0.07 rad for the setup (2.47), whose centres of mass are 0.04 m off the rod
    axis. The switch "at the vertical" of (2.39) is the passage through this angle: the
    bottom of the swing, where the mass is raised at the highest speed."""
    c = np.asarray(body.com(np.array([0.0, x])))
    # rotation about +y: height z = c_z cos(phi) - c_x sin(phi) is lowest here
    return float(math.atan2(c[0], -c[2]))


def feedback_modes(
    body: MultiBody, law: EnergyFeedback, setpoint: Setpoint, friction: float = 0.0
) -> dict[str, Mode]:
    """Modes ``"outward"`` (``(phi - phi_eq) phi' > 0``, :func:`hanging_angle`) and
    ``"inward"``, same body, slide held;
    the guards re-choose the slide position from (2.44)-(2.46) with the energy before
    the switch. ``body`` has ``q = [phi, x]``."""
    if body.nq != 2 or body.nv != 2:
        raise ControllerError(f"need a 2-DOF model q = [phi, slide], got nq = {body.nq}")

    def switch(to: str) -> Guard:
        def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
            x_new = law.length(body.total_energy(q, v), setpoint(t), outward=to == "outward")
            q_new = np.array([q[0], x_new])
            ratio = body.mass_matrix(q)[0, 0] / body.mass_matrix(q_new)[0, 0]
            return Reset(to, q_new, np.array([v[0] * ratio, 0.0]))

        if to == "outward":
            return Guard(
                "inward->outward at phi = phi_eq",
                lambda t, q, v, z: float(q[0]) - hanging_angle(body, float(q[1])),
                0.0,
                reset,
            )
        return Guard("outward->inward at phi' = 0", lambda t, q, v, z: float(v[0]), 0.0, reset)

    hold = SlideHold(body, friction)
    return {
        name: Mode(name, body, hold, (switch(other),), friction=np.array([friction, 0.0]))
        for name, other in (("outward", "inward"), ("inward", "outward"))
    }


def run_energy_feedback(
    body: MultiBody,
    law: EnergyFeedback,
    setpoint: Setpoint,
    phi0: float,
    t_end: float,
    friction: float = 0.0,
) -> SimLog:
    """From rest at ``phi0`` [rad] with the slide at the "inward" position for the energy
    at rest; ``setpoint(t)`` [J] may step."""
    if not (math.isfinite(phi0) and math.isfinite(t_end) and t_end > 0):
        raise ControllerError(f"need a finite phi0 and t_end > 0, got {phi0}, {t_end}")
    if not (math.isfinite(friction) and friction >= 0):
        raise ControllerError(f"friction must be finite and >= 0 [N m s], got {friction}")
    q_rest = np.array([phi0, law.x0])
    x0 = law.length(body.total_energy(q_rest, np.zeros(2)), setpoint(0.0), outward=False)
    # just off rest so that (phi - phi_eq) phi' < 0 (inward) holds from the first instant
    v0 = np.array([-1e-12 * math.copysign(1.0, phi0 - hanging_angle(body, x0)), 0.0])
    modes = feedback_modes(body, law, setpoint, friction)
    return simulate(
        modes,
        "inward",
        np.array([phi0, x0]),
        v0,
        t_end,
        settings=SimulationSettings(zeno_events=10**9, max_events=10**6),
    )
