"""Step maps, periodic orbits and Floquet multipliers (issue 13) against closed forms (the
rimless wheel), an independent hand-written compass gait step map, and the whole step map
differenced."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotto_dyn.analytic.compass_gait import CompassGait
from rotto_dyn.bifurcation import OrbitContinuationSettings, continue_orbits, period_two_branch
from rotto_dyn.hybrid import Guard, Mode
from rotto_dyn.impact import ImpactMap, SwingImpact
from rotto_dyn.model import load_model
from rotto_dyn.orbit import OrbitError, StepError, StepMap, find_orbit, floquet
from rotto_dyn.params import gravity, parameters
from rotto_dyn.walkers import PassiveWalker

#: the closed forms of the rimless wheel are met to this (the issue's goal)
CLOSED_FORM_TOL = 1e-10
#: the exact and the differenced monodromy agree to this, relative (the issue's goal)
MONODROMY_RTOL = 1e-8
#: the hand-written compass gait and rotto's reach the same fixed point to this [rad, rad/s]
#: (both integrate to 1e-12..1e-13; the fixed points are Newton-converged to 1e-12)
REFERENCE_TOL = 1e-9
#: the reference's multipliers, from its 3 x 3 step map differenced (fourth order, h = 1e-4:
#: truncation ~1e-12, noise ~1e-12 / 1e-4), agree to this
REFERENCE_MULTIPLIER_TOL = 1e-9

COMPASS_GUESS = np.array([-0.27, 0.54, 1.09, -0.71])


def wheel_closed_form(slope: float, spokes: int = 8, leg: float = 1.0) -> tuple[float, float]:
    """Energy over a step, ``w-^2 = w+^2 + 4 g/l sin(a) sin(slope)``, and the impact,
    ``w+ = cos(2a) w-`` (angular momentum about the new foot): the fixed point
    ``w+ = cot(2a) sqrt(4 g/l sin(a) sin(slope))`` and ``d w+' / d w+ = cos(2a)^2``."""
    a = math.pi / spokes
    gain = 4.0 * gravity() / leg * math.sin(a) * math.sin(slope)
    return math.sqrt(gain) / math.tan(2.0 * a), math.cos(2.0 * a) ** 2


def wheel_map(slope: float) -> StepMap:
    return PassiveWalker(load_model("rimless_wheel", slope=slope)).step_map()


def compass_map(slope_deg: float) -> StepMap:
    return PassiveWalker(load_model("compass_gait", slope=math.radians(slope_deg))).step_map()


def test_swing_impact_jacobian_is_the_derivative_of_the_impact(rng: np.random.Generator) -> None:
    """The exact impact Jacobian against central differences of the impact; the impact
    itself against impulse dynamics where the old foot leaves the ground."""
    for name in ("compass_gait", "five_link", "rimless_wheel"):
        st = load_model(name, slope=0.05).stance("left")
        imp = SwingImpact(st)
        for _ in range(3):
            q, v = rng.normal(size=st.nq) * 0.3, rng.normal(size=st.nv)
            J = imp.jacobian(q, v)
            x = np.concatenate([q, v])
            h = 1e-5
            cols = []
            for e in np.eye(x.size) * h:
                a, b = imp(*np.split(x + e, 2)), imp(*np.split(x - e, 2))
                cols.append((np.concatenate(a[:2]) - np.concatenate(b[:2])) / (2 * h))
            fd = np.array(cols).T
            # central differences: error ~ h^2 |third derivative| + 1e-16 / h
            assert np.max(np.abs(J - fd)) < 1e-8 * max(1.0, np.max(np.abs(J)))
        if name == "rimless_wheel":
            continue  # its free-flyer mass matrix is singular: no impulse dynamics to compare
        compared = 0
        for _ in range(50):
            q, v = rng.normal(size=st.nq) * 0.3, rng.normal(size=st.nv)
            full = ImpactMap(st, ground_tol=None)(q, v)
            if not full.old_foot_lifts:
                continue
            q_new, v_new, lift = imp(q, v)
            assert lift == pytest.approx(full.old_foot_vertical_velocity, abs=1e-12)
            np.testing.assert_allclose(v_new, full.v_new, atol=1e-12 * (1 + np.abs(v).max()))
            np.testing.assert_allclose(q_new, full.q_new, atol=1e-14)
            compared += 1
        assert compared >= 5


