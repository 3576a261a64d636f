"""The hand-written five-mass reference (rotto_dyn.analytic.five_mass) against Pinocchio's
stance model of the bundled ``five_mass`` and its swing impact, and the impact's physics
checked without Pinocchio."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn.analytic.five_mass import LINKS, FiveMassReference
from rotto_dyn.errors import DimensionError
from rotto_dyn.impact import SwingImpact
from rotto_dyn.model import load_model
from rotto_dyn.stance import StanceModel

SEED = 20260517
#: random states per comparison
N_STATES = 10
#: M, h, g(q), ABA against Pinocchio, relative to the norm of Pinocchio's value
#: [measured: M, h, g 6.5e-16; ABA 6.2e-15; M a + h = tau of the reference itself 1.4e-14]
DYNAMICS_RTOL = 1e-10
#: energies against Pinocchio, relative to max(|E|, ENERGY_SCALE) (the potential energy
#: crosses zero in random postures) [measured 2.1e-16]
ENERGY_RTOL = 1e-10
#: positions [m] and rotations against Pinocchio's frames [measured 8.9e-16]
KINEMATICS_ATOL = 1e-12
#: the impact against SwingImpact: q+ absolute [rad], v+ relative to max(|v+|, 1 rad/s)
#: [measured 1.7e-16 and 3.6e-14 at touch-down; 8.4e-15 and 9.3e-15 off the ground]
IMPACT_TOL = 1e-10
#: conserved angular momenta, relative to the largest link term of the sum [measured 5.2e-16]
MOMENTUM_RTOL = 1e-12
#: the impact against the extended-coordinates impulse solution [measured 7.4e-15]
EXTENDED_RTOL = 1e-10
#: how much the kinetic energy may grow through the impact, relative (round-off only)
ENERGY_GROWTH_RTOL = 1e-12
#: height [m] of the swing foot in the constructed touch-down states
TOUCHDOWN_ATOL = 1e-12
#: complex-step size for the Jacobians of the extended-coordinates check (exact to round-off)
COMPLEX_STEP = 1e-30

#: the stance links of the left stance model, in the reference's order (LINKS)
LEFT_LINKS = ("left_shank", "left_thigh", "torso", "right_thigh", "right_shank")
RIGHT_LINKS = ("right_shank", "right_thigh", "torso", "left_thigh", "left_shank")


@pytest.fixture(scope="module")
def left() -> StanceModel:
    return load_model("five_mass").stance("left")


@pytest.fixture(scope="module")
def right(left: StanceModel) -> StanceModel:
    return left.floating.stance("right")


@pytest.fixture(scope="module")
def swing_impact(left: StanceModel, right: StanceModel) -> SwingImpact:
    return SwingImpact(left, right)


@pytest.fixture(scope="module")
def ref() -> FiveMassReference:
    return FiveMassReference()


def random_states(n: int, seed: int = SEED) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(q, v, tau): joint angles over the whole circle, rates up to 3 rad/s, torques up to
    20 N m."""
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-math.pi, math.pi, 5), rng.uniform(-3, 3, 5), rng.uniform(-20, 20, 5))
        for _ in range(n)
    ]


def touchdown_states(ref: FiveMassReference) -> list[tuple[np.ndarray, np.ndarray]]:
    """States with the swing foot on the ground: the symmetric postures
    ``q = [a, 0, b, -2a - b, 0]`` (straight legs equally inclined, swing foot ahead) and
    bent-knee ones whose swing knee is solved for the foot's height to vanish; random
    rates, the first of each kind with the swing foot moving down."""
    rng = np.random.default_rng(SEED + 1)
    ls, lt = ref.p.l_shank, ref.p.l_thigh
    out = []
    for _ in range(3):
        a, b = rng.uniform(0.1, 0.45), rng.uniform(-0.3, 0.3)
        out.append(np.array([a, 0.0, b, -2 * a - b, 0.0]))
    while len(out) < 8:
        th1 = rng.uniform(0.1, 0.4)
        th2 = th1 + rng.uniform(-0.3, 0.1)  # stance knee
        th3 = th2 + rng.uniform(-0.4, 0.4)  # torso
        th4 = -rng.uniform(0.1, 0.5)  # swing thigh: its knee ahead of the hip
        c5 = (ls * math.cos(th1) + lt * math.cos(th2) - lt * math.cos(th4)) / ls
        if abs(c5) >= 1.0:
            continue
        th5 = -math.acos(c5)  # swing shank: the foot ahead of the knee
        out.append(np.diff(np.array([0.0, th1, th2, th3, th4, th5])))
    states = []
    for k, q in enumerate(out):
        v = rng.uniform(-2, 2, 5)
        if k in (0, 3):  # a physical touch-down: the stance leg falls forward
            v = np.array([1.2, 0.3, -0.5, -2.0, 0.4])
        states.append((q, v))
    return states


