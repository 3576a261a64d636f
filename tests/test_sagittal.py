"""Sagittal walking of the five-mass biped (issue 14, thesis section 5.3): the step
constraint from a ballistic step, the walk from standing, its energy laws, the impact, the
stride map's multipliers, falls and bad input.

Expected values are physical properties or independent references: the symmetric step's
constraint is odd in the support angle and meets the touchdown posture; angular momentum
about the striking foot is conserved through the impact (the hand-written reference
:mod:`rotto_dyn.analytic.five_mass` computes it); a walk does not fall, and walks faster
with more energy; the set-point-reaching law's mean energy meets its set point; the stride
map's multipliers lie inside the unit circle."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from rotto_dyn.analytic.five_mass import FiveMassReference
from rotto_dyn.hybrid import SimulationSettings, simulate
from walking.walkers.sagittal import constraint as sc
from walking.walkers.sagittal.controller import WalkParameters
from walking.walkers.sagittal.family import family_both_ways, parse_family, walk_cycle
from walking.walkers.sagittal.walk import MODE, Walker, parse_schedule
from walking.walkers.walker import Push, WalkError, parse_push

A = math.radians(20.0)
#: the nominal set point [J] (energy above standing still) of the tests' walk
NOMINAL = 1.0
#: a walk of at least this many steps must not fall (the issue: >= 100)
STEPS = 100
#: the reduced step's constraint: its fit error [rad], and the symmetric step's oddness
#: f(-phi) = -f(phi) and end values [rad] (measured: 1.1e-5, 2e-14)
FIT_TOL = 1e-4
SYMMETRY_TOL = 1e-6
#: angular momentum about the striking foot through the impact, relative (measured 1e-15)
MOMENTUM_RTOL = 1e-10
#: the set-point-reaching law's steady mean energy, relative to its set point (the issue: 1 %)
SETPOINT_RTOL = 0.01


@pytest.fixture(scope="module")
def reduced_gait():  # type: ignore[no-untyped-def]
    return sc.reduced_step(A)


@pytest.fixture(scope="module")
def nominal():  # type: ignore[no-untyped-def]
    walker = Walker(NOMINAL)
    return walker, walker.run(0.49 * STEPS)


def test_reduced_constraint_is_the_symmetric_step(reduced_gait) -> None:  # type: ignore[no-untyped-def]
    c = sc.StepConstraint.from_dict(reduced_gait.extras[sc.EXTRAS_KEY])
    assert c.max_error < FIT_TOL
    assert c.amplitude == pytest.approx(A, abs=SYMMETRY_TOL)
    phi = np.linspace(-A / 2, A / 2, 41)
    f = c.evaluate(phi)
    np.testing.assert_allclose(f, -c.evaluate(-phi), atol=SYMMETRY_TOL)
    assert f[0] == pytest.approx(-A, abs=SYMMETRY_TOL) and f[-1] == pytest.approx(
        A, abs=SYMMETRY_TOL
    )
    # the swing leg moves one way all along the step
    assert np.all(np.diff(f) > 0)
    # scaling to another amplitude scales both angles (Fig. 5.13 a)
    half = c.scaled(A / 2)
    assert half(A / 8)[0] == pytest.approx(0.5 * c(A / 4)[0], rel=1e-12)


def test_constraint_stored_with_the_gait(reduced_gait, tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "step.h5"
    reduced_gait.save(path)
    from ballistic.gait import Gait

    c = sc.from_gait(Gait.load(path))
    assert c == sc.StepConstraint.from_dict(reduced_gait.extras[sc.EXTRAS_KEY])
    # without the stored constraint the fit to the gait's samples gives the same one
    bare = replace(reduced_gait, extras={})
    fitted = sc.from_gait(bare)
    phi = np.linspace(-A / 2, A / 2, 21)
    np.testing.assert_allclose(fitted.evaluate(phi), c.evaluate(phi), atol=1e-9)


def test_gait_of_another_model_is_refused(reduced_gait) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(sc.ConstraintError, match="rimless_wheel"):
        sc.from_gait(replace(reduced_gait, model="rimless_wheel"))


def test_rottos_ladder_step_gives_a_constraint(rotto_gait_file, reduced_gait) -> None:  # type: ignore[no-untyped-def]
    """The DOF ladder's ROTTO step (15 DOF) as ``f`` for the 3-D walk: its legs swap
    symmetrically (the step ends in the mirror of its start: the inter-leg angle from
    ``-A`` to ``+A``), the swing leg moves forward all along, and the fit holds."""
    from ballistic.gait import Gait

    c = sc.rotto_step_constraint(Gait.load(rotto_gait_file))
    assert c.max_error < FIT_TOL
    assert c.phi2[0] == pytest.approx(-c.phi2[-1], abs=SYMMETRY_TOL)
    assert math.radians(2.0) < c.amplitude < math.radians(30.0)
    assert np.all(np.diff(c.evaluate(np.linspace(c.phi1[0], c.phi1[-1], 41))) > 0)
    assert "ROTTO ballistic step" in c.source
    with pytest.raises(sc.ConstraintError, match="not of ROTTO"):
        sc.rotto_step_constraint(reduced_gait)


def test_linear_and_sinusoidal_constraints() -> None:
    lin, sine = sc.linear(A), sc.sinusoidal(A)
    assert lin(A / 4)[0] == pytest.approx(A / 2) and lin(0.1)[1] == pytest.approx(2.0)
    assert sine(0.0)[0] == pytest.approx(0.0, abs=1e-12)
    assert sine(-A / 2)[0] == pytest.approx(-A) and sine(A / 2)[0] == pytest.approx(A)
    with pytest.raises(sc.ConstraintError, match="monotonic"):
        sc.fit_constraint(np.array([0.0, 0.1, 0.05, 0.2]), np.zeros(4), knots=4)


def test_walks_100_steps_from_standing(nominal) -> None:  # type: ignore[no-untyped-def]
    walker, res = nominal
    assert res.status == "walking", res.message
    assert res.step_times.size >= STEPS
    st = res.metrics["steady"]
    # a periodic gait: the last steps repeat
    assert st["step_time_spread_s"] < 1e-3
    # forward, every step the same way, no scuffing: the stance knee never hyper-extended
    # past its stop's compliance, the torso upright
    assert np.all(res.step_lengths > 0.15)
    assert np.max(res.log.q[:, 1]) < math.radians(1.0)
    assert np.max(np.abs(res.log.q[:, 0] + res.log.q[:, 1] + res.log.q[:, 2])) < math.radians(30)
    assert res.metrics["cost_of_transport"] > 0


def test_impact_conserves_angular_momentum_about_the_striking_foot(nominal) -> None:  # type: ignore[no-untyped-def]
    walker, res = nominal
    ref = FiveMassReference()
    guard = walker.mode.guards[0]
    assert guard.name == "touchdown" and guard.reset is not None
    log = res.log
    checked = 0
    for t in res.step_times[2:6]:
        i = int(np.flatnonzero(log.t == t)[0])  # the sample before the reset
        q, v, z = log.q[i], log.v[i], log.z[i]
        foot = ref.swing_foot(q)
        before = ref.angular_momentum(q, v, foot)
        after = guard.reset(float(t), q, v, z)
        L = ref.angular_momentum(after.q, after.v, np.zeros(2))
        assert L == pytest.approx(before, rel=MOMENTUM_RTOL)
        # the new stance foot is the old swing foot, at rest on the ground
        assert abs(foot[1]) < 1e-6
        checked += 1
    assert checked == 4


def test_speed_increases_with_the_energy_set_point(nominal) -> None:  # type: ignore[no-untyped-def]
    """The gait family followed from the nominal walk down to 0.6 J: a stable fixed point of
    the stride map there, slower than the nominal walk (longer steps in time, lower speed),
    the rigid ground holding it."""
    walker, res = nominal
    (slow,) = family_both_ways(walker, res, [0.6])
    assert slow["setpoint_J"] == 0.6 and slow["converged"], slow["message"]
    steady = res.metrics["steady"]
    assert slow["speed_m_s"] < steady["speed_m_s"] - 0.05
    assert slow["period_s"] > steady["step_time_s"] + 0.05
    assert 0 < slow["spectral_radius"] < 1 and slow["ground"] == "held"
    assert parse_family("0:1:0.25") == [0.0, 0.25, 0.5, 0.75, 1.0]
    for bad in ("1:0:0.1", "0:1", "0:1:0"):
        with pytest.raises(WalkError, match="family"):
            parse_family(bad)


def test_thesis_law_misses_and_integral_law_reaches_its_set_point(nominal) -> None:  # type: ignore[no-untyped-def]
    _, res = nominal
    # the proportional law (4.20) settles well away from its set point
    assert abs(res.metrics["energy"]["relative_error"]) > 0.5
    target = 2.0
    ours = Walker(target, params=WalkParameters(law="integral")).run(30.0)
    assert ours.status == "walking", ours.message
    en = ours.metrics["energy"]
    assert abs(en["mean_J"] - target) < SETPOINT_RTOL * target


#: the band of deviations from the fixed point [max norm, rad and rad/s] where the walk's
#: approach is geometric: below the nonlinear start, above the integration's noise (RK45 at
#: 1e-7 holds the walk within 5e-6 of its cycle)
GEOMETRIC_BAND = (3e-5, 1e-2)
#: the contraction per step observed in the walk against the leading multiplier [relative]
CONTRACTION_RTOL = 0.05
#: the walk's last touchdown state against the stride map's fixed point [max norm]
ON_CYCLE_TOL = 1e-4


def test_the_walk_contracts_onto_its_cycle_by_its_leading_multiplier(nominal) -> None:  # type: ignore[no-untyped-def]
    """The stride map's fixed point is where the walk goes, and its largest multiplier is
    the rate at which it gets there: the walk's deviation from the fixed point right after
    each touchdown shrinks, step by step, by the spectral radius (its geometric mean over
    the steps whose deviation lies in :data:`GEOMETRIC_BAND`). Before the step map let the
    knee strikes of a step's first fifth fire, its fixed point lay 7e-3 rad/s from the walk."""
    walker, res = nominal
    m = walk_cycle(walker, res)
    orbit = m["orbit"]
    assert orbit["converged"], orbit["message"]
    assert m["periodic_orbit"] and orbit["spectral_radius"] < 1.0
    # the orbit's period is the walk's step time
    assert orbit["period_s"] == pytest.approx(res.metrics["steady"]["step_time_s"], abs=2e-3)
    star = np.array(orbit["state"])
    log = res.log
    dev = []
    for t in res.step_times:
        i = int(np.flatnonzero(log.t == float(t))[-1])  # right after the touchdown
        x = np.concatenate([log.q[i], log.v[i], log.z[i]])
        dev.append(float(np.max(np.abs(x - star))))
    d = np.array(dev)
    assert d[-1] < ON_CYCLE_TOL
    lo, hi = GEOMETRIC_BAND
    band = np.flatnonzero((d > lo) & (d < hi))
    assert band.size >= 5 and np.all(np.diff(band) == 1), d  # one run of steps, contracting
    rate = (d[band[-1]] / d[band[0]]) ** (1.0 / (band[-1] - band[0]))
    assert rate == pytest.approx(orbit["spectral_radius"], rel=CONTRACTION_RTOL)


