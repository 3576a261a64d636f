"""ROTTO's 3-D walk with rotors: how the walk and the simulation's speed change with the leg
motors' armature (their rotor inertia through the gearbox), on both engines.

Each walk is ``rotto walk rotto``'s default (1.5 J, the walk's own step) from standing on
wood, the twelve leg joints given the armature ``I_a`` [kg m^2] (``Rotto3D(armature=I_a)``;
the thesis gives none, 0 is the toolkit's default), run on rotto's engine and on MuJoCo's
through the engine interface. The walks run as a batch on parallel processes
(:func:`walking.walkers.batch.run_batch`, ``--workers``), its throughput printed; each
row's wall time is its own process's, so ratios between rows of one run compare like with
like (the machine is shared: read the ratios, not the seconds).

    python bench/armature3d.py [--armature 0,0.01,0.1] [--seconds 10] [--json PATH]
    python bench/armature3d.py --quick      # 0 and 0.1, 0.5 s walks: a smoke test
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

_HERE = str(Path(__file__).resolve().parent)
sys.path[:] = [p for p in sys.path if p not in ("", _HERE)]

#: the energy set point of the walks [J] (``rotto walk rotto``'s default)
ENERGY = 1.5


def _walk(job: dict[str, Any]) -> dict[str, Any]:
    from walking.walkers.engines import engine
    from walking.walkers.spatial import Rotto3D, RottoWalker
    from walking.walkers.spatial.measures import summary

    walker = RottoWalker.of(Rotto3D("wood", armature=job["armature"]), ENERGY)
    runner = engine(job["engine"], walker)
    t0 = time.perf_counter()
    run = walker.measure(runner.run(walker, job["seconds"]))
    wall = time.perf_counter() - t0
    m = summary(run, job["engine"], wall)
    return dict(
        job,
        simulated_s=job["seconds"],
        wall_s=wall,
        realtime=job["seconds"] / wall,
        status=m["status"],
        forward_steps=m["forward_steps"],
        step_length_m=m.get("step_length_m"),
        speed_m_s=m["speed_m_s"],
        mean_energy_J=m["mean_energy_J"],
        rhs_or_steps=int(run.log.rhs_evals),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--armature", default="0,0.01,0.1", help="rotor inertias [kg m^2]")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds a walk")
    ap.add_argument("--engines", default="rotto,mujoco", help="engines, comma separated")
    ap.add_argument("--workers", type=int, default=2, help="parallel processes")
    ap.add_argument("--quick", action="store_true", help="0 and 0.1, 0.5 s walks")
    ap.add_argument("--json", type=Path, help="write the rows to this file")
    args = ap.parse_args(argv)
    rotors = [float(a) for a in args.armature.split(",")]
    seconds = args.seconds
    if args.quick:
        rotors, seconds = [0.0, 0.1], 0.5
    jobs = [
        {"engine": e, "armature": a, "seconds": seconds}
        for e in args.engines.split(",")
        for a in rotors
    ]
    print(
        f"ROTTO's 3-D walk with leg rotors: {len(jobs)} walks of {seconds:g} s at {ENERGY:g} J, "
        f"{args.workers} processes; python {platform.python_version()}",
        flush=True,
    )
    from walking.walkers.batch import run_batch

    batch = run_batch(_walk, jobs, args.workers)
    rows = batch.rows
    print("| engine | armature kg m^2 | status | forward steps | step cm | speed m/s | "
          "x real time | x the engine's at 0 |")  # fmt: skip
    print("|---|---:|---|---:|---:|---:|---:|---:|")
    for r in rows:
        base = next(b for b in rows if b["engine"] == r["engine"] and b["armature"] == rotors[0])
        step = "-" if r["step_length_m"] is None else f"{100 * r['step_length_m']:.2f}"
        print(
            f"| {r['engine']} | {r['armature']:g} | {r['status']} | {r['forward_steps']} | "
            f"{step} | {r['speed_m_s']:.4f} | {r['realtime']:.3f} | "
            f"{r['realtime'] / base['realtime']:.2f} |"
        )
    print(batch.describe())
    if args.json:
        env = {
            "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "python": platform.python_version(),
            "nproc": os.cpu_count(),
        }
        out = {"environment": env, "rows": rows, "throughput": batch.throughput}
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