@pytest.mark.parametrize("slope", [0.08, 0.12, 0.25])
def test_rimless_wheel_matches_its_closed_forms(slope: float) -> None:
    omega, lam = wheel_closed_form(slope)
    smap = wheel_map(slope)
    alpha = math.pi / 8
    orbit = find_orbit(smap, np.array([-alpha, 1.5]))
    assert orbit.converged, orbit.message
    # the orbit starts right after an impact: the new stance spoke leans back by alpha
    assert orbit.x[0] == pytest.approx(-alpha, abs=CLOSED_FORM_TOL)
    assert abs(orbit.x[1] - omega) < CLOSED_FORM_TOL
    # one multiplier, no spurious one: the state is 2-D, the flow direction is not one
    assert orbit.multipliers.shape == (1,)
    assert abs(orbit.multipliers[0] - lam) < CLOSED_FORM_TOL
    assert orbit.monodromy_method == "exact"
    assert orbit.floquet.flow_residual < 1e-10
    assert orbit.stable and orbit.floquet.margin == pytest.approx(1 - lam, abs=1e-9)


def test_rimless_wheel_has_no_rolling_orbit_below_its_critical_slope() -> None:
    """On a shallow slope the closed-form speed is below the speed that carries the hub over
    the spoke's apex (``w+^2 >= 2 g/l (1 - cos(a - slope))``): the wheel rocks back and stops,
    and no orbit is found (a fall, not a false fixed point)."""
    slope, alpha = 0.02, math.pi / 8
    omega, _ = wheel_closed_form(slope)
    assert omega**2 < 2 * gravity() * (1 - math.cos(alpha - slope))
    smap = wheel_map(slope)
    try:
        orbit = find_orbit(smap, np.array([-alpha, 1.5]))
    except StepError:
        return
    assert not orbit.converged