def test_a_fall_ends_the_run_with_a_clear_status() -> None:
    res = Walker(NOMINAL).run(4.0, pushes=[Push(1.5, -25.0)])
    assert res.status == "fell" and res.fell
    assert res.fall in ("hip", "torso", "knee", "stumble", "lift", "slip", "double support")
    assert "fell" in res.message or "slips" in res.message or "lifts" in res.message
    assert res.log.t[-1] < 4.0


def test_bad_inputs() -> None:
    with pytest.raises(WalkError, match="set point"):
        Walker(-1.0)
    with pytest.raises(WalkError, match="schedule"):
        parse_schedule("0:1,x")
    with pytest.raises(WalkError, match="push"):
        parse_push("3")
    with pytest.raises(WalkError, match="after the walk"):
        Walker(NOMINAL).run(1.0, pushes=[Push(2.0, 1.0)])
    with pytest.raises(WalkError, match="duration"):
        Walker(NOMINAL).run(-1.0)


def test_knee_strike_stops_the_knee() -> None:
    walker = Walker(NOMINAL)
    q, v, z = walker.standing()
    log = simulate(
        walker.modes, MODE, q, v, 1.2, z, SimulationSettings(dt_log=2e-3, rtol=1e-7, atol=1e-7)
    )
    strikes = [e for e in log.events if e.guard.startswith("knee strike")]
    assert strikes, "a knee reaching its stop is struck"
    for e in strikes:
        i = int(np.flatnonzero(log.t == e.t)[-1])
        j = 1 if e.guard.endswith("1") else 4
        assert log.v[i, j] == pytest.approx(0.0, abs=1e-12)
        # an inelastic stop loses kinetic energy
        assert e.energy_after <= e.energy_before + 1e-12


