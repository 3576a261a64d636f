"""Cost of gait libraries (ballistic.library, project issue 12), measured in one run.

1. ``scaling``: the same five-link grid built into fresh files with 1 and with 2 local Dask
   workers, the order alternating round by round; gaits per minute of each and their ratio
   (goal >= :data:`GOAL_SCALING` on a 2-core machine).
2. ``warm_vs_cold``: one chain along T (step length 0.2 m) solved point by point cold
   (``solve_step(..., "auto")``: IPOPT, then multiple shooting, then continuation) and warm
   (each point by LM from its neighbour's node states moved to the point, then by
   continuation, as a build does):
   iterations (IPOPT iterations, LM Jacobians, continuation steps) and wall time per point,
   and the ratio of the totals (goal >= :data:`GOAL_WARM` times fewer).
3. ``grid`` (full mode): the 16 x 15 five-link grid over step lengths 0.1-0.4 m and step
   times 0.35-0.7 s with 2 workers: statuses, converged and feasible fractions, gaits per
   minute, file size per gait.
4. ``query``: opening a library (reading its index), a lookup in the index read once
   (:meth:`ballistic.library.Library.lookup`) and loading one gait, the minimum over
   repetitions (goal: a lookup < 1 ms); the polished query at random points inside the grid
   (goal: < 0.5 s) and the interpolated one, with its distance from the exact gait.

Usage::

    python bench/library.py            # full run (minutes: item 3 builds 240 gaits)
    python bench/library.py --quick    # small grids, items 1, 2 and 4: a smoke test
    python bench/library.py --json results.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or os.curdir).resolve() != _HERE]

import numpy as np  # noqa: E402

from ballistic.library import (  # noqa: E402
    BuildSettings,
    Library,
    LibraryError,
    RunSettings,
    build,
    family,
    load_gait,
    parse_grid,
    read_library,
    solve_point,
)

GOAL_SCALING = 1.7
GOAL_WARM = 3.0
GOAL_LOOKUP_MS = 1.0
GOAL_POLISHED_S = 0.5


@dataclass(frozen=True)
class Mode:
    full: bool
    scaling_grid: str
    scaling_rounds: int
    chain: str
    query_rounds: int
    query_points: int


FULL = Mode(
    True, "step_length=0.1:0.4:8, T=0.35:0.5:6", 2, "step_length=0.2, T=0.35:0.7:15", 50, 12
)
QUICK = Mode(
    False, "step_length=0.1:0.2:2, T=0.35:0.45:3", 1, "step_length=0.2, T=0.35:0.45:3", 5, 2
)
FULL_GRID = "step_length=0.1:0.4:16, T=0.35:0.7:15"


def _build(grid: str, path: Path, workers: int) -> tuple[float, Any]:
    axes = parse_grid(grid, family("five_link").parameters)
    t0 = time.perf_counter()
    report = build("five_link", axes, path, run=RunSettings(workers=workers, progress=False))
    return time.perf_counter() - t0, report


def scaling(mode: Mode, folder: Path) -> dict[str, Any]:
    times: dict[int, list[float]] = {1: [], 2: []}
    gaits = 0
    for r in range(mode.scaling_rounds):
        order = (1, 2) if r % 2 == 0 else (2, 1)
        for w in order:
            wall, report = _build(mode.scaling_grid, folder / f"scale_{r}_{w}.h5", w)
            times[w].append(wall)
            gaits = report.total
            print(f"  {gaits} gaits, {w} worker(s): {wall:.1f} s", flush=True)
    best = {w: min(t) for w, t in times.items()}
    rate = {w: 60.0 * gaits / best[w] for w in best}
    return {
        "grid": mode.scaling_grid,
        "gaits": gaits,
        "wall_s": best,
        "gaits_per_minute": rate,
        "ratio": rate[2] / rate[1],
    }


def warm_vs_cold(mode: Mode) -> dict[str, Any]:
    fam = family("five_link")
    axes = parse_grid(mode.chain, fam.parameters)
    s = BuildSettings()
    line = [
        {a.name: a.values[0] for a in axes if a.size == 1} | {"T": T}
        for T in next(a for a in axes if a.name == "T").values
    ]
    cold = [solve_point("five_link", p, s) for p in line]
    warm = [cold[0]]
    for p in line[1:]:
        prev = warm[-1]
        seed = prev.seed(s.segments) if prev.status == "converged" else None
        warm.append(solve_point("five_link", p, s, seed, prev.point if seed is not None else None))
    rows = [
        {
            "T": p["T"],
            "cold_iterations": c.iterations,
            "cold_s": c.wall_s,
            "cold_status": c.status,
            "warm_iterations": w.iterations,
            "warm_s": w.wall_s,
            "warm_status": w.status,
            "warm": w.warm,
            "cold_energy": c.row.get("energy", math.nan),
            "warm_energy": w.row.get("energy", math.nan),
            "v0_difference": (
                float(abs(c.gait.v[0] - w.gait.v[0]).max())
                if c.gait is not None and w.gait is not None
                else math.nan
            ),
        }
        for p, c, w in zip(line, cold, warm, strict=True)
    ]
    # point 0 is the same cold start in both
    ci = sum(r["cold_iterations"] for r in rows[1:])
    wi = sum(r["warm_iterations"] for r in rows[1:])
    ct = sum(r["cold_s"] for r in rows[1:])
    wt = sum(r["warm_s"] for r in rows[1:])
    print(
        "  |     T | cold its | cold s | cold      | cold E/J | warm its | warm s | warm      "
        "| warm E/J |"
    )
    for r in rows:
        print(
            f"  | {r['T']:.3f} | {r['cold_iterations']:8d} | {r['cold_s']:6.2f} | "
            f"{r['cold_status']:<9} | {r['cold_energy']:8.3f} | {r['warm_iterations']:8d} | "
            f"{r['warm_s']:6.2f} | {r['warm_status']:<9} | {r['warm_energy']:8.3f} |"
        )
    return {
        "chain": mode.chain,
        "rows": rows,
        "iterations_ratio": ci / max(wi, 1),
        "time_ratio": ct / max(wt, 1e-9),
        "same_gaits": all(not r["v0_difference"] > 1e-6 for r in rows),
        # points where the cold start and the warm chain found different gaits (branches)
        "other_branch": [
            {k: r[k] for k in ("T", "cold_energy", "warm_energy", "v0_difference")}
            for r in rows
            if r["v0_difference"] > 1e-6
        ],
    }


def grid(folder: Path) -> dict[str, Any]:
    path = folder / "grid.h5"
    wall, report = _build(FULL_GRID, path, 2)
    info = read_library(path)
    rows = info.rows
    n = len(rows)
    feasible = sum(1 for r in rows if r.get("feasible") == 1)
    converged = sum(1 for r in rows if r["status"] == "converged")
    return {
        "grid": FULL_GRID,
        "gaits": n,
        "wall_s": wall,
        "gaits_per_minute": 60.0 * n / wall,
        "statuses": report.statuses,
        "converged_fraction": converged / n,
        "feasible_fraction": feasible / n,
        "bytes_per_gait": path.stat().st_size / max(converged, 1),
        "segment_replayed": sum(1 for r in rows if r.get("replay_segments", 1) > 1),
        "max_replay_deviation_q": max(
            (
                load_gait(path, r["key"]).replay_deviation_q
                for r in rows
                if r["status"] == "converged"
            ),
            default=math.nan,
        ),
        "failed": [
            {k: r[k] for k in ("step_length", "T", "status", "message")}
            for r in rows
            if r["status"] != "converged"
        ],
    }


def query(path: Path, rounds: int, points: int) -> dict[str, Any]:
    """Opening a library (its index), a cached lookup, loading one gait, and the polished
    and interpolated queries at ``points`` random points (seeded) inside the grid."""
    opens, lookups, loads = [], [], []
    lib = Library(path)
    key = lib.rows[len(lib.rows) // 2]["key"]
    rng = np.random.default_rng(5)
    full = lib.full_point({k: float(np.mean(v)) for k, v in lib.values.items()})
    for _ in range(rounds):
        t0 = time.perf_counter()
        lib = Library(path)
        opens.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(100):
            lib.lookup(full)
        lookups.append((time.perf_counter() - t0) / 100)
        t0 = time.perf_counter()
        lib.gait(key)
        loads.append(time.perf_counter() - t0)
    varying = {k: v for k, v in lib.values.items() if v.size > 1}
    polished, interpolated = [], []
    lib.query(full)  # warm the family cache
    for _ in range(points):
        x = {k: float(rng.uniform(v[0], v[-1])) for k, v in varying.items()}
        t0 = time.perf_counter()
        q = lib.query(x)
        polished.append(
            {"point": x, "s": time.perf_counter() - t0, "status": q.entry.status,
             "iterations": q.entry.iterations, "residual": q.entry.residual_norm}
        )  # fmt: skip
        t0 = time.perf_counter()
        try:
            qi = lib.query(x, interpolate=True)
        except LibraryError as exc:
            interpolated.append({"point": x, "s": math.nan, "error": str(exc)})
            continue
        g = qi.entry.gait
        exact = q.entry.gait
        interpolated.append(
            {"point": x, "s": time.perf_counter() - t0, "residual": qi.entry.residual_norm,
             "max_torque": g.max_torque() if g else math.nan,
             "max_q_error": float(np.max(np.abs(g.q - exact.q))) if g and exact else math.nan}
        )  # fmt: skip
    for r in polished:
        print(
            f"  polished at {r['point']}: {r['s']:.2f} s, {r['status']}, "
            f"{r['iterations']} iterations, residual {r['residual']:.1e}"
        )
    ps = [r["s"] for r in polished]
    ok = [r for r in interpolated if "error" not in r]
    return {
        "library": path.name,
        "open_ms": 1e3 * min(opens),
        "lookup_ms": 1e3 * min(lookups),
        "load_gait_ms": 1e3 * min(loads),
        "polished": polished,
        "polished_median_s": float(np.median(ps)),
        "polished_max_s": float(np.max(ps)),
        "interpolated": interpolated,
        "interpolated_median_s": float(np.median([r["s"] for r in ok])) if ok else math.nan,
        "interpolated_max_q_error": max((r["max_q_error"] for r in ok), default=math.nan),
        "interpolated_max_torque": max((r["max_torque"] for r in ok), default=math.nan),
        "bytes_per_gait": path.stat().st_size / max(len(lib.rows), 1),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small grids: a smoke test")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results here")
    args = parser.parse_args(argv)
    mode = QUICK if args.quick else FULL
    env = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "nproc": os.cpu_count(),
        "platform": platform.platform(),
    }
    print(f"rotto library benchmark: {env['nproc']} CPUs, {'quick' if args.quick else 'full'} mode")
    t0 = time.perf_counter()
    out: dict[str, Any] = {"environment": env, "mode": {"quick": args.quick}}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"\n1. scaling: {mode.scaling_grid}, 1 vs 2 workers")
        out["scaling"] = scaling(mode, folder)
        print(f"\n2. warm vs cold starts along one chain: {mode.chain}")
        out["warm_vs_cold"] = warm_vs_cold(mode)
        out["grid"] = None
        if mode.full:
            print(f"\n3. the five-link grid {FULL_GRID} with 2 workers")
            out["grid"] = grid(folder)
            g = out["grid"]
            print(
                f"  {g['gaits']} gaits in {g['wall_s']:.0f} s ({g['gaits_per_minute']:.1f} per "
                f"minute): {g['statuses']}; converged {100 * g['converged_fraction']:.0f} %, "
                f"feasible {100 * g['feasible_fraction']:.0f} %, "
                f"{g['bytes_per_gait'] / 1e3:.0f} kB per gait; {g['segment_replayed']} sampled "
                f"segment by segment; independent replay within "
                f"{g['max_replay_deviation_q']:.1e} rad"
            )
            for f in g["failed"]:
                print(f"    {f}")
        print("\n4. queries")
        lib = folder / ("grid.h5" if mode.full else "scale_0_2.h5")
        out["query"] = query(lib, mode.query_rounds, mode.query_points)
    sc, wc, q = out["scaling"], out["warm_vs_cold"], out["query"]
    goals = {
        "scaling": (
            f"2 workers vs 1: {sc['ratio']:.2f}x the gaits per minute "
            f"({sc['gaits_per_minute'][1]:.1f} vs {sc['gaits_per_minute'][2]:.1f}) vs goal >= "
            f"{GOAL_SCALING}: {'met' if sc['ratio'] >= GOAL_SCALING else 'NOT met'}"
        ),
        "warm": (
            f"warm vs cold: {wc['iterations_ratio']:.1f}x fewer iterations, "
            f"{wc['time_ratio']:.1f}x less time ("
            + (
                "same gaits"
                if wc["same_gaits"]
                else "cold starts on another branch at T = "
                + ", ".join(f"{b['T']:.3g}" for b in wc["other_branch"])
            )
            + f") vs goal >= "
            f"{GOAL_WARM}x fewer iterations: "
            f"{'met' if wc['iterations_ratio'] >= GOAL_WARM else 'NOT met'}"
        ),
        "lookup": (
            f"index lookup {1e3 * q['lookup_ms']:.0f} us (Library.lookup on the index read "
            f"once; opening the library {q['open_ms']:.1f} ms, one gait loaded in "
            f"{q['load_gait_ms']:.1f} ms) vs goal < {GOAL_LOOKUP_MS} ms: "
            f"{'met' if q['lookup_ms'] < GOAL_LOOKUP_MS else 'NOT met'}"
        ),
        "polished": (
            f"polished query: median {q['polished_median_s']:.2f} s, at most "
            f"{q['polished_max_s']:.2f} s over {len(q['polished'])} random points vs goal < "
            f"{GOAL_POLISHED_S} s: "
            f"{'met' if q['polished_median_s'] < GOAL_POLISHED_S else 'NOT met'} (median); "
            f"interpolated: median {q['interpolated_median_s']:.2f} s, up to "
            f"{q['interpolated_max_q_error']:.1e} rad from the exact gait, needing up to "
            f"{q['interpolated_max_torque']:.2g} N m"
        ),
    }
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
