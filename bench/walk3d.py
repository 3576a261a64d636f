"""ROTTO's 3-D walk: simulated seconds per wall second, rotto's simulator against MuJoCo.

The same walk (:func:`walking.spatial.walk.walk`: the frontal reaching law at 1.5 J, the
sagittal step paced by the rocking, from standing) runs on two engines in one process,
interleaved (rotto, MuJoCo, rotto, MuJoCo, ...) so that the shared machine's noise hits
both alike; the minimum wall time of each is kept (all are in the JSON):

* rotto: :func:`rotto_dyn.hybrid.simulate` on the 18-DOF model (Pinocchio ABA, the sole
  contact of :mod:`rotto_dyn.contact3d`, BDF at 1e-7);
* MuJoCo: :class:`walking.spatial.mujoco_engine.MujocoRotto` (its own contact, Euler at
  5e-5 s), the same controller object.

The issue's goal is 1x real time. Each run also reports what it walked (forward steps,
distance), so that a fast run that fell is seen as one.

    python bench/walk3d.py [--quick] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

# Run as a script, this file's folder comes first on sys.path, where bench/ballistic.py
# would shadow the ballistic package
_HERE = str(Path(__file__).resolve().parent)
sys.path[:] = [p for p in sys.path if p not in ("", _HERE)]

#: simulated seconds of a walk, and rounds (full, quick)
T_FULL, ROUNDS_FULL = 20.0, 2
T_QUICK, ROUNDS_QUICK = 1.0, 1
#: the goal, simulated seconds per wall second
GOAL = 1.0


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args(argv)
    T, rounds = (T_QUICK, ROUNDS_QUICK) if args.quick else (T_FULL, ROUNDS_FULL)

    from walking.spatial import MujocoRotto, Rotto3D, walk, walk_mujoco

    robot = Rotto3D("wood")
    engine = MujocoRotto(robot)
    engine.standing(robot.bent())  # MuJoCo's settling, once, outside the timing
    variants = {
        "rotto": lambda: walk(robot, 1.5, T),
        "mujoco": lambda: walk_mujoco(engine, 1.5, T),
    }
    load0 = _load()
    print(
        f"ROTTO 3-D walk, {T:g} s simulated, rounds interleaved rotto/MuJoCo, best of "
        f"{rounds}; python {platform.python_version()}; load average {load0}"
    )
    walls: dict[str, list[float]] = {k: [] for k in variants}
    last: dict[str, Any] = {}
    for _ in range(rounds):
        for name, fn in variants.items():
            t0 = time.perf_counter()
            run = fn()
            walls[name].append(time.perf_counter() - t0)
            last[name] = run
    rows = []
    print("| engine | wall s | x real time | status | forward steps | distance m |")
    print("|--------|-------:|------------:|--------|--------------:|-----------:|")
    for name in variants:
        run = last[name]
        best = min(walls[name])
        row = {
            "engine": name,
            "simulated_s": T,
            "best_s": best,
            "wall_s": walls[name],
            "realtime": T / best,
            "status": run.log.status,
            "forward_steps": len(run.forward_steps),
            "distance_m": float(run.com[-1, 0] - run.com[0, 0]),
            "goal_met": T / best >= GOAL,
        }
        rows.append(row)
        print(
            f"| {name:6} | {best:6.1f} | {row['realtime']:11.3f} | {row['status']:9} "
            f"| {row['forward_steps']:13d} | {row['distance_m']:10.3f} |"
        )
    ratio = rows[0]["best_s"] / rows[1]["best_s"]
    print(f"rotto/MuJoCo wall time: {ratio:.2f}; the goal, {GOAL:g}x real time:", end=" ")
    print(", ".join(f"{r['engine']} {'met' if r['goal_met'] else 'not met'}" for r in rows))
    print(f"load average at the end {_load()}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "ratio_rotto_mujoco": ratio, "load": [load0, _load()]}, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
