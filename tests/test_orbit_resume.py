"""``rotto orbit continue -o``: a branch file rewritten after each orbit found, an interrupted
run (Ctrl-C, SIGTERM) that leaves every orbit found so far and says how to resume, and a
resumed run that goes on from the last stored orbit and ends with the branch an
uninterrupted run finds.

Mutations these tests catch: the checkpoint written before the step size is updated (the
resumed branch differs from the uninterrupted one), the tangent or the multipliers not
stored (the resume stops or finds other bifurcations), the stored points recomputed (the
step count of the resumed run exceeds the fresh one's), the request not compared (a rerun
with another --to resumes a branch it is not).
"""

from __future__ import annotations

import json
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from conftest import as_at_a_terminal, rotto_here

from rotto_dyn import bifurcation
from rotto_dyn.bifurcation import Branch, BranchFile, load_branches

#: a few seconds of continuation through the compass gait's period doubling (4.39 deg)
ARGS = ("orbit", "continue", "compass_gait", "--slope", "4", "--to", "4.6", "--ds", "0.001")
#: orbits stored before the run is interrupted
AT_LEAST = 2
#: the resumed branch against the uninterrupted one [rad, rad/s, s]
SAME_TOL = 1e-10


def _stored(path: Path) -> int:
    """Orbits in the branch file at ``path`` now (0 while there is none)."""
    try:
        with h5py.File(path, "r") as f:
            return sum(int(g.attrs["points"]) for k, g in f.items() if k.startswith("branch_"))
    except (OSError, KeyError):
        return 0


def _interrupt(path: Path, sig: signal.Signals) -> subprocess.CompletedProcess[str]:
    """``rotto ARGS -o path`` in its own process, sent ``sig`` once the file holds
    :data:`AT_LEAST` orbits."""
    argv = [sys.executable, "-m", "walking.cli", *ARGS, "--quiet", "-o", str(path)]
    proc = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=as_at_a_terminal,
    )
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline and _stored(path) < AT_LEAST:
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)


def _points(br: Branch) -> dict[str, np.ndarray]:
    return {
        "p": br.p,
        "x": br.x,
        "period": br.period,
        "tangent": np.array([pt.tangent for pt in br.points]),
        "residual": np.array([pt.residual for pt in br.points]),
        "multipliers": np.array([pt.multipliers for pt in br.points]),
    }


def _same(a: Branch, b: Branch, k: int | None = None, tol: float = 0.0) -> None:
    """The first ``k`` points (all) of ``a`` and ``b`` equal to ``tol`` (0: bit for bit)."""
    pa, pb = _points(a), _points(b)
    for key in pa:
        x, y = pa[key][:k], pb[key][:k]
        assert x.shape == y.shape, key
        if tol:
            np.testing.assert_allclose(x, y, rtol=0, atol=tol, err_msg=key)
        else:
            np.testing.assert_array_equal(x, y, err_msg=key)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], BranchFile]:
    """The uninterrupted run: its --json summary and its branch file."""
    path = tmp_path_factory.mktemp("fresh") / "branch.h5"
    r = rotto_here(*ARGS, "--quiet", "--json", "-o", str(path))
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), load_branches(path)


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str, BranchFile]:
    """A run stopped by Ctrl-C: its file, what it printed, the file as it was left."""
    path = tmp_path_factory.mktemp("interrupted") / "branch.h5"
    r = _interrupt(path, signal.SIGINT)
    assert r.returncode == 130, r.stderr
    return path, r.stderr, load_branches(path)


def _resume_command(err: str) -> list[str]:
    (line,) = [ln for ln in err.splitlines() if "resume with:" in ln]
    words = shlex.split(line.split("resume with:", 1)[1])
    assert words[:3] == ["rotto", "orbit", "continue"]
    return words[1:]


