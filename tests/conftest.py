"""Shared fixtures: seeded RNG and cached models."""

from __future__ import annotations

import subprocess
from functools import cache

import numpy as np
import pytest

from rotto_dyn.model import RobotModel, load_model

SEED = 20261212


@cache
def model(name: str) -> RobotModel:
    return load_model(name)


#: the files whose tests take longest, longest first (``--durations`` of a fresh-clone run of
#: ``.ci/run`` on 2 cores, 2026-12-25: the 3-D walks about 220 s, the frontal rocking 125 s,
#: the feasible ladder 110 s, ...): started first, so that the two workers end together
#: (longest-processing-time-first) instead of one waiting on a long file started last
HEAVY_FILES: tuple[str, ...] = (
    "tests/test_spatial_walk.py",
    "tests/test_spatial_frontal.py",
    "tests/test_notebooks.py",
    "tests/test_feasible_ladder.py",
    "tests/test_sagittal.py",
    "tests/test_frontal_scenarios.py",
    "tests/test_library.py",
    "tests/test_interrupt.py",
    "tests/test_cli_walk.py",
    "tests/test_library_interrupt.py",
)
#: files whose tests share nothing (each its own xdist group): one notebook each
SPLIT_FILES: tuple[str, ...] = ("tests/test_notebooks.py",)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under ``--dist=loadgroup`` (scripts/test.sh) a test file is one xdist group, as under
    ``--dist=loadfile``, so that its module fixtures run once; a test or a file that names its
    own ``xdist_group`` goes there instead (files sharing a session fixture); each test of
    :data:`SPLIT_FILES` is a group of its own. The files of :data:`HEAVY_FILES` go first."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            file = item.nodeid.split("::", 1)[0]
            group = item.nodeid if file in SPLIT_FILES else file
            item.add_marker(pytest.mark.xdist_group(group))
    rank = {f: k for k, f in enumerate(HEAVY_FILES)}
    order = {id(item): k for k, item in enumerate(items)}
    items.sort(key=lambda i: (rank.get(i.nodeid.split("::", 1)[0], len(HEAVY_FILES)), order[id(i)]))


def under_both_jacobians(mode, q0, t_end: float, tol: float) -> tuple:  # type: ignore[no-untyped-def]
    """``mode`` simulated from ``(q0, 0)`` for ``t_end`` [s] by BDF at ``tol``, with scipy's
    differences for the Jacobian and with the model's (:func:`rotto_dyn.hybrid.flow_jacobian`):
    the two logs, both checked completed."""
    from rotto_dyn.hybrid import SimulationSettings, simulate

    logs = tuple(
        simulate(
            {mode.name: mode},
            mode.name,
            np.asarray(q0, float),
            np.zeros(mode.body.nv),
            t_end,
            settings=SimulationSettings(rtol=tol, atol=tol, method="BDF", jacobian=jacobian),
        )
        for jacobian in ("differences", "model")
    )
    assert all(log.status == "completed" for log in logs), [log.message for log in logs]
    return logs


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


def rotto_env() -> dict[str, str]:
    """The environment of a ``python -m walking.cli`` subprocess: this tree first on its
    module path (the interpreter's own install of rotto may be another checkout's)."""
    import os
    from pathlib import Path

    root = str(Path(__file__).resolve().parent.parent)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    return env


def as_at_a_terminal() -> None:
    """A ``preexec_fn`` for a command a test will interrupt: the child takes SIGINT and SIGTERM
    as one a terminal starts does (default dispositions, not blocked), whatever the test's
    own process inherited (a shell's background job, say, starts with SIGINT ignored, and
    a Python child would keep it ignored)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def run_bench(script: str, out: object, *extra: str) -> tuple[str, object]:
    """Run ``bench/<script> --quick --json <out> [extra]``; return its stdout and the JSON it
    wrote."""
    import json
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run(
        [sys.executable, str(root / "bench" / script), "--quick", "--json", str(out), *extra],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=root,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout, json.loads(Path(str(out)).read_text())


def rotto_here(*args: str) -> subprocess.CompletedProcess[str]:
    """``python -m walking.cli ARGS`` run in this process (:func:`walking.cli.main`, its
    output captured, argparse's exit caught): the same command, without an interpreter's
    start-up (about 2 s each)."""
    import contextlib
    import io

    from walking.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:  # --help, or options argparse refuses
            code = 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 1
    return subprocess.CompletedProcess(["rotto", *args], code, out.getvalue(), err.getvalue())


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


#: the xdist group of the files that share :func:`rotto_rocking`
ROTTO_ROCKING = "rotto-rocking"
#: its energy set point [J] and length [s]
ROCKING_HS, ROCKING_S = 1.5, 6.0


@pytest.fixture(scope="session")
def rotto_rocking() -> object:
    """ROTTO rocking from standing under the reaching law at :data:`ROCKING_HS` for
    :data:`ROCKING_S` on wood (:func:`walking.walkers.spatial.frontal.swing`), run once per session:
    tests/test_spatial_frontal.py checks it, tests/test_spatial_mujoco.py sets MuJoCo's
    rocking beside it (both files in the xdist group :data:`ROTTO_ROCKING`, so one worker
    runs it)."""
    from walking.walkers.spatial import Rotto3D
    from walking.walkers.spatial.frontal import swing

    return swing(Rotto3D("wood"), ROCKING_HS, ROCKING_S, law="reaching")


#: the xdist group of the files that share :func:`blocked` and :func:`pd`
FRONTAL_RUNS = "frontal-runs"


@pytest.fixture(scope="session")
def blocked() -> object:
    """``frontal-blocked`` (short), run once per session (tests/test_frontal_scenarios.py and
    tests/test_frontal_reference.py, both in the xdist group :data:`FRONTAL_RUNS`)."""
    import walking.oscillators.frontal.scenarios  # noqa: F401  (registers the scenarios)
    from walking import run_scenario

    return run_scenario("frontal-blocked", True)


@pytest.fixture(scope="session")
def pd() -> object:
    """``frontal-pd`` (short), run once per session (as :func:`blocked`)."""
    import walking.oscillators.frontal.scenarios  # noqa: F401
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
