"""The simplest walker (Garcia, Chatterjee, Ruina and Coleman 1998; issue 13): the bundled
``simplest_walker`` (feet of mass ``beta M``) against the hand-written ``beta -> 0`` step map
of :mod:`rotto_dyn.analytic.simplest_walker`: its long- and short-period gaits, their
stability, the period doubling of the long-period gait and the period-2 gaits beyond it.

Every expected value comes from the reference map (or from Garcia's printed numbers where
the reference reproduces them); rotto's model differs from the limit by O(beta), and the
tolerances below say how much.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from rotto_dyn import urdfgen
from rotto_dyn.analytic.simplest_walker import (
    SimplestWalker,
    from_stance,
    period_doubling_slope,
    state_to_stance,
    to_stance,
)
from rotto_dyn.bifurcation import (
    Branch,
    OrbitContinuationSettings,
    continue_orbits,
    period_two_branch,
)
from rotto_dyn.impact import SwingImpact
from rotto_dyn.model import RobotModel, load_model
from rotto_dyn.orbit import Orbit, StepMap, find_orbit
from rotto_dyn.params import ParameterSet, gravity, load_parameters, parameters
from rotto_dyn.walkers import PassiveWalker

SLOPE = 0.009
#: Garcia et al. (1998) at gamma = 0.009, just after heelstrike: the long-period gait's
#: (theta*, theta'*) as printed, and the short-period gait's theta* to the digits quoted
GARCIA_LONG = (0.20031090049483, -0.19983247291764)
GARCIA_SHORT_THETA = 0.19393
#: the reference reproduces the printed long-period gait to this (both integrate to ~1e-12)
PUBLISHED_TOL = 1e-9

PARAMETERS = parameters("simplest_walker")
BETA = PARAMETERS["beta"]
LEG = PARAMETERS["leg"]
G = gravity()
RATE = math.sqrt(G / LEG)
"""Garcia's dimensionless rates are rotto's over this [1/s]"""

# Tolerances. The bundled model is Garcia's with feet of mass beta M, so its gaits differ
# from the beta -> 0 limit by terms of first order in beta (the feet's mass enters the
# equations of motion and the impact with coefficients of order one). Varying beta
# (1e-3 ... 1e-5) shows them first order: the offsets below scale with beta to 3-4 digits,
# and test_the_offset_is_first_order_in_beta checks that on two models.
#: fixed points [rad and dimensionless rates]: the walker's angles and rates are ~0.2 and
#: their first-order offsets a fraction of beta times that (measured 0.15 beta for the
#: long-period gait, 0.56 beta for the short one); 2 beta bounds them
FIXED_POINT_TOL = 2.0 * BETA
#: step times (dimensionless): the step lasts ~3-4 and its offset is ~beta times that
#: (measured 0.52 beta and 1.03 beta)
PERIOD_TOL = 4.0 * BETA
#: multipliers: the swing foot's mass sets the swing dynamics the stability comes from, so
#: they move more, 11-14 beta at gamma = 0.009 and ~35 beta near the period doubling
#: (measured); 100 beta (1e-3) bounds that, 400 times less than the long-period gait's
#: distance from the unit circle (0.41)
MULTIPLIER_TOL = 100.0 * BETA
#: one application of rotto's map against the reference's at the same state (random
#: states, the vector field and the impact): O(beta) with coefficients of order one
MAP_TOL = 10.0 * BETA
#: the period-2 orbits: P^2 of the reference at rotto's period-2 point returns to it within
#: two steps' O(beta) differences (measured <= 2 beta)
PERIOD_TWO_TOL = 5.0 * BETA
#: the relative change of the swing foot's inertia by the point masses' pitch moments,
#: which are not O(beta): 2 TINY_INERTIA / (beta M l^2) = 2e-8 (see urdfgen.simplest_walker)
PITCH_MOMENT = 2.0 * urdfgen.TINY_INERTIA / (BETA * PARAMETERS["m_hip"] * LEG**2)
#: Richardson extrapolation to beta = 0 from beta and 10 beta removes the first-order
#: offset; what is left is O(beta^2) and the pitch moments' change. States: second-order
#: coefficients of order one, 10 beta^2 after the extrapolation (measured 1e-9 in all);
#: step times: the pitch moments move them by ~3 PITCH_MOMENT (measured 5.8e-8);
#: multipliers: second-order coefficients ~200, so 10 * 200 beta^2 = 2e-7 (measured 6e-7)
EXTRAPOLATED_STATE_TOL = 100.0 * BETA**2 + PITCH_MOMENT
EXTRAPOLATED_PERIOD_TOL = 100.0 * BETA**2 + 10.0 * PITCH_MOMENT
EXTRAPOLATED_MULTIPLIER_TOL = 3e4 * BETA**2 + 10.0 * PITCH_MOMENT
#: the reference multipliers are fourth-order differences with h = 1e-4: ~4e-8 accurate
REFERENCE_JACOBIAN_TOL = 1e-7


# ----------------------------------------------------------------------------- helpers
def family(slope: float) -> StepMap:
    return PassiveWalker(load_model("simplest_walker", slope=slope)).step_map()


def sorted_multipliers(lam: np.ndarray) -> np.ndarray:
    return np.sort_complex(np.asarray(lam, complex))


def walker_with_beta(beta: float, folder: Path) -> RobotModel:
    """The bundled model's generator with another foot mass ratio, loaded from a file."""
    table = {
        k: {"value": p.value, "unit": p.unit, "source": p.source}
        for k, p in load_parameters()["simplest_walker"].items()
    }
    table["beta"]["value"] = beta
    path = folder / "simplest_walker_beta.urdf"
    path.write_text(urdfgen.simplest_walker(ParameterSet("simplest_walker", table)).xml())
    return load_model(
        path, base="free_flyer", feet={"left": "left_foot", "right": "right_foot"}, slope=SLOPE
    )


