"""ROTTO reduced to chapter 4's two-link pendulum on a sole edge
(walking.walkers.spatial.reduction):
its inertias and gravity moment against the robot's Lagrangian, and the optimal law's lean
against chapter 4's."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.oscillators.frontal.controllers import IntuitiveLaw, OptimalLaw
from walking.walkers.spatial import Rotto3D
from walking.walkers.spatial.frontal import FrontalLaw, frontal_law
from walking.walkers.spatial.reduction import EdgeReduction

#: finite-difference step of the roll and lean [rad]
STEP = 1e-6
#: the reduction against the Lagrangian's inertias and moment, relative (central differences
#: of the configuration at STEP, the table's linear interpolation between grid points)
RTOL = 1e-6
#: leans and rolls the checks sample [rad]
LEANS = (-0.15, 0.0, 0.1)
ROLLS = (0.0, 0.03, 0.08)


@pytest.fixture(scope="module")
def robot() -> Rotto3D:
    return Rotto3D("wood")


@pytest.fixture(scope="module")
def reduction(robot: Rotto3D) -> EdgeReduction:
    # the grid through the sampled leans, so the table is exact there
    return EdgeReduction(robot, robot.bent(), span=0.15, n_grid=61)


def pivoted(red: EdgeReduction, side: str, phi: float, alpha: float) -> Array:
    """``q`` of the robot on its stance sole's edge: leaned by ``alpha`` with that sole where
    it is at no lean, then turned by ``phi`` about the edge (world ``x``)."""
    o0 = red.edge(red.configuration(0.0), side)
    q = red.configuration(alpha)
    base = o0 - red.edge(q, side)  # the sole back where it was (the sway keeps it level)
    c, s = np.cos(phi), np.sin(phi)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    q[:3] = o0 + R @ (base - o0)
    q[5] = phi
    return q


def kinetic(red: EdgeReduction, side: str, phi: float, alpha: float, a: float, b: float) -> float:
    """The kinetic energy at roll rate ``a`` and lean rate ``b`` [J]: the velocity by
    central differences of :func:`pivoted`, the mass matrix by CRBA."""
    q = pivoted(red, side, phi, alpha)
    v = (
        pivoted(red, side, phi + STEP * a, alpha + STEP * b)
        - pivoted(red, side, phi - STEP * a, alpha - STEP * b)
    ) / (2 * STEP)
    M = red.robot.body.mass_matrix(q)
    return float(0.5 * v @ M @ v)


@pytest.mark.parametrize("side", ["right", "left"])
def test_inertias_are_the_lagrangians_coefficients(reduction: EdgeReduction, side: str) -> None:
    """``T = j1 phi'^2 / 2 + j2 phi' alpha' + ...`` at a fixed roll: ``j1 = 2 T(1, 0)`` and
    ``j2 = T(1, 1) - T(1, 0) - T(0, 1)``; ``K = dT/dphi'`` is the momentum (3.77)."""
    table = reduction.tables[side]
    for alpha in LEANS:
        T10 = kinetic(reduction, side, 0.0, alpha, 1.0, 0.0)
        T01 = kinetic(reduction, side, 0.0, alpha, 0.0, 1.0)
        T11 = kinetic(reduction, side, 0.0, alpha, 1.0, 1.0)
        j1, j2 = (np.interp(alpha, table.alpha, x) for x in (table.j1, table.j2))
        assert j1 == pytest.approx(2 * T10, rel=RTOL)
        assert j2 == pytest.approx(T11 - T10 - T01, rel=RTOL)


@pytest.mark.parametrize("side", ["right", "left"])
def test_the_gravity_moment_is_minus_the_potentials_slope(
    reduction: EdgeReduction, side: str
) -> None:
    """(3.76): ``G(phi, alpha) = -dV/dphi`` with the robot turned about the edge."""
    body = reduction.robot.body
    sign = 1.0 if side == "right" else -1.0
    for alpha in LEANS:
        for phi in ROLLS:
            ph = sign * phi

            def V(x: float, alpha: float = alpha) -> float:
                return body.potential_energy(pivoted(reduction, side, x, alpha))

            slope = (V(ph + STEP) - V(ph - STEP)) / (2 * STEP)
            assert reduction.moment(side, ph, alpha) == pytest.approx(-slope, rel=RTOL)


def test_the_inertia_is_the_bodies_parallel_axis_sum(reduction: EdgeReduction) -> None:
    """``j1`` once more, from each body's inertia moved to the edge (Steiner)."""
    body = reduction.robot.body
    model, data = body.model, body.data
    for side in ("right", "left"):
        for alpha in LEANS:
            q = reduction.configuration(alpha)
            o = reduction.edge(q, side)
            pin.forwardKinematics(model, data, q)
            total = 0.0
            for i in range(1, model.njoints):
                world = data.oMi[i].act(model.inertias[i])
                r = world.lever - o
                total += world.inertia[0, 0] + world.mass * (r[1] ** 2 + r[2] ** 2)
            table = reduction.tables[side]
            assert np.interp(alpha, table.alpha, table.j1) == pytest.approx(total, rel=RTOL)


def test_the_optimal_lean_at_a_deficit_is_chapter_4s(
    robot: Rotto3D, reduction: EdgeReduction
) -> None:
    """At an energy deficit (3.80) leans ROTTO's body as far as (3.81) allows towards the
    side it will fall to, the lean of (3.83); at an excess, the other way. Chapter 4's
    two-link mechanism does the same (its optimal law against its intuitive law)."""
    H0 = robot.energy(reduction.configuration(0.0), np.zeros(robot.body.nv))
    for dH in (0.5, -0.5):
        optimal = FrontalLaw(robot.energy, lambda t, dH=dH: H0 + dH, "optimal", reduction=reduction)
        intuitive = FrontalLaw(robot.energy, lambda t, dH=dH: H0 + dH, "intuitive")
        for side, phi in (("right", 0.02), ("left", -0.02)):
            q = pivoted(reduction, side, phi, 0.0)
            v = np.zeros(robot.body.nv)
            z = np.array([H0])
            a_opt, a_int = optimal.alpha(0.0, q, v, z), intuitive.alpha(0.0, q, v, z)
            assert np.sign(a_opt) == np.sign(a_int) != 0
            assert abs(a_opt) == pytest.approx(min(optimal.alpha_max, optimal.gamma * 0.5))
    # chapter 4's mechanism, right stance, a deficit
    two = [
        law(lambda q, v: 0.0, lambda t: 0.3, side=1.0)(0.0, np.array([0.03, 0.0]), np.zeros(2))
        for law in (OptimalLaw, IntuitiveLaw)
    ]
    assert np.sign(two[0]) == np.sign(two[1]) != 0


def test_the_optimal_law_needs_its_reduction(robot: Rotto3D) -> None:
    with pytest.raises(ControllerError, match="EdgeReduction"):
        FrontalLaw(robot.energy, lambda t: 1.0, "optimal")
    with pytest.raises(ControllerError, match="span"):
        EdgeReduction(robot, robot.bent(), span=0.0)
    assert frontal_law(robot, lambda t: 1.0, "optimal").reduction is not None
