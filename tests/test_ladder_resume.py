"""A rerun of the ladder trusts a stage's gait file only when it still replays: the same
robot parameters, joints, step time and start, and v(0) meeting the boundary conditions
when integrated again."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest

from ballistic import Gait, StepProblem, solve_step
from ballistic.ladder import resume_from_gaits
from rotto_dyn import leg_swapped, load_model


@pytest.fixture(scope="module")
def solved(tmp_path_factory: pytest.TempPathFactory) -> tuple[StepProblem, Path]:
    st = load_model("five_link").stance("left")
    q0 = np.radians([-12.0, 0.0, 12.0, 12.0, 0.0])
    problem = StepProblem(st, q0, leg_swapped(st, q0), 0.5)
    res = solve_step(problem)
    assert res.converged
    path = tmp_path_factory.mktemp("ladder") / "01_step.h5"
    Gait.from_solution(problem, res, name="step").save(path)
    return problem, path


def test_a_gait_that_replays_is_resumed(solved: tuple[StepProblem, Path]) -> None:
    problem, path = solved
    res = resume_from_gaits({"step": path})("step", problem)
    assert res is not None and res.converged and res.solver == "resumed"
    assert res.residual_norm <= 1e-9


def test_another_problem_or_no_file_is_solved_again(
    solved: tuple[StepProblem, Path], tmp_path: Path
) -> None:
    problem, path = solved
    resume = resume_from_gaits({"step": path, "gone": tmp_path / "none.h5"})
    assert resume("step", replace(problem, T=0.45)) is None
    assert resume("step", replace(problem, q0=problem.q0 + 1e-6)) is None
    assert resume("gone", problem) is None
    assert resume("unlisted", problem) is None


def test_a_tampered_gait_is_solved_again(solved: tuple[StepProblem, Path], tmp_path: Path) -> None:
    problem, path = solved
    bad = tmp_path / "bad.h5"
    bad.write_bytes(path.read_bytes())
    with h5py.File(bad, "r+") as f:
        v = f["step"]["v"]
        row = v[0].copy()
        row[0] += 1e-3  # v(0) off by 1 mrad/s: the replay misses qT
        v[0] = row
    assert resume_from_gaits({"step": bad})("step", problem) is None
    (tmp_path / "junk.h5").write_text("not HDF5")
    assert resume_from_gaits({"step": tmp_path / "junk.h5"})("step", problem) is None
