"""The five-mass walk (section 5.3): simulated seconds per wall second, and its stride map.

The walk of ``rotto walk five-mass`` (the thesis's law at 1 J, from standing) on rotto's
engine, on the rigid ground (impacts) and on the compliant wood (spring-damper feet), and the
stride map's fixed point with its Floquet multipliers at the walk's set point
(:func:`walking.walkers.sagittal.family.walk_cycle`: Newton on the map from the walk's last
touchdown, the monodromy by central differences). Issue 29's goals are 50x real time for the
walk and its multipliers "in seconds"; the rows say where the walk stands against them. Each
row also says what the walk did (steps, speed, the leading multiplier), so a fast run that
fell is seen as one. One process, the variants one after another, ``--rounds`` times (the
minimum wall time kept; all in the JSON).

    python bench/walk5.py [--seconds 30] [--rounds 1] [--json PATH]
    python bench/walk5.py --quick      # 2 s walks, no stride map: a smoke test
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

#: the walk's energy set point [J] (``rotto walk five-mass``'s default)
ENERGY = 1.0
#: issue 29's goal for the five-mass walk, simulated seconds per wall second
GOAL = 50.0


def _walk(ground: str, seconds: float) -> tuple[Any, Any, float]:
    from walking.walkers.sagittal import CompliantWalker, Walker

    if ground == "rigid":  # the walker built outside the timing: the run is what is timed
        walker = Walker(ENERGY)
        t0 = time.perf_counter()
        result = walker.run(seconds)
    else:
        compliant = CompliantWalker(ENERGY, ground)
        walker, t0 = compliant.rigid, time.perf_counter()
        result = compliant.run(seconds)
    return walker, result, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds a walk")
    ap.add_argument("--rounds", type=int, default=1, help="rounds (the best kept)")
    ap.add_argument("--quick", action="store_true", help="2 s walks, no stride map")
    ap.add_argument("--json", type=Path, help="write the rows to this file")
    args = ap.parse_args(argv)
    seconds, rounds = (2.0, 1) if args.quick else (args.seconds, args.rounds)
    from walking.walkers.sagittal.family import walk_cycle
    from walking.walkers.sagittal.walk import walk_summary

    print(
        f"five-mass walk at {ENERGY:g} J, {seconds:g} s simulated, best of {rounds}; python "
        f"{platform.python_version()}",
        flush=True,
    )
    rows = []
    for ground in ("rigid", "wood"):
        walls = []
        for _ in range(rounds):
            walker, result, wall = _walk(ground, seconds)
            walls.append(wall)
        s = walk_summary(result.metrics)
        row: dict[str, Any] = {
            "ground": ground,
            "simulated_s": seconds,
            "wall_s": walls,
            "best_s": min(walls),
            "realtime": seconds / min(walls),
            "status": s.status,
            "steps": s.steps,
            "speed_m_s": s.speed_m_s,
            "rhs": int(result.log.rhs_evals),
            "goal_met": seconds / min(walls) >= GOAL,
        }
        if ground == "rigid" and not args.quick and s.status == "walking":
            t0 = time.perf_counter()
            cycle = walk_cycle(walker, result)
            orbit = cycle["orbit"]
            row["stride_map_s"] = time.perf_counter() - t0
            row["stride_map_converged"] = bool(orbit.get("converged"))
            row["spectral_radius"] = orbit.get("spectral_radius")
        rows.append(row)
    print("| ground | wall s | x real time | goal 50x | status | steps | speed m/s | RHS |")
    print("|---|---:|---:|---|---|---:|---:|---:|")
    for r in rows:
        speed = "-" if r["speed_m_s"] is None else f"{r['speed_m_s']:.4f}"
        print(
            f"| {r['ground']} | {r['best_s']:.2f} | {r['realtime']:.2f} | "
            f"{'met' if r['goal_met'] else 'not met'} | {r['status']} | {r['steps']} | "
            f"{speed} | {r['rhs']} |"
        )
    for r in rows:
        if "stride_map_s" in r:
            print(
                f"stride map at {ENERGY:g} J (rigid ground): {r['stride_map_s']:.1f} s of wall "
                f"time, converged {r['stride_map_converged']}, leading |multiplier| "
                f"{r['spectral_radius']:.3f}"
            )
    if args.json:
        env = {
            "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "python": platform.python_version(),
            "nproc": os.cpu_count(),
        }
        args.json.write_text(json.dumps({"environment": env, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
