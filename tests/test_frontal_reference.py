"""The independent analytic simulator of the frontal mechanism (rotto_dyn.analytic.frontal)
against the project's Pinocchio scenarios, and the readings of the thesis it implements."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import FRONTAL_RUNS

import walking.oscillators.frontal.scenarios as fs
from rotto_dyn.analytic import frontal as fr
from rotto_dyn.errors import RottoError
from rotto_dyn.hybrid import SimLog, SimulationSettings
from rotto_dyn.stance import StanceModel
from walking.actuators import ActuatedController, PositionLoop, TorqueLoop
from walking.cli import main
from walking.oscillators.frontal.controllers import GAMMA, IntuitiveLaw, oscillation_energy
from walking.oscillators.scenarios import ScenarioResult
from walking.setpoints import StepSchedule

# Tolerances of the cross-checks, reading A against the Pinocchio scenarios. Measured
# agreement (this machine) in brackets; each tolerance leaves a margin of 3-20 x.
#: first impact's energy ratio, relative: the bundled URDF's left and right halves differ
#: by ~1e-4 in M[0, 0] (see tests/test_frontal_scenarios.py) [0.962297 vs 0.962244: 5.5e-5]
IMPACT_RATIO_RTOL = 2e-4
#: times of the first three PD impacts [s] [8e-11, 4.1e-5, 9.2e-6 s]
IMPACT_TIME_ATOL = 2e-4
#: PD time to 10 % of H0, relative: sampled at the integrators' steps (here at most
#: MAX_STEP = 5 ms apart, i.e. 3e-3 of 1.64 s) [1.63786 vs 1.63840 s: 3.3e-4]
PD_DECAY_RTOL = 5e-3
#: blocked time to 10 %, relative: the URDF's asymmetry shifts each left-stance half-cycle
#: by ~5 ms, which accumulates over 30 impacts [25.8954 vs 25.9288 s: 1.3e-3]
BLOCKED_DECAY_RTOL = 5e-3
#: intuitive law (3.83) at 0.25 J, mean H over 4-8 s [J] [0.118179 vs 0.118130: 5e-5 J]
INTUITIVE_MEAN_ATOL = 2e-3
#: the welded map against the rigid-body closed form (both exact)
WELDED_RTOL = 1e-9
#: energy balance of the PD run between impacts [J]: the actuator's work by the trapezoid
#: rule over the solver's samples (at most MAX_STEP = 5 ms apart) [<= 7e-5 J on segments
#: of >= 20 samples, which change H by 0.03-0.07 J]
POWER_ATOL = 5e-4
#: the welded run's energy between impacts, relative to H0 (rtol 1e-9) [8e-14]
CONSERVATION_RTOL = 1e-9

A = "A_exact_mirror"
#: the session's blocked and PD runs are shared with tests/test_frontal_scenarios.py
pytestmark = pytest.mark.xdist_group(FRONTAL_RUNS)


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def ref_blocked() -> fr.Run:
    return fr.simulate(A, "blocked", t_end=40.0)


@pytest.fixture(scope="module")
def ref_pd() -> fr.Run:
    return fr.simulate(A, "pd", t_end=3.0)


def _project_intuitive(Hs: float, t_end: float) -> SimLog:
    """As tests/test_frontal_scenarios.py's ``_intuitive``: (3.83) at one set point."""
    schedule = StepSchedule((Hs,))

    def make(s: float, st: StanceModel) -> ActuatedController:
        return ActuatedController(IntuitiveLaw(oscillation_energy(st), schedule, side=s))

    return fs._run(
        fs.frontal_modes(make), 2, t_end, settings=SimulationSettings(rtol=1e-8, atol=1e-9)
    )


# --------------------------------------------------------------------------- cross-checks
def test_model_constants_are_the_projects() -> None:
    pos, lag = PositionLoop(), TorqueLoop()
    assert (fr.K_P, fr.K_D, fr.ALPHA_MAX) == (pos.K_p, pos.K_D, pos.alpha_max)
    assert (fr.T_LAG, fr.XI_LAG, fr.M_MAX) == (lag.T, lag.xi, lag.M_max)
    assert (fr.GAMMA, fr.PHI0, fr.FALL_ANGLE) == (GAMMA, fs.PHI0, fs.FALL_ANGLE)


