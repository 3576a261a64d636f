"""Ctrl-C (SIGINT) and SIGTERM in the long commands: each output file is complete and valid
or absent, the command says what it kept and how to resume, and the resumed run recomputes
nothing that was stored and ends as the uninterrupted run ends.

Each command runs as a real process (``rotto``), signalled once it has shown progress
(a stage file written, a walked second reported), so the test does not depend on the
machine's speed.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import as_at_a_terminal

ROTTO = str(Path(sys.executable).with_name("rotto"))
#: how long a command may take to show the progress it is signalled after [s]
PROGRESS_BOUND_S = 120.0
#: how long a signalled command may take to stop [s]
STOP_BOUND_S = 30.0


class Running:
    """A ``rotto`` process whose stderr is read as it comes (tqdm's bars end in ``\\r``)."""

    def __init__(self, argv: list[str]) -> None:
        self.proc = subprocess.Popen(
            [ROTTO, *argv],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            preexec_fn=as_at_a_terminal,
        )
        self.err = ""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        while chunk := self.proc.stderr.read(1):
            self.err += chunk

    def wait_for(self, ready, what: str) -> None:  # type: ignore[no-untyped-def]
        t0 = time.monotonic()
        while not ready():
            if self.proc.poll() is not None:
                pytest.fail(f"the command ended ({self.proc.returncode}) before {what}: {self.err}")
            if time.monotonic() - t0 > PROGRESS_BOUND_S:
                self.proc.kill()
                pytest.fail(f"no {what} within {PROGRESS_BOUND_S} s: {self.err}")
            time.sleep(0.02)

    def stop(self, sig: signal.Signals) -> tuple[int, str]:
        self.proc.send_signal(sig)
        self.proc.wait(timeout=STOP_BOUND_S)
        self._reader.join(timeout=5)
        return self.proc.returncode, self.err


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def _mark_stored_part(log: Path) -> float:
    """Write a marker into the stored part of an interrupted walk's log (the energy at its
    second sample; not its last state, which the walk goes on from) and return it: a resumed
    walk that keeps the marker did not walk that part again."""
    with h5py.File(log, "r+") as f:
        marker = float(f["energy"][1]) + 1234.5
        f["energy"][1] = marker
    return marker


# ---------------------------------------------------------------------------- the ladder
def test_a_terminated_ladder_keeps_its_stages_and_resumes_them(tmp_path: Path) -> None:
    from ballistic.gait import Gait

    out = tmp_path / "ladder"
    argv = ["ballistic", "ladder", "--robot", "bolt", "-o", str(out)]
    run = Running(argv)
    run.wait_for(lambda: out.is_dir() and any(out.glob("*.h5")), "a stage gait")
    code, err = run.stop(signal.SIGTERM)
    assert code == 128 + signal.SIGTERM, err
    assert "ladder stopped" in err and "resumes from them" in err, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "rotto: terminated"
    kept = sorted(out.glob("*.h5"))
    assert kept and not _temporaries(out)
    for path in kept:  # each a complete gait file
        gait = Gait.load(path)
        assert gait.T > 0 and gait.q.shape[0] == gait.t.size > 1
    stored = {p.name for p in kept}
    assert f"{len(kept)} of " in err
    again = subprocess.run([ROTTO, *argv, "--json"], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    stages = json.loads(again.stdout)["stages"]
    resumed = [s["name"] for s in stages if s["resumed"]]
    # every stage stored was replayed, not solved again, and the ladder went on to the end
    assert len(resumed) == len(stored)
    assert all(any(name.endswith(f"_{r}.h5") for name in stored) for r in resumed)
    assert len(stages) > len(resumed) and json.loads(again.stdout)["converged"]


# ---------------------------------------------------------------------------- the walks
#: the walk interrupted [s]: long enough to be signalled in its middle, short for the suite
WALK_S = 8
WALK = ["walk", "five-mass", "--duration", str(WALK_S), "--no-orbit"]


def _walked(run: Running, seconds: float):  # type: ignore[no-untyped-def]
    """True once the progress bar reports ``seconds`` walked."""
    marks = [f"{k:.1f}/{WALK_S:.1f} s walked" for k in range(int(seconds), WALK_S + 1)]
    return lambda: any(m in run.err for m in marks)


@pytest.fixture(scope="module")
def whole_walk(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("whole") / "walk.h5"
    done = subprocess.run([ROTTO, *WALK, "--save-log", str(path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return path


def test_an_interrupted_walk_resumes_to_the_same_walk(tmp_path: Path, whole_walk: Path) -> None:
    """The walk so far is saved, a complete log marked interrupted; the same command goes
    on from there and the log it ends with is the uninterrupted walk's, sample for sample.
    (Ctrl-C here, SIGTERM in the 3-D walk's test: both paths through the walkers.)"""
    sig = signal.SIGINT
    log = tmp_path / "walk.h5"
    argv = [*WALK, "--save-log", str(log)]
    run = Running(argv)
    run.wait_for(_walked(run, 2.0), "two walked seconds")
    code, err = run.stop(sig)
    assert code == 128 + sig, err
    assert "Traceback" not in err
    assert "walk stopped at t = " in err and "resumes it there" in err, err
    assert not _temporaries(tmp_path)
    with h5py.File(log, "r") as f:  # a complete log of the part walked
        stopped = json.loads(f.attrs["metrics"])["interrupted"]
        t_stop = float(f["t"][-1])
        assert f.attrs["status"] == "completed"
    assert stopped["t_s"] == t_stop and 2.0 <= t_stop < WALK_S
    assert t_stop == int(t_stop)  # the end of a one-second piece
    marker = _mark_stored_part(log)
    again = subprocess.run([ROTTO, *argv], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert f"resuming the walk in {log} at t = {t_stop:g} s" in again.stderr
    with h5py.File(log, "r") as a, h5py.File(whole_walk, "r") as b:
        assert a["energy"][1] == marker  # the stored part kept, not walked again
        a_energy = a["energy"][()]
        a_energy[1] = b["energy"][1]
        np.testing.assert_array_equal(a_energy, b["energy"][()], err_msg="energy")
        for key in ("t", "q", "v", "tau", "mode"):
            np.testing.assert_array_equal(a[key][()], b[key][()], err_msg=key)
        assert json.loads(a.attrs["events"]) == json.loads(b.attrs["events"])
        assert "interrupted" not in json.loads(a.attrs["metrics"])


def test_a_walk_of_another_request_does_not_resume_an_interrupted_one(tmp_path: Path) -> None:
    log = tmp_path / "walk.h5"
    run = Running([*WALK, "--save-log", str(log)])
    run.wait_for(_walked(run, 1.0), "a walked second")
    code, _ = run.stop(signal.SIGINT)
    assert code == 130 and log.is_file()
    before = log.read_bytes()
    other = subprocess.run(
        [ROTTO, *WALK, "--energy", "2", "--save-log", str(log)], capture_output=True, text=True
    )
    assert other.returncode == 3
    assert "another request" in other.stderr and "--energy" in other.stderr
    assert log.read_bytes() == before


def test_an_interrupted_3d_walk_resumes_to_the_same_walk(tmp_path: Path) -> None:
    """ROTTO's walk on rotto's engine, in pieces of a second: terminated after its first,
    the same command walks the rest, and the log is the uninterrupted walk's."""
    log, whole = tmp_path / "walk.h5", tmp_path / "whole.h5"
    argv = ["walk", "rotto", "--duration", "2"]
    run = Running([*argv, "--save-log", str(log)])
    run.wait_for(lambda: "1.0/2.0 s walked" in run.err, "a walked second")
    code, err = run.stop(signal.SIGTERM)
    assert code == 128 + signal.SIGTERM and "walk stopped at t = 1 s" in err, err
    with h5py.File(log, "r") as f:
        assert json.loads(f.attrs["metrics"])["interrupted"]["t_s"] == float(f["t"][-1]) == 1.0
    marker = _mark_stored_part(log)
    again = subprocess.run([ROTTO, *argv, "--save-log", str(log)], capture_output=True, text=True)
    assert again.returncode == 0 and "resuming the walk" in again.stderr, again.stderr
    done = subprocess.run([ROTTO, *argv, "--save-log", str(whole)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    with h5py.File(log, "r") as a, h5py.File(whole, "r") as b:
        assert a["energy"][1] == marker  # the stored second kept, not walked again
        a_energy = a["energy"][()]
        a_energy[1] = b["energy"][1]
        np.testing.assert_array_equal(a_energy, b["energy"][()], err_msg="energy")
        for key in ("t", "q", "v", "z", "mode"):
            np.testing.assert_array_equal(a[key][()], b[key][()], err_msg=key)
        assert json.loads(a.attrs["events"]) == json.loads(b.attrs["events"])


def test_an_interrupted_mujoco_walk_writes_nothing(tmp_path: Path) -> None:
    log, plot = tmp_path / "walk.h5", tmp_path / "walk.png"
    argv = ["walk", "rotto", "--engine", "mujoco", "--duration", "20"]
    run = Running([*argv, "--save-log", str(log), "--plot", str(plot)])
    run.wait_for(lambda: "walking ROTTO" in run.err, "the walk's start")
    time.sleep(1.0)
    code, err = run.stop(signal.SIGINT)
    assert code == 130, err
    assert "Traceback" not in err and "nothing written" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []
