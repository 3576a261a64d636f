"""The variable-length pendulum of chapter 2 as a hybrid system.

The length ``l`` is switched instantly between ``l_min`` and ``l_max`` (the relay laws
(2.39) swinging and (2.40) damping): each length is a mode, the pendulum with its slide
locked; a switch conserves the angular momentum about O (2.12),
``m l_old^2 phi'_old = m l_new^2 phi'_new``, because the forces that move the mass act
along the rod.

Law (2.39) (swinging): ``l = l_min`` while ``phi * phi' > 0`` (moving away from the
vertical), ``l_max`` while ``phi * phi' < 0``: the mass is raised as the pendulum passes the
bottom and lowered at the extremes. (2.40) (damping) is the opposite assignment.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from rotto_dyn.hybrid import Guard, Mode, Reset, SimLog, SimulationSettings, simulate
from rotto_dyn.model import load_model
from rotto_dyn.multibody import Array
from rotto_dyn.params import parameters

Law = Literal["swing", "damp"]


def relay_modes(law: Law = "swing", friction: float = 0.0) -> tuple[dict[str, Mode], float, float]:
    """Modes ``"l_min"`` and ``"l_max"`` with the switching guards of (2.39) or (2.40).

    Returns the modes and ``(l_min, l_max)`` [m].
    """
    p = parameters("vlp")
    l_min, l_max = p["l_min"], p["l_max"]
    robot = load_model("vlp")
    bodies = {
        "l_min": robot.locked_variant({"slide": l_min}),
        "l_max": robot.locked_variant({"slide": l_max}),
    }
    length = {"l_min": l_min, "l_max": l_max}

    def switch(to: str, frm: str) -> Guard:
        ratio = (length[frm] / length[to]) ** 2

        def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
            return Reset(to, q.copy(), v * ratio)  # (2.12)

        if (law == "swing") == (to == "l_min"):
            # through the vertical (phi = 0): phi * phi' turns positive
            return Guard(f"{frm}->{to} at phi = 0", lambda t, q, v, z: float(q[0]), 0.0, reset)
        # at an extreme (phi' = 0): phi * phi' turns negative
        return Guard(f"{frm}->{to} at phi' = 0", lambda t, q, v, z: float(v[0]), 0.0, reset)

    modes = {
        name: Mode(name, bodies[name], guards=(switch(other, name),), friction=friction)
        for name, other in (("l_min", "l_max"), ("l_max", "l_min"))
    }
    return modes, l_min, l_max


def run_relay(law: Law, phi0: float, t_end: float, friction: float = 0.0) -> SimLog:
    """From rest at ``phi0`` [rad]: the first mode is the one the law assigns to
    ``phi * phi' < 0`` (about to swing towards the vertical)."""
    modes, _, _ = relay_modes(law, friction)
    start = "l_max" if law == "swing" else "l_min"
    # start just off rest so that phi * phi' < 0 holds from the first instant
    v0 = -1e-12 * math.copysign(1.0, phi0)
    return simulate(
        modes,
        start,
        np.array([phi0]),
        np.array([v0]),
        t_end,
        settings=SimulationSettings(zeno_events=10**9),
    )


def extremes(log: SimLog) -> Array:
    """|phi| at the successive extremes (the phi' = 0 events), first one included."""
    out = [abs(float(log.q[0, 0]))]
    for ev in log.events:
        if "phi' = 0" in ev.guard:
            i = int(np.searchsorted(log.t, ev.t))
            out.append(abs(float(log.q[min(i, len(log.t) - 1), 0])))
    return np.array(out)
