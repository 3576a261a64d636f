"""Shared fixtures: seeded RNG and cached models."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from rotto_dyn.model import RobotModel, load_model

SEED = 20261212


@cache
def model(name: str) -> RobotModel:
    return load_model(name)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


def run_bench(script: str, out: object) -> tuple[str, object]:
    """Run ``bench/<script> --quick --json <out>``; return its stdout and the JSON it wrote."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run(
        [sys.executable, str(root / "bench" / script), "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=root,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout, json.loads(Path(str(out)).read_text())