def _momentum_about_foot(walker: Walker, q: np.ndarray, v: np.ndarray) -> float:
    """The robot's angular momentum about the stance foot (the stance model's origin),
    ``L_y`` [kg m^2/s], from its centroidal momentum."""
    import pinocchio as pin

    st = walker.stance
    h = pin.computeCentroidalMomentum(st.model, st.data, q, v)
    c = st.data.com[0]
    lin, ang = np.asarray(h.linear), np.asarray(h.angular)
    return float(ang[1] + (c[2] * lin[0] - c[0] * lin[2]))


def test_a_push_changes_the_momentum_by_its_moment_and_the_walk_recovers() -> None:
    """A backward push of 2 N s on the torso's centre of mass mid-walk: the robot's angular
    momentum about the stance foot jumps by the impulse's moment (height times impulse:
    the foot's own impulse has no moment about it), and the gait comes back to its step
    time within a few steps."""
    walker = Walker(NOMINAL)
    q, v, _ = walker.standing()
    z_p = float(walker.stance.frame_placement(q, walker.robot.root_link).translation[2])
    z_p += 0.5 * walker.torso_length * math.cos(float(q[0] + q[1] + q[2]))
    jump = _momentum_about_foot(walker, q, walker.push(q, v, -2.0)) - _momentum_about_foot(
        walker, q, v
    )
    assert jump == pytest.approx(z_p * -2.0, rel=1e-10)
    res = walker.run(14.0, pushes=[Push(9.0, -2.0)])
    assert res.status == "walking", res.message
    (row,) = res.metrics["pushes"]
    assert row["recovered"] and row["steps"] <= 12, row


