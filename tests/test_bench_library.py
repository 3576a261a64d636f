"""bench/library.py runs in quick mode and writes the expected JSON."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import run_bench


@pytest.mark.slow
def test_library_benchmark_quick(tmp_path: Path) -> None:
    stdout, data = run_bench("library.py", tmp_path / "library.json")
    assert "Goals:" in stdout
    for key in ("environment", "mode", "scaling", "warm_vs_cold", "grid", "query", "goals"):
        assert key in data, key
    assert data["mode"]["quick"] is True and data["grid"] is None
    sc = data["scaling"]
    assert sc["gaits"] == 6 and sc["ratio"] > 0
    wc = data["warm_vs_cold"]
    assert len(wc["rows"]) == 3 and wc["same_gaits"]
    assert all(r["cold_status"] == "converged" for r in wc["rows"])
    q = data["query"]
    assert q["lookup_ms"] > 0 and q["load_gait_ms"] > 0 and q["open_ms"] > 0
    assert len(q["polished"]) == 2 and all(r["status"] == "converged" for r in q["polished"])
    assert all(r["residual"] <= 1e-9 for r in q["polished"])
