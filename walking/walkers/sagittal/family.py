"""The five-mass walk's gaits: the stride map's fixed point with the controller in the loop
(:func:`walk_cycle`, its Floquet multipliers) and the family of gaits over energy set points
(:func:`walk_family`), each continued from a walk of :class:`walking.walkers.sagittal.walk.Walker`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from rotto_dyn.hybrid import Mode, SimulationSettings, simulate
from rotto_dyn.multibody import Array
from rotto_dyn.orbit import StepError
from walking.orbits import NEUTRAL_TOL
from walking.walkers.sagittal.controller import SagittalController
from walking.walkers.sagittal.measures import MODE, WalkResult, _ground_violation, _truncated
from walking.walkers.sagittal.walk import WALK_METHOD, WALK_TOL, Walker
from walking.walkers.walker import WalkError

#: integration tolerance of the stride map (Newton stops at 100 times it; the differenced
#: monodromy's noise is about it over :data:`walking.orbits.FD_STEP`)
CYCLE_TOL = 1e-8


def walk_cycle(walker: Walker, result: WalkResult, tolerance: float = CYCLE_TOL) -> dict[str, Any]:
    """The stride map's fixed point and Floquet multipliers at the walk's last set point,
    with the controller in the loop (the map from right after one touchdown to right after
    the next), from the run's state right after its last touchdown: :func:`walk_family` at
    that one set point, as ``periodic_orbit`` (found and orbitally stable) and ``orbit``
    (the figures :func:`walking.orbits.describe` prints)."""
    if result.step_times.size < 3:
        return {
            "periodic_orbit": False,
            "orbit": {"converged": False, "message": "fewer than 3 steps"},
        }
    row = walk_family(walker, result, [float(walker.schedule.values[-1])], tolerance, 0.0)[0]
    orbit = {k: v for k, v in row.items() if k != "setpoint_J"}
    if row.get("converged"):
        rho = row["spectral_radius"]
        orbit.update(
            stable=rho < 1.0 - NEUTRAL_TOL,
            neutral=abs(rho - 1.0) <= NEUTRAL_TOL,
            margin=1.0 - rho,
            method="fd",
            section="touchdown",
        )
    return {"periodic_orbit": bool(orbit.get("stable", False)), "orbit": orbit}


def cycle_walker(walker: Walker, setpoint: float) -> tuple[SagittalController, Mode]:
    """The walker's controller and mode with the set point held at ``setpoint`` [J]."""
    ctrl = SagittalController(walker.stance, walker.constraint, lambda t: setpoint, walker.params)
    return ctrl, walker._mode(ctrl)


def walk_family(
    walker: Walker,
    result: WalkResult,
    setpoints: Sequence[float],
    tolerance: float = CYCLE_TOL,
    settle: float = 8.0,
) -> list[dict[str, Any]]:
    """The family of gaits over ``setpoints`` [J] (the thesis law's or ours, as the walker's
    parameters say): at each set point in turn the walk goes on from the last gait's state
    for ``settle`` seconds with that set point held, and the stride map's fixed point is
    found by Newton from its last touchdown (Newton from the neighbour's fixed point alone
    fails already 0.2 J away: the knee strikes come and go along the family and the map is
    only piecewise smooth). Per set point: whether a fixed point was found, its period (the
    step time) [s], step length [m] and speed [m/s], the mean energy over the step [J], the
    multipliers and their largest modulus, and whether the rigid ground holds the gait
    (the ground check of one period). Where Newton fails, the walk settles as long again and
    Newton tries once more; a set point without a fixed point is reported as such and the
    family goes on from the walk's state (with ``settle = 0``: it stops there). The family
    stops at the first set point where the walk falls."""
    if result.step_times.size < 3:
        raise WalkError("the walk has fewer than 3 steps: no gait to continue from")
    log = result.log
    i = int(np.flatnonzero(log.t == float(result.step_times[-1]))[-1])
    x = np.concatenate([log.q[i], log.v[i], log.z[i]])
    period = float(np.mean(np.diff(result.step_times)[-3:]))
    rows: list[dict[str, Any]] = []
    for hs in setpoints:
        ctrl, mode = cycle_walker(walker, float(hs))
        row: dict[str, Any] = {"setpoint_J": float(hs)}
        orbit = None
        # at most two tries: settle, Newton; if Newton fails, settle as long again and retry
        for _attempt in range(2 if settle > 0 else 1):
            if settle > 0:
                settled = _settled(mode, x, settle)
                if isinstance(settled, str):
                    row.update(converged=False, message=f"the walk at {hs:g} J: {settled}")
                    rows.append(row)
                    return rows  # the walk fell: the family ends here
                x, period = settled
            orbit = _fixed_point(mode, x, period, tolerance, row)
            if orbit is not None and orbit.converged:
                break
        if orbit is None or not orbit.converged:
            # no fixed point found here (the map is only piecewise smooth where knee strikes
            # come and go); the walk goes on from where it settled to the next set point
            rows.append(row)
            if settle > 0:
                continue
            break
        x, period = orbit.x, orbit.period
        row.update(_gait(walker, ctrl, mode, orbit))
        rows.append(row)
    return rows


