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


@pytest.fixture(scope="session")
def ladder_stages() -> list:
    """The DOF ladder 5 -> 14 on ROTTO, run once per session (about 12 s)."""
    from ballistic.ladder import run_ladder

    return run_ladder(load_model("rotto"))


@pytest.fixture(scope="session")
def rotto_gait_file(ladder_stages: list, tmp_path_factory: pytest.TempPathFactory) -> object:
    """The 14-DOF ROTTO step of the ladder, saved as a gait file."""
    from ballistic.gait import Gait

    last = ladder_stages[-1]
    assert last.dofs == 14 and last.converged
    path = tmp_path_factory.mktemp("gait") / "rotto14.h5"
    Gait.from_solution(last.problem, last.result, name="rotto14").save(path)
    return path


@pytest.fixture(scope="session")
def blocked() -> object:
    """``frontal-blocked`` (short), run once per session."""
    import walking.frontal.scenarios  # noqa: F401  (registers the scenarios)
    from walking import run_scenario

    return run_scenario("frontal-blocked", True)


@pytest.fixture(scope="session")
def pd() -> object:
    """``frontal-pd`` (short), run once per session."""
    import walking.frontal.scenarios  # noqa: F401
    from walking import run_scenario

    return run_scenario("frontal-pd", True)