def test_family_set_points_parse() -> None:
    assert parse_family("0:1:0.25") == [0.0, 0.25, 0.5, 0.75, 1.0]
    for bad in ("1:0:0.1", "0:1", "0:1:0", "-1:1:0.5"):
        with pytest.raises(WalkError, match="family"):
            parse_family(bad)


#: the backward walk of the test: its length [s], and its fewest steps (measured: 40 in 30 s)
BACKWARD_S, BACKWARD_STEPS = 8.0, 9


def test_walks_backward_with_its_knee_and_slips_with_the_forward_one() -> None:
    """Section 5.3's backward walk (the knee factor 0.9 in (4.17)): with the backward knee
    flexion (:data:`walking.walkers.sagittal.controller.KNEE_MAX`) every step goes backward, on
    alternate feet, without a fall; with the forward walk's 40 deg the stance foot slips
    in the first step, the friction cone left (the reason the default differs)."""
    from walking.walkers.sagittal.controller import KNEE_MAX

    back = WalkParameters(direction="backward", knee_max=KNEE_MAX["backward"])
    res = Walker(NOMINAL, params=back).run(BACKWARD_S)
    assert res.status == "walking", res.message
    assert res.step_times.size >= BACKWARD_STEPS
    assert np.all(res.step_lengths < -0.15)
    assert np.max(np.abs(res.log.q[:, 0] + res.log.q[:, 1] + res.log.q[:, 2])) < math.radians(30)
    slipped = Walker(NOMINAL, params=replace(back, knee_max=KNEE_MAX["forward"])).run(2.0)
    assert slipped.status == "fell" and "slips" in slipped.message
