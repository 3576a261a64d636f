"""Memory of long runs (project issue 26, "Long runs"): a walk ten times longer and a library
ten times larger, each run as the ``rotto`` command a user types, in a process of its own.

1. ``walk``: ``rotto walk five-mass --no-orbit --save-log LOG --plot FIG`` (section 5.3;
   the stride map's fixed point at the end is a fixed cost, not the walk's) for 1 and for 10
   minutes of simulated time (quick: :data:`QUICK_WALKS`): the walk measured as it goes, its
   log written as it goes, its figure from the thinned overview and the last seconds.
2. ``library``: ``rotto library build five_link`` into fresh files over a grid of 100 and of
   1,000 points (quick: :data:`QUICK_GRIDS`), 2 local workers. Its points are cheap: chains
   along T in steps of 2 ms, each point warm-started from its neighbour. Then ``rotto
   library info`` on each library (it reads every gait back against its checksum).

Each command's peak resident set size is the kernel's: ``ru_maxrss`` from ``os.wait4``, the
largest of the process and of the children it waited for (a build's workers). A build's own
process (the Dask client, the scheduler, the nannies, the merges) and its workers are also
sampled from ``/proc`` every :data:`SAMPLE_S` (psutil), so that each has its peak. The
ratio of the long run's peak to the short one's is the growth over ten times the work;
flat memory is a ratio within :data:`GOAL_RATIO`.

Usage::

    python bench/memory.py                # full run (about half an hour on 2 cores)
    python bench/memory.py --quick        # short runs: a smoke test
    python bench/memory.py --only walk --json results.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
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
QUICK_WALKS = (1.0, 4.0)
#: library grids: small, large (100 and 1,000 points)
FULL_GRIDS = (
    "step_length=0.15:0.25:5, T=0.35:0.55:20",
    "step_length=0.15:0.25:10, T=0.35:0.55:100",
)
QUICK_GRIDS = ("step_length=0.15:0.25:2, T=0.35:0.55:2", "step_length=0.15:0.25:2, T=0.35:0.55:5")
WALK = ("walk", "five-mass", "--no-orbit", "--quiet")


@dataclass
class Run:
    """One command's run: its exit code, wall time, peak RSS and sampled RSS."""

    command: list[str]
    returncode: int = 0
    wall_s: float = 0.0
    peak_rss_mb: float = 0.0
    """the kernel's ``ru_maxrss``: the largest of the process and its waited-for children"""
    own_peak_mb: float = 0.0
    """the sampled peak of the process itself"""
    children_peak_mb: float = 0.0
    """the sampled peak of its children's RSS, summed (a build's workers)"""
    samples: list[tuple[float, float, float]] = field(default_factory=list)
    """``(t [s], own RSS [MB], children's RSS [MB])``"""
    stdout: str = ""
    stderr_tail: str = ""


def _rss_mb(p: psutil.Process) -> float:
    try:
        return float(p.memory_info().rss) / 2**20
    except psutil.Error:  # ended between listing and reading
        return 0.0


