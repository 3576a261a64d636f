"""Double-pendulum scenarios of chapter 3 for ``rotto simulate``.

Energies (logged ``H`` and the set points) are measured from the hanging rest ``q = 0``
(see :mod:`walking.oscillators.double_pendulum.controllers`): the log's ``energy`` is ``T + V -
V(0)``, not the
model's energy with its zero at O.

* ``dp-speed-gradient``: (3.15) on the model (3.17), ``H_s`` stepped 3.8 -> 6 -> 8 J
  (section 3.2.2), ideal torque; ``gamma`` and ``M_max`` are not given by the thesis.
* ``dp-optimal-*``, ``dp-friction*``, ``dp-static-torque``: the energy law (3.29)-(3.30)
  on the model (3.31) with the angle loop ``K = [50.5, 5.02]``, ``alpha_max = 10 deg``,
  ``M_max = 5 N m`` (section 3.3.2). The thesis gives neither the friction coefficient nor
  the static torque; the values below are this toolkit's choices.

``short=True`` starts a multi-step protocol at its last step (from the previous level's
energy, ``alpha = 0``, at rest at the turning point) so each run stays below ~5 s.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from rotto_dyn.analytic.lagrangian import TwoLinkPendulum
from rotto_dyn.hybrid import Controller, Mode, SimLog, SimulationSettings, simulate
from rotto_dyn.model import load_model
from rotto_dyn.multibody import Array
from walking.orbits import SECTION, Cycle, guess_at_crossing, with_section
from walking.oscillators.double_pendulum.controllers import (
    AdjustedAngleControl,
    SpeedGradientControl,
    b_coefficients,
)
from walking.oscillators.scenarios import (
    ScenarioResult,
    energy_metrics,
    orbit_metrics,
    poincare_crossings,
    scenario,
    transient_time,
)
from walking.setpoints import Setpoint, StepSchedule

SIMULATION = "double_pendulum"
"""model (3.17), section 3.2.2"""
EXPERIMENTAL = "double_pendulum_experimental"
"""model (3.31), section 3.3.2"""

SG_GAMMA = 0.1
"""speed-gradient gain [N m / (J rad/s)] (not given in the thesis; gives 0.29 s / 0.25 s)"""
ENERGY_GAMMA = 2.0
"""(3.30) gain [rad/J] (not given in the thesis)"""
FRICTION = 0.05
"""viscous friction at O [N m s/rad] (not given in the thesis)"""
STATIC_TORQUE = 2.0
"""constant disturbing torque at O [N m] (not given in the thesis)"""
SHORT_RUN = 12.0
"""length of a short run of the energy law [s] (about 8 oscillations)"""
RTOL = 1e-8
"""integrator tolerance: the angle laws switch alpha_s discontinuously"""

TABLE_3_1 = "Table 3.1 (simulation column; experiment in brackets)"


def turning_point(model: TwoLinkPendulum, energy: float) -> Array:
    """``q`` at rest with ``alpha = 0`` holding ``energy`` [J] above the hanging rest."""
    b1, b2 = b_coefficients(model)
    return np.array([math.acos(1.0 - energy / -(b1 + b2)), 0.0])


def _mode(name: str, controller: Controller, friction: float, torque_at_o: float) -> Mode:
    body = load_model(name)
    external: Callable[[float, Array, Array], Array] | None = None
    if torque_at_o:

        def external(t: float, q: Array, v: Array) -> Array:
            return np.array([torque_at_o, 0.0])

    return Mode("swing", body, controller, friction=np.array([friction, 0.0]), external=external)


def _steady_cycle(mode: Mode, log: SimLog) -> Cycle:
    """``mode`` (its controller on the last set point) with the section ``phi = 0``
    upwards; the guess is the run's last crossing."""
    t_cross, _ = poincare_crossings(log.t, log.q, log.v, 0)
    period = float(t_cross[-1] - t_cross[-2]) if t_cross.size >= 2 else 2.0
    return Cycle({"swing": with_section(mode)}, "swing", SECTION, guess_at_crossing(log), period)


