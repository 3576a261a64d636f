"""The thesis's controlled cycles as step-map fixed points (walking.orbits): the exact
monodromy of a smooth law against the whole map differenced, and a section added to a
system without guards."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import ellipk

from rotto_dyn.bifurcation import OrbitContinuationSettings, continue_orbits
from rotto_dyn.hybrid import Mode
from rotto_dyn.model import load_model
from rotto_dyn.orbit import StepMap, find_orbit, floquet
from rotto_dyn.params import gravity, parameters
from walking.orbits import SECTION, Cycle, cycle_metrics, describe, with_section
from walking.oscillators.vlp.controllers import EnergyFeedback, feedback_modes
from walking.oscillators.vlp.scenarios import SECTION as VLP_SECTION


def _vlp_cycle() -> Cycle:
    p = parameters("vlp")
    body = load_model("vlp")
    law = EnergyFeedback(p["l_min"], p["l_max"], 2.0)
    Hs = -p["mass"] * gravity() * law.x0 + 0.3  # 0.3 J above the hanging rest at l0
    modes = feedback_modes(body, law, lambda t: Hs, 0.0)
    # at the hanging angle, moving outwards with the 0.3 J of the set point at l = l0
    rate = math.sqrt(2 * 0.3 / (p["mass"] * law.x0**2))
    guess = np.array([0.0, law.x0, rate, 0.0])
    return Cycle(modes, "outward", VLP_SECTION, guess, 1.5, returns=2)


def test_vlp_feedback_cycle_exact_monodromy_matches_the_differenced_map() -> None:
    """The feedback's cycle passes two switch events per half period (a reset at the
    vertical, one at each extreme): the saltation matrices and the resets' (differenced)
    Jacobians must give the monodromy the whole map gives when differenced."""
    cycle = _vlp_cycle()
    assert cycle.smooth
    m = cycle_metrics(cycle)
    assert m["periodic_orbit"], m["orbit"]
    orbit = m["orbit"]
    assert orbit["method"] == "exact flow"  # the resets' Jacobians are differenced
    smap = cycle.step_map()
    x = np.array(orbit["state"])
    step = smap.step(x, monodromy=True)
    assert len(step.events) == 4  # vertical, extreme, vertical, extreme
    fd = smap.monodromy_fd(x, 1e-4)
    assert step.monodromy is not None
    assert np.max(np.abs(fd - step.monodromy)) < 1e-6 * np.max(np.abs(step.monodromy))
    lam_fd = floquet(fd, smap.vector_field(x)).multipliers
    lam = np.array([complex(*z) for z in orbit["multipliers"]])
    assert np.max(np.abs(np.sort_complex(lam_fd) - np.sort_complex(lam))) < 1e-6
    assert "orbitally stable" in describe(orbit)


def test_a_section_makes_a_continuous_system_a_step_map() -> None:
    """The free pendulum: with the section phi = 0 (upwards) its step map's fixed points are
    its swings (a one-parameter family: a multiplier at 1, energy kept), and the period is
    the pendulum's at that amplitude."""
    body = load_model("vlp").locked_variant({"slide": 0.5})
    mode = with_section(Mode("swing", body))
    assert mode.guards[-1].name == SECTION
    cycle = Cycle({"swing": mode}, "swing", SECTION, np.array([0.0, 1.0]), 1.4)
    orbit = find_orbit(cycle.step_map(), cycle.guess, tol=1e-10)
    assert orbit.converged and orbit.residual < 1e-10
    (lam,) = orbit.multipliers
    assert lam == pytest.approx(1.0, abs=1e-8)
    # the period of a pendulum of length L from its amplitude a: 4 sqrt(L/g) K(sin(a/2)),
    # with sin(a/2) = w / (2 sqrt(g/L)) for the rate w = 1 rad/s at the bottom
    length = 0.5
    k = 1.0 / (2 * math.sqrt(gravity() / length))
    period = 4 * math.sqrt(length / gravity()) * ellipk(k**2)
    assert orbit.period == pytest.approx(period, rel=1e-9)


def test_vlp_cycles_continue_in_the_energy_set_point() -> None:
    """A family in a controller's set point: the feedback's cycles from 0.3 J to 0.6 J
    above the hanging rest. Every one is stable, and the period grows with the energy, as a
    pendulum's does with its amplitude (between those of the free pendulums of l_min and
    l_max at small amplitude, which bound a swing between the two lengths from below)."""
    p = parameters("vlp")
    body = load_model("vlp")
    law = EnergyFeedback(p["l_min"], p["l_max"], 2.0)
    rest = -p["mass"] * gravity() * law.x0

    def family(level: float) -> StepMap:
        modes = feedback_modes(body, law, lambda t: rest + level, 0.0)
        return Cycle(modes, "outward", VLP_SECTION, np.zeros(4), 1.5, returns=2).step_map()

    start = cycle_metrics(_vlp_cycle())["orbit"]
    branch = continue_orbits(
        family,
        np.array(start["state"]),
        0.3,
        0.6,
        settings=OrbitContinuationSettings(ds=0.05, ds_max=0.1, tol=1e-9),
    )
    assert branch.status == "completed", branch.message
    assert len(branch.points) >= 3 and branch.bifurcations == []
    assert all(pt.stable for pt in branch.points)
    assert np.all(np.diff(branch.period) > 0)
    small = 2 * math.pi * math.sqrt(p["l_min"] / gravity())
    assert np.all(branch.period > small)
