"""Libraries of gaits the robot can make (project issue 27), measured in one run.

1. ``five_link``: the five-link biped over the thesis's ranges (step length 0.1-0.4 m, step
   time 0.35-0.7 s, 10 x 10) twice: the bundled straight-legged family (section 5.2.1) and
   the ladder's bent-knee family ``five_link:sagittal`` (pelvis at :data:`HEIGHT` of its
   standing height, ``--feasible`` cold starts). Feasible fraction of each (goal:
   :data:`GOAL_FIVE_LINK` of the grid), and which checks the others fail.
2. ``rotto``: ROTTO's 15-DOF steps (the ladder's ``3d-ankle-roll`` stage, the stance ankle
   roll passive) over step length 0.04-0.16 m and step time 0.25-0.6 s (10 x 10), each
   chain's first point solved at 5 DOF and carried up the ladder: feasible fraction (the
   ground wrench within the sole and friction included) and the checks the others fail.

Each library's map (the largest joint rate, which bounds the feasible region, feasible points
ringed) goes to ``--maps DIR`` when given.

Usage::

    python bench/feasible_libraries.py              # full run (about 6 min on 2 cores)
    python bench/feasible_libraries.py --quick      # 3 x 3 grids: a smoke test
    python bench/feasible_libraries.py --json out.json --maps figures/
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or os.curdir).resolve() != _HERE]

from ballistic.library import (  # noqa: E402
    BuildSettings,
    RunSettings,
    build,
    family,
    family_of,
    parse_grid,
    verify_library,
)
from rotto_dyn.model import load_model  # noqa: E402

#: the bent-knee five-link family's pelvis height [fraction of standing]
HEIGHT = 0.9
#: goal of issue 27: at least this fraction of the five-link grid feasible
GOAL_FIVE_LINK = 0.5


@dataclass(frozen=True)
class Mode:
    five_link: str
    rotto: str


FULL = Mode("step_length=0.1:0.4:10, T=0.35:0.7:10", "step_length=0.04:0.16:10, T=0.25:0.6:10")
QUICK = Mode("step_length=0.1:0.3:3, T=0.35:0.55:3", "step_length=0.06:0.12:3, T=0.3:0.4:3")


def library(fam: Any, grid: str, path: Path, feasible: bool, maps: Path | None) -> dict[str, Any]:
    """Build ``fam`` over ``grid`` into ``path`` and say what it holds."""
    axes = parse_grid(grid, fam.parameters)
    t0 = time.perf_counter()
    report = build(
        fam.ref, axes, path, BuildSettings(feasible=feasible), RunSettings(progress=False)
    )
    wall = time.perf_counter() - t0
    info = verify_library(path)
    rows = info.rows
    feasible_n = sum(1 for r in rows if r.get("feasible") == 1)
    coverage = _coverage(rows)
    if maps is not None:
        from walking.viz.plots import library_map, save

        maps.mkdir(parents=True, exist_ok=True)
        save(
            library_map(rows, "step_length", "T", "max_rate", title=fam.name),
            maps / f"{path.stem}.png",
        )
    return {
        "family": fam.name,
        "grid": grid,
        "points": len(rows),
        "statuses": report.statuses,
        "feasible": feasible_n,
        "feasible_fraction": feasible_n / max(len(rows), 1),
        "failed_checks": info.failed_checks,
        "wall_s": wall,
        "coverage": coverage,
    }


def _coverage(rows: list[dict[str, Any]]) -> list[str]:
    """Lines of the grid: T down, step length across; F feasible, o converged, x not."""
    xs = sorted({float(r["step_length"]) for r in rows})
    ys = sorted({float(r["T"]) for r in rows})
    at = {(float(r["step_length"]), float(r["T"])): r for r in rows}
    lines = ["  T \\ step_length " + " ".join(f"{x:6.3f}" for x in xs)]
    for y in ys:
        marks = []
        for x in xs:
            r = at.get((x, y))
            m = "." if r is None else ("F" if r.get("feasible") == 1 else
                                       "o" if r["status"] == "converged" else "x")  # fmt: skip
            marks.append(f"{m:>6}")
        lines.append(f"  {y:5.3f}            " + " ".join(marks))
    return lines


def _print(res: dict[str, Any]) -> None:
    print(
        f"  {res['family']}: {res['points']} points in {res['wall_s']:.0f} s, "
        f"{res['statuses']}; feasible {res['feasible']} ({100 * res['feasible_fraction']:.0f} %)"
        + (f"; the others fail: {res['failed_checks']}" if res["failed_checks"] else "")
    )
    for line in res["coverage"]:
        print(line)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 x 3 grids: a smoke test")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results here")
    parser.add_argument("--maps", type=Path, metavar="DIR", help="write the libraries' maps here")
    args = parser.parse_args(argv)
    mode = QUICK if args.quick else FULL
    env = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "nproc": os.cpu_count(),
    }
    print(f"feasible libraries: {env['nproc']} CPUs, {'quick' if args.quick else 'full'} mode")
    t0 = time.perf_counter()
    out: dict[str, Any] = {"environment": env, "mode": {"quick": args.quick}}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"\n1. five-link over {mode.five_link}")
        bent_grid = f"{mode.five_link}, height={HEIGHT}"
        straight = library(
            family("five_link"), mode.five_link, folder / "five_link.h5", False, args.maps
        )
        _print(straight)
        bent_family = family_of(load_model("five_link"), "sagittal")
        bent = library(bent_family, bent_grid, folder / "five_link_bent.h5", True, args.maps)
        _print(bent)
        print(f"\n2. ROTTO's 15-DOF steps over {mode.rotto}")
        rotto_family = family_of(load_model("rotto"), "3d-ankle-roll")
        rotto = library(rotto_family, mode.rotto, folder / "rotto15.h5", True, args.maps)
        _print(rotto)
    out.update(five_link_straight=straight, five_link_bent=bent, rotto15=rotto)
    met = bent["feasible_fraction"] >= GOAL_FIVE_LINK
    goals = {
        "five_link": (
            f"five-link feasible: {100 * bent['feasible_fraction']:.0f} % bent-knee against "
            f"{100 * straight['feasible_fraction']:.0f} % straight-legged vs goal >= "
            f"{100 * GOAL_FIVE_LINK:.0f} %: {'met' if met else 'NOT met'}"
        ),
        "rotto": f"ROTTO 15-DOF feasible: {100 * rotto['feasible_fraction']:.0f} %",
    }
    out["goals"] = goals
    print("\nGoals:")
    for text in goals.values():
        print(f"  {text}")
    out["elapsed_s"] = time.perf_counter() - t0
    print(f"benchmark wall time {out['elapsed_s']:.1f} s")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
