"""Budgets that hold: ``--timeout`` bounds every solver, the feasibility route and the ladder;
a hybrid run that stops making progress ends ``stalled`` instead of hanging.

Each solve here is given a budget far shorter than it needs (it runs on for many times its
budget when nothing stops it: the unbounded times are in the comment of each case), so it
cannot finish: the command must end within :data:`SLACK` of its budget plus one iteration of
its solvers, as long as they time it themselves (the output's "longest solver iteration"),
with exit 1 and the time taken printed. A stage that ignored the budget (not handed it, or
checking it only after its loop) runs on for seconds past it.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ballistic.budget import Budget
from ballistic.errors import SolveTimeoutError
from ballistic.feasibility import feasibility
from ballistic.gait import Gait, replay_deviation
from rotto_dyn.hybrid import Guard, Mode, Reset, SimLog, SimulationSettings, simulate
from walking.cli import main
from walking.cli.options import EXIT_FAILED

#: a command may overrun its budget by this fraction, plus one solver iteration
SLACK = 1.10
#: ROTTO's 14-DOF stage between the ladder's bent-knee boundaries (7 deg, shanks at 26 deg)
ROTTO_14 = ["ballistic", "solve", "--model", "rotto", "--dofs", "14", "--bent-knee", "7", "26"]
#: what ``ballistic solve`` prints of its time once the budget stopped it
SOLVE_TIME = re.compile(
    r"in (?P<wall>[\d.]+) s \(budget (?P<budget>[\d.]+) s, "
    r"longest solver iteration (?P<iteration>[\d.e+-]+) s\)"
)
LADDER_TIME = re.compile(
    r"stopped by its time budget of (?P<budget>[\d.]+) s \(longest solver iteration "
    r"(?P<iteration>[\d.e+-]+) s\) at stage (?P<stage>\S+), (?P<done>\d+) of (?P<of>\d+) "
    r"stages done, in (?P<wall>[\d.]+) s"
)


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, float, str]:
    """Exit code, wall time [s] and standard output of ``rotto ARGV``."""
    t0 = time.perf_counter()
    code = main(argv)
    return code, time.perf_counter() - t0, capsys.readouterr().out


def _assert_held(
    code: int, wall: float, out: str, timeout: float, pattern: re.Pattern[str]
) -> re.Match[str]:
    """Exit 1, the time printed, and the wall time within the budget, its slack and one
    iteration of the solver's own measure."""
    assert code == EXIT_FAILED, out
    found = pattern.search(out)
    assert found is not None, out
    assert float(found["budget"]) == timeout
    iteration = float(found["iteration"])
    assert float(found["wall"]) <= wall + 0.01
    assert wall <= SLACK * timeout + iteration, (wall, iteration, out)
    return found


# (extra options, timeout [s]); unbounded, each runs for (measured) more than
@pytest.mark.parametrize(
    ("options", "timeout"),
    [
        # 40 s (LM from the linearised guess, iterations of 0.3 s)
        pytest.param(["--solver", "lm", "--T", "0.35"], 1.0, id="lm"),
        # 120 s (four segments)
        pytest.param(["--solver", "ms"], 1.0, id="ms"),
        # 30 s (IPOPT, then the polish it never reaches)
        pytest.param(["--solver", "ipopt", "--T", "0.8"], 1.0, id="ipopt"),
        # 6.7 s (eight segments)
        pytest.param(["--solver", "continuation", "--segments", "8"], 1.0, id="continuation"),
        # 30 s of IPOPT, then the fallbacks (multiple shooting, continuation)
        pytest.param(["--solver", "auto", "--T", "0.8"], 1.0, id="auto"),
        # 20 s and more (IPOPT iterations of 1.7 s: the ground wrench's Jacobian; its
        # iteration 0, with IPOPT's set-up, 3 s)
        pytest.param(["--feasible", "--contact"], 5.0, id="feasible-contact"),
    ],
)
def test_a_solve_stops_at_its_budget(
    options: list[str], timeout: float, capsys: pytest.CaptureFixture[str]
) -> None:
    code, wall, out = _run([*ROTTO_14, *options, "--timeout", str(timeout)], capsys)
    _assert_held(code, wall, out, timeout, SOLVE_TIME)
    assert "NOT converged within the time budget" in out
    assert f"time budget of {timeout:g} s spent" in out
    if "auto" in options:  # the fallbacks were not started on a spent budget
        assert "ms and continuation not tried" in out