def test_blocked_first_impact_and_decay_agree_with_pinocchio(
    blocked: ScenarioResult, ref_blocked: fr.Run
) -> None:
    e, r = blocked.log.events[0], ref_blocked.impacts[0]
    assert ref_blocked.H[0] == pytest.approx(blocked.log.energy[0], rel=1e-6)
    assert r.H_after / r.H_before == pytest.approx(
        e.energy_after / e.energy_before, rel=IMPACT_RATIO_RTOL
    )
    assert r.t == pytest.approx(e.t, abs=IMPACT_TIME_ATOL)
    assert fr.decay_time(ref_blocked) == pytest.approx(
        blocked.metrics["decay_time_10pct_s"], rel=BLOCKED_DECAY_RTOL
    )
    assert all(i.H_after < i.H_before for i in ref_blocked.impacts)
    assert ref_blocked.status == "rest"  # Zeno: at rest in double support in finite time
    assert ref_blocked.t_end < 40.0


def test_pd_impacts_and_decay_agree_with_pinocchio(pd: ScenarioResult, ref_pd: fr.Run) -> None:
    ours = [i.t for i in ref_pd.impacts[:3]]
    theirs = [e.t for e in pd.log.events[:3]]
    np.testing.assert_allclose(ours, theirs, atol=IMPACT_TIME_ATOL, rtol=0)
    assert fr.decay_time(ref_pd) == pytest.approx(
        pd.metrics["decay_time_10pct_s"], rel=PD_DECAY_RTOL
    )
    # the physical angles follow the project's convention: phi changes sign at impacts
    assert np.all(ref_pd.phi[ref_pd.side > 0] >= -1e-12)
    assert np.all(ref_pd.phi[ref_pd.side < 0] <= 1e-12)


def test_intuitive_mean_energy_agrees_with_pinocchio() -> None:
    log = _project_intuitive(0.25, 8.0)
    m = (log.t >= 4.0) & (log.t <= 8.0)
    theirs = float(np.trapezoid(log.energy[m], log.t[m]) / (log.t[m][-1] - log.t[m][0]))
    run = fr.simulate(A, "intuitive", setpoint=0.25, t_end=8.0)
    assert run.status == log.status == "completed"
    assert fr.mean_energy(run, 4.0, 8.0) == pytest.approx(theirs, abs=INTUITIVE_MEAN_ATOL)


def _section_4_2() -> dict[str, float]:
    """The quantities of section 4.2 from the parameter file (3.82): masses, the lower
    part's inertia about its centre of mass C, the body's about its centre of mass D, and
    the lengths OB, BC, BD [SI]."""
    from rotto_dyn.params import parameters

    p = parameters("frontal")
    m1, ob, oc, g0, g1 = p["m1"], p["OB"], p["OC"], p["gamma0"], p["gamma1"]
    B = ob * np.array([math.sin(g1), math.cos(g1)])  # from the right foot O
    C = oc * np.array([math.sin(g0), math.cos(g0)])
    return {
        "m1": m1,
        "m2": p["m2"],
        "I1": p["I_O"] - m1 * oc**2,
        "I2": p["J2"],
        "OB": ob,
        "OC": oc,
        "BC": float(np.linalg.norm(C - B)),
        "BD": p["BD"],
        "gamma0": g0,
        "gamma1": g1,
    }


