"""The walker and engine interfaces (:mod:`walking.walkers.walker`,
:mod:`walking.walkers.engines`): a toy
walker and a toy engine written from the interfaces alone, as ``docs/extending.md`` says.

The toy walker is McGeer's passive rimless wheel rolling down a slope (eight spokes, a point
mass at the hub), its modes from :class:`rotto_dyn.walkers.PassiveWalker`. On rotto's
engine its rate right after each touchdown goes to the closed form's fixed point, at the
closed form's contraction ``cos(2 alpha)^2`` a step (both measured in the walk); a push is
the walker's own velocity change, applied at its instant, and conserves the angular
momentum about the stance foot up to the impulse's moment. A toy engine registered by name
runs the same walker to the same trajectory.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn.hybrid import Mode, SimLog, SimulationSettings, simulate
from rotto_dyn.model import load_model
from rotto_dyn.params import gravity
from rotto_dyn.walkers import PassiveWalker, rimless_wheel_fixed_point
from walking.walkers.engines import RottoEngine, engine, engine_names, register_engine
from walking.walkers.walker import Engine, Push, Walker, WalkError, WalkStart

SPOKES = 8
SLOPE = 0.08
#: the integration's tolerance in these tests
TOL = 1e-10
#: the rate after touchdown at its closed-form fixed point, relative, after 30 steps from
#: 30 % off (the contraction 0.5 a step: 0.3 * 0.5^30 ~ 3e-10; the integrator's error above)
FIXED_POINT_RTOL = 1e-6
#: the measured contraction of the rate's error over a step against cos(2 alpha)^2, from
#: the fourth step on (errors below 2 % of the rate: the step map's quadratic part ~1 %)
CONTRACTION_RTOL = 0.02
#: the angular momentum about the stance foot after a push [kg m^2/s], against the one
#: before plus the impulse's moment (round-off)
MOMENTUM_ATOL = 1e-12
#: the toy engine's trajectory against rotto's engine's (its pieces restart the integrator
#: elsewhere: the difference is the integration's error, ~TOL over the walk)
SAME_WALK_ATOL = 1e-7


class RimlessWheel:
    """A toy walker written from :class:`walking.walkers.walker.Walker` alone; ``controller``: the
    pivot's torque (default none: passive)."""

    name = "rimless-wheel"

    def __init__(self, rate: float, slope: float = SLOPE, controller: Any = None) -> None:
        self.robot = load_model("rimless_wheel", slope=slope)
        self.passive = PassiveWalker(self.robot)
        self.stance = self.passive.stance
        self.rate = rate
        self._modes = {k: replace(m, controller=controller) for k, m in self.passive.modes.items()}

    @property
    def mass(self) -> float:
        return float(self.stance.total_mass)

    @property
    def modes(self) -> dict[str, Mode]:
        return self._modes

    def start(self) -> WalkStart:
        alpha = math.pi / SPOKES
        return WalkStart("left", np.array([-alpha]), np.array([self.rate]), np.zeros(0))

    def settings(self) -> SimulationSettings:
        return SimulationSettings(dt_log=1e-2, rtol=TOL, atol=TOL, method="DOP853")

    def before_piece(self, t0: float, mode: str, z: np.ndarray) -> None:
        pass

    def push_velocity(self, q: np.ndarray, v: np.ndarray, push: Push, mode: str) -> np.ndarray:
        """``v + M^-1 J^T P`` at the hub (its linear Jacobian in the stance frame)."""
        st = self.stance
        fid = st.frame_id(self.robot.root_link)
        J = np.reshape(
            pin.computeFrameJacobian(st.model, st.data, q, fid, pin.LOCAL_WORLD_ALIGNED), (6, -1)
        )[:3]
        return np.asarray(v + np.linalg.solve(st.mass_matrix(q), J.T @ push.vector(0.0)))

    def hub(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.stance.frame_placement(q, self.robot.root_link).translation)


def after_touchdowns(log: SimLog) -> np.ndarray:
    """The rate right after each touchdown (the log holds its instant twice)."""
    rates = []
    for e in log.events:
        if e.guard == "touchdown":
            (k,) = np.flatnonzero(log.t == e.t)[-1:]
            rates.append(float(log.v[k, 0]))
    return np.array(rates)


def test_a_toy_walker_walks_to_its_closed_form_on_rottos_engine() -> None:
    g = gravity()
    omega, contraction = rimless_wheel_fixed_point(SPOKES, 1.0, SLOPE, g)
    walker = RimlessWheel(1.3 * omega)
    assert isinstance(walker, Walker)
    log = RottoEngine().run(walker, 40.0)
    assert log.status == "completed", log.message
    rates = after_touchdowns(log)
    assert rates.size > 30
    np.testing.assert_allclose(rates[30:], omega, rtol=FIXED_POINT_RTOL)
    errors = np.abs(rates[3:15] - omega)  # small: the map's linear part
    np.testing.assert_allclose(errors[1:] / errors[:-1], contraction, rtol=CONTRACTION_RTOL)