def _settled(mode: Mode, x: Array, settle: float) -> tuple[Array, float] | str:
    """The state right after the last touchdown of ``settle`` seconds of walking from ``x``
    and the mean of the last three step times [s]; or why the walk did not get there."""
    walk = simulate({MODE: mode}, MODE, x[:5], x[5:10], settle, x[10:], _cycle_settings())
    tds = [e.t for e in walk.events if e.guard == "touchdown"]
    if walk.status != "completed" or len(tds) < 3:
        return walk.message
    j = int(np.flatnonzero(walk.t == tds[-1])[-1])
    return np.concatenate([walk.q[j], walk.v[j], walk.z[j]]), float(np.mean(np.diff(tds)[-3:]))


def _fixed_point(mode: Mode, x: Array, period: float, tolerance: float, row: dict[str, Any]) -> Any:
    """Newton on the stride map from ``x`` (:func:`rotto_dyn.orbit.find_orbit`); the outcome
    written into ``row``; None where a step of the map failed."""
    from rotto_dyn.orbit import find_orbit
    from walking.orbits import CHORD, FD_STEP, NEWTON_FACTOR, Cycle

    cyc = Cycle({MODE: mode}, MODE, "touchdown", x, period=period, tolerance=tolerance)
    try:
        orbit = find_orbit(
            cyc.step_map(),
            x,
            tol=NEWTON_FACTOR * tolerance,
            max_iterations=20,
            monodromy="fd",
            fd_step=FD_STEP,
            fd_order=2,
            chord_refresh=CHORD,
        )
    except StepError as exc:
        row.update(converged=False, message=str(exc))
        return None
    row.update(
        converged=orbit.converged,
        message=orbit.message,
        residual=orbit.residual,
        iterations=orbit.iterations,
        state=orbit.x.tolist(),
    )
    return orbit


def _gait(walker: Walker, ctrl: SagittalController, mode: Mode, orbit: Any) -> dict[str, Any]:
    """The figures of the gait at a fixed point: one period walked from it (its step
    length, speed, mean energy and whether the rigid ground holds it) and its multipliers."""
    period = orbit.period
    q, v, z = orbit.x[:5], orbit.x[5:10], orbit.x[10:]
    one = simulate({MODE: mode}, MODE, q, v, 1.2 * period, z, _cycle_settings())
    td = [e for e in one.events if e.guard == "touchdown"]
    k = int(np.flatnonzero(one.t == td[0].t)[0]) if td else -1
    length = float(walker.stance.swing_foot_placement(one.q[k]).translation[0])
    cut = _ground_violation(walker, _truncated(one, k + 1)) if td else None
    energies = [ctrl.energy(qq, vv) for qq, vv in zip(one.q[:k], one.v[:k], strict=True)]
    return dict(
        period_s=period,
        step_length_m=length,
        speed_m_s=length / period,
        spectral_radius=orbit.floquet.spectral_radius,
        stable=bool(orbit.floquet.spectral_radius < 1.0),
        multipliers=[[float(m.real), float(m.imag)] for m in orbit.floquet.multipliers],
        ground=cut[2] if cut else "held",
        mean_energy_J=float(np.mean(energies)) if energies else None,
    )


def family_both_ways(
    walker: Walker, result: WalkResult, setpoints: Sequence[float], settle: float = 8.0
) -> list[dict[str, Any]]:
    """:func:`walk_family` over ``setpoints`` [J] from the walk's last set point: downwards
    through those below it, then upwards through the others (each way from the walk's own
    gait); the rows sorted by set point."""
    here = float(walker.schedule.values[-1])
    down = sorted((h for h in setpoints if h < here), reverse=True)
    up = sorted(h for h in setpoints if h >= here)
    rows: list[dict[str, Any]] = []
    for part in (down, up):
        if part:
            rows += walk_family(walker, result, part, settle=settle)
    return sorted(rows, key=lambda r: r["setpoint_J"])


def parse_family(text: str) -> list[float]:
    """``"A:B:STEP"`` (energies [J], ``A <= B``, ``STEP > 0``) as the set points from ``A`` to
    ``B``."""
    try:
        a, b, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise WalkError(f"family {text!r}: write 'A:B:STEP' [J], e.g. '0:1.6:0.2'") from None
    if not (0 <= a <= b and step > 0 and math.isfinite(b) and (b - a) / step <= 100):
        raise WalkError(f"family {text!r}: need 0 <= A <= B and STEP > 0, at most 100 points")
    n = int(math.floor((b - a) / step + 1e-9)) + 1
    return [round(a + k * step, 12) for k in range(n)]


def _cycle_settings() -> SimulationSettings:
    return SimulationSettings(
        dt_log=1e-3, rtol=WALK_TOL, atol=WALK_TOL, max_events=100, method=WALK_METHOD
    )
