"""The stability certificate of ROTTO's 3-D walk: its stride map's multipliers, checked
against the walk itself.

The walk (:func:`walking.walkers.spatial.walk.walk` on rotto's engine, from standing, at
``--energy``; its step from ``--library`` as ``rotto walk rotto --library`` takes it, or a
speed command through it with ``--speed``, else the walk's default constraint) is walked
for ``--walk`` seconds; from there its stride map (:mod:`walking.walkers.spatial.stride`) is taken
at its section, its fixed point found by chord steps and ``DP`` taken by central
differences (``2 N + 1`` strides on ``--workers`` processes). Then the walk itself is
walked from the point found and from that point moved along the leading eigenvector by
``--kick`` (the eigenvector's largest entry that large), stride after stride, and the two
walks' distance measured at each section: its ratio from one stride to the next is what
the leading multiplier predicts (its modulus, once the faster modes have died out; a
complex pair turns the distance between its two vectors, so the geometric mean over the
strides is compared).

    python bench/floquet3d.py --library rotto15.h5 [--speed 0.06] [--json PATH]
    python bench/floquet3d.py --quick     # the default walk, a short map: a smoke test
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

import numpy as np

_HERE = str(Path(__file__).resolve().parent)
sys.path[:] = [p for p in sys.path if p not in ("", _HERE)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--library", help="take the walk's step from this library of ROTTO's steps")
    ap.add_argument("--speed", type=float, help="with --library: a constant speed command [m/s]")
    ap.add_argument("--energy", type=float, default=1.5, help="frontal energy set point [J]")
    ap.add_argument("--walk", type=float, default=11.0, help="walked before the map [s]")
    ap.add_argument("--chord", type=int, default=0, help="chord steps to the fixed point")
    ap.add_argument("--kick", type=float, default=1e-3, help="the walk's start off the point")
    ap.add_argument("--strides", type=int, default=6, help="strides walked from the kick")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="a short walk, no chord step")
    ap.add_argument("--json", type=Path, metavar="PATH")
    ap.add_argument("--save", type=Path, metavar="NPZ", help="keep the map's point and DP")
    args = ap.parse_args(argv)

    from walking.walkers.spatial import Rotto3D
    from walking.walkers.spatial.controller import StepShape, controller
    from walking.walkers.spatial.stride import StrideMap, fixed_point, section_state
    from walking.walkers.spatial.walk import walk

    if args.quick:
        args.walk, args.chord, args.strides = 7.0, 0, 2
    robot = Rotto3D("wood")
    constraint, shape, plan, what = None, None, None, "the default step"
    if args.library and args.speed:
        from walking.walkers.spatial.library_steps import speed_plan

        plan = speed_plan(args.library, f"0:{args.speed}")
        shape = StepShape(amplitude=plan.steps[0].constraint.amplitude)
        what = f"{args.speed:g} m/s through {args.library}"
    elif args.library:
        from walking.walkers.spatial.library_steps import library_step

        step = library_step(args.library)
        constraint, shape, what = step.constraint, step.shape(), step.describe()
    env = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "nproc": os.cpu_count(),
    }
    print(
        f"ROTTO's 3-D walk at {args.energy:g} J, {what}: {args.walk:g} s from standing", flush=True
    )
    t0 = time.perf_counter()
    run = walk(robot, args.energy, args.walk, constraint=constraint, shape=shape, plan=plan)
    if run.log.status != "completed":
        print(f"the walk did not last: {run.log.message}")
        return 1
    ctrl = controller(robot, args.energy, constraint=constraint, shape=shape, plan=plan)
    log = run.log
    state = np.concatenate([log.q[-1], log.v[-1], log.z[-1]])
    start = StrideMap(robot, ctrl, float(log.t[-1]))
    base, ts = section_state(start, state, float(log.t[-1]))
    m = StrideMap(robot, ctrl, ts)
    print(f"  section at {ts:.3f} s, {m.size} coordinates; DP by central differences", flush=True)
    fq = fixed_point(m, base, args.chord, workers=args.workers, progress=lambda s: print("  " + s))
    wall_map = time.perf_counter() - t0
    if args.save:
        np.savez(args.save, x=fq.x, base=fq.base, J=fq.jacobian, t=ts)
    print(
        f"  fixed point: residual {fq.residual:.3g} after {fq.chord_steps} chord steps, "
        f"stride {fq.stride_time:.4f} s"
    )
    print("  | multiplier | modulus | moves most |")
    for row in fq.leading(6):
        w = row["multiplier"]
        print(
            f"  | {w.real:+.4f}{w.imag:+.4f}j | {row['modulus']:.4f} | {', '.join(row['moves'])} |"
        )
    # the walk itself: from the point, and from it moved along the leading vector; their
    # distance at each section shrinks (or grows) by the leading multiplier's modulus
    lead = np.real(fq.vectors[:, 0])
    lead = lead / np.max(np.abs(lead))
    walks = [fq.base.copy(), m.full(fq.x + args.kick * lead, fq.base)]
    times = [ts, ts]
    distances = [float(np.linalg.norm(m.reduce(walks[1]) - m.reduce(walks[0])))]
    for _ in range(args.strides):
        for i in range(2):
            walks[i], dt, _ = StrideMap(robot, ctrl, times[i]).run(walks[i])
            times[i] += dt
        distances.append(float(np.linalg.norm(m.reduce(walks[1]) - m.reduce(walks[0]))))
    ratios = [b / a for a, b in zip(distances, distances[1:], strict=False) if a > 0]
    mean_ratio = (distances[-1] / distances[0]) ** (1.0 / args.strides)
    lam = complex(fq.multipliers[0])
    print(
        f"  two walks {args.kick:g} apart along the leading vector: distances "
        + ", ".join(f"{d:.3g}" for d in distances)
    )
    print(
        f"  ratio per stride {', '.join(f'{r:.3f}' for r in ratios)} (geometric mean "
        f"{mean_ratio:.3f}); leading multiplier modulus {abs(lam):.3f} "
        f"({'unstable' if abs(lam) > 1 else 'stable'}); wall time {time.perf_counter() - t0:.0f} s"
    )
    if args.json:
        out: dict[str, Any] = {
            "environment": env,
            "energy_J": args.energy,
            "step": what,
            "section_s": ts,
            "size": m.size,
            "fd_step": fq.h,
            "residual": fq.residual,
            "chord_steps": fq.chord_steps,
            "stride_s": fq.stride_time,
            "multipliers": [[float(w.real), float(w.imag)] for w in fq.multipliers],
            "leading": [
                dict(r, multiplier=[r["multiplier"].real, r["multiplier"].imag])
                for r in fq.leading(6)
            ],  # fmt: skip
            "walk_distances": distances,
            "walk_ratios": ratios,
            "walk_mean_ratio": mean_ratio,
            "wall_map_s": wall_map,
        }
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
