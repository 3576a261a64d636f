"""Cost of periodic orbits of passive walkers (rotto_dyn.orbit, project issue 13), measured in
one run, on the bundled compass gait walker (``PassiveWalker(load_model("compass_gait",
slope=...)).step_map()``) against the hand-written, independent compass gait step map
(:class:`rotto_dyn.analytic.compass_gait.CompassGait`, on its 3-D section
``z = (th1, th1', th2') = (q0, v0, v0 + v1)``).

1. ``fixed_point``: the orbit at 3 deg by Newton from the guess :data:`GUESS` with the exact
   monodromy (:func:`~rotto_dyn.orbit.find_orbit`, ``monodromy="exact"``) and with the
   whole step map differenced (``monodromy="fd"``, fourth order, ``h = 1e-4``: the
   baseline), the two alternating round by round: wall time (the minimum over the rounds),
   step-map evaluations, Newton iterations, and the accuracy of each against the reference
   map: the largest multiplier difference from the reference's multipliers (its 3 x 3 map
   differenced with the fourth-order stencil, ``h = 1e-4``, at its own fixed point, found by
   ``scipy.optimize.fsolve`` from the same guess), ``|x - x_ref|``, and the reference map's
   residual ``|P_ref(z) - z|`` at rotto's orbit. The reference's own resolution is measured
   too: its multipliers with ``h / 2`` against those with ``h`` (the ``h = 1e-4`` stencil's
   truncation dominates), its fixed point at a ten times looser tolerance against the one
   used. Goal: the exact monodromy >= :data:`GOAL_EXACT_SPEEDUP` times faster at equal or
   better accuracy: each of its two errors at most the baseline's plus the reference's
   resolution (a difference the reference cannot resolve counts as equal).
2. ``continuation``: :data:`FULL_POINTS` compass gait orbits in slope from 1 deg upward
   (:func:`~rotto_dyn.bifurcation.continue_orbits`, a fixed arclength step
   :data:`CONTINUATION_DS`), wall time (goal < :data:`GOAL_CONTINUATION_S` s), steps,
   the bifurcations found (kind, slope) and, as a figure that travels between machines,
   the wall time in units of one step with its exact monodromy measured in the same run
   (the minimum over rounds before and after the branch). Every point is checked on the
   reference map (its residual at the point's slope) and the reference's multipliers at a
   located period doubling against -1.
3. ``step_map_vs_analytic``: one application of rotto's step map (``smap(x)``, no monodromy)
   against ``CompassGait.step(z)`` at the orbit, both with DOP853 at rtol = atol = 1e-13
   (rotto's default :class:`~rotto_dyn.orbit.StepSettings`), interleaved, the minimum over
   the rounds, and their ratio; also one step with the exact monodromy; and the agreement of
   the two maps' outputs and step times at the orbit.

Usage::

    python bench/orbits.py            # full run (about half a minute)
    python bench/orbits.py --quick    # fewer rounds, 10 continuation points: a smoke test
    python bench/orbits.py --json results.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or os.curdir).resolve() != _HERE]

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import scipy  # noqa: E402
from scipy.optimize import fsolve  # noqa: E402

from rotto_dyn.analytic.compass_gait import CompassGait  # noqa: E402
from rotto_dyn.bifurcation import OrbitContinuationSettings, continue_orbits  # noqa: E402
from rotto_dyn.model import load_model  # noqa: E402
from rotto_dyn.orbit import Orbit, StepMap, StepSettings, find_orbit  # noqa: E402
from rotto_dyn.params import gravity  # noqa: E402
from rotto_dyn.walkers import PassiveWalker  # noqa: E402

GOAL_EXACT_SPEEDUP = 3.0
GOAL_CONTINUATION_S = 30.0
#: the hand-written map and rotto's step map agree to this at the orbit [rad, rad/s, s]
AGREEMENT_TOL = 1e-9

SLOPE_DEG = 3.0
#: a guess of the 3 deg compass gait orbit, x = [q0, q1, v0, v1]
GUESS = np.array([-0.27, 0.54, 1.09, -0.71])
#: the reference's multipliers: fourth-order differences with this step on its section
REF_FD_STEP = 1e-4
#: the reference map's integrator tolerance: rotto's default (rtol = atol)
REF_TOL = StepSettings().rtol
CONTINUATION_START_DEG = 1.0
#: the continuation ends by its point count, well before this slope
CONTINUATION_END_DEG = 20.0
#: fixed arclength step (ds = ds_max) of the continuation, in units of (rad, rad/s, rad)
CONTINUATION_DS = 0.02
FULL_POINTS = 100


@dataclass(frozen=True)
class Mode:
    full: bool
    orbit_rounds: int
    """rounds of item 1, each Newton solve once per round"""
    points: int
    """orbits of item 2's branch"""
    baseline_rounds: int
    """steps with monodromy timed before and after item 2's branch (each)"""
    map_rounds: int
    """rounds of item 3, each map once per round"""