def _rigid_impact_ratio() -> float:
    """``phi'+ / phi'-`` of the welded, upright mechanism landing on F: one rigid body,
    angular momentum about the striking foot F conserved (O leaves; F's impulse has no
    moment about F): ``I_F w+ = (I_G + m (G - F).(G - O)) w-``, G the centre of mass."""
    s = _section_4_2()
    m1, m2, g1 = s["m1"], s["m2"], s["gamma1"]
    foot_o = np.zeros(2)  # the right foot, the origin
    B = s["OB"] * np.array([math.sin(g1), math.cos(g1)])
    F = np.array([2.0 * B[0], 0.0])
    C = s["OC"] * np.array([math.sin(s["gamma0"]), math.cos(s["gamma0"])])
    D = B + np.array([0.0, s["BD"]])
    m = m1 + m2
    G = (m1 * C + m2 * D) / m
    I_G = s["I1"] + m1 * float((C - G) @ (C - G)) + s["I2"] + m2 * float((D - G) @ (D - G))
    I_F = I_G + m * float((G - F) @ (G - F))
    return (I_G + m * float((G - F) @ (G - foot_o))) / I_F


def _printed_welded_ratio() -> float:
    """``phi'+ / phi'-`` of the printed closed form (3.72) at ``psi = 0`` (the body
    upright), written here from the thesis's text: ``cos 2 psi = 1``,
    ``cos(2 gamma1 - 2 psi) = cos 2 gamma1``."""
    s = _section_4_2()
    I1, I2, m1, m2 = s["I1"], s["I2"], s["m1"], s["m2"]
    BC, BD, OB = s["BC"], s["BD"], s["OB"]
    c1, c2 = math.cos(s["gamma1"]), math.cos(2.0 * s["gamma1"])
    num = (
        I1 * I2
        + BC**2 * I2 * m1
        + BD**2 * I1 * m2
        + BC**2 * BD**2 * m1 * m2
        - 2 * BD**2 * OB**2 * m2**2
        + (I2 * OB**2 * (m1 + m2) + BD**2 * OB**2 * m2 * (m1 - m2)) * c2
        - 4 * OB * m1 * BC * (I2 + BD**2 * m2) * c1
    )
    den = (
        I1 * I2
        - BD**2 * OB**2 * m2**2
        + BC**2 * I2 * m1
        + BD**2 * I1 * m1
        + I2 * OB**2 * (m1 + m2)
        + BC**2 * BD**2 * m1 * m2
        + BD**2 * OB**2 * m1 * m2
        - 2 * BD**2 * OB**2 * m2**2 * c2
        - 4 * BC * OB * m1 * (I2 + BD**2 * m2) * c1
    )
    return num / den


def test_welded_map_equals_the_rigid_body_closed_form() -> None:
    """As tests/test_frontal_scenarios.py: angular momentum about F is conserved."""
    # the reference's stance velocity before the impact is -|w| (phi_t falling to 0)
    assert fr.welded_impact(fr.IMPACT, 0.0, -1.0) == pytest.approx(
        -_rigid_impact_ratio(), rel=WELDED_RTOL
    )


def test_energy_changes_only_by_the_actuators_work_between_impacts(ref_pd: fr.Run) -> None:
    """Physics residual of the PD run: between impacts ``dH/dt = tau alpha_t'`` (the
    inter-link torque is the only non-conservative force), integrated over the solver's
    samples; at each impact of the exact map the energy can only drop."""
    tau = np.clip(ref_pd.torque, -fr.M_MAX, fr.M_MAX)
    power = tau * ref_pd.dalpha_t
    bounds = [0.0, *(i.t for i in ref_pd.impacts), ref_pd.t_end]
    checked = 0
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        inside = (ref_pd.t > a) & (ref_pd.t < b)
        if inside.sum() < 20:  # the rebounds' short segments carry too few samples
            continue
        t, H, P = ref_pd.t[inside], ref_pd.H[inside], power[inside]
        work = float(np.trapezoid(P, t))
        assert H[-1] - H[0] == pytest.approx(work, abs=POWER_ATOL), (a, b)
        checked += 1
    assert checked >= 3
    assert all(i.H_after <= i.H_before + 1e-12 for i in ref_pd.impacts)


