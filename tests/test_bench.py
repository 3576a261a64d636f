"""The benchmark scripts run (quick mode) and produce their tables."""

from __future__ import annotations

import json
from pathlib import Path

from conftest import run_bench


def test_dynamics_benchmark_quick(tmp_path: Path) -> None:
    stdout, data = run_bench("dynamics.py", tmp_path / "bench.json")
    assert "ratio" in stdout
    text = json.dumps(data)
    for op in ("rnea", "aba", "crba", "impact"):
        assert f'"{op}"' in text


def test_simulation_benchmark_quick(tmp_path: Path) -> None:
    _, data = run_bench("simulation.py", tmp_path / "sim.json")
    rows = data["rows"]  # type: ignore[index]
    assert {r["family"] for r in rows} == {"vlp-relay", "frontal-impacts", "dp-speed-gradient"}
    for r in rows:
        assert r["rotto_events"] == r["baseline_events"]
