"""Hybrid simulation speed: simulated seconds per wall second, rotto vs a plain loop.

For each family the same motion is run by two variants in one process, interleaved: the
rounds alternate rotto, baseline, rotto, baseline, ... so that the shared machine's noise
hits both alike; the minimum wall time of each variant is kept (all are in the JSON):

* rotto: :func:`rotto_dyn.hybrid.simulate` on the Pinocchio models (ABA, impact map);
* baseline: ``scipy.integrate.solve_ivp`` on the thesis's analytic model, the events and
  resets written out by hand, the same integrator (DOP853) and tolerances.

The real-time factor is simulated seconds / wall seconds. Families, two-DOF with impacts
first (the goal of the issue: >= 20x real time for two-DOF systems with impacts):

* ``frontal-pd`` (2 DOF, impacts): the frontal mechanism with its body held by the PD loop
  and torque lag (the modes of scenario ``frontal-pd``, Fig. 4.8, its tolerances); the
  baseline is the independent analytic simulator :mod:`rotto_dyn.analytic.frontal`
  (reading A, equations (3.49)-(3.50), the exact impact map). 1.5 s: the nine impacts
  before they start to accumulate (there rotto ends "zeno" while the reference enters
  double support, so the two stop counting alike);
* ``vlp-feedback`` (2 DOF, slide jumps): the variable-length pendulum ``q = [phi, l]``
  under the energy feedback (2.44)-(2.46) (:func:`walking.vlp.controllers.run_energy_feedback`:
  the slide is a coordinate, held still between the switches at ``phi = 0`` and
  ``phi' = 0``, where it jumps with (2.12)); the baseline integrates the point-mass
  pendulum's two coordinates with the same law object;
* for comparison, one-DOF systems with impacts: ``vlp-relay`` (the relay (2.39), the
  length is a parameter, not a coordinate) and ``frontal-blocked`` (the body welded, the
  rigid rocking-block impact law, Fig. 4.5);
* and a two-DOF system without impacts: ``dp-speed-gradient`` (the double pendulum (3.17)
  under the speed-gradient law (3.15); the baseline integrates (3.3)-(3.5) with the same
  controller object).

Also timed, once each: the short runs of the VLP scenarios (``run_scenario(name,
short=True)``), whose budget (< 5 s each, so the test suite stays fast) is checked here
rather than in the tests.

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
from typing import Any, NamedTuple

_HERE = str(Path(__file__).resolve().parent)
sys.path[:] = [p for p in sys.path if p not in ("", _HERE)]

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from rotto_dyn.analytic import frontal as frontal_reference  # noqa: E402
from rotto_dyn.hybrid import Mode, SimulationSettings, simulate  # noqa: E402
from rotto_dyn.model import load_model  # noqa: E402
from rotto_dyn.params import gravity, parameters  # noqa: E402
from walking.vlp.controllers import EnergyFeedback, run_energy_feedback  # noqa: E402
from walking.vlp.relay import run_relay  # noqa: E402

RTOL = ATOL = 1e-10
"""tolerances of the families that run at the simulator's defaults"""
PD_RTOL, PD_ATOL = 1e-8, 1e-9
"""scenario ``frontal-pd``'s tolerances (the torque lag makes 1e-10 needlessly slow)"""
PD_T_END = 1.5
"""[s] the PD-held mechanism's nine impacts before they accumulate (module docstring)"""
GOAL_REALTIME = 20.0
"""the issue's goal for two-DOF systems with impacts [simulated s / wall s]"""
SHORT_SCENARIO_BUDGET_S = 5.0
"""wall-clock budget of one short VLP scenario run [s] (the test suite runs them all)"""

Run = Callable[[], tuple[int, float]]
"""a timed variant: returns (events, simulated seconds)"""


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


def frontal_pd_rotto(t_end: float) -> tuple[int, float]:
    """Scenario ``frontal-pd``'s modes, released at 3 deg at rest in the right stance."""
    from walking.frontal.scenarios import PHI0, _pd_modes

    log = simulate(
        _pd_modes(),
        "right",
        np.array([PHI0, 0.0]),
        np.zeros(2),
        t_end,
        z0=np.zeros(2),
        settings=SimulationSettings(rtol=PD_RTOL, atol=PD_ATOL),
    )
    return len(log.events), float(log.t[-1])


def frontal_pd_baseline(t_end: float) -> tuple[int, float]:
    """The analytic reference (3.49)-(3.50) with the exact impact map, same tolerances."""
    run = frontal_reference.simulate(
        "A_exact_mirror", "pd", t_end=t_end, rtol=PD_RTOL, atol=PD_ATOL
    )
    return len(run.impacts), run.t_end


