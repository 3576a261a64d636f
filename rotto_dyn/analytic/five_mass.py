"""A hand-written Lagrangian model of the bundled planar five-mass biped ``five_mass``.

What it is for: an independent reference, in plain numpy (no Pinocchio, no casadi), that
the tests check Pinocchio's stance model and its swing-foot impact against
(``tests/test_five_mass_reference.py``), and the speed baseline of a closed-form model for
the walking benchmark (:meth:`FiveMassReference.rhs`). It shares no code with the
Pinocchio models: only the numbers of ``urdf/parameters.toml``.

Units: SI throughout -- m, kg, kg m^2, s, rad, N m, J; gravity ``g > 0`` along ``-z``.

Conventions (those of ``load_model("five_mass").stance(side)``, checked against it by the
tests). The robot moves in the x-z plane, x forward, z up; angles are rotations about +y.
The stance coordinates are ``q = [pivot, stance knee, stance hip, swing hip, swing knee]``.
Each link's absolute angle ``theta`` is measured from the vertical, positive when the
link's top (the end nearer the torso) is ahead (+x) of its bottom:

    theta_1 = q0                      stance shank
    theta_2 = theta_1 + q1            stance thigh
    theta_3 = theta_2 + q2            torso
    theta_4 = theta_3 + q3            swing thigh
    theta_5 = theta_4 + q4            swing shank

that is ``theta = T q`` with ``T`` the lower-triangular matrix of ones, and
``omega = T v``. With ``e(t) = (sin t, cos t)`` (x, z), the stance foot at the origin and
the ground the plane ``z = 0``:

    knee    K = l_s e1                hip       H = l_s e1 + l_t e2
    shank   c1 = l_s/2 e1             thigh     c2 = l_s e1 + l_t/2 e2
    torso   c3 = H + l_T/2 e3         (the hips are at the torso's bottom)
    thigh   c4 = H - l_t/2 e4         shank     c5 = H - l_t e4 - l_s/2 e5
    swing foot  F = H - l_t e4 - l_s e5

At ``q = 0`` the robot stands straight with the hip at (0, 0.7). Every point is
``r = sum_j a_j e(theta_j)``, so its velocity is ``sum_j a_j e'(theta_j) omega_j`` with
``e'(t) = (cos t, -sin t)`` and ``e'_j . e'_k = cos(theta_j - theta_k)``.

Dynamics. With ``A`` the 5 x 5 matrix of the coefficients ``a_ij`` of the centres of mass
(rows: links, columns: angles), ``m`` the link masses and ``J`` their inertias about the
centres of mass, ``P = A^T diag(m) A`` and ``b = A^T m`` are constants and

    T_kin = 1/2 omega^T D(theta) omega,   D_jk = P_jk cos(theta_j - theta_k) + J_j delta_jk
    V     = g sum_j b_j cos(theta_j)      (zero at the ground, like Pinocchio's stance model)

Lagrange's equations in the absolute angles are ``D theta'' + S(theta) omega^2 + G = u``
with ``S_jk = P_jk sin(theta_j - theta_k)``, ``G_j = -g b_j sin(theta_j)`` and ``u`` the
torques on the links, ``u = T^-T tau`` (``u_j = tau_j - tau_{j+1}``: joint ``j`` turns the
link above it by ``+tau_j`` and the one below by ``-tau_j``). In the stance coordinates
``M = T^T D T`` and ``h = T^T (S omega^2 + G)``, so ``M a + h = tau``. :meth:`rhs` solves
the 5 x 5 system in the absolute angles and returns ``a = T^-1 theta''``.

Impact (perfectly inelastic: the swing foot stops dead, the old stance foot leaves the
ground, no impulse acts there). The angles do not change; relabelling the legs reverses
them, ``theta' = (theta_5, ..., theta_1)``: each link keeps its orientation and its "top"
is still the end nearer the torso. Take the extended coordinates ``(theta, p)``, ``p`` the
old stance foot's position, with kinetic metric ``[[D, E^T], [E, m_tot I]]``,
``E = [b_j e'_j]``. The motions of the new stance model (new foot fixed) are
``omega = R omega'``, ``p_dot = -J_F R omega'`` with ``R`` the reversal and ``J_F = [f_j e'_j]``
the swing foot's Jacobian (``F = p + sum_j f_j e_j``). The foot impulse does no work on
them, so the momentum conjugate to them is conserved:

    D(theta') omega'+ = R (D(theta) - J_F^T E) omega-
    (J_F^T E)_jk = f_j b_k cos(theta_j - theta_k), so D - J_F^T E = (P - f b^T) o cos + J

(before the impact the old foot is at rest, ``p_dot = 0``). In the new stance coordinates
these are the conserved angular momenta: of the whole robot about the striking foot (the
impulse passes through it) and of the part beyond each joint about that joint (only the
joint's internal impulse acts on it, which has no moment there). One 5 x 5 solve;
``q+ = T^-1 theta'`` (the pivot angle ``theta_5`` taken into [-pi, pi], as Pinocchio reads
it off the foot's rotation), ``v+ = T^-1 omega'+``. It needs no ground contact of the swing foot
(the map is the same formula anywhere), but it is the physical impact only at ``F_z = 0``
with the old foot's vertical velocity after it ``>= 0``
(:attr:`ImpactDetails.old_foot_velocity`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import cos, sin

import numpy as np
import numpy.typing as npt

from rotto_dyn.errors import DimensionError
from rotto_dyn.params import gravity, parameters

Array = npt.NDArray[np.float64]

#: link names in the order of the absolute angles theta_1 .. theta_5
LINKS = ("stance_shank", "stance_thigh", "torso", "swing_thigh", "swing_shank")

_T = np.tril(np.ones((5, 5)))
"""theta = T q (lower-triangular ones)"""
_LOWER = np.tril_indices(5)
"""the lower triangle, row by row (the order :func:`_solve_sym5` takes)"""


@dataclass(frozen=True)
class FiveMassParameters:
    """Masses [kg], lengths [m], inertias about the centres of mass [kg m^2], and |g|
    [m/s^2]. Both legs are equal (section 5.3)."""

    m_thigh: float
    m_shank: float
    m_torso: float
    l_thigh: float
    l_shank: float
    l_torso: float
    J_thigh: float
    J_shank: float
    J_torso: float
    g: float

    @classmethod
    def from_file(cls) -> FiveMassParameters:
        """The ``[five_mass]`` section of the parameter file and its gravity."""
        p = parameters("five_mass")
        names = [n for n in cls.__dataclass_fields__ if n != "g"]
        return cls(**{n: p[n] for n in names}, g=gravity())


@dataclass(frozen=True)
class ImpactDetails:
    """The impact :meth:`FiveMassReference.impact_details` computes."""

    q_new: Array
    """configuration in the new stance coordinates (old swing leg first) [rad]"""
    v_new: Array
    """velocity in the new stance coordinates [rad/s]"""
    impulse: Array
    """impulse (x, z) of the ground on the striking foot [N s]"""
    old_foot_velocity: Array
    """velocity (x, z) of the old stance foot just after the impact [m/s]: it leaves the
    ground when its z component is >= 0"""
    energy_minus: float
    """kinetic energy before [J]"""
    energy_plus: float
    """kinetic energy after [J]"""


class FiveMassReference:
    """The five-mass biped on its stance foot, closed form (module docstring).

    Args:
        p: the parameters (default: :meth:`FiveMassParameters.from_file`).
    """

    nq = 5
    nv = 5

    def __init__(self, p: FiveMassParameters | None = None) -> None:
        p = p or FiveMassParameters.from_file()
        self.p = p
        ls, lt, lT = p.l_shank, p.l_thigh, p.l_torso
        self.masses = np.array([p.m_shank, p.m_thigh, p.m_torso, p.m_thigh, p.m_shank])
        """link masses in the order of :data:`LINKS` [kg]"""
        self.inertias = np.array([p.J_shank, p.J_thigh, p.J_torso, p.J_thigh, p.J_shank])
        """link inertias about their centres of mass [kg m^2]"""
        self.total_mass = float(self.masses.sum())
        self.g = p.g
        # centres of mass c_i = sum_j A_ij e(theta_j)
        self.A = np.array(
            [
                [ls / 2, 0.0, 0.0, 0.0, 0.0],
                [ls, lt / 2, 0.0, 0.0, 0.0],
                [ls, lt, lT / 2, 0.0, 0.0],
                [ls, lt, 0.0, -lt / 2, 0.0],
                [ls, lt, 0.0, -lt, -ls / 2],
            ]
        )
        self.hip_coeffs = np.array([ls, lt, 0.0, 0.0, 0.0])
        """the hip H = sum_j h_j e(theta_j)"""
        self.foot_coeffs = np.array([ls, lt, 0.0, -lt, -ls])
        """the swing foot F = sum_j f_j e(theta_j)"""
        self.P = self.A.T @ (self.masses[:, None] * self.A)
        self.b = self.A.T @ self.masses
        self._gb = self.g * self.b
        self._Jdiag = np.diag(self.inertias)
        # the impact's right-hand side: P - f b^T
        self._P_impact = self.P - np.outer(self.foot_coeffs, self.b)
        # scalars of the fast path (rhs): only the torso's own centre of mass depends on
        # theta_3, and it does not on the swing leg's angles, so P_34 = P_35 = 0
        assert self.P[2, 3] == 0.0 and self.P[2, 4] == 0.0
        D0 = self.P + self._Jdiag
        self._Pc = tuple(
            float(D0[j, k])
            for j, k in [
                (0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 1), (1, 2), (1, 3), (1, 4),
                (2, 2), (3, 3), (3, 4), (4, 4),
            ]
        )  # fmt: skip
        self._Gc = tuple(float(x) for x in self._gb)

    # ------------------------------------------------------------------ kinematics
    @staticmethod
    def angles(q: Array) -> Array:
        """Absolute link angles theta = T q [rad] (:data:`LINKS` order)."""
        return np.cumsum(q)

    def _phase(self, q: Array) -> tuple[Array, Array]:
        """theta and the matrix exp(i (theta_j - theta_k)): cos and sin of the differences."""
        theta = np.cumsum(q)
        z = np.exp(1j * theta)
        return theta, z[:, None] * z.conj()

    def com_positions(self, q: Array) -> Array:
        """Centres of mass (5 x 2: x, z) of the links [m], stance foot at the origin."""
        theta = np.cumsum(q)
        return np.asarray(self.A @ np.stack([np.sin(theta), np.cos(theta)], axis=1))

    def link_velocities(self, q: Array, v: Array) -> tuple[Array, Array]:
        """Velocities (5 x 2: x, z) of the centres of mass [m/s] and the links' angular
        rates omega [rad/s], the stance foot at rest."""
        theta, omega = np.cumsum(q), np.cumsum(v)
        de = np.stack([np.cos(theta), -np.sin(theta)], axis=1) * omega[:, None]
        return np.asarray(self.A @ de), omega

    def com(self, q: Array) -> Array:
        """The whole robot's centre of mass (x, z) [m]."""
        theta = np.cumsum(q)
        return np.array([self.b @ np.sin(theta), self.b @ np.cos(theta)]) / self.total_mass

    def hip(self, q: Array) -> Array:
        """Hip position (x, z) [m]."""
        theta = np.cumsum(q)
        h = self.hip_coeffs
        return np.array([h @ np.sin(theta), h @ np.cos(theta)])

    def swing_foot(self, q: Array) -> Array:
        """Swing foot position (x, z) [m]; it touches the ground at z = 0."""
        theta = np.cumsum(q)
        f = self.foot_coeffs
        return np.array([f @ np.sin(theta), f @ np.cos(theta)])

    def swing_foot_velocity(self, q: Array, v: Array) -> Array:
        """Swing foot velocity (x, z) [m/s]."""
        theta, omega = np.cumsum(q), np.cumsum(v)
        fw = self.foot_coeffs * omega
        return np.array([fw @ np.cos(theta), -(fw @ np.sin(theta))])

    def angular_momentum(self, q: Array, v: Array, point: Array) -> float:
        """Angular momentum [kg m^2/s] about the +y axis through ``point`` (x, z) [m]:
        ``sum_i m_i (z_i - z_p) vx_i - (x_i - x_p) vz_i + J_i omega_i``."""
        r = self.com_positions(q) - np.asarray(point)
        vel, omega = self.link_velocities(q, v)
        cross = r[:, 1] * vel[:, 0] - r[:, 0] * vel[:, 1]
        return float(self.masses @ cross + self.inertias @ omega)

    # ------------------------------------------------------------------ dynamics
    def _abs_mass(self, E: Array) -> Array:
        return np.asarray(self.P * E.real + self._Jdiag)

    def mass_matrix(self, q: Array) -> Array:
        """``M(q) = T^T D(theta) T`` [kg m^2]."""
        _, E = self._phase(np.asarray(q, dtype=float))
        return np.asarray(_T.T @ self._abs_mass(E) @ _T)

    def bias(self, q: Array, v: Array) -> Array:
        """``h(q, v)``, Coriolis and centrifugal plus gravity [N m]: ``M a + h = tau``."""
        theta, E = self._phase(np.asarray(q, dtype=float))
        omega = np.cumsum(v)
        h_abs = (self.P * E.imag) @ (omega * omega) - self._gb * np.sin(theta)
        return np.asarray(_T.T @ h_abs)

    def gravity(self, q: Array) -> Array:
        """Generalized gravity ``dV/dq`` [N m]."""
        theta = np.cumsum(q)
        return np.asarray(_T.T @ (-self._gb * np.sin(theta)))

    def rhs(self, q: Array, v: Array, tau: Array) -> Array:
        """Joint accelerations [rad/s^2] for joint torques ``tau`` [N m] (``tau[0]``: a
        torque at the pivot), the fast path: scalar closed form, one pass, the 5 x 5
        system solved in the absolute angles by an unrolled symmetric elimination (for a
        5 x 5 system numpy's per-call overhead is several times the arithmetic). ``q``,
        ``v``, ``tau`` must be float arrays of length 5; :meth:`aba` checks them."""
        q0, q1, q2, q3, q4 = q.tolist()
        v0, v1, v2, v3, v4 = v.tolist()
        u0, u1, u2, u3, u4 = tau.tolist()
        P11, P12, P13, P14, P15, P22, P23, P24, P25, P33, P44, P45, P55 = self._Pc
        G1, G2, G3, G4, G5 = self._Gc
        t1 = q0
        t2 = t1 + q1
        t3 = t2 + q2
        t4 = t3 + q3
        t5 = t4 + q4
        w1 = v0
        w2 = w1 + v1
        w3 = w2 + v2
        w4 = w3 + v3
        w5 = w4 + v4
        c1, s1, c2, s2, c3, s3 = cos(t1), sin(t1), cos(t2), sin(t2), cos(t3), sin(t3)
        c4, s4, c5, s5 = cos(t4), sin(t4), cos(t5), sin(t5)
        # cos and sin of theta_j - theta_k for the pairs that interact (the torso does not
        # with the swing leg: P_34 = P_35 = 0)
        c12, s12 = c1 * c2 + s1 * s2, s1 * c2 - c1 * s2
        c13, s13 = c1 * c3 + s1 * s3, s1 * c3 - c1 * s3
        c14, s14 = c1 * c4 + s1 * s4, s1 * c4 - c1 * s4
        c15, s15 = c1 * c5 + s1 * s5, s1 * c5 - c1 * s5
        c23, s23 = c2 * c3 + s2 * s3, s2 * c3 - c2 * s3
        c24, s24 = c2 * c4 + s2 * s4, s2 * c4 - c2 * s4
        c25, s25 = c2 * c5 + s2 * s5, s2 * c5 - c2 * s5
        c45, s45 = c4 * c5 + s4 * s5, s4 * c5 - c4 * s5
        # S_jk = P_jk sin(theta_j - theta_k) (antisymmetric), W = omega^2
        S12, S13, S14, S15 = P12 * s12, P13 * s13, P14 * s14, P15 * s15
        S23, S24, S25, S45 = P23 * s23, P24 * s24, P25 * s25, P45 * s45
        W1, W2, W3, W4, W5 = w1 * w1, w2 * w2, w3 * w3, w4 * w4, w5 * w5
        # right-hand side u - S omega^2 - G, u = T^-T tau, G_j = -g b_j sin(theta_j)
        r1 = u0 - u1 - (S12 * W2 + S13 * W3 + S14 * W4 + S15 * W5) + G1 * s1
        r2 = u1 - u2 - (S23 * W3 + S24 * W4 + S25 * W5 - S12 * W1) + G2 * s2
        r3 = u2 - u3 + (S13 * W1 + S23 * W2) + G3 * s3
        r4 = u3 - u4 - (S45 * W5 - S14 * W1 - S24 * W2) + G4 * s4
        r5 = u4 + (S15 * W1 + S25 * W2 + S45 * W4) + G5 * s5
        x1, x2, x3, x4, x5 = _solve_sym5(
            P11,
            P12 * c12,
            P22,
            P13 * c13,
            P23 * c23,
            P33,
            P14 * c14,
            P24 * c24,
            0.0,
            P44,
            P15 * c15,
            P25 * c25,
            0.0,
            P45 * c45,
            P55,
            r1,
            r2,
            r3,
            r4,
            r5,
        )
        return np.array([x1, x2 - x1, x3 - x2, x4 - x3, x5 - x4])

    def aba(self, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike) -> Array:
        """:meth:`rhs` with the inputs converted to float vectors of length 5."""
        return self.rhs(_vec(q, "q"), _vec(v, "v"), _vec(tau, "tau"))

    def kinetic_energy(self, q: Array, v: Array) -> float:
        """``1/2 omega^T D omega`` [J]."""
        _, E = self._phase(np.asarray(q, dtype=float))
        omega = np.cumsum(v)
        return 0.5 * float(omega @ self._abs_mass(E) @ omega)

    def potential_energy(self, q: Array) -> float:
        """``g sum m_i z_i`` [J], zero at the ground z = 0."""
        return float(self._gb @ np.cos(np.cumsum(q)))

    def total_energy(self, q: Array, v: Array) -> float:
        return self.kinetic_energy(q, v) + self.potential_energy(q)

    # ------------------------------------------------------------------ impact
    def impact(self, q: Array, v: Array) -> tuple[Array, Array]:
        """The swing foot's inelastic impact and the support swap (module docstring):
        ``(q+, v+)`` in the stance coordinates on the other leg."""
        q = np.asarray(q, dtype=float)
        theta, E = self._phase(q)
        C = E.real
        # R (D(theta) - J_F^T E) omega-: the conserved momenta, in the new order
        momentum = ((self._P_impact * C + self._Jdiag) @ np.cumsum(v))[::-1]
        # D(theta'), theta' = R theta: cos(theta'_j - theta'_k) is C reversed both ways
        D_new = self.P * C[::-1, ::-1] + self._Jdiag
        w1, w2, w3, w4, w5 = _solve_sym5(*D_new[_LOWER].tolist(), *momentum.tolist())
        # q+ = T^-1 R theta: the joint angles are -q[4], -q[3], -q[2], -q[1]; the pivot
        # angle theta_5 is taken into [-pi, pi] (Pinocchio's new stance model reads it off
        # the foot's rotation)
        q_new = np.empty(5)
        q_new[0] = math.remainder(float(theta[4]), 2.0 * math.pi)
        q_new[1:] = -q[4:0:-1]
        return q_new, np.array([w1, w2 - w1, w3 - w2, w4 - w3, w5 - w4])

    def impact_details(self, q: npt.ArrayLike, v: npt.ArrayLike) -> ImpactDetails:
        """:meth:`impact` with the impulse on the striking foot (the change of the linear
        momentum, the only external impulse), the old foot's velocity after it, and the
        kinetic energies."""
        q_, v_ = _vec(q, "q"), _vec(v, "v")
        q_new, v_new = self.impact(q_, v_)
        # both stance frames are fixed to the ground: their velocities agree
        impulse = self.total_mass * (self._com_velocity(q_new, v_new) - self._com_velocity(q_, v_))
        return ImpactDetails(
            q_new=q_new,
            v_new=v_new,
            impulse=impulse,
            old_foot_velocity=self.swing_foot_velocity(q_new, v_new),
            energy_minus=self.kinetic_energy(q_, v_),
            energy_plus=self.kinetic_energy(q_new, v_new),
        )

    def _com_velocity(self, q: Array, v: Array) -> Array:
        theta, omega = np.cumsum(q), np.cumsum(v)
        bw = self.b * omega
        return np.array([bw @ np.cos(theta), -(bw @ np.sin(theta))]) / self.total_mass


