"""Memory of long runs (project issue 26, "Long runs"): a ten-minute walk and a 1,000-point
library, each run as the ``rotto`` command a user types, in a process of its own.

1. ``walks``: ``rotto walk five-mass`` (section 5.3, ``--no-orbit``: the stride map's fixed
   point at the end is a fixed cost, not the walk's) and ``rotto walk rotto`` (the 3-D walk on
   rotto's simulator), each for a short and a long duration of simulated time (full: 60 s and
   600 s; quick: :data:`QUICK_WALKS`). Each run's peak resident set size is the kernel's
   (``ru_maxrss`` of that process, from ``os.wait4``); its RSS is also sampled every
   :data:`SAMPLE_S` from ``/proc``. The ratio of the long run's peak to the short one's is the
   growth over ten times the simulated time.
2. ``library``: ``rotto library build five_link`` over :data:`FULL_GRID` (1,000 points; quick:
   :data:`QUICK_GRID`), 2 local workers, into a fresh file. The build's own process (the Dask
   client, the scheduler, the merges) and its workers are sampled while the points are
   stored (the count read from the progress bar): RSS when a tenth of the points and when all
   of them are stored, the peak up to each, and their ratio; then the wall time and peak RSS
   of ``rotto library info`` (which reads every gait back against its checksum) on the
   finished library.

Flat memory is a ratio within :data:`GOAL_RATIO`.

Usage::

    python bench/memory.py                # full run (about 50 minutes: the 3-D walk of 600 s)
    python bench/memory.py --quick        # short runs: a smoke test
    python bench/memory.py --json results.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import psutil

_ROOT = Path(__file__).resolve().parent.parent
#: the growth of peak RSS, long run over short, that still counts as flat
GOAL_RATIO = 1.1
#: RSS sampling period [s]
SAMPLE_S = 0.5
#: walk durations [s] of simulated time: short, long
FULL_WALKS = (60.0, 600.0)
QUICK_WALKS = {"five-mass": (1.0, 4.0), "rotto": (0.5, 1.0)}
FULL_GRID = "step_length=0.1:0.4:40, T=0.35:0.6:25"
QUICK_GRID = "step_length=0.1:0.2:2, T=0.35:0.45:5"
_PROGRESS = re.compile(rb"(\d+)/(\d+) \[")


@dataclass
class Run:
    """One command's run: its exit code, wall time, peak RSS and sampled RSS."""

    command: list[str]
    returncode: int = 0
    wall_s: float = 0.0
    peak_rss_mb: float = 0.0
    """the kernel's ``ru_maxrss`` of the process itself"""
    samples: list[dict[str, float]] = field(default_factory=list)
    """``t`` [s], ``rss_mb`` of the process, ``workers_mb`` (its child processes' RSS,
    summed), ``done`` (points stored, from the progress bar; -1 without one)"""
    stdout: str = ""
    stderr_tail: str = ""


def _rss_mb(p: psutil.Process) -> float:
    try:
        return p.memory_info().rss / 2**20
    except psutil.Error:
        return 0.0


def measure(command: Sequence[str], env: dict[str, str]) -> Run:
    """Run ``command``, sampling its RSS and its children's every :data:`SAMPLE_S` and
    reading a progress bar's count from its stderr; its peak RSS from ``os.wait4``."""
    run = Run(list(command))
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=_ROOT
    )
    done = [-1]
    err = bytearray()
    out = bytearray()

    def read_err() -> None:
        assert proc.stderr is not None
        while chunk := proc.stderr.read1(65536):
            err.extend(chunk)
            found = _PROGRESS.findall(bytes(chunk))
            if found:
                done[0] = int(found[-1][0])
            del err[: max(0, len(err) - 20000)]

    def read_out() -> None:
        assert proc.stdout is not None
        while chunk := proc.stdout.read1(65536):
            out.extend(chunk)

    readers = [threading.Thread(target=f, daemon=True) for f in (read_err, read_out)]
    for r in readers:
        r.start()
    me = psutil.Process(proc.pid)
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        try:
            children = me.children(recursive=True)
        except psutil.Error:
            children = []
        run.samples.append(
            {
                "t": time.perf_counter() - t0,
                "rss_mb": _rss_mb(me),
                "workers_mb": sum(_rss_mb(c) for c in children),
                "done": float(done[0]),
            }
        )
        time.sleep(SAMPLE_S)
    proc.returncode = run.returncode = os.waitstatus_to_exitcode(status)
    for r in readers:
        r.join(timeout=10)
    run.wall_s = time.perf_counter() - t0
    run.peak_rss_mb = usage.ru_maxrss / 1024  # kB on Linux
    run.stdout = out.decode(errors="replace")
    run.stderr_tail = err.decode(errors="replace")[-2000:]
    return run


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(_ROOT), env.get("PYTHONPATH")]))
    return env


def _rotto(*args: str) -> list[str]:
    return [sys.executable, "-m", "walking.cli", *args]


def walks(quick: bool) -> dict[str, Any]:
    env = _env()
    out: dict[str, Any] = {}
    commands = {
        "five-mass": ("walk", "five-mass", "--no-orbit", "--quiet"),
        "rotto": ("walk", "rotto", "--quiet"),
    }
    for name, args in commands.items():
        durations = QUICK_WALKS[name] if quick else FULL_WALKS
        runs = []
        for d in durations:
            r = measure(_rotto(*args, "--duration", f"{d:g}"), env)
            status = " ".join((r.stdout.splitlines() or [r.stderr_tail[-300:]])[0].split())
            print(
                f"  {name} {d:g} s: exit {r.returncode}, {r.wall_s:.0f} s wall, peak RSS "
                f"{r.peak_rss_mb:.1f} MB ({status.strip()})",
                flush=True,
            )
            runs.append(
                {
                    "duration_s": d,
                    "returncode": r.returncode,
                    "wall_s": r.wall_s,
                    "peak_rss_mb": r.peak_rss_mb,
                    "status": status.strip(),
                    "rss_samples": [(s["t"], s["rss_mb"]) for s in r.samples],
                }
            )
        out[name] = {
            "command": " ".join(["rotto", *args]),
            "runs": runs,
            "ratio": runs[-1]["peak_rss_mb"] / runs[0]["peak_rss_mb"],
        }
    return out