def test_welded_energy_is_constant_between_impacts(ref_blocked: fr.Run) -> None:
    """Without actuator or friction the welded mechanism loses energy only at impacts,
    each time by the rigid-body ratio squared (potential energy equal before and after)."""
    bounds = [0.0, *(i.t for i in ref_blocked.impacts[:20])]
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        inside = (ref_blocked.t > a) & (ref_blocked.t < b)
        assert np.ptp(ref_blocked.H[inside]) < CONSERVATION_RTOL * ref_blocked.H[0], (a, b)
    ratio = _rigid_impact_ratio() ** 2
    for i in ref_blocked.impacts[:20]:
        assert i.H_after / i.H_before == pytest.approx(ratio, rel=WELDED_RTOL)


# --------------------------------------------------------------------------- readings
def test_printed_map_adds_energy_at_the_welded_impact_the_exact_map_loses_it() -> None:
    """(3.72)-(3.73) with psi = body roll (reading B1): the upright welded body gains ~5 %
    at its first impact, a rigid inelastic impact cannot. At phi = 0 the energy is kinetic
    with the same inertia before and after, so E+/E- is the velocity ratio squared: the
    rigid body's, and (3.72)'s written out in this file."""
    ratios = {}
    for name in (A, "B1_printed_mirror_psi=roll"):
        run = fr.simulate(name, "blocked", t_end=0.6)  # the first impact is at 0.455 s
        assert len(run.impacts) == 1
        ratios[name] = run.impacts[0].H_after / run.impacts[0].H_before
    assert ratios[A] == pytest.approx(_rigid_impact_ratio() ** 2, rel=WELDED_RTOL)
    assert ratios[A] < 1.0
    printed = _printed_welded_ratio() ** 2
    assert printed > 1.0
    assert ratios["B1_printed_mirror_psi=roll"] == pytest.approx(printed, rel=WELDED_RTOL)


def test_every_reading_runs_and_terminates() -> None:
    for name in fr.READINGS:
        run = fr.simulate(name, "pd", t_end=0.5)
        assert run.status in ("completed", "fell"), (name, run.status)
        assert run.t.shape == run.H.shape == run.side.shape == run.alpha_t.shape


def test_impact_cap_ends_the_run_with_a_status() -> None:
    run = fr.simulate(A, "blocked", t_end=40.0, max_impacts=5)
    assert run.status == "max_impacts"
    assert len(run.impacts) == 5


def test_bad_input_raises_rotto_errors() -> None:
    with pytest.raises(fr.UnknownReadingError) as err:
        fr.simulate("no-such-reading")
    assert isinstance(err.value, RottoError)
    for name in fr.READINGS:
        assert name in str(err.value)
    with pytest.raises(fr.UnknownReadingError, match="pd"):
        fr.simulate(A, "optimal")
    with pytest.raises(fr.FrontalReferenceError):
        fr.simulate(A, t_end=0.0)
    with pytest.raises(fr.FrontalReferenceError):
        fr.simulate(A, max_impacts=0)
    assert main(["reference", "frontal", "--reading", "nope"]) == 3


def test_help_explains_the_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as ex:
        main(["reference", "frontal", "--help"])
    assert ex.value.code == 0
    out = capsys.readouterr().out
    assert "reading" in out and A in out


def test_table_row_of_reading_A(
    capsys: pytest.CaptureFixture[str], blocked: ScenarioResult, pd: ScenarioResult
) -> None:
    """The row's first impact is the rigid body's; its PD/blocked decay ratio is that of
    the Pinocchio scenarios (an independent implementation), and it does not give the
    thesis's 2.5."""
    assert main(["reference", "frontal", "--json", "--reading", A, "--jobs", "2"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["blocked_first_impact_ratio"] == pytest.approx(
        _rigid_impact_ratio() ** 2, rel=WELDED_RTOL
    )
    assert row["pd_over_blocked_decay"] == pytest.approx(
        pd.metrics["decay_time_10pct_s"] / blocked.metrics["decay_time_10pct_s"],
        rel=PD_DECAY_RTOL + BLOCKED_DECAY_RTOL,
    )
    lo, hi = fr.SLOWDOWN_RANGE
    assert not lo <= row["pd_over_blocked_decay"] <= hi
    assert not row["reproduces_thesis"]