def test_the_json_summary_reports_the_budget(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_file = tmp_path / "step.h5"
    code, wall, out = _run(
        [*ROTTO_14, "--solver", "ms", "--timeout", "0.5", "--json", "-o", str(out_file)], capsys
    )
    assert code == EXIT_FAILED
    summary = json.loads(out)
    assert summary["budget_s"] == 0.5 and summary["budget_spent"] is True
    assert not summary["converged"] and not out_file.exists()
    assert summary["command_wall_s"] <= wall
    # the budget's own clock (it starts with the solve, after the command's start-up, which
    # a loaded machine stretched: the outer wall was 0.555 s once, for 0.55 s allowed)
    assert summary["command_wall_s"] <= SLACK * 0.5 + summary["longest_iteration_s"]


@pytest.fixture(scope="module")
def stopped_ladder(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, float, str, Path]:
    """ROTTO's ladder (unbounded: 10 s for its eight stages, the first in 0.7 s) with a
    budget of 2.5 s for all of it."""
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("ladder")
    buffer = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(buffer):
        code = main(["ballistic", "ladder", "--output", str(folder), "--timeout", "2.5"])
    return code, time.perf_counter() - t0, buffer.getvalue(), folder


def test_the_ladder_stops_at_its_budget_with_the_stages_done_stored(
    stopped_ladder: tuple[int, float, str, Path],
) -> None:
    code, wall, out, folder = stopped_ladder
    found = _assert_held(code, wall, out, 2.5, LADDER_TIME)
    done, stages = int(found["done"]), int(found["of"])
    assert 1 <= done < stages, out
    saved = sorted(p.name for p in folder.glob("*.h5"))
    assert len(saved) == done, (saved, out)
    # the stage it stopped in says why, and has no file
    assert "time budget of 2.5 s spent" in out
    assert not any(found["stage"] in name for name in saved)


def test_a_spent_budget_stops_the_replay_and_the_feasibility_check(
    stopped_ladder: tuple[int, float, str, Path],
) -> None:
    """The first stage's gait, checked again: without a budget it gets its report, with a
    spent one the check and the independent replay stop at their first sample."""
    *_, folder = stopped_ladder
    gait = Gait.load(sorted(folder.glob("*.h5"))[0])
    assert feasibility(gait).as_dict() == gait.extras["feasibility"]
    spent = Budget(1e-9)
    with pytest.raises(SolveTimeoutError, match="checking the swing foot's clearance"):
        feasibility(gait, budget=spent)
    stance = gait.stance_model()
    with pytest.raises(SolveTimeoutError, match="replaying the gait"):
        replay_deviation(stance, gait.t, gait.q, gait.v, budget=spent)


# ------------------------------------------------------------------ the hybrid simulator
#: wall-clock budget [s] of a run that must end on its own far sooner: a detection that
#: does not work ends "timeout" here instead of hanging the suite
WATCHDOG = SimulationSettings(timeout_s=10.0)


def _pendulum(t_end: float, **mode: Any) -> SimLog:
    """The frontal mechanism with its pelvis joint blocked, one rigid body rocking on a foot
    (1 DOF), falling from 3 deg in a mode of ``mode``'s guards or external force."""
    from walking.oscillators.frontal.scenarios import frontal_modes

    body = frontal_modes(blocked=True)["right"].body
    m = Mode("m", body, **mode)
    return simulate({"m": m}, "m", np.radians([3.0]), np.zeros(1), t_end, settings=WATCHDOG)


def test_a_guard_that_fires_again_at_once_ends_stalled() -> None:
    """A reset that puts the state back just above its guard, still moving into it: the guard
    fires again within picoseconds, time stands still. Zeno would end it too, later and
    under the wrong name (its 20 events within 10 ms); the run must say stalled."""

    def back_above(t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> Reset:
        return Reset("m", np.array([1e-12]), v.copy())

    floor = Guard("floor", lambda t, q, v, z: float(q[0]), -1.0, reset=back_above)
    log = _pendulum(5.0, guards=(floor,))
    assert log.status == "stalled", log.message
    assert len(log.events) == WATCHDOG.stall_events
    assert "floor" in log.message and "fires again at once" in log.message
    assert np.ptp([e.t for e in log.events]) < WATCHDOG.stall_window
    assert log.wall_s < 0.1 * WATCHDOG.timeout_s


def test_a_collapsed_step_size_ends_stalled() -> None:
    """Dry friction of 20 N m on the rocking body: its sign flips with the rate at every
    step once the body sticks, and the integrator's steps shrink below a nanosecond without
    end (unbounded, 30 s of wall time reach t = 15 us). The run must end stalled, with its
    samples up to there."""

    def dry_friction(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return -20.0 * np.sign(v)

    log = _pendulum(1.0, external=dry_friction)
    assert log.status == "stalled", log.message
    assert "step size collapsed" in log.message
    stopped = float(log.message.split(" at t = ")[1].split(" s")[0])
    assert 0.0 < log.t[-1] <= stopped < 1e-3  # samples up to where it stuck, not to t_end
    # the stall rule ended it, long before the wall-clock budget (a loaded 2-core machine
    # has taken 1.06 s here, idle 0.3 s)
    assert log.wall_s < 0.5 * WATCHDOG.timeout_s