FULL = Mode(True, 5, FULL_POINTS, 5, 30)
QUICK = Mode(False, 2, 10, 2, 5)


# ---------------------------------------------------------------------------- helpers
def compass_map(slope: float) -> StepMap:
    return PassiveWalker(load_model("compass_gait", slope=slope)).step_map()


def reference(slope: float) -> CompassGait:
    return CompassGait(slope=slope, g=gravity())


def to_section(x: np.ndarray) -> np.ndarray:
    """rotto's state ``[q0, q1, v0, v1]`` right after a touchdown -> ``(th1, th1', th2')``."""
    return np.array([x[0], x[2], x[2] + x[3]])


def from_section(z: np.ndarray) -> np.ndarray:
    """``(th1, th1', th2')`` with ``th2 = -th1`` -> ``[q0, q1, v0, v1]`` (``q1 = th2 - th1``)."""
    return np.array([z[0], -2.0 * z[0], z[1], z[2] - z[1]])


def ref_step(ref: CompassGait, z: np.ndarray, tol: float = REF_TOL) -> tuple[np.ndarray, float]:
    return ref.step(z, rtol=tol, atol=tol)


def ref_multipliers(ref: CompassGait, z: np.ndarray, h: float = REF_FD_STEP) -> np.ndarray:
    """The reference map's multipliers at ``z``: its 3 x 3 Jacobian by the fourth-order
    central stencil with step ``h``; sorted (``np.sort_complex``)."""
    cols = []
    for e in np.eye(3) * h:
        p2, p1 = ref_step(ref, z + 2 * e)[0], ref_step(ref, z + e)[0]
        m1, m2 = ref_step(ref, z - e)[0], ref_step(ref, z - 2 * e)[0]
        cols.append((-p2 + 8 * p1 - 8 * m1 + m2) / (12 * h))
    return np.sort_complex(np.linalg.eigvals(np.array(cols).T))


def ref_fixed_point(ref: CompassGait, z0: np.ndarray, tol: float = REF_TOL) -> np.ndarray:
    z, _, ier, msg = fsolve(
        lambda z: ref_step(ref, z, tol)[0] - z, z0, xtol=1e-13, full_output=True
    )
    res = float(np.max(np.abs(ref_step(ref, z, tol)[0] - z)))
    # a point fixed to the integrator's resolution is accepted whatever fsolve's flag says
    # (2-5 when xtol asks for more than the map's noise allows)
    if not res < 1e-11:
        raise RuntimeError(f"the reference map's fixed point: fsolve {ier}: {msg} (res {res:.2g})")
    return z


def multiplier_error(lam: np.ndarray, lam_ref: np.ndarray) -> float:
    return float(np.max(np.abs(np.sort_complex(lam) - lam_ref)))


def complex_list(lam: np.ndarray) -> list[list[float]]:
    """Multipliers for the JSON: ``[re, im]`` pairs."""
    return [[float(c.real), float(c.imag)] for c in np.asarray(lam, complex)]