def test_a_guard_early_in_the_step_fires_in_the_step_map_as_in_a_run() -> None:
    """Only the section waits for ``min_time``: another guard early in the step (here a
    brake that takes 10 % of the wheel's rate as its spoke passes 0.02 rad past its start)
    fires and resets in the step map as it does in a simulated run, and the map ends where
    the run reaches its section. (The map used to integrate the first ``min_time`` with no
    guards at all: the five-mass walker's knee strikes were skipped.)"""
    from rotto_dyn.hybrid import Reset, SimulationSettings, simulate
    from rotto_dyn.orbit import StepSettings

    slope, alpha = 0.12, math.pi / 8
    walker = PassiveWalker(load_model("rimless_wheel", slope=slope))
    ((name, mode),) = walker.modes.items()
    mark = -alpha + 0.02

    def brake_reset(t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> Reset:
        return Reset(name, q + 1e-9, 0.9 * v)  # just past the mark: it does not fire again

    brake = Guard("brake", lambda t, q, v, z: float(q[0] - mark), 1.0, brake_reset)
    modes = {name: Mode(name, mode.body, guards=(brake, *mode.guards))}
    section = mode.guards[0].name
    settings = StepSettings(rtol=1e-11, atol=1e-11, min_time=0.2)  # past the brake
    smap = StepMap(modes, name, section, settings=settings)
    x0 = np.array([-alpha, 1.34])
    step = smap.step(x0)
    assert [e.guard for e in step.events] == ["brake", section]
    run = simulate(modes, name, x0[:1], x0[1:], 2.0, None,
                   SimulationSettings(rtol=1e-11, atol=1e-11, max_events=4))  # fmt: skip
    assert [e.guard for e in run.events][:2] == ["brake", section]
    t_section = run.events[1].t
    k = int(np.flatnonzero(run.t == t_section)[-1])  # right after the section's reset
    assert step.duration == pytest.approx(t_section, abs=1e-8)
    np.testing.assert_allclose(step.x, np.concatenate([run.q[k], run.v[k]]), atol=1e-8)


#: a sample this near the closed-form boundary of the basin [(rad/s)^2] is not judged
BASIN_MARGIN = 1e-6


def test_rimless_wheel_basin_is_its_closed_form_apex_condition() -> None:
    """The basin of the rolling orbit, sampled by :func:`rotto_dyn.basin.basin`, against its
    closed form: from right after an impact, the wheel leaning on its spoke at ``q`` (from the
    slope's normal) with rate ``w``, the hub passes over the spoke's apex if and only if
    ``w^2 > 2 g/l (1 - cos(q + slope))``; once over, every later impact leaves it faster than
    that (``cos(2a)^2 (w-^2) > w_c^2`` on this slope), so it converges to the orbit; short of
    it, the wheel rocks back and no step ends (a fall). Both outcomes are exercised, and
    every sample lands where the closed form says."""
    from rotto_dyn.basin import basin

    slope, alpha, leg = 0.12, math.pi / 8, 1.0
    orbit = find_orbit(wheel_map(slope), np.array([-alpha, 1.5]))
    assert orbit.converged, orbit.message
    b = basin(wheel_map(slope), orbit.x, (0, 1), (0.05, 1.0), samples=60, seed=1, max_steps=60)
    judged = {"converges": 0, "falls": 0}
    for (dq, dw), outcome in zip(b.perturbations, b.outcomes, strict=True):
        q0, w0 = orbit.x[0] + dq, orbit.x[1] + dw
        excess = w0**2 - 2.0 * gravity() / leg * (1.0 - math.cos(q0 + slope))
        if abs(excess) < BASIN_MARGIN:
            continue
        expected = "converges" if w0 > 0 and excess > 0 else "falls"
        assert outcome == expected, (q0, w0, excess, outcome)
        judged[expected] += 1
    assert judged["converges"] >= 10 and judged["falls"] >= 10, judged
    # after the first impact the closed form holds the wheel above the apex speed: the
    # slowest wheel that passes its apex leaves its next impact faster than it must
    w_minus2 = 2.0 * gravity() / leg * (1.0 - math.cos(alpha + slope))
    assert math.cos(2 * alpha) ** 2 * w_minus2 > 2.0 * gravity() / leg * (
        1 - math.cos(alpha - slope)
    )


def test_rimless_wheel_multiplier_is_flat_along_continuation_in_slope() -> None:
    omega0, lam = wheel_closed_form(0.08)
    branch = continue_orbits(
        wheel_map,
        np.array([-math.pi / 8, omega0]),
        0.08,
        0.25,
        settings=OrbitContinuationSettings(ds=0.02, ds_max=0.05),
    )
    assert branch.status == "completed", branch.message
    assert len(branch.points) >= 4 and branch.p[-1] >= 0.25
    for pt in branch.points:
        omega, _ = wheel_closed_form(pt.p)
        assert abs(pt.x[1] - omega) < CLOSED_FORM_TOL
        assert abs(pt.multipliers[0] - lam) < CLOSED_FORM_TOL
    assert branch.bifurcations == []


@pytest.fixture(scope="module")
def compass_orbit() -> tuple[StepMap, object]:
    smap = compass_map(3.0)
    orbit = find_orbit(smap, COMPASS_GUESS)
    assert orbit.converged, orbit.message
    return smap, orbit


def test_compass_gait_exact_and_differenced_monodromy_agree(compass_orbit) -> None:  # type: ignore[no-untyped-def]
    smap, orbit = compass_orbit
    fd = smap.monodromy_fd(orbit.x)
    scale = np.max(np.abs(orbit.monodromy))
    assert np.max(np.abs(fd - orbit.monodromy)) < MONODROMY_RTOL * scale
    lam_fd = floquet(fd, smap.vector_field(orbit.x)).multipliers
    assert np.max(np.abs(lam_fd - orbit.multipliers)) < MONODROMY_RTOL
    # Newton with the differenced monodromy reaches the same orbit
    fd_orbit = find_orbit(smap, COMPASS_GUESS, monodromy="fd")
    assert fd_orbit.converged and fd_orbit.monodromy_method == "fd"
    assert np.max(np.abs(fd_orbit.x - orbit.x)) < 1e-10


def _reference_multipliers(ref: CompassGait, z: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """Multipliers of the hand-written map on its 3-D section, fourth-order differences."""
    cols = []
    for e in np.eye(3) * h:
        p2, p1 = ref.step(z + 2 * e)[0], ref.step(z + e)[0]
        m1, m2 = ref.step(z - e)[0], ref.step(z - 2 * e)[0]
        cols.append((-p2 + 8 * p1 - 8 * m1 + m2) / (12 * h))
    return np.linalg.eigvals(np.array(cols).T)


def test_compass_gait_matches_a_hand_written_step_map(compass_orbit) -> None:  # type: ignore[no-untyped-def]
    """The literature's compass gait (its Lagrangian and angular-momentum impact written
    out) has the same orbit, period and multipliers as the URDF-built walker."""
    _, orbit = compass_orbit
    ref = CompassGait(slope=math.radians(3.0), g=gravity())
    q, v = orbit.x[:2], orbit.x[2:]
    z = np.array([q[0], v[0], v[0] + v[1]])  # th1, th1', th2' with th2 = th1 + hip
    assert q[0] + (q[0] + q[1]) == pytest.approx(0.0, abs=1e-12)  # th2 = -th1 after impact
    z_next, period = ref.step(z)
    assert np.max(np.abs(z_next - z)) < REFERENCE_TOL
    assert period == pytest.approx(orbit.period, abs=REFERENCE_TOL)
    lam_ref = np.sort_complex(_reference_multipliers(ref, z))
    lam = np.sort_complex(orbit.multipliers)
    assert np.max(np.abs(lam_ref - lam)) < REFERENCE_MULTIPLIER_TOL
    assert orbit.stable
    assert 0.0 < orbit.floquet.margin < 1.0


def test_a_step_that_starts_on_its_guard_has_no_spurious_multiplier(compass_orbit) -> None:  # type: ignore[no-untyped-def]
    """The literature's touchdown guard, th1 + th2 = 0 (rising), is zero right after an
    impact too: a step starting there must not fire at once, and its exact monodromy must not
    add a multiplier (the -1 published scripts report). Differencing the whole map with that
    guard cannot work: a start perturbed to th1 + th2 < 0 fires at once (a "step" of zero
    length), which is why the walker's own guard is positive after an impact."""
    smap, orbit = compass_orbit
    walker = PassiveWalker(load_model("compass_gait", slope=math.radians(3.0)))
    mode = walker.modes["left"]
    touchdown = mode.guards[0]
    n = mode.body.nv

    def classic(t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> float:
        return float(2 * q[0] + q[1])  # th1 + th2

    def gradient(t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        return np.array([2.0, 1.0] + [0.0] * n)

    guard = Guard("touchdown", classic, 1.0, touchdown.reset, gradient, touchdown.reset_jacobian)
    on_guard = StepMap({"left": Mode("left", mode.body, guards=(guard,))}, "left", "touchdown")
    assert classic(0.0, orbit.x[:2], orbit.x[2:], np.zeros(0)) == pytest.approx(0.0, abs=1e-12)
    step = on_guard.step(orbit.x, monodromy=True)
    assert step.duration == pytest.approx(orbit.period, abs=1e-9)
    assert np.max(np.abs(step.x - orbit.x)) < 1e-10
    assert step.monodromy is not None and step.exact
    lam = floquet(step.monodromy, on_guard.vector_field(orbit.x)).multipliers
    assert lam.shape == (3,)
    assert np.max(np.abs(np.sort_complex(lam) - np.sort_complex(orbit.multipliers))) < 1e-9
    assert np.min(np.abs(lam + 1.0)) > 0.5
    with pytest.raises(StepError, match="a stumble"):
        on_guard.monodromy_fd(orbit.x)


def test_compass_gait_period_doubling_and_the_period_two_branch() -> None:
    """Continuation in slope from 3 deg finds the first period doubling; the period-2 branch
    born there is made of fixed points of P^2 that are not fixed points of P, checked with
    the hand-written map."""
    family = lambda s: PassiveWalker(load_model("compass_gait", slope=s)).step_map()  # noqa: E731
    settings = OrbitContinuationSettings(ds=0.01, ds_max=0.05)
    branch = continue_orbits(
        family, COMPASS_GUESS, math.radians(3.0), math.radians(4.7), settings=settings
    )
    assert branch.status == "completed", branch.message
    doublings = [b for b in branch.bifurcations if b.kind == "period_doubling"]
    assert len(doublings) == 1
    pd = doublings[0]
    assert abs(np.min(np.abs(pd.multipliers + 1.0))) < 1e-8
    # stable before, unstable after
    before = [pt for pt in branch.points if pt.p < pd.p]
    after = [pt for pt in branch.points if pt.p > pd.p]
    assert all(pt.stable for pt in before) and not any(pt.stable for pt in after)
    # the reference map at the located slope has a multiplier at -1 too
    ref = CompassGait(slope=pd.p, g=gravity())
    z = np.array([pd.x[0], pd.x[2], pd.x[2] + pd.x[3]])
    assert np.min(np.abs(_reference_multipliers(ref, z) + 1.0)) < 1e-6
    two = period_two_branch(family, pd, math.radians(4.7), settings=settings)
    assert two.converged and two.returns == 2, two.message
    assert len(two.points) >= 3
    for pt in two.points[1:]:
        ref = CompassGait(slope=pt.p, g=gravity())
        z = np.array([pt.x[0], pt.x[2], pt.x[2] + pt.x[3]])
        z1, t1 = ref.step(z)
        z2, t2 = ref.step(z1)
        assert np.max(np.abs(z2 - z)) < REFERENCE_TOL
        assert np.max(np.abs(z1 - z)) > 1e-3  # a period-2 orbit: two different steps
        assert t1 + t2 == pytest.approx(pt.period, abs=1e-9)
    # supercritical: the period-2 orbits next to the doubling are stable
    assert two.points[1].stable


def test_step_map_errors_name_the_problem() -> None:
    smap = compass_map(3.0)
    with pytest.raises(OrbitError, match="4 entries"):
        smap.step(np.zeros(3))
    with pytest.raises(OrbitError, match="no guard is named"):
        StepMap(smap.modes, "left", "heelstrike")
    with pytest.raises(OrbitError, match="unknown mode"):
        StepMap(smap.modes, "right", "touchdown")
    # at rest, leaning back: the walker falls backwards (its hip sinks): a terminal guard
    with pytest.raises(StepError, match="fell"):
        smap.step(np.array([-0.3, 0.6, 0.0, 0.0]))
    with pytest.raises(OrbitError, match="monodromy"):
        find_orbit(smap, COMPASS_GUESS, monodromy="guess")  # type: ignore[arg-type]


def test_a_clocked_system_has_a_fixed_period_map() -> None:
    """A pendulum (point mass m on a rod of length l, viscous friction c at the pivot) driven
    by a torque A sin(W t): its orbit is the forced response, a fixed point of the map over
    one forcing period T = 2 pi / W. At an amplitude of 1e-5 rad the pendulum is linear to
    1e-11, so the response is ``Im[A e^{iWt} / (k - J W^2 + i c W)]`` (J = m l^2, k = m g l)
    and the multipliers are exp(lambda T) of the free linear motion, lambda = -c/2J +- i w_d:
    both closed forms."""
    p = parameters("vlp")
    length, mass = 0.5, p["mass"]
    body = load_model("vlp").locked_variant({"slide": length})
    c, A, W = 0.05, 1e-5, 5.0
    T = 2 * math.pi / W

    def forcing(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array([A * math.sin(W * t)])

    mode = Mode("swing", body, friction=c, external=forcing)
    smap = StepMap({"swing": mode}, "swing", None, period=T)
    orbit = find_orbit(smap, np.zeros(2), tol=1e-16)
    assert orbit.converged and orbit.period == pytest.approx(T, abs=1e-12)
    J, k = mass * length**2, mass * gravity() * length
    H = A / (k - J * W**2 + 1j * c * W)
    theta0, rate0 = H.imag, (1j * W * H).imag  # theta(t) = Im[H e^{iWt}] at t = 0
    # to ten times the integrator's absolute tolerance (1e-13), 2e-7 of the amplitude
    assert abs(orbit.x[0] - theta0) < 1e-12
    assert abs(orbit.x[1] - rate0) < 1e-12
    sigma = -c / (2 * J)
    wd = math.sqrt(k / J - sigma**2)
    expected = np.exp((sigma + 1j * wd) * T), np.exp((sigma - 1j * wd) * T)
    lam = np.sort_complex(orbit.multipliers)
    assert np.max(np.abs(lam - np.sort_complex(np.array(expected)))) < 1e-9
    with pytest.raises(OrbitError, match="fixed period"):
        StepMap({"swing": mode}, "swing", None)


def test_a_neimark_sacker_point_is_found_on_a_forced_self_excited_pendulum() -> None:
    """A pendulum with van der Pol damping (negative at small swings, positive at large:
    a self-excited oscillation of its own frequency) driven off its frequency: strong
    forcing entrains it (a stable forced response, a fixed point of the map over one
    forcing period), weak forcing cannot, and the response loses stability through a
    complex pair of multipliers leaving the unit circle (the motion becomes quasi-periodic
    on a torus). The point is located with the pair on the circle, its multipliers agree
    with the whole map differenced, and beyond it a start near the fixed point drifts away."""
    body = load_model("vlp").locked_variant({"slide": 0.5})
    J = parameters("vlp")["mass"] * 0.5**2
    mu, a, W = 0.2, 0.1, 5.0
    T = 2 * math.pi / W

    def family(A: float) -> StepMap:
        def drive(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
            return np.array([J * (mu * (1 - (q[0] / a) ** 2) * v[0] + A * math.cos(W * t))])

        mode = Mode("swing", body, external=drive)
        return StepMap({"swing": mode}, "swing", None, period=T)

    start = find_orbit(family(1.2), np.zeros(2), tol=1e-11)
    assert start.converged and start.stable
    settings = OrbitContinuationSettings(ds=0.05, ds_max=0.1, tol=1e-10)
    branch = continue_orbits(family, start.x, 1.2, 0.4, settings=settings)
    assert branch.status == "completed", branch.message
    (ns,) = branch.bifurcations
    assert ns.kind == "neimark_sacker" and 0.4 < ns.p < 1.2
    assert np.all(np.abs(np.abs(ns.multipliers) - 1.0) < 1e-8)
    assert np.all(np.abs(ns.multipliers.imag) > 0.1)  # a complex pair, not +-1
    assert all(pt.stable for pt in branch.points if pt.p > ns.p)
    assert not any(pt.stable for pt in branch.points if pt.p < ns.p)
    smap = family(ns.p)
    lam_fd = floquet(smap.monodromy_fd(ns.x), None).multipliers
    assert np.max(np.abs(np.abs(lam_fd) - 1.0)) < 1e-6
    # beyond it the forced response repels: a start 1e-6 off drifts away step by step
    beyond = branch.points[-1]
    smap = family(beyond.p)
    x = beyond.x + 1e-6
    for _ in range(30):
        x = smap(x)
    assert float(np.max(np.abs(x - beyond.x))) > 1e-5