@dataclasses.dataclass
class Gait:
    z: np.ndarray
    """the reference's fixed point (theta, theta', phi')"""
    tau: float
    """its step time (dimensionless)"""
    multipliers: np.ndarray


@pytest.fixture(scope="module")
def reference() -> dict[str, Gait]:
    ref = SimplestWalker(SLOPE)
    theta, rate = GARCIA_LONG
    guesses = {
        "long": np.array([theta, rate, (1 - math.cos(2 * theta)) * rate]),
        "short": np.array([GARCIA_SHORT_THETA, -0.204, -0.015]),
    }
    out = {}
    for name, guess in guesses.items():
        z = ref.fixed_point(guess)
        out[name] = Gait(z, ref.step(z)[1], ref.multipliers(z))
    return out


@pytest.fixture(scope="module")
def orbits(reference: dict[str, Gait]) -> dict[str, Orbit]:
    walker = PassiveWalker(load_model("simplest_walker", slope=SLOPE))
    assert walker.symmetric  # one mode serves both legs: the hip mass sits on the hip axis
    long = find_orbit(walker.step_map(), to_stance(reference["long"].z, G, LEG))
    short = find_orbit(walker.step_map(), to_stance(reference["short"].z, G, LEG))
    return {"long": long, "short": short}


# ------------------------------------------------------------------------------- tests
def test_reference_reproduces_garcias_gaits(reference: dict[str, Gait]) -> None:
    """The hand-written map has Garcia's long-period gait to his printed digits, and the
    relation phi'* = (1 - cos 2 theta*) theta'* of its impact; its short-period gait has
    his theta*."""
    long, short = reference["long"], reference["short"]
    assert long.z[0] == pytest.approx(GARCIA_LONG[0], abs=PUBLISHED_TOL)
    assert long.z[1] == pytest.approx(GARCIA_LONG[1], abs=PUBLISHED_TOL)
    for gait in (long, short):
        theta, rate, phi_rate = gait.z
        assert phi_rate == pytest.approx((1 - math.cos(2 * theta)) * rate, abs=1e-12)
    assert short.z[0] == pytest.approx(GARCIA_SHORT_THETA, abs=1e-5)
    # stable long-period gait with a complex pair, unstable short-period gait; the third
    # multiplier is 0 (the next state depends on theta-, theta'- only)
    assert np.all(np.abs(long.multipliers) < 1.0) and abs(long.multipliers[0].imag) > 0.1
    assert abs(short.multipliers[0]) > 1.0
    for gait in (long, short):
        assert abs(gait.multipliers[2]) < REFERENCE_JACOBIAN_TOL