def test_a_push_is_the_walkers_velocity_change_at_its_instant() -> None:
    """The engine pushes at the push's time (logged ``push0``, the instant held twice) with
    the walker's velocity change; about the stance foot the angular momentum changes by the
    impulse's moment ``z_hub * P`` (a horizontal impulse at the hub), an independent law."""
    omega, _ = rimless_wheel_fixed_point(SPOKES, 1.0, SLOPE, gravity())
    walker = RimlessWheel(omega)
    push = Push(1.234, 0.2)
    log = RottoEngine().run(walker, 2.0, [push])
    assert [e.guard for e in log.events].count("push0") == 1
    before, after = np.flatnonzero(log.t == push.t)
    q = log.q[before]
    assert np.array_equal(q, log.q[after])
    st, fid = walker.stance, walker.stance.frame_id(walker.robot.root_link)
    J = np.reshape(
        pin.computeFrameJacobian(st.model, st.data, q, fid, pin.LOCAL_WORLD_ALIGNED), (6, -1)
    )[:3]
    r = walker.hub(q)  # from the stance foot, at the stance frame's origin
    L = [walker.mass * float(np.cross(r, J @ log.v[k])[1]) for k in (before, after)]
    assert L[1] - L[0] == pytest.approx(float(np.cross(r, push.vector(0.0))[1]), abs=MOMENTUM_ATOL)
    assert abs(L[1] - L[0]) > 0.05  # the push did something
    with pytest.raises(WalkError, match="after the walk's end"):
        RottoEngine().run(walker, 1.0, [Push(1.5, 0.1)])


class OnePiece:
    """A toy engine written from :class:`walking.walkers.walker.Engine` alone: the walk in one
    piece between pushes, each push the walker's velocity change."""

    name = "one-piece"

    def run(self, walker, duration, pushes=(), progress=None):  # type: ignore[no-untyped-def]
        st = walker.start()
        mode, q, v, z = st.mode, st.q, st.v, st.z
        t0, logs = 0.0, []
        for p in [*sorted(pushes, key=lambda p: p.t), None]:
            t_end = duration if p is None else p.t
            log = simulate(walker.modes, mode, q, v, t_end, z, walker.settings(), t0=t0)
            logs.append(log)
            mode, q, v, z = log.mode[-1], log.q[-1], log.v[-1], log.z[-1]
            if p is not None:
                v = walker.push_velocity(q, v, p, mode)
            t0 = t_end
        return logs


def test_a_toy_engine_joins_by_name_and_walks_the_same_walk() -> None:
    register_engine("one-piece", lambda walker: OnePiece())
    assert "one-piece" in engine_names()
    with pytest.raises(WalkError, match="registered already"):
        register_engine("one-piece", lambda walker: OnePiece())
    with pytest.raises(WalkError, match="unknown engine"):
        engine("none-such", RimlessWheel(1.0))
    omega, _ = rimless_wheel_fixed_point(SPOKES, 1.0, SLOPE, gravity())
    walker = RimlessWheel(1.1 * omega)
    toy = engine("one-piece", walker)
    assert isinstance(toy, Engine)
    push = Push(2.5, 0.1)
    pieces = toy.run(walker, 4.0, [push])
    ours = RottoEngine().run(walker, 4.0, [push])
    for piece in pieces:
        held = [push.t, *(e.t for e in ours.events)]  # instants held twice: before, after
        mine = np.isin(piece.t, ours.t) & ~np.isin(piece.t, held)
        k = np.searchsorted(ours.t, piece.t[mine])
        assert mine.sum() > 10
        np.testing.assert_allclose(piece.q[mine], ours.q[k], atol=SAME_WALK_ATOL)


class ConstantTorque:
    """A toy controller written from :class:`rotto_dyn.hybrid.Controller` alone: a constant
    torque ``tau`` [N m] at the stance pivot, no states."""

    n_states = 0

    def __init__(self, tau: float) -> None:
        self.tau = tau

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        return np.array([self.tau])

    def dz(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        return np.zeros(0)


def test_a_toy_controller_powers_the_toy_walker_on_level_ground() -> None:
    """On level ground a pivot torque ``tau`` does ``2 alpha tau`` of work over a step (from
    ``-alpha`` to ``alpha``; gravity's work over it is zero), which the impact takes back:
    ``omega-^2 = omega+^2 + 4 alpha tau / (m l^2)`` and ``omega+ = cos(2 alpha) omega-``
    give the rate after touchdown ``cot(2 alpha) sqrt(4 alpha tau / (m l^2))``, reached in
    the walk."""
    tau, alpha = 2.0, math.pi / SPOKES  # enough to pass the apex at the fixed point
    walker = RimlessWheel(1.5, slope=0.0, controller=ConstantTorque(tau))
    m, leg = walker.mass, 1.0
    expected = math.sqrt(4.0 * alpha * tau / (m * leg**2)) / math.tan(2.0 * alpha)
    log = RottoEngine().run(walker, 40.0)
    assert log.status == "completed", log.message
    rates = after_touchdowns(log)
    assert rates.size > 30
    np.testing.assert_allclose(rates[30:], expected, rtol=FIXED_POINT_RTOL)
    np.testing.assert_allclose(log.tau[:, 0], tau)
