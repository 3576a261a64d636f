"""Bézier virtual constraints (ballistic.virtual): the Bernstein basis, exactness on
polynomial motions, and the fit of a real step."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ballistic.fivelink import FiveLinkStep
from ballistic.gait import Gait
from ballistic.solve import solve_step
from ballistic.virtual import bernstein, fit, support_leg_angle

#: least squares on 201 samples of an exactly representable motion: rounding only
EXACT_TOL = 1e-10


@pytest.fixture(scope="module")
def gait() -> Gait:
    p = FiveLinkStep().problem()
    return Gait.from_solution(p, solve_step(p))


def test_bernstein_basis_sums_to_one_and_interpolates_the_ends() -> None:
    s = np.linspace(0.0, 1.0, 11)
    for degree in (1, 3, 6):
        B = bernstein(s, degree)
        np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-14)
        np.testing.assert_allclose(B[0], np.eye(degree + 1)[0], atol=1e-14)
        np.testing.assert_allclose(B[-1], np.eye(degree + 1)[-1], atol=1e-14)
        assert (B >= 0.0).all()


def test_a_polynomial_motion_is_fitted_exactly(gait: Gait) -> None:
    """Joint angles that are cubics of t / T lie in the degree-6 Bézier space of the time
    phase: the fit is exact, and it reproduces them where evaluated."""
    rng = np.random.default_rng(20261216)
    tau = gait.t / gait.T
    c = rng.uniform(-0.3, 0.3, (4, gait.q.shape[1]))
    q = c[0] + np.outer(tau, c[1]) + np.outer(tau**2, c[2]) + np.outer(tau**3, c[3])
    vc = fit(replace(gait, q=q), degree=6)
    assert vc.max_error < EXACT_TOL
    if vc.phase == "time":
        np.testing.assert_allclose(vc.evaluate(tau), q, atol=EXACT_TOL)


def test_a_ballistic_step_gets_a_phase_and_its_fit_error(gait: Gait) -> None:
    vc = fit(gait)
    theta = support_leg_angle(gait)
    assert vc.phase in ("support-leg angle", "time")
    if vc.phase == "support-leg angle":
        assert np.all(np.diff(theta) > 0)
        s = (theta - theta[0]) / (theta[-1] - theta[0])
    else:
        s = gait.t / gait.T
    err = np.abs(vc.evaluate(s) - gait.q).max()
    assert err == pytest.approx(vc.max_error, rel=1e-9)
    # the end points of a Bezier curve are its first and last coefficients
    np.testing.assert_allclose(np.asarray(vc.coefficients)[:, 0], vc.evaluate(np.zeros(1))[0])
    # Bezier spaces of growing degree are nested: in the same phase, least squares can only
    # get closer (in the sum of squares)
    hi = fit(gait, degree=10)
    if hi.phase == vc.phase:
        lo_ss = float(np.sum((vc.evaluate(s) - gait.q) ** 2))
        hi_ss = float(np.sum((hi.evaluate(s) - gait.q) ** 2))
        assert hi_ss <= lo_ss * (1 + 1e-9)
