"""Independent Lagrangian reference models, written from the thesis's formulas.

They share no code with the Pinocchio path: their parameters come straight from
``urdf/parameters.toml`` (or, for a foreign URDF, from its ``<inertial>`` tags) and their
equations are the thesis's, corrected where the printed text has a slip (each noted).
They exist only to test :mod:`rotto_dyn` (``rotto check``, ``tests/``).

All models give ``M(q)``, the bias ``h(q, v) = C(q, v) v + g(q)``, ``g(q)``, ``T`` and
``V``; :class:`AnalyticModel` derives RNEA ``tau = M a + h`` and ABA ``a = M^-1 (tau - h)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from rotto_dyn.params import ParameterSet, gravity, parameters

Array = np.ndarray


class AnalyticModel:
    """Base: RNEA, ABA and total energy from ``M``, ``h``, ``T`` and ``V``."""

    nv: int = 0

    def mass_matrix(self, q: Array) -> Array:
        raise NotImplementedError

    def bias(self, q: Array, v: Array) -> Array:
        raise NotImplementedError

    def gravity(self, q: Array) -> Array:
        return self.bias(q, np.zeros(self.nv))

    def kinetic_energy(self, q: Array, v: Array) -> float:
        return 0.5 * float(v @ self.mass_matrix(q) @ v)

    def potential_energy(self, q: Array) -> float:
        raise NotImplementedError

    def total_energy(self, q: Array, v: Array) -> float:
        return self.kinetic_energy(q, v) + self.potential_energy(q)

    def rnea(self, q: Array, v: Array, a: Array) -> Array:
        return self.mass_matrix(q) @ a + self.bias(q, v)

    def aba(self, q: Array, v: Array, tau: Array) -> Array:
        return np.linalg.solve(self.mass_matrix(q), tau - self.bias(q, v))


# --------------------------------------------------------------------------- chapter 2
@dataclass(frozen=True)
class VariableLengthPendulum(AnalyticModel):
    """Point mass ``m`` on a massless rod of length ``l`` (Fig. 2.1), q = [phi, l].

    (2.5): ``m l^2 phi'' + 2 m l l' phi' + m g l sin(phi) = M`` and
    ``m l'' - m l phi'^2 - m g cos(phi) = F`` with ``g = +9.81`` and ``phi`` from the
    downward vertical (the thesis prints ``2 m l phi'`` for ``2 m l l' phi'``).
    ``V = -m g l cos(phi)`` (zero at the suspension point O); the thesis's (2.3)
    ``V = m g l cos(phi)`` is the same with its ``g = -9.81``.
    """

    m: float
    g: float
    nv: int = 2

    @classmethod
    def from_parameters(cls, pset: ParameterSet | None = None) -> VariableLengthPendulum:
        p = pset or parameters("vlp")
        return cls(p["mass"], gravity())

    def mass_matrix(self, q: Array) -> Array:
        return np.diag([self.m * q[1] ** 2, self.m])

    def bias(self, q: Array, v: Array) -> Array:
        phi, length = q
        dphi, dl = v
        return np.array(
            [
                2 * self.m * length * dl * dphi + self.m * self.g * length * math.sin(phi),
                -self.m * length * dphi**2 - self.m * self.g * math.cos(phi),
            ]
        )

    def potential_energy(self, q: Array) -> float:
        return -self.m * self.g * q[1] * math.cos(q[0])


# --------------------------------------------------------------------------- chapters 3-4
@dataclass(frozen=True)
class TwoLinkPendulum(AnalyticModel):
    """Two links on hinges at O and B, q = [phi, alpha]: (3.1)-(3.5) and (3.43)-(3.50).

    ``T = 1/2 [a11 phi'^2 + 2 a12 phi' (phi' + alpha') cos(alpha + eps) + a22 (phi' + alpha')^2]``
    ``V = b11 cos(phi - gamma0) + b12 cos(phi - gamma1) + b13 cos(phi + alpha - gamma2)``

    The double pendulum (3.1)-(3.2) is ``gamma* = eps = 0``, ``b11 + b12 = b1``,
    ``b13 = b2``; the frontal mechanism (3.44)-(3.45) is ``eps = 0``, ``gamma2 = gamma1``.
    ``eps`` and the ``gamma`` s let a link's centre of mass sit off the line of its
    joints (a foreign URDF).
    """

    a11: float
    a12: float
    a22: float
    b11: float
    b12: float
    b13: float
    gamma0: float = 0.0
    gamma1: float = 0.0
    gamma2: float = 0.0
    eps: float = 0.0
    v0: float = 0.0
    """potential energy [J] of the configuration-independent part (a raised pivot O)"""
    nv: int = 2

    @classmethod
    def double_pendulum(cls, name: str = "double_pendulum") -> TwoLinkPendulum:
        """(3.1)-(3.5) from the parameter set (3.17) or (3.31).

        ``a11 = I + m2 OB^2`` with ``I = J1 + m1 r1^2`` about O, ``a12 = m2 r2 OB``,
        ``a22 = J2 + m2 r2^2`` about B; ``b1 = (m1 r1 + m2 OB) g``, ``b2 = m2 r2 g`` with
        the thesis's ``g = -9.81`` (phi from the downward vertical). The thesis prints
        ``b2 = m2 BD g``; ``r2`` is what (3.3) needs, as in ``a12``.
        """
        p = parameters(name)
        m1, m2, ob, r1, r2 = p["m1"], p["m2"], p["l1"], p["r1"], p["r2"]
        g = -gravity()
        return cls(
            a11=p["J1"] + m1 * r1**2 + m2 * ob**2,
            a12=m2 * r2 * ob,
            a22=p["J2"] + m2 * r2**2,
            b11=m1 * r1 * g,
            b12=m2 * ob * g,
            b13=m2 * r2 * g,
        )

    @classmethod
    def frontal(cls) -> TwoLinkPendulum:
        """(3.43)-(3.50) from (3.82). ``g = +9.81``: the heights in (3.42) point up (the
        thesis's ``g = -9.81`` would turn the inverted mechanism into a hanging one).
        ``a22 = I_B = I2 + m2 rho^2`` with ``I2 = 0.56`` (see the parameter file)."""
        p = parameters("frontal")
        m1, m2, ob, oc, rho = p["m1"], p["m2"], p["OB"], p["OC"], p["BD"]
        g = gravity()
        return cls(
            a11=p["I_O"] + m2 * ob**2,
            a12=m2 * ob * rho,
            a22=p["J2"] + m2 * rho**2,
            b11=m1 * g * oc,
            b12=m2 * g * ob,
            b13=m2 * g * rho,
            gamma0=p["gamma0"],
            gamma1=p["gamma1"],
            gamma2=p["gamma1"],
        )

    @classmethod
    def from_planar_urdf(cls, path: str | Path, axis: int = 0) -> TwoLinkPendulum:
        """A fixed-base two-joint URDF whose joints both turn about the same axis
        (``axis``: 0 = x, 1 = y, 2 = z of the link frames, all parallel): its
        ``<inertial>`` and joint origins give the planar parameters, ``g = +9.81`` along -z.
        """
        import yourdfpy

        urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=False)
        joints = [j for j in urdf.robot.joints if j.type in ("revolute", "continuous")]
        if len(joints) != 2:
            raise ValueError(f"{path}: expected two revolute joints, found {len(joints)}")
        links = {lk.name: lk for lk in urdf.robot.links}
        # in-plane coordinates (u, w): the two axes other than the hinge axis, with
        # u x w = hinge axis, so positive angles turn u towards w.
        iu, iw = {0: (1, 2), 1: (2, 0), 2: (0, 1)}[axis]

        def planar(vec: Sequence[float]) -> Array:
            return np.array([vec[iu], vec[iw]])

        def body(name: str) -> tuple[float, Array, float]:
            inert = links[name].inertial
            return (
                float(inert.mass),
                planar(inert.origin[:3, 3]),
                float(inert.inertia[axis, axis]),
            )

        m1, c1, j1 = body(joints[0].child)
        m2, c2, j2 = body(joints[1].child)
        b = planar(joints[1].origin[:3, 3])
        g = gravity()

        def angle(vec: Array) -> float:
            return math.atan2(vec[1], vec[0])

        # height of the world's z axis as a function of the in-plane angle: only valid
        # when z lies in the plane (w or u is z); the test models have z = w.
        if iw != 2 and iu != 2:
            raise ValueError("the hinge axis must be horizontal")
        up = 0.5 * math.pi if iw == 2 else 0.0  # direction of +z in the (u, w) plane

        def term(mass: float, vec: Array) -> tuple[float, float]:
            # z(R(theta) vec) = |vec| cos(theta + angle(vec) - up)
            return mass * g * float(np.linalg.norm(vec)), up - angle(vec)

        pivot_height = float(joints[0].origin[2, 3])
        b11, gm0 = term(m1, c1)
        b12, gm1 = term(m2, b)
        b13, gm2 = term(m2, c2)
        return cls(
            a11=j1 + m1 * float(c1 @ c1) + m2 * float(b @ b),
            a12=m2 * float(np.linalg.norm(b)) * float(np.linalg.norm(c2)),
            a22=j2 + m2 * float(c2 @ c2),
            b11=b11,
            b12=b12,
            b13=b13,
            gamma0=gm0,
            gamma1=gm1,
            gamma2=gm2,
            eps=angle(c2) - angle(b),
            v0=(m1 + m2) * g * pivot_height,
        )

    def _j(self, alpha: float) -> tuple[float, float]:
        c = math.cos(alpha + self.eps)
        return self.a11 + self.a22 + 2 * self.a12 * c, self.a22 + self.a12 * c  # (3.4), (3.5)

    def mass_matrix(self, q: Array) -> Array:
        j1, j2 = self._j(q[1])
        return np.array([[j1, j2], [j2, self.a22]])

    def bias(self, q: Array, v: Array) -> Array:
        phi, alpha = q
        dphi, dalpha = v
        s = self.a12 * math.sin(alpha + self.eps)
        g_body = self.b13 * math.sin(phi + alpha - self.gamma2)
        g_all = self.b11 * math.sin(phi - self.gamma0) + self.b12 * math.sin(phi - self.gamma1)
        return np.array(
            [
                -s * (2 * dphi * dalpha + dalpha**2) - g_all - g_body,  # (3.3) / (3.49)
                s * dphi**2 - g_body,  # (3.3) / (3.50)
            ]
        )

    def potential_energy(self, q: Array) -> float:
        phi, alpha = q
        return self.v0 + (
            self.b11 * math.cos(phi - self.gamma0)
            + self.b12 * math.cos(phi - self.gamma1)
            + self.b13 * math.cos(phi + alpha - self.gamma2)
        )


# --------------------------------------------------------------------------- chapter 5
@dataclass(frozen=True)
class PlanarLink:
    """One link of a planar tree in absolute angles (rotation about +y from the vertical).

    ``up``: the link points from its proximal end upwards at angle 0 (stance leg, torso),
    else downwards (swing leg). ``parent``: index of the link whose distal end carries
    it, ``None`` for the ground pivot, or ``("proximal", i)`` for link i's proximal end.
    """

    name: str
    length: float
    com: float
    """distance [m] of the centre of mass from the proximal end along the link"""
    mass: float
    inertia: float
    up: bool
    parent: int | None | tuple[str, int]


class PlanarTree(AnalyticModel):
    """(4.6) ``H(q) q'' + g L sin q + M(q) q'^2 = Gamma`` in absolute link angles.

    The matrices are not printed in the thesis, so the Lagrangian is written from the
    link geometry (x forward, z up, foot of the first link at the origin) and
    differentiated symbolically (casadi); ``g = +9.81``, ``V = sum m g z``.
    A link at angle ``theta`` points along ``(sin theta, cos theta)`` (up) or
    ``-(sin theta, cos theta)`` (down) in the (x, z) plane... with Pinocchio's sign: a
    positive rotation about +y moves an upward link's tip to +x.
    """

    def __init__(self, links: Sequence[PlanarLink], g: float) -> None:
        self.links = list(links)
        self.nv = len(self.links)
        q = ca.SX.sym("q", self.nv)
        v = ca.SX.sym("v", self.nv)
        proximal: list[ca.SX] = []
        distal: list[ca.SX] = []
        kinetic = ca.SX(0)
        potential = ca.SX(0)
        for i, lk in enumerate(self.links):
            if lk.parent is None:
                start = ca.SX.zeros(2)
            elif isinstance(lk.parent, tuple):
                start = proximal[lk.parent[1]]
            else:
                start = distal[lk.parent]
            s = 1.0 if lk.up else -1.0
            direction = s * ca.vertcat(ca.sin(q[i]), ca.cos(q[i]))
            proximal.append(start)
            distal.append(start + lk.length * direction)
            com = start + lk.com * direction
            vel = ca.jtimes(com, q, v)
            kinetic += 0.5 * lk.mass * ca.dot(vel, vel) + 0.5 * lk.inertia * v[i] ** 2
            potential += lk.mass * g * com[1]
        dT_dv = ca.gradient(kinetic, v)
        M = ca.jacobian(dT_dv, v)
        bias = ca.jtimes(dT_dv, q, v) - ca.gradient(kinetic, q) + ca.gradient(potential, q)
        self._M = ca.Function("M", [q], [M])
        self._h = ca.Function("h", [q, v], [bias])
        self._V = ca.Function("V", [q], [potential])
        self._T = ca.Function("T", [q, v], [kinetic])

    def mass_matrix(self, q: Array) -> Array:
        return np.array(self._M(q))

    def bias(self, q: Array, v: Array) -> Array:
        return np.array(self._h(q, v)).ravel()

    def kinetic_energy(self, q: Array, v: Array) -> float:
        return float(self._T(q, v))

    def potential_energy(self, q: Array) -> float:
        return float(self._V(q))


def five_link(name: str = "five_link") -> PlanarTree:
    """Five-link biped (Fig. 5.5) standing on the foot of link 0.

    Absolute angles ``[stance shank, stance thigh, torso, swing thigh, swing shank]``;
    the thesis orders ``[psi, alpha1, alpha2, beta1, beta2]`` (torso, thighs, shanks),
    see :func:`five_link_thesis_order`. Uniform rods of section 5.2.1 (J = m l^2/12),
    or section 5.3's links for ``five_mass``.
    """
    p = parameters(name)

    def inertia(part: str) -> float:
        if name == "five_mass":
            return p[f"J_{part}"]
        return p[f"m_{part}"] * p[f"l_{part}"] ** 2 / 12.0

    ls, lt, lo = p["l_shank"], p["l_thigh"], p["l_torso"]
    ms, mt, mo = p["m_shank"], p["m_thigh"], p["m_torso"]
    links = [
        PlanarLink("stance_shank", ls, ls / 2, ms, inertia("shank"), True, None),
        PlanarLink("stance_thigh", lt, lt / 2, mt, inertia("thigh"), True, 0),
        PlanarLink("torso", lo, lo / 2, mo, inertia("torso"), True, 1),
        PlanarLink("swing_thigh", lt, lt / 2, mt, inertia("thigh"), False, 1),
        PlanarLink("swing_shank", ls, ls / 2, ms, inertia("shank"), False, 3),
    ]
    return PlanarTree(links, gravity())


#: index of [psi, alpha1, alpha2, beta1, beta2] (4.7) in the order of :func:`five_link`
FIVE_LINK_THESIS_ORDER = (2, 1, 3, 0, 4)


def compass() -> PlanarTree:
    """Two-mass compass (Fig. 5.12): stance leg OB from the foot O up to the hip B, swing
    leg BD down from B; (4.9)'s centres of mass ``a1 + cg1_y`` from O and ``a2 + cg2_y``
    from B. Absolute angles ``[stance leg, swing leg]``."""
    p = parameters("compass")
    a1, a2 = p["a1"], p["a2"]
    links = [
        PlanarLink("stance_leg", a1, a1 + p["cg1_y"], p["m1"], p["I1"], True, None),
        PlanarLink("swing_leg", a2, a2 + p["cg2_y"], p["m2"], p["I2"], False, 0),
    ]
    return PlanarTree(links, gravity())


# --------------------------------------------------------------------------- impact 4.2
@dataclass(frozen=True)
class FrontalImpactParameters:
    """Quantities of section 4.2 for the frontal mechanism (3.82)."""

    m1: float
    m2: float
    I1: float
    """inertia of the lower part about its centre of mass C [kg m^2]"""
    I2: float
    """inertia of the body about its centre of mass D [kg m^2]"""
    OB: float
    BC: float
    BD: float
    gamma1: float
    delta: float
    """angle [rad] of BC from the lower part's midline (0 in the thesis's (3.54))"""

    @classmethod
    def from_parameters(cls) -> FrontalImpactParameters:
        p = parameters("frontal")
        g0, g1, ob, oc = p["gamma0"], p["gamma1"], p["OB"], p["OC"]
        # C seen from B in the lower part's frame (lateral, vertical), right foot at O
        cy = -ob * math.sin(g1) + oc * math.sin(g0)
        cz = -ob * math.cos(g1) + oc * math.cos(g0)
        return cls(
            m1=p["m1"],
            m2=p["m2"],
            I1=p["I_O"] - p["m1"] * oc**2,
            I2=p["J2"],
            OB=ob,
            BC=math.hypot(cy, cz),
            BD=p["BD"],
            gamma1=g1,
            delta=math.atan2(cy, -cz),
        )


def frontal_kinetic_matrix(prm: FrontalImpactParameters, psi: float, phi: float = 0.0) -> Array:
    """The kinetic-energy matrix (3.60) of the free mechanism ``z = [x, y, phi, psi]`` (B's
    position, the lower part's angle, the body's absolute angle)."""
    m1, m2, bc, bd = prm.m1, prm.m2, prm.BC, prm.BD
    cph, sph = math.cos(phi + prm.delta), math.sin(phi + prm.delta)
    cps, sps = math.cos(psi), math.sin(psi)
    m = m1 + m2
    # (3.54)-(3.60): x_C = x + BC sin(phi), y_C = y - BC cos(phi) (here with C's small
    # offset delta from the midline); x_D = x - BD sin(psi), y_D = y + BD cos(psi)
    return np.array(
        [
            [m, 0.0, m1 * bc * cph, -m2 * bd * cps],
            [0.0, m, m1 * bc * sph, -m2 * bd * sps],
            [m1 * bc * cph, m1 * bc * sph, prm.I1 + m1 * bc**2, 0.0],
            [-m2 * bd * cps, -m2 * bd * sps, 0.0, prm.I2 + m2 * bd**2],
        ]
    )


def frontal_impact_reference(
    prm: FrontalImpactParameters, psi: float, dphi: float, dalpha: float
) -> tuple[float, float, Array]:
    """Impact of foot F at phi = 0 with foot O leaving: (3.60)-(3.71) in matrix form.

    The free mechanism ``z = [x, y, phi, psi]`` (B's position, the lower part's angle,
    the body's absolute angle) has the kinetic-energy matrix of (3.60) (printed in
    (3.62) with halved diagonal entries, which (3.61) contradicts); F's velocity vanishes
    after the impact (3.65); O carries no impulse. Returns ``(dphi+, dalpha+, E_F)``
    where ``E_F`` is F's impulse (x lateral towards F, y up) [N s].
    """
    ob, g1, phi = prm.OB, prm.gamma1, 0.0
    M = frontal_kinetic_matrix(prm, psi, phi)
    # F = B + OB (sin(phi + gamma1), -cos(phi + gamma1)); its Jacobian (3.64)
    J_F = np.array(
        [[1.0, 0.0, ob * math.cos(phi + g1), 0.0], [0.0, 1.0, ob * math.sin(phi + g1), 0.0]]
    )
    # before the impact O is fixed: B = O + OB (-sin(phi - gamma1), cos(phi - gamma1))
    z_minus = np.array(
        [-ob * math.cos(phi - g1) * dphi, -ob * math.sin(phi - g1) * dphi, dphi, dphi + dalpha]
    )
    K = np.block([[M, -J_F.T], [J_F, np.zeros((2, 2))]])
    sol = np.linalg.solve(K, np.concatenate([M @ z_minus, np.zeros(2)]))
    z_plus, impulse = sol[:4], sol[4:]
    return float(z_plus[2]), float(z_plus[3] - z_plus[2]), impulse


def frontal_impact_thesis(
    prm: FrontalImpactParameters, psi: float, dphi: float, dalpha: float
) -> tuple[float, float]:
    """The printed closed form (3.72)-(3.73), transcribed literally (``psi`` = body angle
    at the impact). Kept to compare with :func:`frontal_impact_reference`."""
    I1, I2, m1, m2 = prm.I1, prm.I2, prm.m1, prm.m2
    BC, BD, OB, g1 = prm.BC, prm.BD, prm.OB, prm.gamma1
    c = math.cos
    num = (
        I1 * I2
        + BC**2 * I2 * m1
        + BD**2 * I1 * m2
        + BC**2 * BD**2 * m1 * m2
        - 2 * BD**2 * OB**2 * m2**2 * c(2 * psi)
        + (I2 * OB**2 * m1 + I2 * OB**2 * m2 + BD**2 * OB**2 * m1 * m2 - BD**2 * OB**2 * m2**2)
        * c(2 * g1)
        - 4 * OB * m1 * BC * (I2 + BD**2 * m2) * c(g1)
    )
    den = (
        I1 * I2
        - BD**2 * OB**2 * m2**2
        + BC**2 * I2 * m1
        + BD**2 * I1 * m1
        + I2 * OB**2 * m1
        + I2 * OB**2 * m2
        + BC**2 * BD**2 * m1 * m2
        + BD**2 * OB**2 * m1 * m2
        - 2 * BD**2 * OB**2 * m2**2 * c(2 * g1 - 2 * psi)
        - 4 * BC * I2 * OB * m1 * c(g1)
        - 4 * BD**2 * BC * m1 * OB * m2 * c(g1)
    )
    dphi_plus = dphi * num / den
    num_a = (
        BD
        * m2
        * OB
        * (
            (2 * BC**2 * m1 + OB**2 * m1 + OB**2 * m2 + 2 * I1) * c(g1 + psi)
            - 2 * (I1 + BC**2 * m1) * c(g1 - psi)
            - (m1 + m2) * OB**2 * c(3 * g1 - psi)
            + 4 * BC * m1 * OB * (c(2 * g1 - psi) - c(2 * g1 + psi))
        )
    )
    den_a = (
        I1 * I2
        + BD**2 * I1 * (m1 + m2)
        + I2 * OB**2 * (m1 + m2)
        + (BC**2 * m1 + OB**2 * m1 - OB**2 * m2) * BD**2 * m2
        - 2 * BD**2 * OB**2 * m2**2 * c(2 * g1 - 2 * psi)
        - 4 * BC * m1 * OB * (I2 + BD**2 * m2) * c(g1)
    )
    dalpha_plus = dalpha * num_a / den_a + dalpha + dphi - dphi_plus
    return dphi_plus, dalpha_plus


AnalyticFactory = Callable[[], AnalyticModel]

__all__ = [
    "FIVE_LINK_THESIS_ORDER",
    "AnalyticFactory",
    "AnalyticModel",
    "FrontalImpactParameters",
    "PlanarLink",
    "PlanarTree",
    "TwoLinkPendulum",
    "VariableLengthPendulum",
    "compass",
    "five_link",
    "frontal_impact_reference",
    "frontal_impact_thesis",
    "frontal_kinetic_matrix",
]
