"""Hybrid simulation: length switching of the variable-length pendulum (2.12)-(2.14),
impacts of the frontal mechanism with the pelvis joint blocked (Fig. 4.5, Zeno)."""

from __future__ import annotations

import numpy as np
import pytest

from rotto_dyn.hybrid import Mode, SimulationError, SimulationSettings, simulate
from walking.vlp.relay import extremes, relay_modes, run_relay

#: (2.13)-(2.14) hold exactly for instantaneous switching; the integrator's tolerance
#: (1e-10) leaves this much
RTOL_SWING = 1e-6


def test_swing_law_multiplies_one_minus_cos_by_the_length_ratio_cubed() -> None:
    log = run_relay("swing", -0.1, 6.0)
    assert log.status == "completed"
    ex = extremes(log)
    assert ex.size >= 6
    _, l_min, l_max = relay_modes()
    ratio = (1 - np.cos(ex[1:])) / (1 - np.cos(ex[:-1]))
    assert np.allclose(ratio, (l_max / l_min) ** 3, rtol=RTOL_SWING)
    # energy constant between switches, changed only at them (2.15)-(2.17)
    for i in range(1, len(log.t)):
        if log.t[i] != log.t[i - 1] and log.mode[i] == log.mode[i - 1]:
            assert abs(log.energy[i] - log.energy[i - 1]) < 1e-8


def test_damping_law_shrinks_the_amplitude() -> None:
    ex = extremes(run_relay("damp", -1.2, 4.0))
    assert np.all(np.diff(ex) < 0)
    _, l_min, l_max = relay_modes()
    ratio = (1 - np.cos(ex[1:])) / (1 - np.cos(ex[:-1]))
    assert np.allclose(ratio, (l_min / l_max) ** 3, rtol=RTOL_SWING)


def _blocked_frontal() -> dict[str, Mode]:
    from walking.frontal.scenarios import frontal_modes

    return frontal_modes(blocked=True)


def test_blocked_frontal_mechanism_loses_energy_at_every_impact_and_ends_zeno() -> None:
    log = simulate(_blocked_frontal(), "right", np.radians([3.0]), np.zeros(1), 60.0)
    assert log.status == "zeno", log.message
    assert len(log.events) > 50
    losses = [e.energy_before - e.energy_after for e in log.events]
    assert all(loss > 0 for loss in losses)
    gaps = np.diff([e.t for e in log.events])
    assert np.all(np.diff(gaps[:50]) < 0)  # impacts come ever faster


def test_bad_mode_is_refused() -> None:
    modes = _blocked_frontal()
    with pytest.raises(SimulationError, match="unknown mode"):
        simulate(modes, "middle", np.zeros(1), np.zeros(1), 1.0)


def test_rocking_matches_the_rigid_block_impact_law() -> None:
    """The welded frontal mechanism rocks like one rigid body: the impact times from the
    Pinocchio hybrid run equal those of the analytic rocking model (angular momentum about
    the striking foot conserved), written independently in bench/simulation.py."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "bench" / "simulation.py"
    spec = importlib.util.spec_from_file_location("bench_simulation", path)
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    times: list[float] = []
    bench.frontal_blocked_baseline(np.radians(3.0), 8.0, times)
    log = simulate(
        _blocked_frontal(),
        "right",
        np.radians([3.0]),
        np.zeros(1),
        8.0,
        settings=SimulationSettings(rtol=1e-11, atol=1e-11),
    )
    ours = [e.t for e in log.events]
    assert len(ours) == len(times) >= 8
    assert np.allclose(ours, times, atol=1e-6)


def test_a_failed_integration_keeps_its_samples_up_to_the_failure() -> None:
    """An external force that is not a number from ``t = 0.5 s`` on stops the integrator
    there: the run says failed, and when, and its log reaches there."""
    body = _blocked_frontal()["right"].body

    def singular(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.full(body.nv, np.nan if t > 0.5 else 0.0)

    log = simulate(
        {"m": Mode("m", body, external=singular)},
        "m",
        np.radians([3.0]),
        np.zeros(1),
        1.0,
        settings=SimulationSettings(rtol=1e-8, atol=1e-8, dt_log=1e-2),
    )
    assert log.status == "failed", log.message
    assert 0.45 < log.t[-1] < 0.5
    stopped = float(log.message.split("at t = ")[1].split(" s")[0])
    assert stopped == pytest.approx(0.5, abs=0.05) and stopped >= log.t[-1]
