"""bench/robots.py runs in quick mode and writes the expected JSON."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import run_bench


@pytest.mark.slow
def test_robots_benchmark_quick(tmp_path: Path) -> None:
    stdout, data = run_bench("robots.py", tmp_path / "robots.json")
    assert "x rotto" in stdout
    assert data["mode"]["quick"] is True
    robots = data["robots"]
    assert set(robots) == {"rotto", "bolt", "talos_legs"}
    for name, b in robots.items():
        assert b["converged"], name  # a fast run that failed is no figure
        assert b["step_length_m"] > 0.05 and b["step_s"] > 0 and b["load_s"] > 0
    assert robots["rotto"]["step_ratio"] == 1.0
