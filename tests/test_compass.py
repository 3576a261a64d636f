"""The two-link ballistic step of section 5.2.3: (4.9)-(4.14) and the properties of Fig. 5.13."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from ballistic.compass import (
    SYMMETRY_TOL,
    CompassParameters,
    Modes,
    NoSymmetricStepError,
    energy_vs_step_length,
    linear_model,
    linear_symmetric_step,
    modes,
    nonlinear_symmetric_step,
    stance,
    start_configuration,
    step_length,
    swapped_end,
    virtual_constraint,
)
from ballistic.linear import LinearisedModel
from ballistic.problem import RESIDUAL_TOL

#: matrices and closed forms against each other (rounding only)
ATOL_EXACT = 1e-12
#: the linear step's scaling properties hold up to rounding (relative)
RTOL_SCALING = 1e-12
#: a zero-torque step conserves the total energy to this [J]
ATOL_ENERGY = 1e-9
#: halving the amplitude divides an O(phi0^2) error by 4 within this
RATIO_TOL = 0.1


@pytest.fixture(scope="module")
def params() -> CompassParameters:
    return CompassParameters.from_file()


def test_stance_coordinates_are_the_thesis_angles(
    params: CompassParameters, rng: np.random.Generator
) -> None:
    """q = [phi, alpha] without sign change: the hip at a1 (sin phi, cos phi), the swing foot
    a2 below it along psi = phi + alpha."""
    st = stance()
    for q in rng.uniform(-0.6, 0.6, (20, 2)):
        phi, psi = q[0], q[0] + q[1]
        hip = params.a1 * np.array([math.sin(phi), math.cos(phi)])
        foot = hip - params.a2 * np.array([math.sin(psi), math.cos(psi)])
        got_hip = st.frame_placement(q, "left_leg").translation[[0, 2]]
        got_foot = st.swing_foot_placement(q).translation[[0, 2]]
        np.testing.assert_allclose(got_hip, hip, atol=ATOL_EXACT)
        np.testing.assert_allclose(got_foot, foot, atol=ATOL_EXACT)


def test_corrected_linear_model_equals_exact_linearisation(params: CompassParameters) -> None:
    B, A = linear_model(params)
    lin = LinearisedModel(stance())
    np.testing.assert_allclose(B, lin.M, atol=ATOL_EXACT)
    np.testing.assert_allclose(A, lin.K, atol=ATOL_EXACT)


def test_printed_model_is_the_stretched_double_pendulum(params: CompassParameters) -> None:
    """The printed (4.9) with g > 0 linearises the compass about q = (0, pi), both legs up;
    with either sign of g its modes are of one kind, against (4.11)."""
    up = dataclasses.replace(params, g=-params.g)
    B, A = linear_model(up, printed=True)
    lin = LinearisedModel(stance(), np.array([0.0, math.pi]))
    np.testing.assert_allclose(B, lin.M, atol=ATOL_EXACT)
    np.testing.assert_allclose(A, lin.K, atol=ATOL_EXACT)
    for p in (params, up):
        lam = scipy.linalg.eigh(*linear_model(p, printed=True)[::-1], eigvals_only=True)
        assert np.all(lam > 0) or np.all(lam < 0)
        with pytest.raises(NoSymmetricStepError, match="one oscillating"):
            Modes.of(*linear_model(p, printed=True))
    lam = scipy.linalg.eigh(*linear_model(params)[::-1], eigvals_only=True)
    assert lam[0] < 0.0 < lam[1]


def test_modes_are_the_normal_form_4_11(params: CompassParameters) -> None:
    B, A = linear_model(params)
    m = modes(params)
    np.testing.assert_allclose(m.R.T @ B @ m.R, np.eye(2), atol=ATOL_EXACT)
    np.testing.assert_allclose(
        m.R.T @ A @ m.R, np.diag([m.w1**2, -(m.w2**2)]), atol=ATOL_EXACT * 1e2
    )


def test_closed_form_4_12_solves_the_boundary_problem(params: CompassParameters) -> None:
    """Boundary values, the ODE (by central differences) and the generic linear layer."""
    m = modes(params)
    x0, xT, T = np.array([0.1, -0.05]), np.array([-0.2, 0.03]), 0.4
    t = np.linspace(0.0, T, 9)
    x, dx = m.motion(x0, xT, T, t)
    np.testing.assert_allclose(x[0], x0, atol=ATOL_EXACT)
    np.testing.assert_allclose(x[-1], xT, atol=ATOL_EXACT)
    h = 1e-4
    xp, _ = m.motion(x0, xT, T, t + h)
    xm, _ = m.motion(x0, xT, T, t - h)
    ddx = (xp - 2 * x + xm) / h**2
    np.testing.assert_allclose(ddx, x * np.array([-(m.w1**2), m.w2**2]), atol=1e-5)
    np.testing.assert_allclose(dx, (xp - xm) / (2 * h), atol=1e-7)
    step = linear_symmetric_step(math.radians(8.0), params)
    lin = LinearisedModel(stance())
    np.testing.assert_allclose(
        lin.initial_velocity(step.q0, step.q_end, step.T), step.v0, atol=ATOL_EXACT
    )
    t = np.linspace(0.0, step.T, 7)
    np.testing.assert_allclose(lin.motion(step.q0, step.v0, t), step.motion(t)[0], atol=1e-11)


def test_swapped_end_exchanges_the_legs() -> None:
    st = stance()
    phi0 = math.radians(12.0)
    q0 = start_configuration(phi0)
    qT = swapped_end(q0)
    np.testing.assert_allclose(qT, -q0, atol=ATOL_EXACT)  # (4.14)
    for a, b in (("left_leg", "right_leg"), ("right_leg", "left_leg")):
        np.testing.assert_allclose(
            st.frame_placement(qT, a).rotation,
            st.frame_placement(q0, b).rotation,
            atol=ATOL_EXACT,
        )
    for q, sign in ((q0, -1.0), (qT, 1.0)):
        foot = st.swing_foot_placement(q).translation
        assert abs(foot[2]) < ATOL_EXACT
        assert foot[0] == pytest.approx(sign * 2 * 0.7 * math.sin(phi0), abs=ATOL_EXACT)


def test_linear_step_time_is_independent_of_step_length() -> None:
    """(a) "for every step length the time of the step is constant": exact, linear model."""
    steps = [linear_symmetric_step(math.radians(d)) for d in (0.5, 2.0, 5.0, 10.0, 20.0, 30.0)]
    T = np.array([s.T for s in steps])
    np.testing.assert_allclose(T, T[0], rtol=RTOL_SCALING)
    rate = np.array([s.phidot0 / s.step_half_angle for s in steps])
    np.testing.assert_allclose(rate, rate[0], rtol=RTOL_SCALING)
    assert 0.0 < T[0] < 2 * math.pi / steps[0].modes.w1
    for s in steps:
        assert s.phidot0 > 0.0
        assert s.symmetry_residual < ATOL_EXACT * max(1.0, s.phidot0)
        assert s.oscillating_share > 0.0


def test_virtual_constraint_scales_with_step_length() -> None:
    """(b) alpha / phi0 as a function of phi / phi0 is the same for every step (Fig. 5.13a)."""
    curves = [virtual_constraint(math.radians(d), 41) for d in (1.0, 7.0, 15.0)]
    ref = curves[0]
    for c in curves:
        assert np.all(np.diff(c.phi) > 0.0)  # alpha = f(phi) is a function
        np.testing.assert_allclose(c.phi[[0, -1]] / c.step_half_angle, [-1.0, 1.0])
        np.testing.assert_allclose(c.alpha[[0, -1]] / c.step_half_angle, [2.0, -2.0])
        for a, b in ((c.phi, ref.phi), (c.alpha, ref.alpha)):
            np.testing.assert_allclose(
                a / c.step_half_angle, b / ref.step_half_angle, atol=RTOL_SCALING * 10
            )


def test_energy_rises_with_step_length() -> None:
    """(c) longer steps in the same (linear) or slowly growing (exact) time need more energy
    (Fig. 5.13b)."""
    angles = np.radians(np.arange(2.0, 21.0, 3.0))
    for nonlinear in (False, True):
        curve = energy_vs_step_length(angles, nonlinear=nonlinear)
        assert np.all(curve.converged)
        assert np.all(np.diff(curve.energy) > 0.0)
        np.testing.assert_allclose(curve.step_length, 2 * 0.7 * np.sin(angles), atol=ATOL_EXACT)
        if nonlinear:
            assert np.all(np.diff(curve.T) > 0.0)  # (a) is a property of the linear model only


def test_nonlinear_step_is_ballistic() -> None:
    step = nonlinear_symmetric_step(math.radians(10.0))
    assert step.converged, step.bvp.message
    assert step.bvp.residual_norm <= RESIDUAL_TOL
    assert step.bvp.v0[1] == 0.0
    assert step.symmetry_residual <= SYMMETRY_TOL  # phi'(T) = phi'(0), not imposed
    assert abs(step.energy_drift) <= ATOL_ENERGY
    assert step_length(step.q0) == pytest.approx(2 * 0.7 * math.sin(math.radians(10.0)))


def test_linear_solution_is_the_small_step_limit() -> None:
    """(d) T and phi'(0)/phi0 of the exact step differ from the linear ones by O(phi0^2):
    halving phi0 divides the errors by 4 (the absolute phi'(0) error by 8)."""
    errors_T, errors_rate = [], []
    for d in (2.0, 1.0, 0.5):
        nl = nonlinear_symmetric_step(math.radians(d))
        assert nl.converged, nl.bvp.message
        errors_T.append(abs(nl.T - nl.linear.T))
        errors_rate.append(abs(nl.phidot0 - nl.linear.phidot0) / nl.step_half_angle)
    for err in (errors_T, errors_rate):
        ratios = np.array(err[:-1]) / np.array(err[1:])
        np.testing.assert_allclose(ratios, 4.0, atol=RATIO_TOL)


def test_no_symmetric_step_is_reported_with_the_reason(params: CompassParameters) -> None:
    """Centres of mass off the legs (below the stance foot, beyond the swing foot): the
    oscillating mode carries a negative part of alpha(0) and F(tau) keeps its sign."""
    a = params.a1
    odd = dataclasses.replace(params, cg1_y=-1.2 * a, cg2_y=0.8 * a, I1=0.01, I2=0.01)
    with pytest.raises(NoSymmetricStepError, match=r"oscillating mode carries -"):
        linear_symmetric_step(0.1, odd)


def test_exact_virtual_constraint_is_a_function_only_for_short_steps() -> None:
    """Unlike the linear one, the exact step's stance leg moves backwards through mid-step
    (phi'(T/2) < 0) above a half angle of about 10.95 deg: alpha = f(phi) is multivalued."""
    short = virtual_constraint(math.radians(8.0), 41, nonlinear=True)
    long = virtual_constraint(math.radians(15.0), 41, nonlinear=True)
    assert np.all(np.diff(short.phi) > 0.0)
    assert not np.all(np.diff(long.phi) > 0.0)
