"""The benchmark scripts run (quick mode) and produce their tables."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_dynamics_benchmark_quick(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "dynamics.py"), "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "ratio" in proc.stdout
    data = json.loads(out.read_text())
    text = json.dumps(data)
    for op in ("rnea", "aba", "crba", "impact"):
        assert f'"{op}"' in text


def test_simulation_benchmark_quick(tmp_path: Path) -> None:
    out = tmp_path / "sim.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "simulation.py"), "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(out.read_text())["rows"]
    assert {r["family"] for r in rows} == {"vlp-relay", "frontal-impacts", "dp-speed-gradient"}
    for r in rows:
        assert r["rotto_events"] == r["baseline_events"]