# --------------------------------------------------------------------------- conventions


def test_conventions_against_pinocchio(left: StanceModel, ref: FiveMassReference) -> None:
    """Link angles, centres of mass, hip, swing foot and whole-robot centre of mass: the
    module docstring's conventions are Pinocchio's."""
    assert ref.hip(np.zeros(5)) == pytest.approx([0.0, 0.7], abs=KINEMATICS_ATOL)
    assert ref.swing_foot(np.zeros(5)) == pytest.approx([0.0, 0.0], abs=KINEMATICS_ATOL)
    inertias = left.floating.link_inertias
    for q, _, _ in random_states(N_STATES):
        pin.framesForwardKinematics(left.model, left.data, q)
        theta, coms = ref.angles(q), ref.com_positions(q)
        for i, name in enumerate(LEFT_LINKS):
            placement = left.data.oMf[left.frame_id(name)]
            R = placement.rotation
            # a rotation by theta about +y: the link's z axis goes to (sin, 0, cos)
            assert np.allclose(R, pin.utils.rotate("y", theta[i]), atol=KINEMATICS_ATOL), name
            c = placement.act(inertias[name].lever)
            assert coms[i] == pytest.approx(c[[0, 2]], abs=KINEMATICS_ATOL), name
        hip = left.data.oMf[left.frame_id("torso")].translation
        assert ref.hip(q) == pytest.approx(hip[[0, 2]], abs=KINEMATICS_ATOL)
        foot = left.swing_foot_placement(q).translation
        assert ref.swing_foot(q) == pytest.approx(foot[[0, 2]], abs=KINEMATICS_ATOL)
        com = left.com(q)
        assert isinstance(com, np.ndarray)
        assert ref.com(q) == pytest.approx(com[[0, 2]], abs=KINEMATICS_ATOL)
    assert ref.total_mass == pytest.approx(left.total_mass, rel=DYNAMICS_RTOL)
    assert LINKS[2] == "torso"


def test_right_stance_uses_the_same_coordinates(left: StanceModel, right: StanceModel) -> None:
    """The right stance model at q is the left one at q with the legs' names swapped."""
    for q, _, _ in random_states(3, SEED + 2):
        for a, b in zip(LEFT_LINKS, RIGHT_LINKS, strict=True):
            pa, pb = left.frame_placement(q, a), right.frame_placement(q, b)
            assert np.allclose(pa.homogeneous, pb.homogeneous, atol=KINEMATICS_ATOL)


# --------------------------------------------------------------------------- dynamics


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_dynamics_against_pinocchio(left: StanceModel, ref: FiveMassReference) -> None:
    scale = ref.total_mass * ref.g * 1.0  # J: the robot lifted by a metre
    for q, v, tau in random_states(N_STATES):
        M = left.mass_matrix(q)
        assert _rel(ref.mass_matrix(q), M) < DYNAMICS_RTOL
        h = left.nonlinear_effects(q, v)
        assert _rel(ref.bias(q, v), h) < DYNAMICS_RTOL
        assert _rel(ref.gravity(q), left.gravity(q)) < DYNAMICS_RTOL
        a = left.aba(q, v, tau)
        assert _rel(ref.rhs(q, v, tau), a) < DYNAMICS_RTOL
        assert _rel(ref.aba(list(q), list(v), list(tau)), a) < DYNAMICS_RTOL
        # the fast path solves M a + h = tau of the matrix path
        a_ref = ref.rhs(q, v, tau)
        assert _rel(ref.mass_matrix(q) @ a_ref + ref.bias(q, v), tau) < DYNAMICS_RTOL
        for mine, theirs in [
            (ref.kinetic_energy(q, v), left.kinetic_energy(q, v)),
            (ref.potential_energy(q), left.potential_energy(q)),
            (ref.total_energy(q, v), left.total_energy(q, v)),
        ]:
            assert abs(mine - theirs) <= ENERGY_RTOL * max(abs(theirs), scale)
        L = left.angular_momentum_about(q, v, np.zeros(3))[1]
        assert ref.angular_momentum(q, v, np.zeros(2)) == pytest.approx(L, rel=DYNAMICS_RTOL)