def best_of(
    fns: dict[str, Callable[[], Any]], rounds: int
) -> tuple[dict[str, float], dict[str, Any]]:
    """Run each of ``fns`` once per round, the order reversed every other round; the minimum
    wall time of each, every round's times and the last result of each."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    last: dict[str, Any] = {}
    names = list(fns)
    for r in range(rounds):
        for k in names if r % 2 == 0 else names[::-1]:
            t0 = time.perf_counter()
            last[k] = fns[k]()
            times[k].append(time.perf_counter() - t0)
    return {k: min(v) for k, v in times.items()}, {"rounds_s": times, "results": last}


# ---------------------------------------------------------------------------- items
def fixed_point(mode: Mode) -> dict[str, Any]:
    slope = math.radians(SLOPE_DEG)
    smap, ref = compass_map(slope), reference(slope)
    # the reference (computed once): its fixed point from the same guess, its multipliers,
    # and its resolution (h / 2 and a ten times looser tolerance)
    z_ref = ref_fixed_point(ref, to_section(GUESS))
    x_ref = from_section(z_ref)
    lam_ref = ref_multipliers(ref, z_ref)
    lam_half = ref_multipliers(ref, z_ref, REF_FD_STEP / 2)
    lam_resolution = multiplier_error(lam_half, lam_ref)
    x_resolution = float(
        np.max(np.abs(from_section(ref_fixed_point(ref, z_ref, 10 * REF_TOL)) - x_ref))
    )
    best, info = best_of(
        {
            "exact": lambda: find_orbit(smap, GUESS, monodromy="exact"),
            "fd": lambda: find_orbit(smap, GUESS, monodromy="fd", fd_step=1e-4, fd_order=4),
        },
        mode.orbit_rounds,
    )
    rows = {}
    for name in ("exact", "fd"):
        o: Orbit = info["results"][name]
        z = to_section(o.x)
        rows[name] = {
            "wall_s": best[name],
            "rounds_s": info["rounds_s"][name],
            "steps": o.steps,
            "iterations": o.iterations,
            "converged": o.converged,
            "status": o.status,
            "monodromy_method": o.monodromy_method,
            "residual": o.residual,
            "period": o.period,
            "x": o.x.tolist(),
            "multipliers": complex_list(o.multipliers),
            "multiplier_error": multiplier_error(o.multipliers, lam_ref),
            "multiplier_error_half_step": multiplier_error(o.multipliers, lam_half),
            "x_error": float(np.max(np.abs(o.x - x_ref))),
            "reference_residual": float(np.max(np.abs(ref_step(ref, z)[0] - z))),
        }
    e, f = rows["exact"], rows["fd"]
    print(
        "  | monodromy | wall s | steps | Newton its | |P(x)-x|  | mult. err vs ref | "
        "(ref h/2) | |x - x_ref| | ref |P(z)-z| |"
    )
    for name, r in rows.items():
        print(
            f"  | {name:<9} | {r['wall_s']:6.3f} | {r['steps']:5d} | {r['iterations']:10d} | "
            f"{r['residual']:9.1e} | {r['multiplier_error']:16.1e} | "
            f"{r['multiplier_error_half_step']:9.1e} | {r['x_error']:11.1e} | "
            f"{r['reference_residual']:14.1e} |"
        )
    print(
        f"  reference: multipliers {np.array2string(lam_ref, precision=8)}; resolution "
        f"{lam_resolution:.1e} (h = {REF_FD_STEP:g} vs {REF_FD_STEP / 2:g}), "
        f"fixed point {x_resolution:.1e} (tol {REF_TOL:g} vs {10 * REF_TOL:g})"
    )
    ratio = f["wall_s"] / e["wall_s"]
    # equal or better: no larger than the baseline's error by more than the reference resolves
    accurate = (
        e["multiplier_error"] <= f["multiplier_error"] + lam_resolution
        and e["x_error"] <= f["x_error"] + x_resolution
    )
    return {
        "slope_deg": SLOPE_DEG,
        "guess": GUESS.tolist(),
        "rounds": mode.orbit_rounds,
        "exact": e,
        "fd": f,
        "reference": {
            "x": x_ref.tolist(),
            "multipliers": complex_list(lam_ref),
            "multipliers_half_step": complex_list(lam_half),
            "fd_step": REF_FD_STEP,
            "tol": REF_TOL,
            "multiplier_resolution": lam_resolution,
            "x_resolution": x_resolution,
        },
        "exact_vs_fd_multipliers": multiplier_error(
            info["results"]["exact"].multipliers, np.sort_complex(info["results"]["fd"].multipliers)
        ),
        "speedup": ratio,
        "accuracy_equal_or_better": bool(accurate),
        "goal_met": bool(ratio >= GOAL_EXACT_SPEEDUP and accurate and e["converged"]),
    }


def _monodromy_step_s(smap: StepMap, x: np.ndarray, rounds: int) -> list[float]:
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        smap.step(x, monodromy=True)
        times.append(time.perf_counter() - t0)
    return times


def continuation(mode: Mode) -> dict[str, Any]:
    p0 = math.radians(CONTINUATION_START_DEG)
    settings = OrbitContinuationSettings(
        ds=CONTINUATION_DS, ds_max=CONTINUATION_DS, max_points=mode.points
    )
    base_map = compass_map(p0)
    x_base = find_orbit(base_map, GUESS).x
    before = _monodromy_step_s(base_map, x_base, mode.baseline_rounds)
    t0 = time.perf_counter()
    branch = continue_orbits(
        compass_map, GUESS, p0, math.radians(CONTINUATION_END_DEG), settings=settings
    )
    wall = time.perf_counter() - t0
    after = _monodromy_step_s(base_map, x_base, mode.baseline_rounds)
    step_s = min(before + after)
    # every point on the reference map at its slope
    ref_res = [
        float(np.max(np.abs(ref_step(reference(pt.p), to_section(pt.x))[0] - to_section(pt.x))))
        for pt in branch.points
    ]
    bifurcations = []
    for b in branch.bifurcations:
        row: dict[str, Any] = {
            "kind": b.kind,
            "slope_deg": math.degrees(b.p),
            "test": b.test,
            "multipliers": complex_list(b.multipliers),
        }
        if b.kind == "period_doubling":
            lam = ref_multipliers(reference(b.p), to_section(b.x))
            row["reference_distance_from_minus_one"] = float(np.min(np.abs(lam + 1.0)))
        bifurcations.append(row)
    slopes = np.degrees(branch.p)
    stable = branch.stable
    radius = branch.spectral_radius()
    print(
        f"  {len(branch.points)} points, slope {slopes[0]:.3f} -> {slopes[-1]:.3f} deg, "
        f"{branch.steps} steps, {wall:.2f} s ({branch.status}: {branch.message}); "
        f"{int(stable.sum())} stable; reference residual at most {max(ref_res):.1e}"
    )
    print(f"  one step with its exact monodromy: {1e3 * step_s:.1f} ms (min of {2 * len(before)})")
    if not mode.full:
        print(f"  (quick mode: {mode.points} points, not the {FULL_POINTS} of the goal)")
    print("  | bifurcation      | slope deg    |   |test| | reference |lambda + 1| |")
    for b in bifurcations:
        ref_d = b.get("reference_distance_from_minus_one", math.nan)
        print(f"  | {b['kind']:<16} | {b['slope_deg']:12.8f} | {b['test']:8.1e} | {ref_d:21.1e} |")
    if not bifurcations:
        print("  | (none)           |              |          |                       |")
    return {
        "points": len(branch.points),
        "requested_points": mode.points,
        "ds": CONTINUATION_DS,
        "start_deg": CONTINUATION_START_DEG,
        "end_deg": float(slopes[-1]),
        "status": branch.status,
        "message": branch.message,
        "converged": branch.converged,
        "wall_s": wall,
        "branch_wall_s": branch.wall_s,
        "steps": branch.steps,
        "monodromy_step_s": step_s,
        "monodromy_step_rounds_s": before + after,
        "wall_in_monodromy_steps": wall / step_s,
        "max_residual": max(pt.residual for pt in branch.points),
        "max_reference_residual": max(ref_res),
        "stable_points": int(stable.sum()),
        "slopes_deg": slopes.tolist(),
        "periods": branch.period.tolist(),
        "spectral_radius": radius.tolist(),
        "bifurcations": bifurcations,
        "goal_met": (bool(wall < GOAL_CONTINUATION_S) if mode.points >= FULL_POINTS else None),
    }


def step_map_vs_analytic(mode: Mode, x: np.ndarray) -> dict[str, Any]:
    slope = math.radians(SLOPE_DEG)
    smap, ref = compass_map(slope), reference(slope)
    z = to_section(x)
    best, info = best_of(
        {
            "rotto": lambda: smap.step(x),
            "reference": lambda: ref_step(ref, z),
            "rotto_monodromy": lambda: smap.step(x, monodromy=True),
        },
        mode.map_rounds,
    )
    st = info["results"]["rotto"]
    z_ref, t_ref = info["results"]["reference"]
    agreement = float(np.max(np.abs(to_section(st.x) - z_ref)))
    duration = abs(st.duration - t_ref)
    ratio = best["rotto"] / best["reference"]
    print("  | map                            |     ms | vs reference |")
    print(f"  | reference CompassGait.step(z)  | {1e3 * best['reference']:6.2f} |         1.00 |")
    print(f"  | rotto smap(x)                  | {1e3 * best['rotto']:6.2f} | {ratio:12.2f} |")
    print(
        f"  | rotto step(x, monodromy=True)  | {1e3 * best['rotto_monodromy']:6.2f} | "
        f"{best['rotto_monodromy'] / best['reference']:12.2f} |"
    )
    print(
        f"  outputs agree to {agreement:.1e} (z), step times to {duration:.1e} s; rotto "
        f"{st.nfev} right-hand sides"
    )
    return {
        "x": np.asarray(x).tolist(),
        "rounds": mode.map_rounds,
        "tol": REF_TOL,
        "rotto_s": best["rotto"],
        "reference_s": best["reference"],
        "rotto_monodromy_s": best["rotto_monodromy"],
        "rounds_s": info["rounds_s"],
        "ratio": ratio,
        "monodromy_ratio": best["rotto_monodromy"] / best["rotto"],
        "rotto_nfev": st.nfev,
        "output_difference": agreement,
        "duration_difference_s": duration,
        "agree": bool(agreement < AGREEMENT_TOL and duration < AGREEMENT_TOL),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds and points")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results here")
    args = parser.parse_args(argv)
    mode = QUICK if args.quick else FULL
    env = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pin.__version__,
        "nproc": os.cpu_count(),
        "platform": platform.platform(),
        "load_average_start": list(os.getloadavg()),
    }
    print(
        f"rotto orbit benchmark: python {env['python']}, pinocchio {env['pinocchio']}, "
        f"{env['nproc']} CPUs, {'quick' if args.quick else 'full'} mode, load average "
        f"{env['load_average_start'][0]:.2f}"
    )
    t0 = time.perf_counter()
    out: dict[str, Any] = {"environment": env, "mode": {"quick": args.quick}}
    print(
        f"\n1. fixed point: compass gait at {SLOPE_DEG:g} deg, Newton from {GUESS.tolist()}, "
        f"exact vs fd monodromy ({mode.orbit_rounds} alternating rounds, min kept)"
    )
    out["fixed_point"] = fixed_point(mode)
    print(
        f"\n2. continuation: {mode.points} orbits in slope from {CONTINUATION_START_DEG:g} deg "
        f"(ds = ds_max = {CONTINUATION_DS:g})"
    )
    out["continuation"] = continuation(mode)
    print(
        f"\n3. step map vs the hand-written map at the {SLOPE_DEG:g} deg orbit "
        f"(rtol = atol = {REF_TOL:g}; {mode.map_rounds} interleaved rounds, min kept)"
    )
    x_orbit = np.array(out["fixed_point"]["exact"]["x"])
    out["step_map_vs_analytic"] = step_map_vs_analytic(mode, x_orbit)
    fp, co, sm = out["fixed_point"], out["continuation"], out["step_map_vs_analytic"]
    e, f = fp["exact"], fp["fd"]
    bif = ", ".join(f"{b['kind']} at {b['slope_deg']:.4f} deg" for b in co["bifurcations"])
    if mode.full:
        cont_verdict = "met" if co["goal_met"] else "NOT met"
    else:
        cont_verdict = (
            f"not judged (quick mode: {co['points']} points, the goal is for {FULL_POINTS})"
        )
    goals = {
        "fixed_point": (
            f"exact monodromy {fp['speedup']:.1f}x faster than fd ({e['wall_s']:.3f} vs "
            f"{f['wall_s']:.3f} s; {e['steps']} vs {f['steps']} steps, {e['iterations']} vs "
            f"{f['iterations']} Newton iterations); multipliers within {e['multiplier_error']:.1e} "
            f"vs {f['multiplier_error']:.1e} of the reference (resolved to "
            f"{fp['reference']['multiplier_resolution']:.1e}), x within {e['x_error']:.1e} vs "
            f"{f['x_error']:.1e} (resolved to {fp['reference']['x_resolution']:.1e}): accuracy "
            f"{'equal or better' if fp['accuracy_equal_or_better'] else 'WORSE'}; vs goal >= "
            f"{GOAL_EXACT_SPEEDUP}x at equal or better accuracy: "
            f"{'met' if fp['goal_met'] else 'NOT met'}"
        ),
        "continuation": (
            f"{co['points']} orbits from {co['start_deg']:g} to {co['end_deg']:.2f} deg in "
            f"{co['wall_s']:.1f} s ({co['wall_in_monodromy_steps']:.0f} times one step with its "
            f"monodromy, {co['steps']} steps; {bif or 'no bifurcation'}) vs goal < "
            f"{GOAL_CONTINUATION_S:g} s for {FULL_POINTS}: {cont_verdict}"
        ),
        "step_map": (
            f"rotto's step map {sm['ratio']:.2f}x the hand-written map's time "
            f"({1e3 * sm['rotto_s']:.1f} vs {1e3 * sm['reference_s']:.1f} ms; with the exact "
            f"monodromy {sm['monodromy_ratio']:.1f}x its own); outputs agree to "
            f"{sm['output_difference']:.1e}, step times to {sm['duration_difference_s']:.1e} s "
            f"vs {AGREEMENT_TOL:g}: {'agree' if sm['agree'] else 'DISAGREE'}"
        ),
    }
    out["goals"] = goals
    elapsed = time.perf_counter() - t0
    env["load_average_end"] = list(os.getloadavg())
    print("\nGoals:")
    for text in goals.values():
        print(f"  {text}")
    print(
        f"benchmark wall time {elapsed:.1f} s (load average {env['load_average_end'][0]:.2f} "
        "at the end)"
    )
    out["elapsed_s"] = elapsed
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=float) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