def _vlp_law() -> tuple[EnergyFeedback, float]:
    """The law of the VLP scenarios (gain 2 /J) and the set point [J, zero at O]: the
    energy of the free swing of 0.7 rad at mid-stroke (scenario ``vlp-friction``'s)."""
    p = parameters("vlp")
    law = EnergyFeedback(p["l_min"], p["l_max"], 2.0)
    m, g = p["mass"], gravity()
    return law, -m * g * law.x0 + m * g * law.x0 * (1.0 - math.cos(0.7))


def vlp_feedback_rotto(phi0: float, t_end: float) -> tuple[int, float]:
    law, Hs = _vlp_law()
    log = run_energy_feedback(load_model("vlp"), law, lambda t: Hs, phi0, t_end)
    return len(log.events), float(log.t[-1])


def vlp_feedback_baseline(
    phi0: float, t_end: float, times: list[float] | None = None
) -> tuple[int, float]:
    """The point mass on a slide, ``y = [phi, l, phi', l']``: (2.7) for ``phi`` with the
    slide held (``l'' = 0``), and the switches of :func:`walking.vlp.controllers.feedback_modes`
    written out: at ``phi = 0`` ("outward") and at ``phi' = 0`` ("inward") the slide jumps to
    (2.44)-(2.46) for the energy before the switch, ``phi'`` scaled by (2.12). The switch
    times are appended to ``times`` (tests/test_bench.py compares them with rotto's)."""
    p = parameters("vlp")
    m, g = p["mass"], gravity()
    law, Hs = _vlp_law()

    def energy(y: np.ndarray) -> float:
        return 0.5 * m * ((y[1] * y[2]) ** 2 + y[3] ** 2) - m * g * y[1] * math.cos(y[0])

    def f(_t: float, y: np.ndarray) -> np.ndarray:
        return np.array([y[2], y[3], -(2.0 * y[3] * y[2] + g * math.sin(y[0])) / y[1], 0.0])

    l0 = law.length(energy(np.array([phi0, law.x0, 0.0, 0.0])), Hs, outward=False)
    y = np.array([phi0, l0, -1e-12 * math.copysign(1.0, phi0), 0.0])
    t, mode, events = 0.0, "inward", 0
    while t < t_end:

        def guard(_t: float, y: np.ndarray, mode: str = mode) -> float:
            return float(y[0] if mode == "inward" else y[2])

        guard.terminal = True  # type: ignore[attr-defined]
        sol = solve_ivp(f, (t, t_end), y, method="DOP853", rtol=RTOL, atol=ATOL, events=guard)
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 1:
            mode = "outward" if mode == "inward" else "inward"
            l_new = law.length(energy(y), Hs, outward=mode == "outward")
            y[2] *= (y[1] / l_new) ** 2
            y[1], y[3] = l_new, 0.0
            events += 1
            if times is not None:
                times.append(t)
    return events, t


def interleaved(variants: dict[str, Run], rounds: int) -> dict[str, dict[str, Any]]:
    """Run the variants in turn, ``rounds`` times (A, B, A, B, ...); per variant the wall
    times [s], the best, and the events and simulated seconds of its last run."""
    out: dict[str, dict[str, Any]] = {k: {"wall_s": []} for k in variants}
    for _ in range(rounds):
        for name, run in variants.items():
            t0 = time.perf_counter()
            events, simulated = run()
            out[name]["wall_s"].append(time.perf_counter() - t0)
            out[name]["events"], out[name]["simulated_s"] = events, simulated
    for r in out.values():
        r["best_s"] = min(r["wall_s"])
        r["realtime"] = r["simulated_s"] / r["best_s"]
    return out


class Family(NamedTuple):
    """A family timed by the bench (a NamedTuple, not a dataclass: tests/test_hybrid.py
    loads this file without registering it in ``sys.modules``)."""

    name: str
    dof: int
    impacts: bool
    rotto: Run
    baseline: Run

    @property
    def goal_applies(self) -> bool:
        """The issue's goal is for two-DOF systems with impacts."""
        return self.dof == 2 and self.impacts