def test_aba_checks_sizes(ref: FiveMassReference) -> None:
    with pytest.raises(DimensionError, match="tau has shape"):
        ref.aba(np.zeros(5), np.zeros(5), np.zeros(4))


# --------------------------------------------------------------------------- impact


def test_touchdown_states(left: StanceModel, ref: FiveMassReference) -> None:
    for q, _ in touchdown_states(ref):
        assert abs(ref.swing_foot(q)[1]) < TOUCHDOWN_ATOL
        assert abs(left.swing_foot_placement(q).translation[2]) < TOUCHDOWN_ATOL
        assert ref.swing_foot(q)[0] > 0.0  # the swing foot lands ahead


def test_impact_against_pinocchio(swing_impact: SwingImpact, ref: FiveMassReference) -> None:
    for q, v in touchdown_states(ref):
        q_pin, v_pin, lift = swing_impact(q, v)
        details = ref.impact_details(q, v)
        q_new, v_new = ref.impact(q, v)
        assert np.array_equal(q_new, details.q_new) and np.array_equal(v_new, details.v_new)
        assert np.max(np.abs(q_new - q_pin)) < IMPACT_TOL
        assert np.max(np.abs(v_new - v_pin)) < IMPACT_TOL * max(np.max(np.abs(v_pin)), 1.0)
        assert details.old_foot_velocity[1] == pytest.approx(lift, abs=IMPACT_TOL)


def test_impact_map_needs_no_ground_contact(
    swing_impact: SwingImpact, ref: FiveMassReference
) -> None:
    """SwingImpact does not check the foot's height (ImpactMap does): off the ground both
    evaluate the same formula, and agree."""
    for q, v, _ in random_states(3, SEED + 3):
        q_pin, v_pin, _ = swing_impact(q, v)
        q_new, v_new = ref.impact(q, v)
        assert np.max(np.abs(q_new - q_pin)) < IMPACT_TOL
        assert np.max(np.abs(v_new - v_pin)) < IMPACT_TOL * max(np.max(np.abs(v_pin)), 1.0)


def _momentum_about(
    ref: FiveMassReference, q: np.ndarray, v: np.ndarray, links: list[int], point: np.ndarray
) -> tuple[float, float]:
    """Angular momentum about +y through ``point`` of the links (indices into LINKS) from
    the reference's link velocities, and the largest single term (the scale of round-off)."""
    r = ref.com_positions(q)[links] - point
    vel, omega = ref.link_velocities(q, v)
    terms = np.concatenate(
        [
            ref.masses[links] * (r[:, 1] * vel[links, 0] - r[:, 0] * vel[links, 1]),
            ref.inertias[links] * omega[links],
        ]
    )
    return float(terms.sum()), float(np.max(np.abs(terms)))


def test_impact_conserves_angular_momenta(ref: FiveMassReference) -> None:
    """The whole robot's about the striking foot, and (the old foot leaves the ground)
    each sub-chain's beyond a joint about that joint, the old stance leg being the free
    end: before the impact with the old labels and origin, after it with the new ones."""
    # links beyond joint k of the new stance model (new order: old 4, 3, 2, 1, 0), as
    # old indices, and the joint as a point of the old posture
    for q, v in touchdown_states(ref):
        q_new, v_new = ref.impact(q, v)
        foot = ref.swing_foot(q)
        th = ref.angles(q)
        ls, lt = ref.p.l_shank, ref.p.l_thigh
        hip = ref.hip(q)
        old_knee = ls * np.array([math.sin(th[0]), math.cos(th[0])])
        new_knee = foot + ls * np.array([math.sin(th[4]), math.cos(th[4])])
        cases = [
            ([0, 1, 2, 3, 4], foot),  # whole robot about the striking foot
            ([0, 1, 2, 3], new_knee),  # all but the new stance shank about its knee
            ([0, 1, 2], hip),  # torso and the old stance leg about the hip
            ([0, 1], hip),  # the old stance leg about the hip
            ([0], old_knee),  # the old stance shank about its knee
        ]
        assert np.allclose(
            old_knee, hip - lt * np.array([math.sin(th[1]), math.cos(th[1])]), atol=1e-15
        )
        for links, point in cases:
            before, s1 = _momentum_about(ref, q, v, links, point)
            # after the impact, new indices 4 - i, new origin at the striking foot
            after, s2 = _momentum_about(ref, q_new, v_new, [4 - i for i in links], point - foot)
            assert after == pytest.approx(before, abs=MOMENTUM_RTOL * max(s1, s2)), links