def _at(samples: list[dict[str, float]], points: int) -> dict[str, float]:
    """The first sample with ``points`` stored, and the peaks up to it."""
    upto = []
    for s in samples:
        upto.append(s)
        if s["done"] >= points:
            break
    last = upto[-1]
    return {
        "done": last["done"],
        "t": last["t"],
        "rss_mb": last["rss_mb"],
        "workers_mb": last["workers_mb"],
        "peak_rss_mb": max(s["rss_mb"] for s in upto),
        "peak_workers_mb": max(s["workers_mb"] for s in upto),
    }


def library(quick: bool, folder: Path) -> dict[str, Any]:
    env = _env()
    grid = QUICK_GRID if quick else FULL_GRID
    path = folder / "memory.h5"
    r = measure(_rotto("library", "build", "five_link", "--grid", grid, "-o", str(path)), env)
    if r.returncode != 0:
        raise SystemExit(f"the build failed (exit {r.returncode}): {r.stderr_tail}")
    total = int(max(s["done"] for s in r.samples))
    tenth, full = _at(r.samples, total // 10), _at(r.samples, total)
    print(
        f"  {total} points in {r.wall_s:.0f} s; the build's process: {tenth['rss_mb']:.1f} MB "
        f"at {tenth['done']:.0f} points, {full['rss_mb']:.1f} MB at {full['done']:.0f} (peaks "
        f"{tenth['peak_rss_mb']:.1f} and {full['peak_rss_mb']:.1f} MB; whole run "
        f"{r.peak_rss_mb:.1f} MB); its workers together: {tenth['workers_mb']:.1f} and "
        f"{full['workers_mb']:.1f} MB",
        flush=True,
    )
    info = measure(_rotto("library", "info", str(path)), env)
    print(
        f"  rotto library info: {info.wall_s:.1f} s, peak RSS {info.peak_rss_mb:.1f} MB; "
        f"file {path.stat().st_size / 2**20:.1f} MB",
        flush=True,
    )
    return {
        "command": f"rotto library build five_link --grid '{grid}' -o LIB.h5",
        "points": total,
        "wall_s": r.wall_s,
        "peak_rss_mb": r.peak_rss_mb,
        "at_tenth": tenth,
        "at_all": full,
        "ratio": full["peak_rss_mb"] / tenth["peak_rss_mb"],
        "workers_ratio": full["peak_workers_mb"] / tenth["peak_workers_mb"],
        "file_mb": path.stat().st_size / 2**20,
        "info_wall_s": info.wall_s,
        "info_peak_rss_mb": info.peak_rss_mb,
        "info_returncode": info.returncode,
        "rss_samples": [(s["t"], s["done"], s["rss_mb"], s["workers_mb"]) for s in r.samples],
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs: a smoke test")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results here")
    parser.add_argument(
        "--only", choices=("walks", "library"), help="measure one item (default both)"
    )
    args = parser.parse_args(argv)
    env = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "nproc": os.cpu_count(),
        "platform": platform.platform(),
        "load_average": os.getloadavg(),
    }
    mode = "quick" if args.quick else "full"
    print(f"rotto memory benchmark: {env['nproc']} CPUs, {mode} mode")
    t0 = time.perf_counter()
    out: dict[str, Any] = {"environment": env, "mode": {"quick": args.quick}}
    goals: dict[str, str] = {}

    def judge(ratio: float) -> str:
        return f"{ratio:.3f} vs goal <= {GOAL_RATIO}: {'met' if ratio <= GOAL_RATIO else 'NOT met'}"

    if args.only in (None, "walks"):
        print("\n1. walks: peak RSS of a short and a long run")
        out["walks"] = walks(args.quick)
        for name, w in out["walks"].items():
            short, long = w["runs"][0], w["runs"][-1]
            goals[f"walk {name}"] = (
                f"rotto walk {name}: peak RSS {long['peak_rss_mb']:.1f} MB at "
                f"{long['duration_s']:g} s / {short['peak_rss_mb']:.1f} MB at "
                f"{short['duration_s']:g} s = " + judge(w["ratio"])
            )
    if args.only in (None, "library"):
        print(f"\n2. library: {QUICK_GRID if args.quick else FULL_GRID}, 2 workers")
        with tempfile.TemporaryDirectory() as tmp:
            out["library"] = lib = library(args.quick, Path(tmp))
        goals["library"] = (
            f"library build: the build's peak RSS {lib['at_all']['peak_rss_mb']:.1f} MB at "
            f"{lib['at_all']['done']:.0f} points / {lib['at_tenth']['peak_rss_mb']:.1f} MB at "
            f"{lib['at_tenth']['done']:.0f} = "
            + judge(lib["ratio"])
            + f"; its workers' {lib['workers_ratio']:.3f}"
        )
    out["goals"] = goals
    elapsed = time.perf_counter() - t0
    print("\nGoals:")
    for text in goals.values():
        print(f"  {text}")
    print(f"benchmark wall time {elapsed:.1f} s")
    out["elapsed_s"] = elapsed
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=float) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