def _vec(x: npt.ArrayLike, what: str) -> Array:
    out = np.asarray(x, dtype=np.float64)
    if out.shape != (5,):
        raise DimensionError(f"five_mass: {what} has shape {out.shape}, expected (5,)")
    return out


def _solve_sym5(
    a11: float,
    a21: float,
    a22: float,
    a31: float,
    a32: float,
    a33: float,
    a41: float,
    a42: float,
    a43: float,
    a44: float,
    a51: float,
    a52: float,
    a53: float,
    a54: float,
    a55: float,
    r1: float,
    r2: float,
    r3: float,
    r4: float,
    r5: float,
) -> tuple[float, float, float, float, float]:
    """``x`` with ``A x = r`` for a symmetric positive definite 5 x 5 ``A`` given by its
    lower triangle: Gaussian elimination without pivoting (``A`` positive definite),
    unrolled, then back substitution. After step k the entries below the diagonal of
    column k are no longer needed: they multiply the back substitution."""
    # eliminate x1 from rows 2..5
    f2, f3, f4, f5 = a21 / a11, a31 / a11, a41 / a11, a51 / a11
    a22 -= f2 * a21
    a32 -= f3 * a21
    a42 -= f4 * a21
    a52 -= f5 * a21
    a33 -= f3 * a31
    a43 -= f4 * a31
    a53 -= f5 * a31
    a44 -= f4 * a41
    a54 -= f5 * a41
    a55 -= f5 * a51
    r2 -= f2 * r1
    r3 -= f3 * r1
    r4 -= f4 * r1
    r5 -= f5 * r1
    # x2 from rows 3..5
    f3, f4, f5 = a32 / a22, a42 / a22, a52 / a22
    a33 -= f3 * a32
    a43 -= f4 * a32
    a53 -= f5 * a32
    a44 -= f4 * a42
    a54 -= f5 * a42
    a55 -= f5 * a52
    r3 -= f3 * r2
    r4 -= f4 * r2
    r5 -= f5 * r2
    # x3 from rows 4..5
    f4, f5 = a43 / a33, a53 / a33
    a44 -= f4 * a43
    a54 -= f5 * a43
    a55 -= f5 * a53
    r4 -= f4 * r3
    r5 -= f5 * r3
    # x4 from row 5
    f5 = a54 / a44
    a55 -= f5 * a54
    r5 -= f5 * r4
    x5 = r5 / a55
    x4 = (r4 - a54 * x5) / a44
    x3 = (r3 - a43 * x4 - a53 * x5) / a33
    x2 = (r2 - a32 * x3 - a42 * x4 - a52 * x5) / a22
    x1 = (r1 - a21 * x2 - a31 * x3 - a41 * x4 - a51 * x5) / a11
    return x1, x2, x3, x4, x5
