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
  under the energy feedback (2.44)-(2.46)
  (:func:`walking.oscillators.vlp.controllers.run_energy_feedback`:
  the slide is a coordinate, held still between the switches at ``phi = 0`` and
  ``phi' = 0``, where it jumps with (2.12)); the baseline integrates the point-mass
  pendulum's two coordinates with the same law object;
* for comparison, one-DOF systems with impacts: ``vlp-relay`` (the relay (2.39), the
  length is a parameter, not a coordinate) and ``frontal-blocked`` (the body welded, the
  rigid rocking-block impact law, Fig. 4.5);
* and a two-DOF system without impacts: ``dp-speed-gradient`` (the double pendulum (3.17)
  under the speed-gradient law (3.15); the baseline integrates (3.3)-(3.5) with the same
  controller object).

And the five-DOF walk, its own goal (the issue: five-mass walking on rigid ground >= 20x
real time, with the same walk's analytic baseline in the same run as the ratio to beat):

* ``five-mass-walk`` (5 DOF, touchdowns and knee strikes): the nominal walk of
  :class:`walking.walkers.sagittal.walk.Walker` (``Walker(1.0)``: the thesis's law, 1 J set point)
  from standing, 10 s (``--quick``: 3 s), at the walk's own integrator and tolerances
  (``WALK_METHOD``, ``WALK_TOL``: RK45 at 1e-7). rotto is
  :func:`rotto_dyn.hybrid.simulate` on the walker's mode (the simulation alone, in one
  piece); also timed in the same rounds, ``rotto_run``, the whole ``Walker.run`` (the
  simulation in 1 s pieces, then its metrics: the ground-force check over every sample,
  the steps, the energy). The baseline integrates the hand-written five-link Lagrangian
  model and impact (:class:`rotto_dyn.analytic.five_mass.FiveMassReference`) under the
  same controller object, the touchdown and knee-strike guards and resets written out
  (:func:`five_mass_walk_baseline`). The two must land the same touchdowns, the last
  within :data:`TOUCHDOWN_ATOL` (printed, and in the JSON under ``check``).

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
from walking.oscillators.vlp.controllers import EnergyFeedback, run_energy_feedback  # noqa: E402
from walking.oscillators.vlp.relay import run_relay  # noqa: E402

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
WALK_T_END, WALK_T_END_QUICK = 10.0, 3.0
"""[s] the five-mass walk's duration (``--quick``: the short one)"""
WALK_SETPOINT = 1.0
"""[J] the nominal walk's energy set point (``Walker(1.0)``)"""
TOUCHDOWN_ATOL = 1e-4
"""[s] the five-mass walk's last touchdown, rotto against the baseline: the two agree when
they count the same touchdowns and the last ones are this close"""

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
    from walking.oscillators.double_pendulum.controllers import SpeedGradientControl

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
    from walking.oscillators.double_pendulum.controllers import SpeedGradientControl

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
    from walking.oscillators.frontal.scenarios import frontal_modes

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
    from walking.oscillators.frontal.scenarios import PHI0, _pd_modes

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
    slide held (``l'' = 0``), and the switches of
    :func:`walking.oscillators.vlp.controllers.feedback_modes`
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


# ------------------------------------------------------------------ five-mass walk
def _walk_settings() -> SimulationSettings:
    """The settings :meth:`walking.walkers.sagittal.walk.Walker.run` walks with."""
    from walking.walkers.sagittal.walk import WALK_METHOD, WALK_TOL

    return SimulationSettings(
        dt_log=2e-3, rtol=WALK_TOL, atol=WALK_TOL, max_events=100_000, method=WALK_METHOD
    )


def five_mass_walk_rotto(
    walker: Any, t_end: float, times: list[float] | None = None, status: list[str] | None = None
) -> tuple[int, float]:
    """The simulation of the nominal walk alone: :func:`rotto_dyn.hybrid.simulate` on the
    walker's mode from :meth:`~walking.walkers.sagittal.walk.Walker.standing`, in one piece, with
    :meth:`~walking.walkers.sagittal.walk.Walker.run`'s settings. The touchdown times are put in
    ``times``, the run's status in ``status``."""
    from walking.walkers.sagittal.walk import MODE

    q, v, z = walker.standing()
    log = simulate(walker.modes, MODE, q, v, t_end, z, _walk_settings())
    if times is not None:
        times[:] = [e.t for e in log.events if e.guard == "touchdown"]
    if status is not None:
        status[:] = [log.status]
    return len(log.events), float(log.t[-1])


def five_mass_walk_run(
    walker: Any, t_end: float, times: list[float] | None = None, status: list[str] | None = None
) -> tuple[int, float]:
    """The whole :meth:`walking.walkers.sagittal.walk.Walker.run`: the simulation in pieces of
    :data:`~walking.walkers.engines.CHUNK`, then the metrics (the ground-force check over
    every sample, the steps, the energy, the torques)."""
    res = walker.run(t_end)
    if times is not None:
        times[:] = [float(t) for t in res.step_times]
    if status is not None:
        status[:] = [res.status]
    return len(res.log.events), float(res.log.t[-1])


def five_mass_walk_baseline(
    walker: Any, t_end: float, times: list[float] | None = None
) -> tuple[int, float]:
    """The same walk on the hand-written Lagrangian model
    (:class:`rotto_dyn.analytic.five_mass.FiveMassReference`: ``rhs`` and the impact with
    the support swap), ``y = [q, v, z]``, driven by the walker's own controller object with
    the knees' stops (:func:`~walking.walkers.sagittal.walk.knee_stops`) added, the same integrator
    and tolerances. The guards and resets of ``Walker._mode`` written out:

    * touchdown, ``z_F + max(0, ARM l - x_F)`` crossing down (``F`` the swing foot, ``l``
      the leg, the reference's hip height standing): the impact, then the stance knee's stop
      (:func:`_knee_stop`), the controller's states swapped and updated for the step;
    * knee strike, the stance knee ``-q1`` or the swing knee ``q4`` crossing down through
      :data:`~walking.walkers.sagittal.walk.STRIKE_ARM` (once bent): that knee set straight and its
      rate zeroed by the inelastic projection.

    Where two guards cross in one step the first in that order fires, as in
    :func:`rotto_dyn.hybrid.simulate`. The fall guards are left out: the benchmark's walk
    does not fall (:func:`five_mass_walk_rotto` reports its status). The touchdown times
    are put in ``times``."""
    from rotto_dyn.analytic.five_mass import FiveMassReference
    from walking.walkers.sagittal.controller import swap_states
    from walking.walkers.sagittal.walk import ARM, STRIKE_ARM, WALK_METHOD, WALK_TOL, knee_stops

    ref, ctrl = FiveMassReference(), walker.controller
    sgn = walker.direction
    armed = ARM * float(ref.hip(np.zeros(5))[1])
    nz = ctrl.n_states

    def f(t: float, y: np.ndarray) -> np.ndarray:
        q, v, z = y[:5], y[5:10], y[10:]
        tau = ctrl.torque(t, q, v, z) + knee_stops(t, q, v)
        dz = ctrl.dz(t, q, v, z) if nz else z
        return np.concatenate([v, ref.rhs(q, v, tau), dz])

    def touchdown(_t: float, y: np.ndarray) -> float:
        x, height = ref.swing_foot(y[:5])
        return float(height + max(0.0, armed - sgn * x))

    def stance_knee(_t: float, y: np.ndarray) -> float:
        return float(-y[1]) - STRIKE_ARM

    def swing_knee(_t: float, y: np.ndarray) -> float:
        return float(y[4]) - STRIKE_ARM

    guards = (touchdown, stance_knee, swing_knee)
    for g in guards:
        g.terminal = True  # type: ignore[attr-defined]
        g.direction = -1.0  # type: ignore[attr-defined]
    q, v, z = walker.standing()
    y, t, events = np.concatenate([q, v, z]), 0.0, 0
    while t < t_end:
        sol = solve_ivp(
            f, (t, t_end), y, method=WALK_METHOD, rtol=WALK_TOL, atol=WALK_TOL, events=guards
        )
        if sol.status == -1:
            raise RuntimeError(f"five-mass baseline: integration failed at t = {t}: {sol.message}")
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 0:
            break
        fired = next(i for i, te in enumerate(sol.t_events) if te.size)
        q, v, z = y[:5], y[5:10], y[10:]
        if fired == 0:
            q, v = ref.impact(q, v)
            v = _knee_stop(ref, q, v, 1)
            z = ctrl.step_update(t, swap_states(z, ctrl.n_lag))
            if times is not None:
                times.append(t)
        else:
            j = (1, 4)[fired - 1]
            q = q.copy()
            q[j] = 0.0
            v = _knee_stop(ref, q, v, j)
        y = np.concatenate([q, v, z])
        events += 1
    return events, t


def _knee_stop(ref: Any, q: np.ndarray, v: np.ndarray, j: int) -> np.ndarray:
    """:func:`walking.walkers.sagittal.walk.knee_stop` on the reference's mass matrix: knee ``j``
    (1 stance, 4 swing) within :data:`~walking.walkers.sagittal.walk.KNEE_STOP_TOL` of straight or
    beyond, moving into hyper-extension (``+q1``, ``-q4``), loses its rate to an impulsive
    moment at the knee: ``v+ = v - M^-1 e_j v_j / (M^-1)_jj``."""
    from walking.walkers.sagittal.walk import KNEE_STOP_TOL

    sign = 1.0 if j == 1 else -1.0
    if sign * q[j] < -KNEE_STOP_TOL or sign * v[j] <= 0.0:
        return v
    Minv_e = np.linalg.solve(ref.mass_matrix(q), np.eye(5)[j])
    return np.asarray(v - Minv_e * (v[j] / Minv_e[j]))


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
    extra: tuple[tuple[str, Run], ...] = ()
    """further variants timed in the same rounds, by name (``rotto_run``: a whole run)"""
    check: Callable[[], dict[str, Any]] | None = None
    """after the rounds: how the variants' last runs agree (printed, and in the JSON)"""
    goal_realtime: float | None = None
    """the family's own goal [simulated s / wall s], judged on rotto's time"""

    @property
    def goal_applies(self) -> bool:
        """The issue's goal is for two-DOF systems with impacts."""
        return self.dof == 2 and self.impacts


def five_mass_walk_family(t_end: float) -> Family:
    """``five-mass-walk``: the nominal walk of ``Walker(1.0)`` from standing on rigid ground,
    ``t_end`` [s]; rotto's simulation alone, the baseline, and the whole ``Walker.run``
    (``rotto_run``), all on one walker (built here, not timed: its controller drives the
    baseline too). The check compares the touchdowns of the last runs."""
    from walking.walkers.sagittal.walk import Walker

    walker = Walker(WALK_SETPOINT)
    ours: list[float] = []
    base: list[float] = []
    whole: list[float] = []
    status: list[str] = []
    run_status: list[str] = []

    def baseline() -> tuple[int, float]:
        base.clear()
        return five_mass_walk_baseline(walker, t_end, base)

    def check() -> dict[str, Any]:
        same = len(ours) == len(base) > 0
        last = ours[-1] - base[-1] if same else None
        return {
            "touchdowns": len(ours),
            "baseline_touchdowns": len(base),
            "run_touchdowns": len(whole),
            "last_touchdown_s": ours[-1] if ours else None,
            "last_touchdown_diff_s": last,
            "max_touchdown_diff_s": max(abs(a - b) for a, b in zip(ours, base, strict=True))
            if same
            else None,
            "run_last_touchdown_diff_s": whole[-1] - ours[-1] if ours and whole else None,
            "status": status[0],
            "run_status": run_status[0],
            "agree": last is not None and abs(last) <= TOUCHDOWN_ATOL and status[0] == "completed",
        }

    return Family(
        "five-mass-walk",
        5,
        True,
        lambda: five_mass_walk_rotto(walker, t_end, ours, status),
        baseline,
        extra=(("rotto_run", lambda: five_mass_walk_run(walker, t_end, whole, run_status)),),
        check=check,
        goal_realtime=GOAL_REALTIME,
    )


def families(t_end: float, walk_t_end: float = WALK_T_END) -> list[Family]:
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
        five_mass_walk_family(walk_t_end),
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
    walk_t_end = WALK_T_END_QUICK if args.quick else WALK_T_END
    load_start = _load()
    print(
        f"hybrid simulation, {t_end} s simulated (frontal-pd {min(t_end, PD_T_END)} s, "
        f"five-mass-walk {walk_t_end} s), rounds interleaved rotto/baseline, best of {rounds}; "
        f"python {platform.python_version()}; load average {load_start}"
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
    fams = families(t_end, walk_t_end)
    for fam in fams:
        res = interleaved({"rotto": fam.rotto, "baseline": fam.baseline, **dict(fam.extra)}, rounds)
        r, b = res["rotto"], res["baseline"]
        row: dict[str, Any] = {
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
        for name, _ in fam.extra:
            x = res[name]
            row |= {
                f"{name}_s": x["best_s"],
                f"{name}_wall_s": x["wall_s"],
                f"{name}_simulated_s": x["simulated_s"],
                f"{name}_events": x["events"],
                f"{name}_realtime": x["realtime"],
            }
        if fam.check is not None:
            row["check"] = fam.check()
        if fam.goal_realtime is not None:
            row["goal_realtime"] = fam.goal_realtime
            row["goal_met"] = r["realtime"] >= fam.goal_realtime
        rows.append(row)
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
    for row in rows:
        if "rotto_run_s" in row:
            print(
                f"{row['family']}: the whole Walker.run (the simulation in pieces, then the "
                f"metrics) {row['rotto_run_s']:.3f} s, {row['rotto_run_realtime']:.1f}x real "
                f"time, {row['rotto_run_events']} events, rotto run/baseline time "
                f"{row['rotto_run_s'] / row['baseline_s']:.2f}"
            )
        if "check" in row and row["family"] == "five-mass-walk":
            print(_walk_agreement(row["check"]))
        if "goal_met" in row:
            print(
                f"goal >= {row['goal_realtime']:g}x real time, {row['family']} "
                f"({row['dof']} DOF, impacts): {row['rotto_realtime']:.1f}x (the simulation; "
                f"the whole run {row.get('rotto_run_realtime', math.nan):.1f}x; the baseline "
                f"{row['baseline_realtime']:.1f}x, rotto/baseline time {row['ratio']:.2f}): "
                f"{'met' if row['goal_met'] else 'NOT met'}"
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


def _walk_agreement(c: dict[str, Any]) -> str:
    """The five-mass walk's check (:func:`five_mass_walk_family`) in one line."""
    if c["last_touchdown_diff_s"] is None:
        return (
            f"five-mass-walk: rotto and the baseline DISAGREE: {c['touchdowns']} touchdowns "
            f"against {c['baseline_touchdowns']} (rotto {c['status']})"
        )
    return (
        f"five-mass-walk: {c['touchdowns']} touchdowns in both (Walker.run: "
        f"{c['run_touchdowns']}), the last at {c['last_touchdown_s']:.4f} s, rotto - baseline "
        f"{c['last_touchdown_diff_s']:.2e} s (largest over all {c['max_touchdown_diff_s']:.2e}"
        f" s; Walker.run - rotto {c['run_last_touchdown_diff_s']:.2e} s); within "
        f"{TOUCHDOWN_ATOL:g} s and no fall (rotto {c['status']}, Walker.run "
        f"{c['run_status']}): {'agree' if c['agree'] else 'DISAGREE'}"
    )


def _load() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


if __name__ == "__main__":
    sys.exit(main())
