"""The benchmark scripts run (quick mode) and produce their tables."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from conftest import run_bench

#: switch times of the VLP feedback, rotto against the hand-written baseline [s]: the same
#: point-mass model and law, both integrated at 1e-10
SWITCH_TIME_ATOL = 1e-6


def _bench() -> ModuleType:
    path = Path(__file__).resolve().parent.parent / "bench" / "simulation.py"
    spec = importlib.util.spec_from_file_location("bench_simulation", path)
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def test_dynamics_benchmark_quick(tmp_path: Path) -> None:
    stdout, data = run_bench("dynamics.py", tmp_path / "bench.json")
    assert "ratio" in stdout
    text = json.dumps(data)
    for op in ("rnea", "aba", "crba", "impact"):
        assert f'"{op}"' in text


def test_simulation_benchmark_quick(tmp_path: Path) -> None:
    stdout, data = run_bench("simulation.py", tmp_path / "sim.json")
    rows = {r["family"]: r for r in data["rows"]}  # type: ignore[index]
    assert set(rows) == {
        "frontal-pd",
        "vlp-feedback",
        "vlp-relay",
        "frontal-blocked",
        "dp-speed-gradient",
        "five-mass-walk",
    }
    for r in rows.values():
        assert r["rotto_events"] == r["baseline_events"], r["family"]
        assert r["simulated_s"] == r["baseline_simulated_s"], r["family"]
        assert r["rotto_realtime"] == r["simulated_s"] / r["rotto_s"]
    # the goal is judged on the two-DOF systems with impacts, and says so
    goal = {f for f, r in rows.items() if r["goal_applies"]}
    assert goal == {"frontal-pd", "vlp-feedback"}
    assert all(rows[f]["dof"] == 2 and rows[f]["impacts"] for f in goal)
    assert rows["frontal-pd"]["rotto_events"] > 0 and rows["vlp-feedback"]["rotto_events"] > 0
    for f in goal:
        assert f"real time, {f} (2 DOF, impacts)" in stdout
    # the five-mass walk: the baseline lands the same steps, and its own goal is reported
    walk = rows["five-mass-walk"]
    check = walk["check"]
    assert check["agree"] and check["touchdowns"] == check["baseline_touchdowns"] >= 3
    assert walk["rotto_run_events"] == walk["rotto_events"]
    assert walk["goal_met"] == (walk["rotto_realtime"] >= walk["goal_realtime"])
    assert "real time, five-mass-walk (5 DOF, impacts)" in stdout
    assert data["short_scenarios"]  # type: ignore[index]


def test_vlp_feedback_baseline_switches_when_rotto_does() -> None:
    """The bench's two-DOF VLP baseline is the same system: the slide switches of
    :func:`walking.oscillators.vlp.controllers.run_energy_feedback` happen at the same instants."""
    from rotto_dyn.model import load_model
    from walking.oscillators.vlp.controllers import run_energy_feedback

    bench = _bench()
    times: list[float] = []
    events, simulated = bench.vlp_feedback_baseline(-0.1, 6.0, times)
    law, Hs = bench._vlp_law()
    log = run_energy_feedback(load_model("vlp"), law, lambda t: Hs, -0.1, 6.0)
    ours = [e.t for e in log.events]
    assert simulated == 6.0 and events == len(times) == len(ours) >= 12
    np.testing.assert_allclose(ours, times, atol=SWITCH_TIME_ATOL, rtol=0)


#: the quick 3-D walks' distances [m]: rotto's with the model's Jacobian against the
#: differences' (the integrator's tolerance, 1e-7), MuJoCo's with its servos' set points
#: held 0.5 ms against those set at every step
SAME_WALK, HELD_WALK = 1e-7, 5e-5


def test_walk3d_benchmark_quick(tmp_path: Path) -> None:
    """Both engines walk the same 1 s, each with and without its speed-up, and the table
    says how fast, against real time; the speed-ups change the work, not the walk: the
    model's Jacobian takes fewer right-hand sides, and the walks end where their
    baselines do (rotto's within its integrator's tolerance, measured 1e-9 m; MuJoCo's
    within what the set points held 0.5 ms move it, measured 2.4e-6 m over the 1 s)."""
    stdout, data = run_bench("walk3d.py", tmp_path / "walk3d.json")
    rows = {r["engine"]: r for r in data["rows"]}  # type: ignore[index]
    assert set(rows) == {"rotto", "rotto-differences", "mujoco", "mujoco-every-step"}
    for r in rows.values():
        assert r["status"] == "completed" and r["realtime"] > 0
        assert r["realtime"] == np.float64(r["simulated_s"]) / r["best_s"]
    assert rows["rotto"]["rhs_or_steps"] < rows["rotto-differences"]["rhs_or_steps"]
    assert rows["mujoco"]["rhs_or_steps"] == rows["mujoco-every-step"]["rhs_or_steps"]
    assert rows["rotto"]["distance_m"] == pytest.approx(
        rows["rotto-differences"]["distance_m"], abs=SAME_WALK
    )
    assert rows["mujoco"]["distance_m"] == pytest.approx(
        rows["mujoco-every-step"]["distance_m"], abs=HELD_WALK
    )
    assert "x real time" in stdout and "rotto/MuJoCo" in stdout and "speed-ups" in stdout


def test_armature3d_benchmark_quick(tmp_path: Path) -> None:
    """Both engines walk with and without leg rotors (0 and 0.1 kg m^2, 0.5 s): the rotors
    reach each engine (on rotto's the stiff mode of the light feet slows and the adaptive
    integrator takes fewer right-hand sides, measured 3.7 times fewer; MuJoCo's fixed-step
    walk moves otherwise, to the bit the same without them), and the table's ratios are the
    rows' real-time factors over their engine's at 0."""
    stdout, data = run_bench("armature3d.py", tmp_path / "armature3d.json")
    rows = {(r["engine"], r["armature"]): r for r in data["rows"]}  # type: ignore[index]
    assert set(rows) == {("rotto", 0.0), ("rotto", 0.1), ("mujoco", 0.0), ("mujoco", 0.1)}
    assert all(r["status"] == "walking" and r["realtime"] > 0 for r in rows.values())
    assert rows["rotto", 0.1]["rhs_or_steps"] < rows["rotto", 0.0]["rhs_or_steps"]
    assert rows["mujoco", 0.1]["mean_energy_J"] != rows["mujoco", 0.0]["mean_energy_J"]
    ratio = rows["rotto", 0.1]["realtime"] / rows["rotto", 0.0]["realtime"]
    assert f"| {ratio:.2f} |" in stdout


def test_walk5_benchmark_quick(tmp_path: Path) -> None:
    """The five-mass walk on the rigid ground and on wood (2 s, measured 3 steps each), its
    real-time factor the simulated time over the best wall time, the 50x goal judged from it."""
    stdout, data = run_bench("walk5.py", tmp_path / "walk5.json")
    rows = {r["ground"]: r for r in data["rows"]}  # type: ignore[index]
    assert set(rows) == {"rigid", "wood"}
    for r in rows.values():
        assert r["status"] == "walking" and r["steps"] >= 2
        assert r["realtime"] == r["simulated_s"] / r["best_s"]
        assert r["goal_met"] == (r["realtime"] >= 50.0)
    assert "x real time" in stdout and "goal 50x" in stdout
