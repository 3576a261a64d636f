"""Two processes building one library (project issue 26, "Long runs"): started together on the
same output, beside a lock file that a dead build left; and what holds the lock says who.

References: the grid's own points (an uninterrupted build holds every one), the process ids
of the two builds.
"""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
from pathlib import Path

from conftest import rotto_env

from ballistic.library import (
    BuildSettings,
    chains,
    family,
    gait_key,
    load_gait,
    parse_grid,
    read_library,
)

GRID = "step_length=0.1:0.3:3, T=0.35:0.5:3"


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_two_builds_into_one_file_one_builds_the_other_is_refused(tmp_path: Path) -> None:
    """Mutations caught: no lock (both build into the file: two exits 0), a refused build that
    waits or retries instead of refusing, a stale lock of a dead process that blocks (both
    refused) or stays behind (a stray ``.lock``), a refusal that does not name the builder's
    process, the scheduler's HTTP server back on its default port 8787 (held here during the
    builds: Dask's "Port 8787 is already in use" warning in the output)."""
    path = tmp_path / "lib.h5"
    stale = {"pid": _dead_pid(), "host": socket.gethostname(), "since": "2026-01-01 00:00:00"}
    (tmp_path / "lib.h5.lock").write_text(json.dumps(stale))
    command = [sys.executable, "-m", "walking.cli", "library", "build", "five_link"]
    command += ["--grid", GRID, "-o", str(path), "--quiet", "--json"]
    held = socket.socket()
    try:
        held.bind(("127.0.0.1", 8787))
        held.listen()
    except OSError:  # taken already: in use either way
        pass
    try:
        procs = [
            subprocess.Popen(
                command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=rotto_env()
            )
            for _ in range(2)
        ]
        results = [(p, *p.communicate(timeout=300)) for p in procs]
    finally:
        held.close()
    codes = sorted(p.returncode for p, _, _ in results)
    assert codes == [0, 3], [(p.returncode, err) for p, _, err in results]
    (winner, out, err), (loser, _, refusal) = sorted(results, key=lambda r: r[0].returncode)
    assert "Warning" not in err and "Traceback" not in err, err
    assert json.loads(out)["statuses"] == {"converged": 9}
    lines = refusal.strip().splitlines()
    assert len(lines) == 1, refusal
    m = re.fullmatch(
        r"rotto: error: (.+) is being built by process (\d+) on (.+) since (.+) \(it holds "
        r".+\.lock\); wait for it to finish or build into another file",
        lines[0],
    )
    assert m and m[1] == str(path) and int(m[2]) == winner.pid != stale["pid"], lines[0]
    assert m[3] == socket.gethostname()
    fam = family("five_link")
    grid = [p for c in chains(parse_grid(GRID, fam.parameters))[1] for p in c]
    rows = {r["key"]: r for r in read_library(path).rows}
    assert set(rows) == {gait_key(fam, p, BuildSettings()) for p in grid}
    for key in rows:
        assert load_gait(path, key).residual_norm <= 1e-9
    assert sorted(os.listdir(tmp_path)) == ["lib.h5"]  # the stale lock gone, no journal
