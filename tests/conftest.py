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
    """The DOF ladder 5 -> 14 -> 15 on ROTTO, run once per session (about 10 s)."""
    from ballistic.ladder import run_ladder

    return run_ladder(load_model("rotto"))


@pytest.fixture(scope="session")
def rotto_gait_file(ladder_stages: list, tmp_path_factory: pytest.TempPathFactory) -> object:
    """The ladder's last ROTTO step (15 DOF, the one the demo plays), saved as a gait file."""
    from ballistic.gait import Gait

    last = ladder_stages[-1]
    assert last.dofs == 15 and last.converged
    path = tmp_path_factory.mktemp("gait") / "rotto15.h5"
    Gait.from_solution(last.problem, last.result, name="rotto15").save(path)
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


@pytest.fixture(scope="session")
def backward_knee_gait() -> object:
    """The first ladder's planar step, deliberately: straight-legged boundaries at 8 deg,
    the locked swing ankle at 0, continuation in T from the linearised guess. Its swing
    knee folds backwards (the bird-like knee of project issue 11)."""
    from ballistic.dofsets import stage_stance
    from ballistic.gait import Gait
    from ballistic.ladder import sagittal_posture
    from ballistic.problem import StepProblem
    from ballistic.solve import solve_step
    from rotto_dyn.mirror import leg_swapped

    st = stage_stance(model("rotto"), "left", 5)
    q0 = sagittal_posture(st, np.radians(8.0), 0.0)
    p = StepProblem(st, q0, leg_swapped(st, q0), 0.5, check_posture=False)
    res = solve_step(p, "continuation")
    assert res.converged
    return Gait.from_solution(p, res)
