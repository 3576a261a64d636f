"""Hybrid simulation speed: simulated seconds per wall second, rotto vs a plain loop.

For each scenario family the same motion is run twice in one process, interleaved over a
few rounds (the machine is shared and noisy; the minimum is kept):

* rotto: :func:`rotto_dyn.hybrid.simulate` on the Pinocchio models (ABA, impact map);
* baseline: ``scipy.integrate.solve_ivp`` with the analytic model of the thesis, the same
  events and resets written out by hand, the same integrator (DOP853) and tolerances.

Families: ``vlp-relay`` (variable-length pendulum under the swing law (2.39), 2 length
switches per half period), ``frontal-impacts`` (the frontal mechanism with its pelvis
joint blocked, rocking from foot to foot with a perfectly inelastic impact at each
change of support, Fig. 4.5) and ``dp-speed-gradient`` (the double pendulum (3.17) under
the speed-gradient law (3.15), no events; the baseline integrates (3.3)-(3.5) with the same
controller object). Goal of the issue: >= 20x real time for two-DOF systems with
impacts.

    python bench/simulation.py [--quick] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

_HERE = str(Path(__file__).resolve().parent)
sys.path[:] = [p for p in sys.path if p not in ("", _HERE)]

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from rotto_dyn.hybrid import Mode, SimulationSettings, simulate  # noqa: E402
from rotto_dyn.model import load_model  # noqa: E402
from rotto_dyn.params import gravity, parameters  # noqa: E402
from walking.vlp.relay import run_relay  # noqa: E402

RTOL = ATOL = 1e-10


# ------------------------------------------------------------------ baselines (analytic)
def vlp_relay_baseline(phi0: float, t_end: float) -> int:
    """(2.7) with l constant between switches, (2.12) at the switches; returns events."""
    p = parameters("vlp")
    l_min, l_max, g = p["l_min"], p["l_max"], gravity()
    t, x, length, events = 0.0, np.array([phi0, -1e-12 * math.copysign(1, phi0)]), l_max, 0
    while t < t_end:

        def f(_t: float, y: np.ndarray, length: float = length) -> np.ndarray:
            return np.array([y[1], -g / length * math.sin(y[0])])

        def guard(_t: float, y: np.ndarray, length: float = length) -> float:
            return float(y[0] if length == l_max else y[1])

        guard.terminal = True  # type: ignore[attr-defined]
        sol = solve_ivp(f, (t, t_end), x, method="DOP853", rtol=RTOL, atol=ATOL, events=guard)
        t, x = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 1:
            new = l_min if length == l_max else l_max
            x[1] *= (length / new) ** 2
            length = new
            events += 1
    return events


def frontal_blocked_baseline(phi0: float, t_end: float, times: list[float] | None = None) -> int:
    """The welded mechanism as one rigid body rocking on its feet: (3.49) with alpha fixed
    (the body welded upright), and at each change of support the angular momentum about
    the striking foot conserved: ``phi'+ = phi'- (I_c + m (C-F).(C-O)) / (I_c + m |C-F|^2)``."""
    p = parameters("frontal")
    g = gravity()
    m1, m2, ob, oc, rho = p["m1"], p["m2"], p["OB"], p["OC"], p["BD"]
    g0, g1 = p["gamma0"], p["gamma1"]
    half, height = ob * math.sin(g1), ob * math.cos(g1)
    # in the lower part's frame (y lateral, z up), origin B
    c1 = np.array([-half + oc * math.sin(g0), -height + oc * math.cos(g0)])
    c2 = np.array([0.0, rho])
    m = m1 + m2
    c = (m1 * c1 + m2 * c2) / m
    i1 = p["I_O"] - m1 * oc**2
    i_c = i1 + m1 * float((c1 - c) @ (c1 - c)) + p["J2"] + m2 * float((c2 - c) @ (c2 - c))
    feet = {+1: np.array([-half, -height]), -1: np.array([half, -height])}  # right, left
    rho_imp = {}
    for s in (+1, -1):
        o, fo = feet[s], feet[-s]
        rho_imp[s] = (i_c + m * float((c - fo) @ (c - o))) / (i_c + m * float((c - fo) @ (c - fo)))
    t, x, side, events = 0.0, np.array([phi0, 0.0]), +1, 0
    while t < t_end:
        r = c - feet[side]  # CoM from the stance foot, lower-part frame
        i_o = i_c + m * float(r @ r)

        def f(_t: float, y: np.ndarray, r: np.ndarray = r, i_o: float = i_o) -> np.ndarray:
            # gravity moment about the foot for the body turned by phi about +x
            ca, sa = math.cos(y[0]), math.sin(y[0])
            ry = ca * r[0] - sa * r[1]
            return np.array([y[1], -m * g * ry / i_o])

        def guard(_t: float, y: np.ndarray, side: int = side) -> float:
            return float(y[0]) * side  # both feet down at phi = 0

        guard.terminal = True  # type: ignore[attr-defined]
        guard.direction = -1  # type: ignore[attr-defined]
        sol = solve_ivp(f, (t, t_end), x, method="DOP853", rtol=RTOL, atol=ATOL, events=guard)
        t, x = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 1:
            x[1] *= rho_imp[side]
            side = -side
            events += 1
            if times is not None:
                times.append(t)
            if events > 2000:
                break
    return events


def dp_speed_gradient_baseline(q0: np.ndarray, t_end: float) -> int:
    """(3.3)-(3.5) in closed form (``TwoLinkPendulum``) driven by the same controller."""
    from rotto_dyn.analytic.lagrangian import TwoLinkPendulum
    from walking.double_pendulum.controllers import SpeedGradientControl

    ref = TwoLinkPendulum.double_pendulum("double_pendulum")
    ctrl = SpeedGradientControl(ref, 0.1, lambda t: 6.0)
    z = np.zeros(0)

    def f(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:2], y[2:]
        return np.concatenate([v, ref.aba(q, v, ctrl.torque(t, q, v, z))])

    solve_ivp(
        f, (0.0, t_end), np.concatenate([q0, np.zeros(2)]), method="DOP853", rtol=RTOL, atol=ATOL
    )
    return 0


def dp_speed_gradient_rotto(q0: np.ndarray, t_end: float) -> int:
    from rotto_dyn.analytic.lagrangian import TwoLinkPendulum
    from walking.double_pendulum.controllers import SpeedGradientControl

    ctrl = SpeedGradientControl(
        TwoLinkPendulum.double_pendulum("double_pendulum"), 0.1, lambda t: 6.0
    )
    mode = Mode("dp", load_model("double_pendulum"), controller=ctrl)
    log = simulate(
        {"dp": mode},
        "dp",
        q0,
        np.zeros(2),
        t_end,
        settings=SimulationSettings(rtol=RTOL, atol=ATOL),
    )
    return len(log.events)


# ------------------------------------------------------------------ rotto
def frontal_blocked_rotto(phi0: float, t_end: float) -> int:
    from walking.frontal.scenarios import frontal_modes

    log = simulate(
        frontal_modes(blocked=True),
        "right",
        np.array([phi0]),
        np.zeros(1),
        t_end,
        settings=SimulationSettings(rtol=RTOL, atol=ATOL, zeno_events=10**9, max_events=2000),
    )
    return len(log.events)


def best_of(fn: Callable[[], int], rounds: int) -> tuple[float, int]:
    best, events = math.inf, 0
    for _ in range(rounds):
        t0 = time.perf_counter()
        events = fn()
        best = min(best, time.perf_counter() - t0)
    return best, events


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args(argv)
    t_end, rounds = (2.0, 1) if args.quick else (10.0, 3)
    phi_vlp, phi_fr, q_dp = -0.1, math.radians(3.0), np.array([0.3, 0.0])
    cases = [
        (
            "vlp-relay",
            lambda: len(run_relay("swing", phi_vlp, t_end).events),
            lambda: vlp_relay_baseline(phi_vlp, t_end),
        ),
        (
            "frontal-impacts",
            lambda: frontal_blocked_rotto(phi_fr, t_end),
            lambda: frontal_blocked_baseline(phi_fr, t_end),
        ),
        (
            "dp-speed-gradient",
            lambda: dp_speed_gradient_rotto(q_dp, t_end),
            lambda: dp_speed_gradient_baseline(q_dp, t_end),
        ),
    ]
    print(
        f"hybrid simulation, {t_end} s simulated, best of {rounds}; python "
        f"{platform.python_version()}; goal >= 20x real time (two-DOF with impacts)"
    )
    print(
        "| family          | rotto s | rotto x real time | events | baseline s | "
        "baseline x real time | events | rotto/baseline time |"
    )
    print(
        "|-----------------|--------:|------------------:|-------:|-----------:|"
        "---------------------:|-------:|--------------------:|"
    )
    rows = []
    for name, rotto, base in cases:
        tr, er = best_of(rotto, rounds)
        tb, eb = best_of(base, rounds)
        rows.append(
            {
                "family": name,
                "simulated_s": t_end,
                "rotto_s": tr,
                "rotto_events": er,
                "baseline_s": tb,
                "baseline_events": eb,
                "rotto_realtime": t_end / tr,
                "baseline_realtime": t_end / tb,
                "ratio": tr / tb,
            }
        )
        print(
            f"| {name:15s} | {tr:7.3f} | {t_end / tr:17.1f} | {er:6d} | {tb:10.3f} | "
            f"{t_end / tb:20.1f} | {eb:6d} | {tr / tb:19.2f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps({"quick": args.quick, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