def measure(command: Sequence[str]) -> Run:
    """Run ``command``, sampling its RSS and its children's every :data:`SAMPLE_S`; its peak
    RSS from ``os.wait4``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(_ROOT), env.get("PYTHONPATH")]))
    run = Run(list(command))
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=_ROOT
    )
    out, err = bytearray(), bytearray()

    def read(stream: Any, into: bytearray, keep: int | None) -> None:
        while chunk := stream.read1(65536):
            into.extend(chunk)
            if keep is not None:
                del into[: max(0, len(into) - keep)]

    readers = [
        threading.Thread(target=read, args=(proc.stdout, out, None), daemon=True),
        threading.Thread(target=read, args=(proc.stderr, err, 20000), daemon=True),
    ]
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
        own, kids = _rss_mb(me), sum(_rss_mb(c) for c in children)
        run.samples.append((time.perf_counter() - t0, own, kids))
        time.sleep(SAMPLE_S)
    proc.returncode = run.returncode = os.waitstatus_to_exitcode(status)
    for r in readers:
        r.join(timeout=10)
    run.wall_s = time.perf_counter() - t0
    run.peak_rss_mb = usage.ru_maxrss / 1024  # kB on Linux
    run.own_peak_mb = max((s[1] for s in run.samples), default=0.0)
    run.children_peak_mb = max((s[2] for s in run.samples), default=0.0)
    run.stdout = out.decode(errors="replace")
    run.stderr_tail = err.decode(errors="replace")[-2000:]
    if run.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed (exit {run.returncode}): {run.stderr_tail}")
    return run


def _rotto(*args: str) -> list[str]:
    return [sys.executable, "-m", "walking.cli", *args]


def _as_dict(r: Run) -> dict[str, Any]:
    return {
        "wall_s": r.wall_s,
        "peak_rss_mb": r.peak_rss_mb,
        "own_peak_mb": r.own_peak_mb,
        "children_peak_mb": r.children_peak_mb,
        "rss_samples": r.samples,
    }


def walk(quick: bool, folder: Path) -> dict[str, Any]:
    runs = []
    for d in QUICK_WALKS if quick else FULL_WALKS:
        log, fig = folder / f"walk_{d:g}.h5", folder / f"walk_{d:g}.png"
        r = measure(
            _rotto(*WALK, "--duration", f"{d:g}", "--save-log", str(log), "--plot", str(fig))
        )
        status = " ".join((r.stdout.splitlines() or [""])[0].split())
        size_mb = log.stat().st_size / 2**20
        print(
            f"  {d:g} s walked: {r.wall_s:.0f} s wall, peak RSS {r.peak_rss_mb:.1f} MB ({status});"
            f" log {size_mb:.1f} MB",
            flush=True,
        )
        runs.append({"duration_s": d, "status": status, "log_mb": size_mb, **_as_dict(r)})
    return {
        "command": " ".join(["rotto", *WALK, "--duration S --save-log LOG --plot FIG"]),
        "runs": runs,
        "ratio": runs[-1]["peak_rss_mb"] / runs[0]["peak_rss_mb"],
    }


def library(quick: bool, folder: Path) -> dict[str, Any]:
    builds = []
    for grid in QUICK_GRIDS if quick else FULL_GRIDS:
        path = folder / f"memory_{len(builds)}.h5"
        b = measure(_rotto("library", "build", "five_link", "--grid", grid, "-o", str(path)))
        summary = b.stdout.strip().splitlines()[-1]
        points = int(summary.split()[0])
        info = measure(_rotto("library", "info", str(path)))
        size_mb = path.stat().st_size / 2**20
        print(
            f"  {points} points in {b.wall_s:.0f} s: peak RSS {b.peak_rss_mb:.1f} MB (the build's "
            f"process {b.own_peak_mb:.1f} MB, its workers together {b.children_peak_mb:.1f} MB); "
            f"file {size_mb:.1f} MB; `rotto library info` {info.wall_s:.1f} s, peak RSS "
            f"{info.peak_rss_mb:.1f} MB",
            flush=True,
        )
        builds.append(
            {
                "grid": grid,
                "points": points,
                "summary": summary,
                "file_mb": size_mb,
                "build": _as_dict(b),
                "info": _as_dict(info),
            }
        )
    small, large = builds

    def ratio(*keys: str) -> float:
        a: Any = large
        z: Any = small
        for k in keys:
            a, z = a[k], z[k]
        return float(a) / float(z)

    return {
        "command": "rotto library build five_link --grid GRID -o LIB.h5; rotto library info LIB.h5",
        "builds": builds,
        "ratio": ratio("build", "peak_rss_mb"),
        "own_ratio": ratio("build", "own_peak_mb"),
        "workers_ratio": ratio("build", "children_peak_mb"),
        "info_ratio": ratio("info", "peak_rss_mb"),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs: a smoke test")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results here")
    parser.add_argument("--only", choices=("walk", "library"), help="one item (default both)")
    args = parser.parse_args(argv)
    env = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "nproc": os.cpu_count(),
        "platform": platform.platform(),
        "load_average": os.getloadavg(),
    }
    print(f"rotto memory benchmark: {env['nproc']} CPUs, {'quick' if args.quick else 'full'} mode")
    t0 = time.perf_counter()
    out: dict[str, Any] = {"environment": env, "mode": {"quick": args.quick}}
    goals: dict[str, str] = {}

    def judge(ratio: float) -> str:
        return f"{ratio:.3f} vs goal <= {GOAL_RATIO}: {'met' if ratio <= GOAL_RATIO else 'NOT met'}"

    if args.only in (None, "walk"):
        print("\n1. walk: peak RSS of a short and a ten times longer walk of the five-mass biped")
        with tempfile.TemporaryDirectory() as tmp:
            out["walk"] = w = walk(args.quick, Path(tmp))
        short, long = w["runs"]
        goals["walk"] = (
            f"walk five-mass: peak RSS {long['peak_rss_mb']:.1f} MB at {long['duration_s']:g} s"
            f" / {short['peak_rss_mb']:.1f} MB at {short['duration_s']:g} s = " + judge(w["ratio"])
        )
    if args.only in (None, "library"):
        print("\n2. library: peak RSS of a build and of `library info`, ten times the points")
        with tempfile.TemporaryDirectory() as tmp:
            out["library"] = lib = library(args.quick, Path(tmp))
        small, large = lib["builds"]
        goals["library"] = (
            f"library build: peak RSS {large['build']['peak_rss_mb']:.1f} MB at "
            f"{large['points']} points / {small['build']['peak_rss_mb']:.1f} MB at "
            f"{small['points']} = "
            + judge(lib["ratio"])
            + f" (the build's process {lib['own_ratio']:.3f}, its workers "
            f"{lib['workers_ratio']:.3f}); library info: {lib['info_ratio']:.3f}"
        )
    out["goals"] = goals
    elapsed = time.perf_counter() - t0
    print("\nGoals:")
    for text in goals.values():
        print(f"  {text}")
    print(f"benchmark wall time {elapsed:.1f} s")
    out["elapsed_s"] = elapsed
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
