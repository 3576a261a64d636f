"""Scenarios of chapter 4: the frontal two-link mechanism with impacts (Figs. 4.5-4.21).

Each stance is a mode; the swing foot's touchdown (its height crossing 0 downwards) fires
the impact map of section 4.2 with the support swap. Energies are oscillation energies
(:mod:`walking.oscillators.frontal.controllers`). Scenarios:

* ``frontal-blocked``: body welded, released at 3 deg: impacts come ever faster (Zeno,
  Fig. 4.5);
* ``frontal-pd``: the actuator chain holding ``body_roll = 0`` (Fig. 4.8);
* ``frontal-intuitive``: law (3.83), set point 0.25 J then 0.4 J (Figs. 4.18-4.19);
* ``frontal-friction``: (3.83) at 0.38 J with viscous friction ``D = 1.5 N m s`` at the
  support joint (Fig. 4.20);
* ``frontal-optimal``: laws (3.80)-(3.81), 0.25 J then 0.35 J then 0.45 J (Fig. 4.11).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from rotto_dyn.hybrid import (
    Controller,
    Guard,
    GuardFn,
    Mode,
    Reset,
    SimLog,
    SimulationSettings,
    simulate,
)
from rotto_dyn.impact import ImpactMap
from rotto_dyn.model import load_model
from rotto_dyn.multibody import Array
from rotto_dyn.stance import StanceModel
from walking.actuators import ActuatedController, constant_setpoint
from walking.orbits import (
    SECTION,
    Cycle,
    guess_after_event,
    guess_at_crossing,
    with_section,
)
from walking.oscillators.frontal.controllers import GAMMA as INTUITIVE_GAMMA
from walking.oscillators.frontal.controllers import (
    STEP_GAIN,
    IntuitiveLaw,
    OptimalLaw,
    ReachingController,
    oscillation_energy,
)
from walking.oscillators.scenarios import (
    ScenarioResult,
    energy_metrics,
    orbit_metrics,
    poincare_crossings,
    scenario,
)
from walking.setpoints import StepSchedule

SIDES = {"right": 1.0, "left": -1.0}
#: initial pivot angle of Figs. 4.5 and 4.8 [rad]
PHI0 = math.radians(3.0)
COORDINATES = ["phi", "body_roll"]
SOURCE = "thesis section 4.4-4.5, Figs. 4.5-4.21"

#: a second touchdown guard fires at this depth [m] of the swing foot: when the velocity
#: after an impact drives the new swing foot straight into the ground (it starts at
#: height 0, so the guard at 0 cannot see a crossing) the next impact still happens
TOUCHDOWN_SLACK = 1e-7

#: the run ends (status "terminated") when the lower part or the body leans this far [rad]
FALL_ANGLE = math.radians(30.0)


def _fallen(t: float, q: Array, v: Array, z: Array) -> float:
    return FALL_ANGLE - float(np.max(np.abs(q)))


ControllerFactory = Callable[[float, StanceModel], Controller | None]


def _constant_moment(nv: int, torque: float) -> Callable[[float, Array, Array], Array]:
    """A constant moment [N m] on the support joint (the first coordinate)."""
    tau = np.zeros(nv)
    tau[0] = torque

    def external(t: float, q: Array, v: Array) -> Array:
        return tau

    return external


def frontal_modes(
    controller: ControllerFactory | None = None,
    blocked: bool = False,
    friction: float = 0.0,
    static_torque: float = 0.0,
) -> dict[str, Mode]:
    """The two stance modes with the touchdown guard and the impact map.

    Args:
        controller: ``controller(side_sign, stance)`` for each stance (+1 right, -1 left).
        blocked: weld the body (``body_roll = 0``): one DOF.
        friction: viscous friction at the support joint [N m s].
        static_torque: constant moment at the support joint about +x [N m] (Fig. 4.15).
    """
    robot = load_model("frontal")
    if blocked:
        robot = robot.locked_variant({"body_roll": 0.0})
    stances = {side: robot.stance(side) for side in SIDES}  # type: ignore[arg-type]
    modes = {}
    for side, st in stances.items():
        other = "left" if side == "right" else "right"
        im = ImpactMap(st, stances[other])

        def height(t: float, q: Array, v: Array, z: Array, st: StanceModel = st) -> float:
            return float(st.swing_foot_placement(q).translation[2])

        def late(t: float, q: Array, v: Array, z: Array, height: GuardFn = height) -> float:
            return height(t, q, v, z) + TOUCHDOWN_SLACK

        def reset(
            t: float, q: Array, v: Array, z: Array, im: ImpactMap = im, other: str = other
        ) -> Reset:
            r = im(q, v)
            return Reset(other, r.q_new, r.v_new)

        fr = np.zeros(st.nv)
        fr[0] = friction
        modes[side] = Mode(
            side,
            st,
            controller=controller(SIDES[side], st) if controller else None,
            guards=(
                Guard("touchdown", height, -1.0, reset),
                Guard("touchdown-late", late, -1.0, reset),
                Guard("fall", _fallen),
            ),
            friction=fr,
            external=_constant_moment(st.nv, static_torque) if static_torque else None,
        )
    return modes


def _run(modes: dict[str, Mode], nq: int, t_end: float, **kw: Any) -> SimLog:
    """Released at ``phi = 3 deg`` at rest in the right stance; the log's energy is the
    oscillation energy (each sample's own stance model gives its total energy)."""
    q0 = np.zeros(nq)
    q0[0] = PHI0
    z0 = np.zeros(2) if modes["right"].controller is not None else None
    log = simulate(modes, "right", q0, np.zeros(nq), t_end, z0=z0, **kw)
    rest = modes["right"].body.total_energy(np.zeros(nq), np.zeros(nq))
    log.energy = log.energy - rest
    for ev in log.events:
        ev.energy_before -= rest
        ev.energy_after -= rest
    return log


def decay_time(log: SimLog, fraction: float = 0.1) -> float:
    """Time [s] for the oscillation energy to fall below ``fraction`` of its start."""
    h = log.energy
    below = np.flatnonzero(h < fraction * h[0])
    return float(log.t[below[0]]) if below.size else math.inf


def apex_section(log: SimLog, settle: float = 0.5, rel: float = 1e-3) -> dict[str, Any]:
    """Poincare section at the right-stance apex, once per cycle.

    The apex is where ``phi'`` crosses 0 downwards with ``phi`` above half its late
    maximum: the upward ``phi`` crossings of :func:`orbit_metrics` also count the short
    rebounds after an impact. Periodic when the last three apex states agree to ``rel``
    (relative) over the last ``1 - settle`` of the run."""
    tc, xs = poincare_crossings(log.t, -log.v, log.q, 0)  # states (-v, q)
    nq = log.q.shape[1]
    late = tc >= log.t[0] + settle * log.duration
    phi_top = float(np.max(xs[late, nq])) if late.any() else 0.0
    keep = late & (xs[:, nq] > 0.5 * phi_top)  # the swing's apex, not a rebound's
    xs = np.hstack([xs[keep, nq:], -xs[keep, :nq]])
    if xs.shape[0] < 3:
        return {"apex_periodic_orbit": False, "apex_spread": None, "apex_count": int(xs.shape[0])}
    spread = float(np.max(np.ptp(xs[-3:], axis=0)))
    return {
        "apex_periodic_orbit": spread <= rel * float(np.max(np.abs(xs))),
        "apex_spread": spread,
        "apex_count": int(xs.shape[0]),
        "apex_phi_deg": float(np.degrees(xs[-1, 0])),
    }


def _result(
    name: str,
    description: str,
    log: SimLog,
    Hs: Array | None,
    thesis: dict[str, Any],
    extra: dict[str, Any] | None = None,
) -> ScenarioResult:
    metrics: dict[str, Any] = {"status": log.status, "impacts": len(log.events)}
    if Hs is not None:
        metrics |= energy_metrics(log, Hs)
    metrics |= orbit_metrics(log, index=0)
    metrics |= apex_section(log)
    metrics["coordinates"] = COORDINATES
    metrics["energy_convention"] = "H = total energy - energy at rest in double support [J]"
    metrics |= extra or {}
    return ScenarioResult(name, description, log, Hs, metrics, thesis, angle_index=0)


@functools.cache
def _blocked_decay() -> tuple[SimLog, float]:
    log = _run(frontal_modes(blocked=True), 1, 60.0)
    return log, decay_time(log)


def _pd_modes() -> dict[str, Mode]:
    return frontal_modes(lambda s, st: ActuatedController(constant_setpoint(0.0)))


@scenario("frontal-blocked", "frontal mechanism, body welded, released at 3 deg (Fig. 4.5)")
def blocked(short: bool) -> ScenarioResult:
    log, t10 = _blocked_decay()
    return _result(
        "frontal-blocked",
        "body welded: impacts accumulate (Zeno)",
        log,
        None,
        {"behaviour": "oscillation dies out in finite time, frequency grows", "source": SOURCE},
        {"decay_time_10pct_s": t10, "zeno_time_s": log.t[-1]},
    )


@scenario("frontal-pd", "frontal mechanism, PD holding the body upright (Fig. 4.8)")
def pd(short: bool) -> ScenarioResult:
    modes = _pd_modes()
    t_end = 6.0 if short else 20.0
    log = _run(modes, 2, t_end, settings=SimulationSettings(rtol=1e-8, atol=1e-9))
    _, t10_blocked = _blocked_decay()
    t10 = decay_time(log)
    return _result(
        "frontal-pd",
        "K_p = 200, K_D = 10, M_max = 5 N m, torque lag T = 9 ms, alpha_s = 0",
        log,
        None,
        {
            "damping_slowdown_vs_blocked": 2.5,
            "note": "section 4.5 says 'twice as slow' for the same comparison",
            "source": "thesis section 4.2, Fig. 4.8",
        },
        {
            "decay_time_10pct_s": t10,
            "blocked_decay_time_10pct_s": t10_blocked,
            "damping_slowdown_vs_blocked": t10 / t10_blocked,
        },
    )


def _energy_modes(
    law: str, schedule: Callable[[float], float], friction: float, static_torque: float
) -> dict[str, Mode]:
    def make(s: float, st: StanceModel) -> Controller:
        H = oscillation_energy(st)
        lw = (
            IntuitiveLaw(H, schedule, side=s)
            if law == "intuitive"
            else OptimalLaw(H, schedule, side=s)
        )
        return ActuatedController(lw)

    return frontal_modes(make, friction=friction, static_torque=static_torque)


def _energy_run(
    law: str,
    schedule: StepSchedule,
    t_end: float,
    friction: float = 0.0,
    static_torque: float = 0.0,
) -> tuple[SimLog, Array]:
    modes = _energy_modes(law, schedule, friction, static_torque)
    log = _run(modes, 2, t_end, settings=SimulationSettings(rtol=1e-8, atol=1e-9))
    return log, np.array([schedule(t) for t in log.t])


def _cycle(
    law: str, Hs: float, log: SimLog, friction: float = 0.0, static_torque: float = 0.0
) -> Cycle:
    """The rocking cycle on the last set point: the step map from a touchdown on the right
    foot to the next (two impacts), the guess the run's last such touchdown."""
    modes = _energy_modes(law, lambda t: Hs, friction, static_torque)
    into_right = [ev.t for ev in log.events if ev.guard == "touchdown" and ev.mode_to == "right"]
    period = into_right[-1] - into_right[-2] if len(into_right) >= 2 else 1.0
    guess = guess_after_event(log, "touchdown", "right")
    return Cycle(modes, "right", "touchdown", guess, period)


def _with_cycle(res: ScenarioResult, cycle: Cycle) -> ScenarioResult:
    res.cycle = cycle
    return res


def _transients(log: SimLog, Hs: Array) -> dict[str, Any]:
    """Transient time and oscillation count after each set-point change (5 % band)."""
    h = log.energy
    change = np.flatnonzero(np.diff(Hs) != 0) + 1
    bounds = [0, *change.tolist(), len(Hs)]
    out = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        t, e, s = log.t[a:b], h[a:b], Hs[a:b]
        outside = np.flatnonzero(np.abs(e - s) > 0.05 * np.abs(s))
        settled = outside.size == 0 or outside[-1] < e.size - 1
        ts = float(t[outside[-1] + 1] - t[0]) if outside.size and settled else 0.0
        n_imp = sum(1 for ev in log.events if t[0] <= ev.t <= t[0] + ts)
        out.append(
            {
                "from_J": float(Hs[a - 1]) if a else None,
                "to_J": float(s[0]),
                "transient_s": ts if settled else None,
                "oscillations": n_imp / 2.0,
                "mean_energy_last_second_J": float(np.mean(e[t >= t[-1] - 1.0])),
            }
        )
    return {"steps": out}


@scenario("frontal-intuitive", "frontal mechanism, intuitive energy law (3.83) (Fig. 4.18)")
def intuitive(short: bool) -> ScenarioResult:
    t1, t_end = (3.0, 6.0) if short else (6.0, 12.0)
    schedule = StepSchedule((0.25, 0.4), (0.0, t1))
    log, Hs = _energy_run("intuitive", schedule, t_end)
    res = _result(
        "frontal-intuitive",
        "(3.83) gamma = 0.14 rad/J, set point 0.25 J then 0.4 J",
        log,
        Hs,
        {
            "transient_0.25_to_0.4_J_s": 1.0,
            "oscillations_0.25_to_0.4_J": 3,
            "limit_cycles_J": [0.25, 0.32, 0.4],
            "source": "thesis section 4.5, Figs. 4.18-4.19",
        },
        _transients(log, Hs),
    )
    return _with_cycle(res, _cycle("intuitive", 0.4, log))


@scenario("frontal-friction", "frontal mechanism, (3.83) with friction D = 1.5 N m s (Fig. 4.20)")
def friction(short: bool) -> ScenarioResult:
    t_end = 6.0 if short else 12.0
    schedule = StepSchedule((0.38,))
    log, Hs = _energy_run("intuitive", schedule, t_end, friction=1.5)
    ref, _ = _energy_run("intuitive", schedule, t_end)
    late = slice(int(0.8 * len(log.t)), None)
    compare = {
        "energy_without_friction_J": float(np.mean(ref.energy[int(0.8 * len(ref.t)) :])),
        "energy_with_friction_J": float(np.mean(log.energy[late])),
    }
    res = _result(
        "frontal-friction",
        "(3.83) at 0.38 J, viscous friction 1.5 N m s at the support joint",
        log,
        Hs,
        {
            "energy_without_friction_J": 0.38,
            "energy_with_friction_J": 0.3,
            "source": "thesis section 4.5, Fig. 4.20",
        },
        _transients(log, Hs) | compare,
    )
    return _with_cycle(res, _cycle("intuitive", 0.38, log, friction=1.5))


@scenario("frontal-optimal", "frontal mechanism, optimal laws (3.80)-(3.81) (Fig. 4.11)")
def optimal(short: bool) -> ScenarioResult:
    t1, t2, t_end = (2.5, 5.0, 7.5) if short else (5.0, 10.0, 15.0)
    schedule = StepSchedule((0.25, 0.35, 0.45), (0.0, t1, t2))
    log, Hs = _energy_run("optimal", schedule, t_end)
    res = _result(
        "frontal-optimal",
        "(3.80)-(3.81), gamma = 0.14 rad/J, alpha0 = 10 deg, 0.25 -> 0.35 -> 0.45 J",
        log,
        Hs,
        {
            "transient_0.25_to_0.35_J_s": 0.8,
            "oscillations_0.25_to_0.35_J": 2,
            "transient_0.35_to_0.45_J_s": 0.9,
            "oscillations_0.35_to_0.45_J": 2,
            "source": "thesis section 4.4, Fig. 4.11",
        },
        _transients(log, Hs),
    )
    return _with_cycle(res, _cycle("optimal", 0.45, log))


def _surface_mode(surface: str, Hs: float) -> tuple[Mode, float]:
    """The mechanism on ``surface`` under (3.83) at ``Hs`` (the mode of :func:`surface_run`)
    and its rest energy."""
    from rotto_dyn.compliant import CompliantGround, Ground, planar_floating
    from rotto_dyn.params import parameters

    body = planar_floating(load_model("frontal"), "frontal")
    ground = CompliantGround(
        body,
        ["left_foot", "right_foot"],
        Ground.surface(surface),  # type: ignore[arg-type]
        "frontal",
    )
    p = parameters("frontal")
    ob, g1 = p["OB"], p["gamma1"]
    rest = body.total_energy(np.array([0.0, ob * math.cos(g1), 0.0, 0.0]), np.zeros(4))

    def H(q: Array, v: Array) -> float:
        return body.total_energy(q, v) - rest

    def law(t: float, q: Array, v: Array) -> float:
        s = float(np.sign(q[2])) or 1.0
        return -INTUITIVE_GAMMA * (Hs - H(q, v)) * s

    ctrl = ActuatedController(law, joint=3, nv=4)
    return Mode("ground", body, controller=ctrl, external=ground), rest


def _surface_cycle(surface: str, Hs: float, log: SimLog) -> Cycle:
    """The rocking on compliant ground at its right apex (``base_roll' = 0`` downwards with
    ``base_roll`` above half the run's late amplitude); the lateral place ``base_y`` is
    pinned to 0 at the section: the uniform ground does not depend on it."""
    mode, _ = _surface_mode(surface, Hs)
    n = mode.body.nv
    late = log.t >= log.t[0] + 0.5 * log.duration
    top = float(np.max(log.q[late, 2]))
    section = with_section(mode, n + 2, -1.0, pinned=(0,), armed_above=(2, 0.5 * top))
    x = np.hstack([log.q, log.v, log.z])
    apex = np.flatnonzero((x[:-1, n + 2] > 0) & (x[1:, n + 2] <= 0) & (x[1:, 2] > 0.5 * top))
    period = float(np.diff(log.t[apex])[-1]) if apex.size >= 2 else 1.8
    guess = guess_at_crossing(log, n + 2, -1.0)
    if guess[2] <= 0.5 * top:  # the last downward crossing was a rebound: take the apex
        i = int(apex[-1])
        guess = x[i + 1].copy()
    guess[0] = 0.0
    # the run's own tolerance, and LSODA: the stiff ground makes each step cost ~2 s with
    # DOP853 at 1e-9, 0.9 s so; the multipliers are then good to ~ tol / FD_STEP = 1e-3
    return Cycle(
        {"ground": section}, "ground", SECTION, guess, period, tolerance=1e-8, method="LSODA"
    )


def surface_run(surface: str, Hs: float, t_end: float) -> tuple[SimLog, float]:
    """The mechanism on a compliant ground (:mod:`rotto_dyn.compliant`) under the intuitive
    law (3.83) through the actuator chain; ``q = [base_y, base_z, base_roll, body_roll]``.
    Returns the log (energy above the upright rest posture standing on the unloaded ground;
    the ground springs' energy is not counted) and the rest energy."""
    from rotto_dyn.params import parameters

    mode, rest = _surface_mode(surface, Hs)
    p = parameters("frontal")
    ob, g1 = p["OB"], p["gamma1"]
    q0 = np.array([-ob * math.sin(PHI0 - g1), ob * math.cos(PHI0 - g1) + 1e-4, PHI0, 0.0])
    log = simulate(
        {"ground": mode},
        "ground",
        q0,
        np.zeros(4),
        t_end,
        z0=np.zeros(2),
        settings=SimulationSettings(rtol=1e-8, atol=1e-8),
    )
    log.energy = log.energy - rest
    return log, rest


@scenario("frontal-surfaces", "frontal mechanism, (3.83) on compliant wood vs carpet (section 4.6)")
def surfaces(short: bool) -> ScenarioResult:
    Hs, t_end = 0.3, (3.0 if short else 8.0)
    out: dict[str, Any] = {"coordinates": ["base_y", "base_z", "base_roll", "body_roll"]}
    logs = {}
    for surface in ("wood", "carpet"):
        log, _ = surface_run(surface, Hs, t_end)
        logs[surface] = log
        late = log.t >= 0.5 * t_end
        out[f"{surface}_amplitude_deg"] = float(np.degrees(np.max(np.abs(log.q[late, 2]))))
        out[f"{surface}_mean_energy_J"] = float(np.mean(log.energy[late]))
    out["amplitude_difference_deg"] = out["wood_amplitude_deg"] - out["carpet_amplitude_deg"]
    out["surface_values"] = "assumed (urdf/parameters.toml [ground_wood], [ground_carpet])"
    log = logs["wood"]
    cycle = _surface_cycle("wood", Hs, log)
    return ScenarioResult(
        "frontal-surfaces",
        "(3.83) gamma = 0.14 rad/J, set point 0.3 J, on wood (log) and carpet (metrics)",
        log,
        np.full(log.t.size, Hs),
        out,
        {
            "amplitude_difference_deg": "about 1 deg less on carpet than on wood (experiment)",
            "carpet": "static energy error on carpet (experiment)",
            "source": "thesis section 4.6, Figs. 4.24-4.26",
        },
        angle_index=2,
        cycle=cycle,
    )


#: constant moment at the support joint [N m] (Fig. 4.15; the thesis gives no value)
STATIC_TORQUE = 0.3


@scenario(
    "frontal-static-torque",
    "frontal mechanism, (3.83) with a constant moment at the support (Fig. 4.15)",
)
def static_torque(short: bool) -> ScenarioResult:
    t_end = 6.0 if short else 12.0
    schedule = StepSchedule((0.3,))
    log, Hs = _energy_run("intuitive", schedule, t_end, static_torque=STATIC_TORQUE)
    ref, _ = _energy_run("intuitive", schedule, t_end)
    late = log.t >= 0.5 * t_end
    ref_late = ref.t >= 0.5 * t_end
    extra = {
        "static_torque_Nm": STATIC_TORQUE,
        "oscillation_centre_deg": float(np.degrees(np.mean(log.q[late, 0]))),
        "oscillation_centre_without_torque_deg": float(np.degrees(np.mean(ref.q[ref_late, 0]))),
        "mean_energy_J": float(np.mean(log.energy[late])),
        "mean_energy_without_torque_J": float(np.mean(ref.energy[ref_late])),
    }
    res = _result(
        "frontal-static-torque",
        f"(3.83) at 0.3 J with a constant {STATIC_TORQUE} N m at the support joint",
        log,
        Hs,
        {
            "behaviour": "the oscillations shift away from the vertical; the energy varies "
            "around the preset level",
            "torque": "not given",
            "source": "thesis section 4.4, Figs. 4.15-4.16",
        },
        _transients(log, Hs) | extra,
    )
    return _with_cycle(res, _cycle("intuitive", 0.3, log, static_torque=STATIC_TORQUE))


#: the set-point-reaching law's protocol (:func:`reaching`): each set point held this long
#: [s] (the reference needs about 10 s to settle; the thesis holds each for 6 s). The thesis's
#: 0.4 J is not among them: reached, it tips the mechanism over (measured: the fall at
#: 21-27 s), which (3.83), holding about 0.26 J there, never comes near
REACHING_SETPOINTS = (0.25, 0.35)
REACHING_HOLD = 15.0
REACHING_SHORT_HOLD = 20.0
#: a set point is reached when the energy's mean over a segment's last seconds is within
#: this fraction of it
REACHED_RTOL = 0.01


def _reaching_modes(schedule: StepSchedule) -> dict[str, Mode]:
    """The modes of :class:`ReachingController`, whose reference moves at each impact."""
    modes = frontal_modes(
        lambda s, st: ReachingController(oscillation_energy(st), schedule, side=s)
    )

    def updated(g: Guard) -> Guard:
        assert g.reset is not None
        inner = g.reset

        def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
            r = inner(t, q, v, z)
            ctrl = modes[r.mode].controller
            assert isinstance(ctrl, ReachingController)
            return Reset(r.mode, r.q, r.v, ctrl.step_update(t, z if r.z is None else r.z))

        return replace(g, reset=reset, reset_jacobian=None)

    return {
        name: replace(
            m,
            guards=tuple(
                updated(g) if g.name == "touchdown" and g.reset is not None else g for g in m.guards
            ),
        )
        for name, m in modes.items()
    }


def law_figures(log: SimLog, schedule: StepSchedule, tail: float = 3.0) -> list[dict[str, Any]]:
    """Per set point of ``schedule``: the steady error (the energy's mean over the
    segment's last ``tail`` seconds minus the set point) [J] and relative, the time from the
    change to the swing after which every swing's mean energy stays within 5 % of the set
    point [s] (None: never), and the step-to-step variation (the largest change of the
    energy right after an impact between consecutive impacts of the segment's last five)
    [J]."""
    edges = [*schedule.times, float(log.t[-1])]
    impacts = np.array([ev.t for ev in log.events])
    out = []
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        hs = float(schedule.values[k])
        late = (log.t >= b - tail) & (log.t <= b)
        mean = float(np.mean(log.energy[late])) if late.any() else math.nan
        inside = impacts[(impacts > a) & (impacts <= b)]
        means = [
            float(np.mean(log.energy[(log.t >= c) & (log.t <= d)]))
            for c, d in zip(inside[:-1], inside[1:], strict=True)
        ]
        ok = np.abs(np.array(means) - hs) <= 0.05 * hs
        band = None
        if ok.size and ok[-1]:
            bad = np.flatnonzero(~ok)
            band = float(inside[bad[-1] + 1] - a) if bad.size else float(inside[0] - a)
        after = [float(np.interp(t, log.t, log.energy)) for t in inside[-5:]]
        out.append(
            {
                "setpoint_J": hs,
                "steady_error_J": mean - hs,
                "relative_error": (mean - hs) / hs,
                "reached": bool(abs(mean - hs) <= REACHED_RTOL * hs),
                "band_time_s": band,
                "step_to_step_J": float(np.max(np.abs(np.diff(after)))) if len(after) > 1 else None,
            }
        )
    return out


@scenario(
    "frontal-reaching",
    "frontal mechanism: (3.83) with a per-swing integral (ours) beside (3.83) itself",
)
def reaching(short: bool) -> ScenarioResult:
    # short: the last set point alone, from rest, held longer (the reference starts farther)
    values = REACHING_SETPOINTS[-1:] if short else REACHING_SETPOINTS
    hold = REACHING_SHORT_HOLD if short else REACHING_HOLD
    schedule = StepSchedule.from_durations(values, [hold] * len(values))
    t_end = hold * len(values)
    modes = _reaching_modes(schedule)
    ctrl = modes["right"].controller
    assert isinstance(ctrl, ReachingController)
    q0 = np.zeros(2)
    q0[0] = PHI0
    log = simulate(
        modes,
        "right",
        q0,
        np.zeros(2),
        t_end,
        z0=ctrl.start(),
        settings=SimulationSettings(rtol=1e-8, atol=1e-9),
    )
    rest = modes["right"].body.total_energy(np.zeros(2), np.zeros(2))
    log.energy = log.energy - rest
    for ev in log.events:
        ev.energy_before -= rest
        ev.energy_after -= rest
    Hs = np.array([schedule(t) for t in log.t])
    thesis_log, _ = _energy_run("intuitive", schedule, t_end)
    return _result(
        "frontal-reaching",
        f"ours: (3.83) on a reference moved by {STEP_GAIN:g} x the swing's energy error at "
        "each impact, against (3.83); set points "
        + ", ".join(f"{v:g} J" for v in values)
        + f", {hold:g} s each",
        log,
        Hs,
        {
            "claim": "the control system reaches the desired level of the energy",
            "source": "thesis section 4.5, Fig. 4.18",
        },
        {"ours": law_figures(log, schedule), "thesis_law": law_figures(thesis_log, schedule)},
    )
