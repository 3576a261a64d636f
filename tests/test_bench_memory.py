"""bench/memory.py runs its walk item in quick mode (about 10 s; the library item, two builds
on fresh clusters, takes half a minute more and is left to the full run) and writes the
expected JSON."""

from __future__ import annotations

from pathlib import Path

from conftest import run_bench


def test_memory_benchmark_quick_walk(tmp_path: Path) -> None:
    stdout, data = run_bench("memory.py", tmp_path / "memory.json", "--only", "walk")
    assert "Goals:" in stdout and "walk five-mass: peak RSS" in stdout
    assert isinstance(data, dict) and data["mode"]["quick"] is True and "library" not in data
    short, long = data["walk"]["runs"]
    assert long["duration_s"] > short["duration_s"]
    for run in (short, long):
        assert run["status"].startswith("status walking") and run["peak_rss_mb"] > 50
        assert run["log_mb"] > 0  # the log written as the walk went
        assert run["own_peak_mb"] <= run["peak_rss_mb"] * 1.05  # the sampled peak, under it
    assert data["walk"]["ratio"] == long["peak_rss_mb"] / short["peak_rss_mb"]
