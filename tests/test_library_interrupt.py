"""Interrupting a library build (project issue 26, "Interruption"): one build stopped three
times over, each time once points are stored, as a user would stop it.

1. SIGTERM to the build's process (what ``kill`` and a job scheduler send);
2. the command it printed, run again; one of its Dask workers killed (its nanny starts
   another), then Ctrl-C as a terminal sends it: SIGINT to the whole process group, the
   workers included;
3. the command printed then, run to the end.

After each stop: exit 128 + the signal, no traceback and no warning in the output, one line
saying how many points are stored and the exact command that resumes, the library complete
and valid (``rotto library info`` reads every gait back against its checksum, every stored
gait loads) and nothing else in the folder (no lock, no journal, no temporary file), no
process of the build left. Each resumed run computes only the missing points and leaves the
stored ones as they were (their index rows, wall times included, unchanged); the finished
library holds the grid's every point, as an uninterrupted build does.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
from conftest import as_at_a_terminal, rotto_env, rotto_here

from ballistic.library import (
    BuildSettings,
    LibraryError,
    chains,
    family,
    gait_key,
    load_gait,
    parse_grid,
    read_library,
    stored_rows,
)

GRID = "step_length=0.1:0.3:4, T=0.35:0.5:5"
POINTS = 20
#: the one line an interrupted build ends with
STOPPED = re.compile(
    r"rotto: interrupted \((SIG\w+)\): (\d+) of (\d+) grid points stored in (.+) \(computed "
    r"(\d+) new, reused (\d+)\); resume with: (.+)"
)


def _start(command: list[str]) -> subprocess.Popen[str]:
    """A ``rotto`` command line, run as ``python -m walking.cli`` in a session of its own
    (its process group is the build and its workers, as a terminal's foreground job)."""
    assert command[0] == "rotto"
    return subprocess.Popen(
        [sys.executable, "-m", "walking.cli", *command[1:]],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=rotto_env(),
        start_new_session=True,
        preexec_fn=as_at_a_terminal,
    )


def _wait_stored(proc: subprocess.Popen[str], path: Path, n: int) -> int:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            stored = len(stored_rows(path))
        except LibraryError:  # the library is being renamed into place this instant
            stored = 0
        if stored >= n:
            return stored
        time.sleep(0.1)
    raise AssertionError(f"the build ended or stalled before {n} points were stored")


def _workers(proc: subprocess.Popen[str]) -> list[psutil.Process]:
    """The LocalCluster's worker processes (spawned children; the nannies stay in the build's
    own process)."""
    found = []
    for c in psutil.Process(proc.pid).children(recursive=True):
        try:
            if "spawn_main" in " ".join(c.cmdline()) and c.status() != psutil.STATUS_ZOMBIE:
                found.append(c)
        except psutil.Error:  # just ended
            continue
    return found


def _ignores_sigint(p: psutil.Process) -> bool:
    try:
        status = Path(f"/proc/{p.pid}/status").read_text()
    except OSError:
        return False
    ignored = int(next(x for x in status.splitlines() if x.startswith("SigIgn")).split()[1], 16)
    return bool(ignored & (1 << (signal.SIGINT - 1)))


def _assert_all_gone(proc: subprocess.Popen[str]) -> None:
    """The build's process group ends with it: its workers go within seconds."""
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    raise AssertionError("processes of the interrupted build are still running")


def _same(a: dict, b: dict) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def _stopped(proc: subprocess.Popen[str], path: Path, signame: str) -> tuple[dict, list[str]]:
    """Wait for an interrupted build and check what it left; its rows and resume command."""
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.Signals[signame], (proc.returncode, err)
    assert "Traceback" not in err and "Warning" not in err, err
    last = err.strip().splitlines()[-1]
    m = STOPPED.fullmatch(last)
    assert m, last
    assert m[1] == signame and int(m[3]) == POINTS and m[4] == str(path)
    stored = int(m[2])
    info = rotto_here("library", "info", str(path), "--json")
    assert info.returncode == 0, info.stderr
    rows = {r["key"]: r for r in read_library(path).rows}
    assert len(rows) == stored and 0 < stored < POINTS
    for key, row in rows.items():
        assert row["status"] == "converged"
        assert load_gait(path, key).residual_norm <= 1e-9
    assert sorted(os.listdir(path.parent)) == [path.name]  # no lock, journal or temporary
    _assert_all_gone(proc)
    return rows, shlex.split(m[7])


def test_a_build_stopped_by_sigterm_and_by_ctrl_c_resumes_without_recomputing(
    tmp_path: Path,
) -> None:
    """Mutations caught: the interrupt not merging the journal into the library (the folder
    keeps ``.lib.h5.journal``, info counts fewer points than the message), SIGTERM not
    turned into the clean path (exit -15, no message), workers not ignoring SIGINT at birth
    or after a restart (their tracebacks in stderr), the lock file left behind, a resumed run
    recomputing stored points (changed rows, ``computed`` too large), a resume command that
    is not the same build (other keys: ``already_stored`` 0)."""
    path = tmp_path / "lib.h5"
    command = ["rotto", "library", "build", "five_link", "--grid", GRID, "-o", str(path)]
    command += ["--workers", "1"]
    proc = _start(command)
    _wait_stored(proc, path, 3)
    proc.send_signal(signal.SIGTERM)
    first, resume = _stopped(proc, path, "SIGTERM")
    assert resume == command

    proc = _start(resume)
    _wait_stored(proc, path, len(first) + 2)
    (worker,) = _workers(proc)
    assert _ignores_sigint(worker)  # born ignoring it
    worker.kill()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # the nanny's new worker, once it ignores SIGINT
        new = [w for w in _workers(proc) if w.pid != worker.pid]
        if new and _ignores_sigint(new[0]):
            break
        time.sleep(0.1)
    else:
        raise AssertionError("no restarted worker that ignores SIGINT")
    _wait_stored(proc, path, len(first) + 3)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C at a terminal
    second, resume = _stopped(proc, path, "SIGINT")
    assert resume == command
    assert all(_same(second[k], row) for k, row in first.items())  # rows untouched

    r = subprocess.run(
        [sys.executable, "-m", "walking.cli", *resume[1:], "--json", "--quiet"],
        capture_output=True,
        text=True,
        env=rotto_env(),
        timeout=300,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["already_stored"] == len(second)
    assert summary["computed"] == POINTS - len(second)
    assert summary["statuses"] == {"converged": POINTS}
    final = {x["key"]: x for x in read_library(path).rows}
    assert all(_same(final[k], row) for k, row in second.items())
    fam = family("five_link")
    grid = [p for c in chains(parse_grid(GRID, fam.parameters))[1] for p in c]
    assert set(final) == {gait_key(fam, p, BuildSettings()) for p in grid}
    assert sorted(os.listdir(tmp_path)) == [path.name]


def test_a_build_stopped_while_its_cluster_starts_stops_cleanly(tmp_path: Path) -> None:
    """SIGTERM as soon as the build's worker process exists: while its cluster starts (the
    worker still importing, not yet connected). Mutations caught: the signal taken in the
    middle of ``LocalCluster``'s start (Dask's ``AssertionError: Status.init`` traceback at
    exit, workers left running), or lost (the build runs to its end: exit 0), an interrupt
    before the build's first point not reported as one (no count of stored points)."""
    path = tmp_path / "lib.h5"
    command = ["rotto", "library", "build", "five_link", "--grid", GRID, "-o", str(path)]
    proc = _start([*command, "--workers", "1"])
    deadline = time.monotonic() + 60
    while not _workers(proc) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert _workers(proc), "the build never started a worker"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, (proc.returncode, err)
    assert "Traceback" not in err and "Warning" not in err, err
    m = STOPPED.fullmatch(err.strip().splitlines()[-1])
    assert m and m[1] == "SIGTERM" and int(m[3]) == POINTS, err
    stored = int(m[2])
    assert stored == (len(read_library(path).rows) if path.exists() else 0) < POINTS
    assert sorted(os.listdir(tmp_path)) == ([path.name] if stored else [])
    _assert_all_gone(proc)
