"""The ballistic step of the two-link (compass) model, section 5.2.3: (4.9)-(4.14), Fig. 5.13.

Coordinates. ``z = [phi, alpha]`` of (4.9) are the stance model's ``q`` of the bundled
``compass`` (``load_model("compass").stance("left")``, joints ``[left_foot_pivot,
hip_pitch]``) without any change of sign or offset: ``phi`` is the stance leg's angle
(its foot-to-hip vector from the upward vertical, positive when the hip is ahead, +x, of
the foot), ``alpha`` the inter-leg angle, and ``psi = phi + alpha`` the swing leg's angle
measured in the same way (its foot-to-hip vector from the upward vertical: the swing foot
is behind the hip for ``psi > 0``). At ``q = 0`` both legs are vertical and the swing foot
touches the ground at the stance foot.

The symmetric step (4.14) of half angle ``phi0`` starts with the stance leg in front,
leaning back, and the swing leg behind, its foot on the ground: ``q(0) = [-phi0, 2 phi0]``
(equal legs); it ends with the legs' attitudes exchanged, ``phi(T) = psi(0)`` and
``psi(T) = phi(0)``, i.e. ``q(T) = [phi0, -2 phi0] = -q(0)`` as (4.14) has it. The swing
leg's inter-link velocity is zero at both ends and ``phi'(T) = phi'(0)``. The symmetric
motion passes through ``q = 0`` at ``T/2``, where the swing foot grazes the ground at the
stance foot (the model has no contact for the swing foot; with the bundled parameters it is
above the ground everywhere else).

The printed (4.9) is not the linearisation of this mechanism (see :func:`linear_model`);
the corrected one equals the exact model's linearisation at ``q = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from ballistic.errors import ProblemError
from ballistic.flow import ZeroTorqueFlow
from ballistic.problem import BVPResult, LinearCondition, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from rotto_dyn.model import load_model
from rotto_dyn.multibody import Array
from rotto_dyn.params import gravity, parameters
from rotto_dyn.stance import StanceModel

#: grid points on which the first root of the symmetric step's time equation is bracketed
ROOT_GRID = 512
#: |v(T) - v(0)| [rad/s] below which a solved step is symmetric ((4.14)'s phi'(T) = phi'(0))
SYMMETRY_TOL = 1e-7


class NoSymmetricStepError(ProblemError):
    """The symmetric boundary-value problem (4.14) has no solution for these parameters."""


@dataclass(frozen=True)
class CompassParameters:
    """The quantities of (4.9). Lengths along a leg, centres of mass as the thesis measures
    them (``cg1_y`` from the hip B on link OB, ``cg2_y`` from the foot D on link BD)."""

    m1: float
    """stance leg mass [kg]"""
    m2: float
    """swing leg mass [kg]"""
    a1: float
    """stance leg length OB [m]"""
    a2: float
    """swing leg length BD [m]"""
    cg1_y: float
    """stance leg centre of mass from B [m] (negative: towards O)"""
    cg2_y: float
    """swing leg centre of mass from D [m] (negative: towards B)"""
    I1: float
    """stance leg inertia about its centre of mass [kg m^2]"""
    I2: float
    """swing leg inertia about its centre of mass [kg m^2]"""
    g: float
    """gravity along the upward vertical [m/s^2]: negative, the thesis's sign (3.17)"""

    @classmethod
    def from_file(cls) -> CompassParameters:
        """The ``[compass]`` set of ``urdf/parameters.toml`` (all assumed, section 5.2.3)."""
        p = parameters("compass")
        names = ("m1", "m2", "a1", "a2", "cg1_y", "cg2_y", "I1", "I2")
        return cls(**{k: p[k] for k in names}, g=-gravity())

    @property
    def l1(self) -> float:
        """stance leg centre of mass from the foot O [m]"""
        return self.a1 + self.cg1_y

    @property
    def l2(self) -> float:
        """swing leg centre of mass from the hip B [m]"""
        return self.a2 + self.cg2_y

    @property
    def b1(self) -> float:
        return self.I1 + self.I2 + self.m1 * self.l1**2 + self.m2 * (self.l2**2 + self.a1**2)

    @property
    def b2(self) -> float:
        return self.m2 * self.a1

    @property
    def b3(self) -> float:
        return self.I2 + self.m2 * self.l2**2