def _run(
    name: str,
    controller: Controller,
    q0: Array,
    t_end: float,
    friction: float = 0.0,
    torque_at_o: float = 0.0,
) -> SimLog:
    body = load_model(name)
    mode = _mode(name, controller, friction, torque_at_o)
    log = simulate(
        {"swing": mode},
        "swing",
        q0,
        np.zeros(2),
        t_end,
        settings=SimulationSettings(rtol=RTOL, atol=RTOL),
    )
    rest = body.total_energy(np.zeros(2), np.zeros(2))
    return dataclasses.replace(log, energy=log.energy - rest)


def _range(x: Array) -> Array:
    return np.array([np.min(x), np.max(x)]) if x.size else np.zeros(2)


def _result(
    name: str,
    description: str,
    log: SimLog,
    hs: Setpoint,
    steps: tuple[float, ...],
    thesis: dict[str, Any],
) -> ScenarioResult:
    Hs = np.array([hs(float(t)) for t in log.t])
    bounds = (*steps, math.inf)
    per_step: list[float | None] = []
    swings: list[int | None] = []
    # the thesis's counts (8 in 7.5 s at a 1.9 s period) are swings: zero crossings of phi
    sign_change = np.flatnonzero(np.diff(np.signbit(log.q[:, 0])))
    t_cross = log.t[sign_change]
    for a, b in zip(bounds, bounds[1:], strict=False):
        s = (log.t >= a) & (log.t < b)
        tt = transient_time(log.t[s], log.energy[s], Hs[s])
        per_step.append(tt)
        swings.append(None if tt is None else int(np.sum((t_cross >= a) & (t_cross < a + tt))))
    late = log.t >= log.t[0] + 0.5 * log.duration
    metrics = {
        **energy_metrics(log, Hs),
        **orbit_metrics(log, 0),
        "transient_times_s": per_step,
        "transient_swings": swings,
        "oscillation_centre_deg": float(np.degrees(np.mean(_range(log.q[late, 0])))),
        "setpoints_J": [hs(a) for a in steps],
        "max_interlink_torque_Nm": float(np.max(np.abs(log.tau[:, 1]))),
        "max_interlink_angle_deg": float(np.degrees(np.max(np.abs(log.q[:, 1])))),
        "energy_zero": "hanging rest q = 0",
        "coordinates": ["phi", "alpha"],
    }
    return ScenarioResult(name, description, log, Hs, metrics, thesis, angle_index=0)


SG_DOC = "double pendulum (3.17), speed gradient (3.15), Hs 3.8 -> 6 -> 8 J"


@scenario("dp-speed-gradient", SG_DOC)
def speed_gradient(short: bool) -> ScenarioResult:
    steps = (0.0, 2.5, 5.0) if short else (0.0, 5.0, 10.0)
    hs = StepSchedule((3.8, 6.0, 8.0), steps)
    model = TwoLinkPendulum.double_pendulum(SIMULATION)
    law = SpeedGradientControl(model, SG_GAMMA, hs)
    log = _run(SIMULATION, law, np.array([0.2, 0.0]), 3 * steps[1])
    held = SpeedGradientControl(model, SG_GAMMA, lambda t: hs.values[-1])
    steady = _steady_cycle(_mode(SIMULATION, held, 0.0, 0.0), log)
    thesis = {
        "transient_3.8_to_6_J_s": 0.49,
        "transient_6_to_8_J_s": 0.25,
        "phase_portrait": "closed trajectories (two periodic modes)",
        "source": "section 3.2.2, Fig. 3.3; phi(0) = 0.2",
    }
    res = _result("dp-speed-gradient", SG_DOC, log, hs, steps, thesis)
    res.cycle = steady
    return res


