"""ROTTO's 3-D walk: simulated seconds per wall second, rotto's simulator against MuJoCo.

The same walk (:func:`walking.walkers.spatial.walk.walk`: the frontal reaching law at 1.5 J, the
sagittal step paced by the rocking, from standing) runs on two engines, each two ways, in
one process, interleaved (round after round, each variant once a round) so that the shared
machine's noise hits all alike; the minimum wall time of each is kept (all are in the JSON):

* ``rotto``: :func:`rotto_dyn.hybrid.simulate` on the 18-DOF model (Pinocchio ABA, the
  sole contact of :mod:`rotto_dyn.contact3d`, BDF at 1e-7) with the model's Jacobian
  (:func:`rotto_dyn.hybrid.flow_jacobian`); ``rotto-differences``: the same with scipy's
  finite differences of the right-hand side for the Jacobian (the baseline);
* ``mujoco``: :class:`walking.walkers.spatial.mujoco_engine.MujocoRotto` (its own contact, Euler
  at 5e-5 s), the same controller object, its set points on MuJoCo's servos every
  :data:`walking.walkers.spatial.mujoco_engine.CONTROL_STEP`; ``mujoco-every-step``: the
  controller called at every MuJoCo step (the baseline).

The goal is issue 29's, 10x real time. Each run also reports what it walked (forward
steps, distance), so that a fast run that fell is seen as one.

    python bench/walk3d.py [--quick] [--seconds T] [--rounds N] [--json PATH]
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
#: the goal, simulated seconds per wall second (issue 29)
GOAL = 10.0


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    ap.add_argument("--seconds", type=float, help="simulated seconds of a walk")
    ap.add_argument("--rounds", type=int, help="rounds (the best of them is kept)")
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args(argv)
    T, rounds = (T_QUICK, ROUNDS_QUICK) if args.quick else (T_FULL, ROUNDS_FULL)
    T, rounds = args.seconds or T, args.rounds or rounds

    from dataclasses import replace

    from walking.walkers.engines import RottoEngine
    from walking.walkers.spatial import MujocoRotto, Rotto3D, RottoWalker
    from walking.walkers.spatial.frontal import default_settings
    from walking.walkers.spatial.mujoco_engine import MujocoEngine
    from walking.walkers.spatial.mujoco_model import TIMESTEP
    from walking.walkers.walker import Engine

    robot = Rotto3D("wood")
    engine = MujocoRotto(robot)
    every_step = MujocoRotto(robot, control_step=TIMESTEP)
    for e in (engine, every_step):  # MuJoCo's settling, once, outside the timing
        e.standing(robot.bent())
    differences = replace(default_settings(), jacobian="differences")
    # the same walker on each engine, through the engine interface (walking.walkers.walker.Engine)
    engines: dict[str, Engine] = {
        "rotto": RottoEngine(),
        "rotto-differences": RottoEngine(differences),
        "mujoco": MujocoEngine(engine),
        "mujoco-every-step": MujocoEngine(every_step),
    }

    def walk_on(runner: Engine) -> Any:
        walker = RottoWalker.of(robot, 1.5)
        return walker.measure(runner.run(walker, T))

    variants = {name: (lambda r=runner: walk_on(r)) for name, runner in engines.items()}
    load0 = _load()
    print(
        f"ROTTO 3-D walk, {T:g} s simulated, rounds interleaved, best of "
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
    print("| engine | wall s | x real time | status | forward steps | distance m | RHS or steps |")
    print("|--------|-------:|------------:|--------|--------------:|-----------:|------:|")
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
            "rhs_or_steps": int(run.log.rhs_evals),
            "goal_met": T / best >= GOAL,
        }
        rows.append(row)
        print(
            f"| {name} | {best:6.1f} | {row['realtime']:11.3f} | {row['status']:9} "
            f"| {row['forward_steps']:13d} | {row['distance_m']:10.3f} | {row['rhs_or_steps']} |"
        )
    best = {r["engine"]: r["best_s"] for r in rows}
    ratio = best["rotto"] / best["mujoco"]
    jacobian = best["rotto-differences"] / best["rotto"]
    servos = best["mujoco-every-step"] / best["mujoco"]
    print(f"speed-ups in this run: rotto's Jacobian {jacobian:.2f}x, MuJoCo's servos {servos:.2f}x")
    print(f"rotto/MuJoCo wall time: {ratio:.2f}; the goal, {GOAL:g}x real time:", end=" ")
    print(", ".join(f"{r['engine']} {'met' if r['goal_met'] else 'not met'}" for r in rows))
    print(f"load average at the end {_load()}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "ratio_rotto_mujoco": ratio, "load": [load0, _load()]}, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