def test_stance_coordinates_are_garcias_mapped(rng: np.random.Generator) -> None:
    """q = [-theta, phi] and v = sqrt(g/l) [-theta', phi']: the hip and the swing foot lie
    where Garcia's angles put them, and the accelerations and the impact of rotto's model
    are the reference's to O(beta)."""
    st = load_model("simplest_walker", slope=SLOPE).stance("left")
    ref = SimplestWalker(SLOPE)
    impact = SwingImpact(st)
    for _ in range(20):
        theta, phi = rng.uniform(-0.4, 0.4, size=2)
        y = np.array([theta, phi, *rng.normal(scale=0.3, size=2)])
        q, v = state_to_stance(y, G, LEG)
        # geometry (slope frame: x down the slope, z normal to it)
        hip = st.frame_placement(q, "hip").translation
        swing = st.swing_foot_placement(q).translation
        np.testing.assert_allclose(
            hip[[0, 2]], LEG * np.array([-math.sin(theta), math.cos(theta)]), atol=1e-14
        )
        psi = theta - phi  # the swing leg's angle, measured as theta
        foot = hip[[0, 2]] + LEG * np.array([math.sin(psi), -math.cos(psi)])
        np.testing.assert_allclose(swing[[0, 2]], foot, atol=1e-14)
        # dynamics: a = (g / l) [-theta'', phi'']
        a = st.aba(q, v, np.zeros(2))
        dy = ref.rhs(0.0, y)
        np.testing.assert_allclose(a / RATE**2, [-dy[2], dy[3]], atol=MAP_TOL)
        # impact at a heelstrike (phi = 2 theta, swing foot ahead)
        y_minus = np.array([-abs(theta), -2 * abs(theta), *y[2:]])
        q_m, v_m = state_to_stance(y_minus, G, LEG)
        assert abs(st.swing_foot_placement(q_m).translation[2]) < 1e-14
        q_new, v_new, _ = impact(q_m, v_m)
        q_ref, v_ref = state_to_stance(ref.impact(y_minus), G, LEG)
        np.testing.assert_allclose(q_new, q_ref, atol=1e-14)
        np.testing.assert_allclose(v_new / RATE, v_ref / RATE, atol=MAP_TOL)


@pytest.mark.parametrize("name", ["long", "short"])
def test_gaits_match_the_reference(
    name: str, reference: dict[str, Gait], orbits: dict[str, Orbit]
) -> None:
    """Rotto's long- and short-period gaits are the reference's fixed points to O(beta),
    the long stable and the short unstable, with the same multipliers to O(beta)."""
    gait, orbit = reference[name], orbits[name]
    assert orbit.converged, orbit.message
    assert orbit.monodromy_method == "exact"
    q0, q1 = orbit.x[:2]
    assert q1 == pytest.approx(-2.0 * q0, abs=1e-12)  # right after an impact
    z = from_stance(orbit.x, G, LEG)
    assert np.max(np.abs(z - gait.z)) < FIXED_POINT_TOL
    assert orbit.period * RATE == pytest.approx(gait.tau, abs=PERIOD_TOL)
    lam = sorted_multipliers(orbit.multipliers)
    assert lam.shape == (3,)  # no trivial or spurious multiplier
    assert np.max(np.abs(lam - sorted_multipliers(gait.multipliers))) < MULTIPLIER_TOL
    assert abs(orbit.multipliers[2]) < 1e-10  # rank 2 for any beta: see the reference
    assert orbit.stable == (name == "long")