def linear_model(p: CompassParameters | None = None, printed: bool = False) -> tuple[Array, Array]:
    """``B, A`` of ``B z'' + A z = 0`` (4.10), ``z = [phi, alpha]``, with the thesis's
    ``b1, b2, b3`` as printed under (4.9).

    The printed (4.9) reads

    .. math::

        (b_1 + 2 b_2 l_2)\\ddot\\varphi + (b_3 + b_2 l_2)\\ddot\\alpha
            - m_2 g (l_2 (\\varphi + \\alpha) + a_1 \\varphi) - m_1 g l_1 \\varphi = 0

        (b_3 + b_2 l_2)\\ddot\\varphi + b_3 \\ddot\\alpha - m_2 g l_2 (\\varphi + \\alpha) = 0

    with ``l1 = a1 + cg1_y``, ``l2 = a2 + cg2_y``. That is the linearisation of a
    *stretched* double pendulum (both links on the same side of their joints: two inverted
    links for ``g > 0``, two hanging ones for ``g < 0``), not of the compass, whose swing
    leg hangs from the hip while the stance leg stands on its foot. Two slips, for the
    thesis's ``g = -9.81``:

    * the cross terms ``b2 l2 = m2 a1 l2`` change sign (``b1 - 2 b2 l2``, ``b3 - b2 l2``):
      the kinetic energy's coupling is ``-m2 a1 l2 cos(alpha) phi' psi'`` for legs folded at
      the hip (``b2 = m2 a1`` itself is right; it always appears times ``l2``);
    * the stance leg's gravity terms change sign (``+ (m1 l1 + m2 a1) g phi``): it is an
      inverted pendulum.

    The print has both modes of one kind (both oscillating for ``g < 0``, both diverging for
    ``g > 0``; the signs of ``eig(A, B)`` do not depend on the coordinates, by Sylvester's
    law of inertia), which contradicts the thesis's own normal form (4.11); the corrected
    model has one of each, and equals the exact model's linearisation at ``q = 0``.

    Args:
        p: the parameters (default the parameter file's).
        printed: return the printed (4.9) instead of the corrected one.
    """
    p = p or CompassParameters.from_file()
    s = 1.0 if printed else -1.0
    c = p.b2 * p.l2
    B = np.array([[p.b1 + s * 2.0 * c, p.b3 + s * c], [p.b3 + s * c, p.b3]])
    k2 = -p.m2 * p.g * p.l2
    k1 = -s * (p.m1 * p.l1 + p.m2 * p.a1) * p.g
    A = np.array([[k1 + k2, k2], [k2, k2]])
    return B, A


@dataclass(frozen=True)
class Modes:
    """The normal form (4.11): ``z = R x``, ``x1'' + w1^2 x1 = 0``, ``x2'' - w2^2 x2 = 0``.

    ``R`` is scaled so that ``R^T B R = I``; its first column is the oscillating mode.
    """

    R: Array
    w1: float
    """oscillating mode's angular frequency [rad/s]"""
    w2: float
    """diverging mode's rate [1/s]"""

    @classmethod
    def of(cls, B: Array, A: Array) -> Modes:
        """The modes of ``B z'' + A z = 0``; :class:`NoSymmetricStepError` unless there is
        exactly one oscillating and one diverging mode (the case (4.11) assumes)."""
        lam, R = scipy.linalg.eigh(A, B)
        if not lam[0] < 0.0 < lam[1]:
            raise NoSymmetricStepError(
                f"eig(A, B) = {lam.tolist()}: (4.11) needs one oscillating (> 0) and one "
                "diverging (< 0) mode; check the signs of B and A (linear_model)"
            )
        return cls(R[:, ::-1].copy(), math.sqrt(lam[1]), math.sqrt(-lam[0]))

    def to_modal(self, z: Array) -> Array:
        """``x = R^-1 z``."""
        return np.linalg.solve(self.R, np.asarray(z, float))

    def motion(self, x0: Array, xT: Array, T: float, t: Array) -> tuple[Array, Array]:
        """``x(t)`` and ``x'(t)`` (rows: times) of the closed form (4.12)."""
        t = np.asarray(t, float)[:, None]
        w1, w2 = self.w1, self.w2
        s1, s2 = math.sin(w1 * T), math.sinh(w2 * T)
        if abs(s1) < 1e-12:
            raise NoSymmetricStepError(
                f"T = {T} s is a multiple of the oscillating mode's half period "
                f"{math.pi / w1:.6g} s: (4.12) has no unique solution"
            )
        x = np.column_stack(
            [
                (xT[0] * np.sin(w1 * t) + x0[0] * np.sin(w1 * (T - t))) / s1,
                (xT[1] * np.sinh(w2 * t) + x0[1] * np.sinh(w2 * (T - t))) / s2,
            ]
        )
        dx = np.column_stack(
            [
                w1 * (xT[0] * np.cos(w1 * t) - x0[0] * np.cos(w1 * (T - t))) / s1,
                w2 * (xT[1] * np.cosh(w2 * t) - x0[1] * np.cosh(w2 * (T - t))) / s2,
            ]
        )
        return x, dx