def _extended_impact(
    ref: FiveMassReference, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The impact in extended coordinates (theta, p), p the old stance foot's position:
    ``D_e (u+ - u-) = J_F^T lambda``, ``J_F u+ = 0``, the Jacobians of the reference's
    positions taken by complex steps (not its closed-form P, b, f). Returns omega+ (old
    order), the old foot's velocity after it, and the impulse lambda."""
    h = COMPLEX_STEP
    Tinv = np.linalg.inv(np.tril(np.ones((5, 5))))
    dcom = np.zeros((5, 2, 5))  # link, (x, z), theta_j
    dfoot = np.zeros((2, 5))
    for j in range(5):
        dq: np.ndarray = q + 1j * h * Tinv[:, j]  # theta + i h e_j
        dcom[:, :, j] = np.imag(ref.com_positions(dq)) / h
        dfoot[:, j] = np.imag(ref.swing_foot(dq)) / h
    D_e = np.zeros((7, 7))
    for i in range(5):
        Jc = np.hstack([dcom[i], np.eye(2)])
        D_e += ref.masses[i] * Jc.T @ Jc
        D_e[i, i] += ref.inertias[i]
    J_F = np.hstack([dfoot, np.eye(2)])
    u_minus = np.concatenate([np.cumsum(v), [0.0, 0.0]])
    K = np.block([[D_e, -J_F.T], [J_F, np.zeros((2, 2))]])
    sol = np.linalg.solve(K, np.concatenate([D_e @ u_minus, [0.0, 0.0]]))
    return sol[:5], sol[5:7], sol[7:]


def test_impact_stops_the_striking_foot(ref: FiveMassReference) -> None:
    """The reference's map is the impulse solution that stops the striking foot dead (in
    extended coordinates, the old foot free): same link rates, old foot velocity,
    impulse; so the new stance foot is at rest after the impact. And it does not gain
    kinetic energy."""
    for q, v in touchdown_states(ref):
        d = ref.impact_details(q, v)
        omega, p_dot, impulse = _extended_impact(ref, q, v)
        omega_new = np.cumsum(d.v_new)[::-1]  # back to the old order
        scale = max(np.max(np.abs(omega)), 1.0)
        assert np.max(np.abs(omega_new - omega)) < EXTENDED_RTOL * scale
        assert np.max(np.abs(d.old_foot_velocity - p_dot)) < EXTENDED_RTOL * scale
        assert np.max(np.abs(d.impulse - impulse)) < EXTENDED_RTOL * max(
            np.max(np.abs(impulse)), 1.0
        )
        # the striking foot's velocity after the impact in the old frame: p' + J_F omega
        dq: np.ndarray = q + 1j * COMPLEX_STEP * np.diff(omega, prepend=0.0)  # theta + i h omega
        dfoot: np.ndarray = np.imag(ref.swing_foot(dq)) / COMPLEX_STEP
        foot_velocity = d.old_foot_velocity + dfoot
        assert np.max(np.abs(foot_velocity)) < EXTENDED_RTOL * scale
        assert d.energy_plus <= d.energy_minus * (1.0 + ENERGY_GROWTH_RTOL)
        assert d.energy_minus == pytest.approx(ref.kinetic_energy(q, v))


def test_physical_touchdown(ref: FiveMassReference) -> None:
    """A touch-down with the swing foot moving down: the ground pushes up on it, energy is
    lost, the old foot leaves the ground, and the robot stands on the other leg with the
    old foot behind."""
    q, v = touchdown_states(ref)[0]
    assert ref.swing_foot_velocity(q, v)[1] < 0.0
    d = ref.impact_details(q, v)
    assert d.impulse[1] > 0.0
    assert d.energy_plus < d.energy_minus
    assert d.old_foot_velocity[1] >= 0.0
    assert ref.swing_foot(d.q_new)[0] < 0.0
    assert abs(ref.swing_foot(d.q_new)[1]) < TOUCHDOWN_ATOL
