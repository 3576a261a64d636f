"""Hybrid simulation: length switching of the variable-length pendulum (2.12)-(2.14),
impacts of the frontal mechanism with the pelvis joint blocked (Fig. 4.5, Zeno)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import under_both_jacobians

from rotto_dyn.hybrid import Mode, SimulationError, SimulationSettings, simulate
from walking.oscillators.vlp.relay import extremes, relay_modes, run_relay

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
    from walking.oscillators.frontal.scenarios import frontal_modes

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


#: the flow's Jacobian (rotto_dyn.hybrid.flow_jacobian) against central differences of the
#: flow, relative to each block's largest entry: exact up to the differences' error where
#: the torques are smooth (measured up to 1e-7 on the double pendulum)
RTOL_FLOW = 1e-6
#: ... and on ROTTO's soles, where the soles' geometry turning under the ground's force is
#: left out (:meth:`rotto_dyn.contact3d.SoleContact.derivatives`; measured 3e-3 to 5e-3)
RTOL_FLOW_SOLES = 1e-2


def _flow_differences(mode: Mode, t: float, y: np.ndarray, h: float = 1e-7) -> np.ndarray:
    from rotto_dyn.hybrid import _flow

    f = _flow(mode, [0])
    out = np.zeros((y.size, y.size))
    for j in range(y.size):
        e = np.zeros(y.size)
        e[j] = h * max(1.0, abs(y[j]))
        out[:, j] = (f(t, y + e) - f(t, y - e)) / (2 * e[j])
    return out


def _blocks_agree(J: np.ndarray, E: np.ndarray, n: int, rtol: float) -> None:
    """Each block of ``d(q', v', z')/d(q, v, z)`` within ``rtol`` of its largest entry."""
    cuts = [slice(0, n), slice(n, 2 * n), slice(2 * n, J.shape[0])]
    for rows in cuts:
        for cols in cuts:
            ref = E[rows, cols]
            if ref.size and np.abs(ref).max() > 0:
                assert np.abs(J[rows, cols] - ref).max() <= rtol * np.abs(ref).max()
            else:
                assert np.abs(J[rows, cols]).max(initial=0.0) <= 1e-9


def test_the_flow_s_jacobian_is_its_differences(rng) -> None:  # type: ignore[no-untyped-def]
    """A controlled double pendulum (the energy law of chapter 2: torques and a state),
    with viscous friction and an external torque: :func:`flow_jacobian` as the central
    differences of the whole right-hand side, at seeded states."""
    from rotto_dyn.hybrid import flow_jacobian
    from rotto_dyn.model import load_model

    body = load_model("double_pendulum")

    class Law:  # a smooth controller with a state of its own
        n_states = 1

        def torque(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
            return np.array([0.0, -3.0 * np.sin(q[1] - z[0]) - 0.2 * v[1] * v[0]])

        def dz(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
            return np.array([q[0] * v[1] - z[0]])

    mode = Mode(
        "m",
        body,
        Law(),
        friction=np.array([0.3, 0.1]),
        external=lambda t, q, v: np.array([np.cos(q[0]) * v[1], 0.5 * q[1] ** 2]),
    )
    jac = flow_jacobian(mode)
    for _ in range(3):
        y = rng.uniform(-1.0, 1.0, 5)
        _blocks_agree(jac(0.1, y), _flow_differences(mode, 0.1, y), 2, RTOL_FLOW)


def test_the_3d_walk_s_flow_jacobian_is_its_differences(rng) -> None:  # type: ignore[no-untyped-def]
    """ROTTO rocking on wood under the frontal law (its soles pressed, tilted and moving):
    the model's Jacobian the BDF integrator uses against the flow's central differences."""
    from rotto_dyn.hybrid import flow_jacobian
    from walking.walkers.spatial import Rotto3D
    from walking.walkers.spatial.frontal import SwingController, frontal_law

    robot = Rotto3D("wood")
    posture = robot.bent()
    law = frontal_law(robot, lambda t: 1.5, "reaching", posture=posture)
    mode = Mode("swing", robot.body, SwingController(robot, law, posture), external=robot.contact)
    n = robot.body.nv
    q0 = robot.equilibrium(posture)
    for _ in range(2):
        q = q0 + 1e-3 * rng.standard_normal(n)
        v = 0.05 * rng.standard_normal(n)
        y = np.concatenate([q, v, law.start(0.0, 1.0)])
        assert sum(f.touching.sum() for f in robot.contact.feet(q, v).values()) >= 4
        _blocks_agree(
            flow_jacobian(mode)(0.3, y), _flow_differences(mode, 0.3, y), n, RTOL_FLOW_SOLES
        )


def test_the_model_s_jacobian_integrates_the_same_run() -> None:
    """An implicit integration with the model's Jacobian takes the run the finite
    differences' Jacobian takes (both under the same error control), on fewer right-hand
    sides: a double pendulum released from 60 and -30 deg under friction, BDF, 3 s."""
    from rotto_dyn.model import load_model

    body = load_model("double_pendulum")
    mode = Mode("m", body, friction=np.array([0.2, 0.05]))
    differences, model = under_both_jacobians(mode, np.radians([60.0, -30.0]), 3.0, 1e-9)
    np.testing.assert_allclose(model.q, differences.q, atol=1e-6)
    assert model.rhs_evals < differences.rhs_evals
    with pytest.raises(SimulationError, match="jacobian"):
        SimulationSettings(jacobian="exact")  # type: ignore[arg-type]
