"""Other robots through the ballistic layer: time per step and per ladder stage.

For each robot (ROTTO, the baseline, measured in the same run; Bolt and Talos's legs from
example-robot-data), interleaved over the rounds so that the shared machine's noise hits all
alike, the minimum wall time of each of:

* ``load``: :func:`rotto_dyn.load_robot`, inference and its checks included;
* ``step``: one ballistic step of the first ladder stage at the ladder's first boundary
  posture (:func:`ballistic.ladder.plan`), :func:`ballistic.solve.solve_step` ``auto``;
* ``ladder``: the whole DOF ladder (:func:`ballistic.ladder.run_ladder`), and each stage's own
  time (its solve, its gait's replay and its feasibility report).

Ratios are each robot's time over ROTTO's in the same round (only they travel between
machines). What each run found is printed with it (converged, step length, the stage the
ladder reached), so that a fast run that failed is seen as one.

    python bench/robots.py [--quick] [--json PATH]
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

ROBOTS = ("rotto", "bolt", "talos_legs")
#: rounds (full, quick); the quick mode times no ladder
ROUNDS_FULL, ROUNDS_QUICK = 3, 1


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def _step(name: str) -> dict[str, Any]:
    from ballistic import LadderGoals, StepProblem, plan, solve_step
    from rotto_dyn import leg_swapped, load_robot

    t0 = time.perf_counter()
    robot = load_robot(name)
    load_s = time.perf_counter() - t0
    p = plan(robot, "left", LadderGoals())
    q0 = p.posture(p.start, 0.0)
    problem = StepProblem(p.stance, q0, leg_swapped(p.stance, q0), p.T)
    t0 = time.perf_counter()
    res = solve_step(problem, "auto")
    step_s = time.perf_counter() - t0
    return {
        "load_s": load_s,
        "step_s": step_s,
        "converged": res.converged,
        "dofs": p.stance.nv,
        "step_length_m": problem.step_length,
        "T_s": p.T,
    }


def _ladder(name: str) -> dict[str, Any]:
    from ballistic import run_ladder
    from rotto_dyn import load_robot

    robot = load_robot(name)
    t0 = time.perf_counter()
    stages = run_ladder(robot)
    wall = time.perf_counter() - t0
    return {
        "ladder_s": wall,
        "stages": [
            {
                "name": s.name,
                "dofs": s.dofs,
                "converged": s.converged,
                "wall_s": s.wall_s,
                "feasible": s.feasible,
                "on_branch": s.on_branch,
            }
            for s in stages
        ],
        "reached": stages[-1].name if stages else None,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="one round, steps only (smoke test)")
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args(argv)
    rounds = ROUNDS_QUICK if args.quick else ROUNDS_FULL
    import pinocchio as pin

    runs: dict[str, list[dict[str, Any]]] = {n: [] for n in ROBOTS}
    for _ in range(rounds):
        for name in ROBOTS:
            run = _step(name)
            if not args.quick:
                run |= _ladder(name)
            runs[name].append(run)
    best: dict[str, dict[str, Any]] = {}
    for name, rs in runs.items():
        b = dict(rs[0])
        for key in ("load_s", "step_s", "ladder_s"):
            if key in b:
                b[key] = min(r[key] for r in rs)
        if "stages" in b:  # each stage's fastest
            for k, stage in enumerate(b["stages"]):
                stage["wall_s"] = min(r["stages"][k]["wall_s"] for r in rs)
        best[name] = b
    base = best["rotto"]
    print(f"{'robot':12s} {'DOF':>3s} {'load/s':>7s} {'step/s':>7s} {'x rotto':>7s} "
          f"{'converged':>9s} {'step/m':>7s} {'T/s':>6s}")  # fmt: skip
    for name, b in best.items():
        b["step_ratio"] = b["step_s"] / base["step_s"]
        print(
            f"{name:12s} {b['dofs']:3d} {b['load_s']:7.3f} {b['step_s']:7.3f} "
            f"{b['step_ratio']:7.2f} {str(b['converged']):>9s} {b['step_length_m']:7.3f} "
            f"{b['T_s']:6.3f}"
        )
    if not args.quick:
        print("\nladders (per stage: wall s, DOF, converged / feasible)")
        for name, b in best.items():
            b["ladder_ratio"] = b["ladder_s"] / base["ladder_s"]
            line = ", ".join(
                f"{s['name']} {s['wall_s']:.1f} s ({s['dofs']}, "
                f"{'c' if s['converged'] else '-'}{'/F' if s['feasible'] else ''})"
                for s in b["stages"]
            )
            print(
                f"{name:12s} {b['ladder_s']:6.1f} s ({b['ladder_ratio']:.2f} x rotto), "
                f"reached {b['reached']}: {line}"
            )
    doc = {
        "environment": {
            "python": platform.python_version(),
            "pinocchio": pin.__version__,
            "nproc": os.cpu_count(),
            "load": _load(),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        },
        "mode": {"quick": args.quick, "rounds": rounds},
        "robots": best,
        "runs": runs,
    }
    if args.json:
        Path(args.json).write_text(json.dumps(doc, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
