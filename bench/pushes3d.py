"""ROTTO's 3-D walk pushed: which pushes it walks through, by size, direction and phase.

Each walk (:func:`walking.walkers.spatial.walk.walk` on rotto's engine, from standing, at
``--energy``;
the step from ``--library`` as ``rotto walk rotto --library`` takes it, or the walk's default
constraint) is pushed once at the torso's centre of mass, at one of ``--phases`` instants
spread over a nominal step after ``--at`` seconds, and walked on for ``--after`` seconds. The
phase recorded is the measured one: the fraction of the stance under way at the push in the
unpushed walk (the time since its support last changed over that stance's length). A walk
that does not fall before its end walked through its push. The walks run in parallel
processes (``--workers``).

    python bench/pushes3d.py --library rotto15.h5 [--sizes 3,6] [--directions 0,90] [--json PATH]
    python bench/pushes3d.py --quick      # one push, a short walk: a smoke test
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

_HERE = str(Path(__file__).resolve().parent)
sys.path[:] = [p for p in sys.path if p not in ("", _HERE)]

#: a nominal step of the walk [s] (half a rocking cycle of about 1 s at 1.5 J): the pushes
#: are spread over it
STEP_S = 0.5


def _walk(job: dict[str, Any]) -> dict[str, Any]:
    from walking.walkers.spatial import Rotto3D
    from walking.walkers.spatial.measures import push_outcomes
    from walking.walkers.spatial.walk import walk
    from walking.walkers.walker import Push

    constraint = shape = None
    if job["library"]:
        from walking.walkers.spatial.library_steps import library_step

        step = library_step(job["library"])
        constraint, shape = step.constraint, step.shape()
    pushes = (
        [Push(job["t"], job["size"], math.radians(job["direction"]))] if job["size"] > 0 else []
    )
    t0 = time.perf_counter()
    run = walk(
        Rotto3D("wood"), job["energy"], job["duration"], constraint=constraint, shape=shape,
        pushes=pushes,
    )  # fmt: skip
    out = dict(job, simulated_s=float(run.log.t[-1]), wall_s=time.perf_counter() - t0)
    out["status"] = run.log.status
    out["walked_on"] = run.log.status == "completed"
    out["forward_steps"] = len(run.forward_steps)
    out["support_changes_s"] = [s.t for s in run.steps]
    if pushes:
        row = push_outcomes(run)[0]
        out.update(outcome=row["outcome"], fell_after_s=row.get("fell_after_s"))
    return out


def phase(t: float, changes: list[float]) -> float | None:
    """The fraction of the stance under way at ``t`` [s] in the unpushed walk whose support
    changes at ``changes`` [s] (None outside them)."""
    before = [c for c in changes if c <= t]
    after = [c for c in changes if c > t]
    return (t - before[-1]) / (after[0] - before[-1]) if before and after else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--library", help="take the walk's step from this library of ROTTO's steps")
    ap.add_argument("--energy", type=float, default=1.5, help="frontal energy set point [J]")
    ap.add_argument("--sizes", default="3,6", help="push sizes [N s], comma-separated")
    ap.add_argument("--directions", default="0,90", help="[deg] from the heading, 90 to the left")
    ap.add_argument("--phases", type=int, default=3, help="push instants over a step")
    ap.add_argument("--at", type=float, default=8.0, help="the first push instant [s]")
    ap.add_argument("--after", type=float, default=4.0, help="walked after the push [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="one push, a short walk")
    ap.add_argument("--json", type=Path, metavar="PATH")
    args = ap.parse_args(argv)
    sizes = [float(s) for s in args.sizes.split(",")]
    directions = [float(d) for d in args.directions.split(",")]
    phases, at, after = args.phases, args.at, args.after
    if args.quick:
        sizes, directions, phases, at, after = [1.0], [0.0], 1, 3.0, 1.0
    duration = at + STEP_S + after
    base = {"library": args.library, "energy": args.energy, "duration": duration}
    jobs = [dict(base, t=at, size=0.0, direction=0.0)]
    for size in sizes:
        for direction in directions:
            for k in range(phases):
                jobs.append(dict(base, t=at + k * STEP_S / phases, size=size, direction=direction))
    env = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "nproc": os.cpu_count(),
    }
    print(
        f"pushes on ROTTO's 3-D walk: {len(jobs)} walks of {duration:g} s at {args.energy:g} J "
        f"({'step from ' + args.library if args.library else 'the default step'}), "
        f"{args.workers} processes",
        flush=True,
    )
    from walking.walkers.batch import run_batch

    batch = run_batch(_walk, jobs, args.workers)
    rows, wall = batch.rows, batch.wall_s
    unpushed, pushed = rows[0], rows[1:]
    for r in pushed:  # the phase of the walk the push met: the unpushed one's, up to the push
        r["phase"] = phase(r["t"], unpushed["support_changes_s"])
    print(
        f"  unpushed: {unpushed['status']}, {unpushed['forward_steps']} forward steps "
        f"({unpushed['wall_s']:.0f} s of wall time)"
    )
    print("  | push N s | direction deg | t s | phase | outcome |")
    for r in pushed:
        ph = f"{r['phase']:.2f}" if r["phase"] is not None else "-"
        fell = f" {r['fell_after_s']:.1f} s after" if r.get("fell_after_s") is not None else ""
        print(
            f"  | {r['size']:8g} | {r['direction']:13g} | {r['t']:.3g} | {ph:>5} | "
            f"{r['outcome']}{fell} |"
        )
    survived = sum(1 for r in pushed if r["walked_on"])
    print(f"walked through {survived} of {len(pushed)} pushes; wall time {wall:.0f} s")
    print(batch.describe())
    if args.json:
        args.json.write_text(json.dumps({"environment": env, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