def test_the_offset_is_first_order_in_beta(
    reference: dict[str, Gait], orbits: dict[str, Orbit], tmp_path: Path
) -> None:
    """A second model with ten times the foot mass: the offsets from the reference grow
    tenfold, and extrapolating the two to beta = 0 meets the reference to O(beta^2)."""
    walker = PassiveWalker(walker_with_beta(10.0 * BETA, tmp_path))
    heavy = {
        "long": find_orbit(walker.step_map(), orbits["long"].x),
        "short": find_orbit(walker.step_map(), orbits["short"].x),
    }
    for name, gait in reference.items():
        a, b = orbits[name], heavy[name]
        assert b.converged, b.message
        za, zb = from_stance(a.x, G, LEG), from_stance(b.x, G, LEG)
        # first order: the heavier feet move the gait ten times as far
        ratio = np.linalg.norm(zb - gait.z) / np.linalg.norm(za - gait.z)
        assert ratio == pytest.approx(10.0, rel=0.01)
        # Richardson: (10 f(beta) - f(10 beta)) / 9 = f(0) + O(beta^2)
        z0 = (10.0 * za - zb) / 9.0
        assert np.max(np.abs(z0 - gait.z)) < EXTRAPOLATED_STATE_TOL
        tau0 = (10.0 * a.period - b.period) * RATE / 9.0
        assert tau0 == pytest.approx(gait.tau, abs=EXTRAPOLATED_PERIOD_TOL)
        lam0 = (10.0 * sorted_multipliers(a.multipliers) - sorted_multipliers(b.multipliers)) / 9.0
        lam_ref = sorted_multipliers(gait.multipliers)
        assert np.max(np.abs(lam0 - lam_ref)) < EXTRAPOLATED_MULTIPLIER_TOL


@pytest.fixture(scope="module")
def doubling(orbits: dict[str, Orbit]) -> tuple[Branch, OrbitContinuationSettings]:
    """Continuation in slope from 0.009 along the long-period gait."""
    settings = OrbitContinuationSettings(ds=0.01, ds_max=0.05)
    branch = continue_orbits(family, orbits["long"].x, SLOPE, 0.016, settings=settings)
    return branch, settings


def test_long_period_gait_loses_stability_by_period_doubling(
    doubling: tuple[Branch, OrbitContinuationSettings], reference: dict[str, Gait]
) -> None:
    """One bifurcation between 0.009 and 0.016, a period doubling, at the reference's slope
    (where its multiplier crosses -1, by Brent's method) to the multipliers' O(beta) over
    the rate at which the reference's multiplier crosses -1."""
    branch, _ = doubling
    assert branch.status == "completed", branch.message
    bifurcations = branch.bifurcations
    assert [b.kind for b in bifurcations] == ["period_doubling"]
    pd = bifurcations[0]
    assert np.min(np.abs(pd.multipliers + 1.0)) < 1e-8
    points = branch.points
    assert all(pt.stable for pt in points if pt.p < pd.p)
    assert not any(pt.stable for pt in points if pt.p > pd.p)
    z_lo = SimplestWalker(0.0145).fixed_point(reference["long"].z)
    gamma, z_pd, rate = period_doubling_slope(0.0145, 0.0155, z_lo)
    tol = MULTIPLIER_TOL / abs(rate)
    assert pd.p == pytest.approx(gamma, abs=tol)
    # the gait there; it moves by ~7 rad per unit slope, so the slopes' offset adds to it
    offset = np.max(np.abs(from_stance(pd.x, G, LEG) - z_pd))
    assert offset < FIXED_POINT_TOL + 10.0 * abs(pd.p - gamma)


def test_period_two_gaits_beyond_the_doubling(
    doubling: tuple[Branch, OrbitContinuationSettings],
) -> None:
    """The period-2 branch born at the doubling: each of its points is a fixed point of the
    reference map applied twice (to O(beta)) and not of the map applied once; the branch is
    stable there, and the reference's own period-2 gait at its last point is rotto's."""
    branch, settings = doubling
    pd = next(b for b in branch.bifurcations if b.kind == "period_doubling")
    two = period_two_branch(family, pd, 0.0163, settings=settings)
    assert two.converged and two.returns == 2, two.message
    assert len(two.points) >= 4 and two.p[-1] >= 0.0163
    for pt in two.points:
        ref = SimplestWalker(pt.p)
        z = from_stance(pt.x, G, LEG)
        once = ref(z)
        assert np.max(np.abs(ref(once) - z)) < PERIOD_TWO_TOL
        assert np.max(np.abs(once - z)) > 10.0 * PERIOD_TWO_TOL  # two different steps
        assert pt.stable
    last = two.points[-1]
    ref = SimplestWalker(last.p)
    z2 = ref.fixed_point(from_stance(last.x, G, LEG), returns=2)
    assert np.max(np.abs(z2 - from_stance(last.x, G, LEG))) < FIXED_POINT_TOL
    lam_ref = sorted_multipliers(ref.multipliers(z2, returns=2))
    assert np.max(np.abs(sorted_multipliers(last.multipliers) - lam_ref)) < MULTIPLIER_TOL