def _check_interrupted_and_resume(
    path: Path, err: str, saved: BranchFile, fresh: tuple[dict[str, Any], BranchFile]
) -> None:
    assert saved.status == "interrupted" and saved.resumable
    ((label, stopped),) = saved.branches
    k = len(stopped.points)
    assert label == "period 1" and stopped.status == "interrupted" and k >= AT_LEAST
    assert f"rotto: {k} points stored in {path}; resume with: " in err and "Traceback" not in err
    assert not [p.name for p in path.parent.iterdir() if p.name.endswith(".tmp")]
    assert saved.record.request["--to"] == 4.6 and saved.package_version
    # the printed command resumes it: only the orbits after the k stored ones are computed
    summary, clean = fresh
    r = rotto_here(*_resume_command(err), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    (branch,) = out["branches"]
    assert out["output"] == str(path) and branch["resumed_points"] == k
    assert branch["computed_points"] == branch["points"] - k
    assert branch["computed_points"] < summary["branches"][0]["computed_points"]
    # every step-map evaluation of the fresh run, none twice: the stored points were kept
    assert branch["steps"] == summary["branches"][0]["steps"]
    done = load_branches(path)
    assert done.status == "completed" and not done.resumable
    resumed = done.branch("period 1")
    assert resumed is not None and resumed.status == "completed"
    _same(resumed, stopped, k)  # the stored points, bit for bit
    expected = clean.branch("period 1")
    assert expected is not None
    _same(resumed, expected, tol=SAME_TOL)
    kinds = [(b.kind, b.p) for b in resumed.bifurcations]
    assert [k for k, _ in kinds] == ["period_doubling"]
    np.testing.assert_allclose(
        [p for _, p in kinds], [b.p for b in expected.bifurcations], rtol=0, atol=SAME_TOL
    )


def test_ctrl_c_leaves_the_orbits_found_and_the_rerun_resumes(
    interrupted: tuple[Path, str, BranchFile],
    fresh: tuple[dict[str, Any], BranchFile],
    tmp_path: Path,
) -> None:
    path, err, saved = interrupted
    assert err.strip().splitlines()[-1] == "rotto: interrupted"
    copy = tmp_path / "copy.h5"
    shutil.copy(path, copy)
    _check_interrupted_and_resume(path, err, saved, fresh)
    # once completed, the file is replaced only with --force (the output rule)
    again = rotto_here(*_resume_command(err))
    assert again.returncode == 3 and "holds a completed run; pass --force" in again.stderr
    # an interrupted file of another request is refused, saying what differs
    other = rotto_here(*ARGS[:-3], "4.5", "--ds", "0.002", "-o", str(copy))
    assert other.returncode == 3
    assert "--to 4.6 in the file, 4.5 asked" in other.stderr
    assert "--ds 0.001 in the file, 0.002 asked" in other.stderr
    assert load_branches(copy).status == "interrupted"
    # ... unless --force, which starts it afresh
    short = ("orbit", "continue", "compass_gait", "--slope", "4", "--to", "4.02")
    r = rotto_here(*short, "--quiet", "--json", "--force", "-o", str(copy))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["branches"][0]["resumed_points"] == 0
    assert load_branches(copy).record.request["--to"] == 4.02


def test_sigterm_leaves_the_orbits_found_and_the_rerun_resumes(
    fresh: tuple[dict[str, Any], BranchFile], tmp_path: Path
) -> None:
    path = tmp_path / "branch.h5"
    r = _interrupt(path, signal.SIGTERM)
    assert r.returncode == 128 + signal.SIGTERM, r.stderr
    assert r.stderr.strip().splitlines()[-1] == "rotto: terminated"
    _check_interrupted_and_resume(path, r.stderr, load_branches(path), fresh)


def test_a_period_two_branch_resumes_where_it_stopped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Interrupted while on the period-2 branch: the period-1 branch is kept as finished,
    the period-2 one goes on from its stored points to the branch of an uninterrupted run."""
    argv = ("orbit", "continue", "compass_gait", "--slope", "4.37", "--to", "4.41")
    argv = (*argv, "--ds", "0.004", "--period-two", "--quiet")
    clean_path = tmp_path / "clean.h5"
    assert rotto_here(*argv, "-o", str(clean_path)).returncode == 0
    clean = load_branches(clean_path)
    save = bifurcation.save_branches
    stop = {"armed": True}

    def interrupted_save(*a: Any, **kw: Any) -> Path:
        """The write, then a Ctrl-C once two period-2 orbits are stored."""
        path = save(*a, **kw)
        labels = dict(a[2])
        if stop["armed"] and "period 2" in labels and len(labels["period 2"].points) >= 2:
            stop["armed"] = False
            raise KeyboardInterrupt
        return path

    path = tmp_path / "branch.h5"
    monkeypatch.setattr(bifurcation, "save_branches", interrupted_save)
    r = rotto_here(*argv, "-o", str(path))
    monkeypatch.undo()
    assert r.returncode == 130 and "resume with:" in r.stderr
    saved = load_branches(path)
    statuses = [(label, br.status, len(br.points)) for label, br in saved.branches]
    assert statuses[0][:2] == ("period 1", "completed") and statuses[1][:2] == (
        "period 2",
        "interrupted",
    )
    r = rotto_here(*_resume_command(r.stderr), "--json")
    assert r.returncode == 0, r.stderr
    one, two = json.loads(r.stdout)["branches"]
    assert one["resumed_points"] == statuses[0][2] == one["points"]
    assert one["computed_points"] == 0
    assert two["resumed_points"] == statuses[1][2] < two["points"]
    assert two["computed_points"] == two["points"] - two["resumed_points"]
    done = load_branches(path)
    for label in ("period 1", "period 2"):
        got, want = done.branch(label), clean.branch(label)
        assert got is not None and want is not None and got.status == want.status == "completed"
        _same(got, want, tol=SAME_TOL)