def modes(p: CompassParameters | None = None) -> Modes:
    """The modes of the corrected linear model (4.10)-(4.11)."""
    return Modes.of(*linear_model(p))


@cache
def stance() -> StanceModel:
    """The bundled compass rooted at its left foot (the exact model)."""
    return load_model("compass").stance("left")


def start_configuration(step_half_angle: float, p: CompassParameters | None = None) -> Array:
    """``q(0) = [-phi0, 2 phi0]``: stance leg in front leaning back by ``phi0`` [rad], the
    swing leg as far behind, both feet on the ground (equal legs only)."""
    p = p or CompassParameters.from_file()
    if not math.isclose(p.a1, p.a2, rel_tol=1e-12):
        raise ProblemError(
            f"the symmetric step (4.14) needs equal legs, got a1 = {p.a1} m, a2 = {p.a2} m"
        )
    return np.array([-step_half_angle, 2.0 * step_half_angle])


def swapped_end(q0: Array) -> Array:
    """The legs-exchanged configuration: ``phi(T) = psi(0)``, ``psi(T) = phi(0)``, so
    ``q(T) = [phi + alpha, -alpha]``; ``-q(0)`` of (4.14) when the swing foot of ``q0`` is on
    the ground (``alpha = -2 phi``).

    ``rotto_dyn.mirror.leg_swapped`` returns ``q0`` itself for the compass: its one hip
    joint is its own mirror by name, so it is copied instead of negated, and the pivot is
    matched to the stance leg's own pitch instead of the swing leg's.
    """
    q0 = np.asarray(q0, float)
    return np.array([q0[0] + q0[1], -q0[1]])


def step_length(q: Array) -> float:
    """Distance between the feet [m] at ``q`` in the exact model."""
    return float(abs(stance().swing_foot_placement(np.asarray(q, float)).translation[0]))


@dataclass(frozen=True)
class LinearSymmetricStep:
    """The closed-form solution of the linear symmetric problem (4.12), (4.14)."""

    step_half_angle: float
    """phi0 [rad]"""
    q0: Array
    q_end: Array
    """``q(T) = -q(0)`` [rad]"""
    T: float
    """step time [s]"""
    v0: Array
    """``[phi'(0), alpha'(0)]`` [rad/s], ``alpha'(0) = 0`` up to rounding"""
    v_end: Array
    """``[phi'(T), alpha'(T)]`` from (4.12) [rad/s]"""
    modes: Modes
    oscillating_share: float
    """the oscillating mode's part of ``alpha(0)``, over ``alpha(0)``; > 0 guarantees a
    step with ``T < 2 pi / w1``"""

    @property
    def phidot0(self) -> float:
        return float(self.v0[0])

    @property
    def symmetry_residual(self) -> float:
        """``max(|alpha'(0)|, |alpha'(T)|, |phi'(T) - phi'(0)|)`` [rad/s]"""
        return float(max(abs(self.v0[1]), abs(self.v_end[1]), abs(self.v_end[0] - self.v0[0])))

    def motion(self, t: Array) -> tuple[Array, Array]:
        """``q(t)`` and ``v(t)`` (rows: times) of the linear motion."""
        m = self.modes
        x, dx = m.motion(m.to_modal(self.q0), m.to_modal(self.q_end), self.T, t)
        return x @ m.R.T, dx @ m.R.T