def families(t_end: float) -> list[Family]:
    phi_vlp, phi_fr, q_dp = -0.1, math.radians(3.0), np.array([0.3, 0.0])

    def relay() -> tuple[int, float]:
        log = run_relay("swing", phi_vlp, t_end)
        return len(log.events), float(log.t[-1])

    return [
        Family(
            "frontal-pd",
            2,
            True,
            lambda: frontal_pd_rotto(min(t_end, PD_T_END)),
            lambda: frontal_pd_baseline(min(t_end, PD_T_END)),
        ),
        Family(
            "vlp-feedback",
            2,
            True,
            lambda: vlp_feedback_rotto(phi_vlp, t_end),
            lambda: vlp_feedback_baseline(phi_vlp, t_end),
        ),
        Family(
            "vlp-relay",
            1,
            True,
            relay,
            lambda: (vlp_relay_baseline(phi_vlp, t_end), t_end),
        ),
        Family(
            "frontal-blocked",
            1,
            True,
            lambda: (frontal_blocked_rotto(phi_fr, t_end), t_end),
            lambda: (frontal_blocked_baseline(phi_fr, t_end), t_end),
        ),
        Family(
            "dp-speed-gradient",
            2,
            False,
            lambda: (dp_speed_gradient_rotto(q_dp, t_end), t_end),
            lambda: (dp_speed_gradient_baseline(q_dp, t_end), t_end),
        ),
    ]


def short_scenarios(quick: bool) -> list[dict[str, Any]]:
    """Wall time of each short VLP scenario run, once (``--quick``: the first only)."""
    from walking import all_scenarios, run_scenario

    names = sorted(n for n in all_scenarios() if n.startswith("vlp-"))
    rows = []
    for name in names[:1] if quick else names:
        t0 = time.perf_counter()
        res = run_scenario(name, True)
        wall = time.perf_counter() - t0
        rows.append({"scenario": name, "wall_s": wall, "status": res.log.status})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args(argv)
    t_end, rounds = (2.0, 1) if args.quick else (10.0, 5)
    load_start = _load()
    print(
        f"hybrid simulation, {t_end} s simulated (frontal-pd {min(t_end, PD_T_END)} s), "
        f"rounds interleaved rotto/baseline, best of {rounds}; python "
        f"{platform.python_version()}; load average {load_start}"
    )
    print(
        "| family            | DOF | impacts | rotto s | rotto x real time | events "
        "| baseline s | baseline x real time | events | rotto/baseline time |"
    )
    print(
        "|-------------------|----:|---------|--------:|------------------:|-------:"
        "|-----------:|---------------------:|-------:|--------------------:|"
    )
    rows = []
    for fam in families(t_end):
        res = interleaved({"rotto": fam.rotto, "baseline": fam.baseline}, rounds)
        r, b = res["rotto"], res["baseline"]
        rows.append(
            {
                "family": fam.name,
                "dof": fam.dof,
                "impacts": fam.impacts,
                "simulated_s": r["simulated_s"],
                "rotto_s": r["best_s"],
                "rotto_wall_s": r["wall_s"],
                "rotto_events": r["events"],
                "baseline_s": b["best_s"],
                "baseline_wall_s": b["wall_s"],
                "baseline_simulated_s": b["simulated_s"],
                "baseline_events": b["events"],
                "rotto_realtime": r["realtime"],
                "baseline_realtime": b["realtime"],
                "ratio": r["best_s"] / b["best_s"],
                "goal_applies": fam.goal_applies,
            }
        )
        print(
            f"| {fam.name:17s} | {fam.dof:3d} | {'yes' if fam.impacts else 'no':7s} "
            f"| {r['best_s']:7.3f} | {r['realtime']:17.1f} | {r['events']:6d} "
            f"| {b['best_s']:10.3f} | {b['realtime']:20.1f} | {b['events']:6d} "
            f"| {r['best_s'] / b['best_s']:19.2f} |"
        )
    for row in rows:
        if row["goal_applies"]:
            met = row["rotto_realtime"] >= GOAL_REALTIME
            print(
                f"goal >= {GOAL_REALTIME:g}x real time, {row['family']} (2 DOF, impacts): "
                f"{row['rotto_realtime']:.1f}x: {'met' if met else 'NOT met'}"
            )
    scenarios = short_scenarios(args.quick)
    for sc in scenarios:
        ok = sc["wall_s"] < SHORT_SCENARIO_BUDGET_S
        print(
            f"short scenario {sc['scenario']}: {sc['wall_s']:.2f} s wall ({sc['status']}), "
            f"budget < {SHORT_SCENARIO_BUDGET_S:g} s: {'met' if ok else 'NOT met'}"
        )
    if args.json:
        doc = {
            "quick": args.quick,
            "rounds": rounds,
            "load_average_start": load_start,
            "load_average_end": _load(),
            "rows": rows,
            "short_scenarios": scenarios,
        }
        Path(args.json).write_text(json.dumps(doc, indent=2))
    return 0


def _load() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


if __name__ == "__main__":
    sys.exit(main())