def _energy_law(
    name: str,
    short: bool,
    levels: tuple[float, ...],
    start: tuple[float, float],
    thesis: dict[str, Any],
    friction: float = 0.0,
    torque_at_o: float = 0.0,
    step: float = 15.0,
) -> ScenarioResult:
    """The energy law (3.29)-(3.30) on (3.31): from ``start[0]`` J at rest at a turning
    point through ``levels``, one every ``step`` seconds; short: only the last level, from
    ``start[1]`` J, for 10 s."""
    model = TwoLinkPendulum.double_pendulum(EXPERIMENTAL)
    e0 = start[1] if short else start[0]
    if short:
        levels, step = levels[-1:], SHORT_RUN
    steps = tuple(step * k for k in range(len(levels)))
    hs = StepSchedule(levels, steps)
    law = AdjustedAngleControl(model, "energy", gamma=ENERGY_GAMMA, setpoint=hs)
    q0 = turning_point(model, e0)
    log = _run(EXPERIMENTAL, law, q0, step * len(levels), friction, torque_at_o)
    res = _result(name, SCENARIO_DOCS[name], log, hs, steps, thesis)
    held = AdjustedAngleControl(
        model, "energy", gamma=ENERGY_GAMMA, setpoint=lambda t: float(levels[-1])
    )
    res.cycle = _steady_cycle(_mode(EXPERIMENTAL, held, friction, torque_at_o), log)
    return res


SCENARIO_DOCS = {
    "dp-optimal-up": "double pendulum (3.31), energy law (3.29), Hs 0.05 -> 1 -> 2 J",
    "dp-optimal-down": "double pendulum (3.31), energy law (3.29), Hs 2 -> 1 J",
    "dp-friction": f"(3.31), energy law, viscous friction {FRICTION} N m s at O, Hs 1 J",
    "dp-friction-10x": f"(3.31), energy law, friction {10 * FRICTION} N m s at O, Hs 1 J",
    "dp-static-torque": f"(3.31), energy law, constant {STATIC_TORQUE} N m at O, Hs 1 J",
}


@scenario("dp-optimal-up", SCENARIO_DOCS["dp-optimal-up"])
def optimal_up(short: bool) -> ScenarioResult:
    thesis = {
        "transient_0.05_to_1_J": "7.5 s, 8 oscillations (experiment 13 s, 9)",
        "transient_1_to_2_J": "4 s, 5 oscillations (experiment 7 s, 5)",
        "source": f"{TABLE_3_1}; section 3.3.2, Fig. 3.7",
    }
    return _energy_law("dp-optimal-up", short, (1.0, 2.0), (0.05, 1.0), thesis)


@scenario("dp-optimal-down", SCENARIO_DOCS["dp-optimal-down"])
def optimal_down(short: bool) -> ScenarioResult:
    thesis = {
        "transient_2_to_1_J": "4 s, 5 oscillations (experiment 7 s, 5)",
        "transient_1_to_0_J": "7.5 s, 8 oscillations (not run: a 0 J set point has no "
        "relative band)",
        "source": f"{TABLE_3_1}; section 3.3.2, Fig. 3.9",
    }
    return _energy_law("dp-optimal-down", short, (1.0,), (2.0, 2.0), thesis)


@scenario("dp-friction", SCENARIO_DOCS["dp-friction"])
def friction(short: bool) -> ScenarioResult:
    thesis = {
        "transient_0_to_1_J": "9 s, 9 oscillations (experiment 13 s, 10)",
        "friction_coefficient": "not given",
        "source": f"{TABLE_3_1}; section 3.3.2, Fig. 3.11",
    }
    return _energy_law(
        "dp-friction", short, (1.0,), (0.05, 0.5), thesis, friction=FRICTION, step=20.0
    )


@scenario("dp-friction-10x", SCENARIO_DOCS["dp-friction-10x"])
def friction_10x(short: bool) -> ScenarioResult:
    thesis = {
        "result": "slight disagreement: the interlink angle does not reach the restriction "
        "(experiment: reaches 10 deg); amplitude drops, steady-state energy error",
        "source": f"{TABLE_3_1}; section 3.3.2, Figs. 3.13-3.14",
    }
    return _energy_law(
        "dp-friction-10x", short, (1.0,), (1.0, 1.0), thesis, friction=10 * FRICTION, step=20.0
    )


@scenario("dp-static-torque", SCENARIO_DOCS["dp-static-torque"])
def static_torque(short: bool) -> ScenarioResult:
    thesis = {
        "result": "the centre of oscillation deflects from the vertical; the energy varies "
        "around the preset level",
        "torque": "not given",
        "source": f"{TABLE_3_1}; section 3.3.2, Fig. 3.15",
    }
    return _energy_law(
        "dp-static-torque",
        short,
        (1.0,),
        (0.05, 1.0),
        thesis,
        torque_at_o=STATIC_TORQUE,
        step=40.0,
    )