def linear_symmetric_step(
    step_half_angle: float, p: CompassParameters | None = None
) -> LinearSymmetricStep:
    """Solve (4.14) on the corrected linear model: the unknowns are ``phi'(0)`` and ``T``.

    With ``x(T) = -x(0)``, (4.12) gives ``x1'(0) = -x1(0) w1 cot(w1 T/2)`` and
    ``x2'(0) = -x2(0) w2 coth(w2 T/2)``; ``alpha'(0) = R_21 x1'(0) + R_22 x2'(0) = 0`` is one
    equation in ``T`` alone. Times ``-sin(w1 T/2) sinh(w2 T/2)`` it is smooth:

    .. math::

        F(\\tau) = R_{21} x_1(0) w_1 \\cos w_1\\tau \\sinh w_2\\tau
                 + R_{22} x_2(0) w_2 \\sin w_1\\tau \\cosh w_2\\tau = 0,
        \\quad \\tau = T/2,

    and ``x(0)`` is proportional to ``phi0``, so ``T`` does not depend on the step length
    and the motion scales with it (Fig. 5.13a). ``F'(0) = w1 w2 alpha(0)``; at
    ``tau = pi/w1`` ``F = -R_21 x1(0) w1 sinh(w2 pi/w1)``: a root with ``T < 2 pi/w1``
    exists when the oscillating mode carries a part of ``alpha(0)`` of the same sign
    (``oscillating_share > 0``). The symmetric solution passes through ``q = 0`` at
    ``T/2``, which gives ``alpha'(T) = 0`` and ``phi'(T) = phi'(0)`` (checked in
    ``symmetry_residual``).

    Raises:
        NoSymmetricStepError: no root with ``T < 2 pi / w1``.
    """
    m = modes(p)
    q0 = start_configuration(step_half_angle, p)
    qT = swapped_end(q0)
    x0 = m.to_modal(q0)
    R = m.R
    w1, w2 = m.w1, m.w2

    def F(tau: float) -> float:
        return float(
            R[1, 0] * x0[0] * w1 * math.cos(w1 * tau) * math.sinh(w2 * tau)
            + R[1, 1] * x0[1] * w2 * math.sin(w1 * tau) * math.cosh(w2 * tau)
        )

    share = float(R[1, 0] * x0[0] / q0[1])
    taus = np.linspace(0.0, math.pi / w1, ROOT_GRID + 1)[1:]
    values = np.array([F(t) for t in taus])
    sign_change = np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))
    if sign_change.size == 0:
        raise NoSymmetricStepError(
            f"F(tau) keeps its sign on (0, pi/w1 = {math.pi / w1:.4g} s]: no symmetric step "
            f"with T < {2 * math.pi / w1:.4g} s; the oscillating mode carries "
            f"{share:.3g} of alpha(0) (a root is guaranteed only when this is > 0), "
            f"w1 = {w1:.4g} rad/s, w2 = {w2:.4g} 1/s"
        )
    i = int(sign_change[0])
    tau = float(brentq(F, taus[i], taus[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps))
    T = 2.0 * tau
    _, dx = m.motion(x0, m.to_modal(qT), T, np.array([0.0, T]))
    vel = dx @ R.T
    return LinearSymmetricStep(step_half_angle, q0, qT, T, vel[0], vel[1], m, share)


@dataclass
class NonlinearSymmetricStep:
    """The symmetric step (4.14) of the exact model, found by shooting."""

    step_half_angle: float
    """phi0 [rad]"""
    q0: Array
    q_end: Array
    bvp: BVPResult
    """the shooting result: unknowns ``phi'(0)``, ``T``; residual ``q(T) - q_end``, ``alpha'(T)``"""
    v_end: Array
    """``v(T)`` of the solved motion [rad/s]"""
    energy: float
    """total energy of the exact model at the start [J]"""
    energy_drift: float
    """total energy at ``T`` minus at 0 [J] (zero for a ballistic motion)"""
    linear: LinearSymmetricStep
    """the linear solution of the same step (the default seed)"""

    @property
    def T(self) -> float:
        return self.bvp.T

    @property
    def phidot0(self) -> float:
        return float(self.bvp.v0[0])

    @property
    def symmetry_residual(self) -> float:
        """``|v(T) - v(0)|_max`` [rad/s]: (4.14)'s ``phi'(T) = phi'(0)``, not imposed."""
        return float(np.max(np.abs(self.v_end - self.bvp.v0)))

    @property
    def converged(self) -> bool:
        return self.bvp.converged and self.symmetry_residual <= SYMMETRY_TOL


def nonlinear_symmetric_step(
    step_half_angle: float,
    guess: tuple[float, float] | None = None,
    settings: ShootingSettings | None = None,
) -> NonlinearSymmetricStep:
    """Solve (4.14) on the exact model by Levenberg-Marquardt single shooting.

    The unknowns are ``phi'(0)`` and ``T`` (``alpha'(0) = 0`` fixed); the residuals
    ``q(T) - q_end`` with ``q_end`` the legs-swapped start (:func:`swapped_end`) and
    ``alpha'(T) = 0``: three equations, consistent by the mechanism's symmetry.

    Args:
        step_half_angle: phi0 [rad].
        guess: ``(phi'(0) [rad/s], T [s])``; default the linear solution (4.12).
        settings: shooting settings (default :class:`ShootingSettings`).
    """
    st = stance()
    lin = linear_symmetric_step(step_half_angle)
    phidot, T = guess if guess is not None else (lin.phidot0, lin.T)
    problem = StepProblem(
        st,
        lin.q0,
        lin.q_end,
        T,
        free=np.array([True, False]),
        v0_fixed=np.zeros(2),
        free_T=True,
        conditions=(LinearCondition.zero_velocity_at_end(st, ["hip_pitch"]),),
    )
    bvp = solve_lm(problem, np.array([phidot, T]), settings)
    x0 = np.concatenate([lin.q0, bvp.v0])
    s = settings or ShootingSettings()
    xT = ZeroTorqueFlow(st, s.rtol, s.atol, s.method).integrate(x0, bvp.T).xT
    n = st.nv
    e0 = st.total_energy(lin.q0, bvp.v0)
    return NonlinearSymmetricStep(
        step_half_angle,
        lin.q0,
        lin.q_end,
        bvp,
        xT[n:],
        e0,
        st.total_energy(xT[:n], xT[n:]) - e0,
        lin,
    )


@dataclass(frozen=True)
class VirtualConstraint:
    """``alpha = f(phi)`` along a step (Fig. 5.13a), sampled uniformly in time."""

    step_half_angle: float
    t: Array
    """[s]"""
    phi: Array
    """[rad]"""
    alpha: Array
    """[rad]"""


def virtual_constraint(
    step_half_angle: float, samples: int = 101, nonlinear: bool = False
) -> VirtualConstraint:
    """``(phi(t), alpha(t))`` of the linear (default) or the exact symmetric step.

    The samples define ``alpha = f(phi)`` only while ``phi`` increases monotonically. With
    the bundled parameters it does along every linear step (they all scale from one), but
    the exact step's stance leg moves backwards through the middle of the step
    (``phi'(T/2) < 0``) above a half angle of about 10.95 deg; other parameter sets can do
    this in the linear case too.
    """
    if nonlinear:
        step = nonlinear_symmetric_step(step_half_angle)
        if not step.converged:
            raise NoSymmetricStepError(f"phi0 = {step_half_angle} rad: {step.bvp.message}")
        t = np.linspace(0.0, step.T, samples)
        res = ZeroTorqueFlow(stance()).integrate(
            np.concatenate([step.q0, step.bvp.v0]), step.T, dense=True
        )
        assert res.sol is not None
        q = res.sol(t)[:2].T
    else:
        lin = linear_symmetric_step(step_half_angle)
        t = np.linspace(0.0, lin.T, samples)
        q, _ = lin.motion(t)
    return VirtualConstraint(step_half_angle, t, q[:, 0], q[:, 1])


@dataclass(frozen=True)
class EnergyCurve:
    """Total energy against step length (Fig. 5.13b)."""

    step_half_angle: Array
    """phi0 [rad]"""
    step_length: Array
    """distance between the feet [m] (``2 a sin phi0``)"""
    T: Array
    """step time [s]"""
    phidot0: Array
    """[rad/s]"""
    energy: Array
    """total energy of the exact model at the start [J] (potential zero at the ground)"""
    converged: Array
    """per angle; all true for the linear solution"""


def energy_vs_step_length(angles: Array, nonlinear: bool = False) -> EnergyCurve:
    """Fig. 5.13b: the exact model's total energy ``st.total_energy(q(0), v(0))`` at the
    start of the linear (default) or exact symmetric step for each half angle [rad].

    The nonlinear steps are solved in order of increasing angle, each seeded from the
    previous solution (continuation).
    """
    angles = np.asarray(angles, float)
    st = stance()
    T, phidot, energy, ok = (np.zeros(angles.size) for _ in range(4))
    prev: tuple[float, float, float] | None = None  # (phi0, phi'(0), T) solved last
    for i in np.argsort(angles):
        a = float(angles[i])
        if nonlinear:
            # phi'(0) scales with phi0 to first order (the linear solution)
            guess = None if prev is None else (prev[1] * a / prev[0], prev[2])
            nl = nonlinear_symmetric_step(a, guess)
            T[i], phidot[i], energy[i], ok[i] = nl.T, nl.phidot0, nl.energy, nl.converged
            if nl.converged:
                prev = (a, nl.phidot0, nl.T)
        else:
            lin = linear_symmetric_step(a)
            T[i], phidot[i], ok[i] = lin.T, lin.phidot0, True
            energy[i] = st.total_energy(lin.q0, lin.v0)
    lengths = np.array([step_length(start_configuration(a)) for a in angles])
    return EnergyCurve(angles, lengths, T, phidot, energy, ok.astype(bool))
