"""The 3-D walk's stride map and its Floquet multipliers (project issue 27).

The walk of :mod:`walking.walkers.spatial.walk` is a hybrid system whose support guard (the frontal
angle passing :data:`walking.walkers.spatial.controller.SWAP` beyond zero) marks its steps. Its
return
map ``P`` takes the state a fixed :data:`DELAY` after a support change to the state the
same delay after the support change two steps later (a stride: a left and a right step,
so that no mirror of the robot is assumed). The delay is the flow's own (a fixed-time map,
smooth and invertible), so ``P`` has the multipliers of the map taken at the support
change itself; there, though, the legs' set points jump, and the state is a noise
amplifier of the change's instant (:data:`DELAY`). A walk that settles on a periodic gait
sits at a fixed point of ``P``; the eigenvalues of ``DP`` there (the Floquet multipliers)
say whether a disturbance dies out and how fast: by the spectral radius per stride.

What ``P`` acts on (:class:`StrideMap`): the state ``[q, v, z]`` without the coordinates the
walk cannot feel, because the ground is flat and the same everywhere: the pelvis's
position on the ground (``base_x``, ``base_y``) and its heading (``base_yaw``; the
controller reads the heading only to tell forward from sideways). The controller's
discrete states (the support side and the lean's side, fixed along the orbit) and the time
of the last support change (the delay before the section) are left out too, and so are
states that do not move in the walk at hand (the speed loop without a speed command, the
stance the clock expects when it is fixed,
:data:`walking.walkers.spatial.controller.STANCE_WEIGHT`).
Time enters the walk through its energy set point's start-up
ramp and a speed command's schedule: the map is taken from a time ``t0`` after the ramp,
with a constant command, where the walk is autonomous.

``DP`` is taken by central differences of the whole hybrid map (:meth:`StrideMap.jacobian`:
each coordinate moved by ``+-h``, positions by ``h`` and rates and controller states by
``10 h``, ``2 N`` strides run in parallel) on the walk's own integrator (BDF at
:data:`walking.walkers.spatial.robot.TOL`). The fixed point is found by chord iterations from a
walk's own state (:func:`fixed_point`).
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotto_dyn.hybrid import Guard, Mode, Reset, SimLog, SimulationSettings, simulate
from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.walkers.spatial.controller import STANCE_WEIGHT, WalkController
from walking.walkers.spatial.frontal import default_settings, fall_guard
from walking.walkers.spatial.robot import Rotto3D

#: the section lies this long after a support change [s]: the shortest stance
#: (:data:`walking.walkers.spatial.controller.STANCE`), when the legs have taken up their new
#: programs.
#: Right at the change the set points jump and the legs' velocities change by thousands of
#: rad/s^2 times any shift of the change's instant: the integrator's error in that instant
#: (~1e-6 s) made the map's differences noise there
DELAY = 0.2
#: a stride that has not ended after this long failed [s] (two steps of at most
#: :data:`walking.walkers.spatial.controller.STANCE`'s longest stance)
MAX_STRIDE = 2.5
#: the positions' step of the central differences [rad, m] (rates and states: ten times it)
FD_STEP = 1e-4
#: the pelvis's coordinates the flat ground cannot feel
NEUTRAL = ("base_x", "base_y", "base_yaw")


class StrideError(ControllerError):
    """A stride that did not end at the section: the robot fell or stopped rocking."""


@dataclass
class StrideMap:
    """``P``: the state right after a support change at time ``t0`` to the state right
    after the ``steps``-th support change after it (module docstring)."""

    robot: Rotto3D
    controller: WalkController
    t0: float
    steps: int = 2
    delay: float = DELAY
    """the section: this long after a support change [s] (:data:`DELAY`)"""
    settings: SimulationSettings = field(default_factory=default_settings)

    def __post_init__(self) -> None:
        ctrl, body = self.controller, self.robot.body
        nz = ctrl.n_states
        n_law = ctrl.law.n_states
        z_moving = [*range(n_law), nz - 4]  # the law's, r_f
        if STANCE_WEIGHT:  # the stance the clock expects, when it moves
            z_moving.append(nz - 1)
        if ctrl.plan is not None:
            z_moving += [nz - 7, nz - 6]  # the speed loop's filter and scale
        skip = {body.idx_q(n) for n in NEUTRAL}
        nq, nv = body.model.nq, body.model.nv
        self.index = np.array(
            [i for i in range(nq) if i not in skip]
            + [nq + i for i in range(nv)]
            + [nq + nv + i for i in sorted(z_moving)]
        )
        """the entries of ``x = [q, v, z]`` the map acts on"""
        self.size = len(self.index)

    def labels(self) -> list[str]:
        """A name per coordinate of the map: ``q:joint``, ``v:joint``, ``z:k`` (``v:base_x``
        and ``v:base_y`` are the pelvis's forward and leftward speeds, :meth:`reduce`)."""
        body = self.robot.body
        joints = [body.model.names[j] for j in range(1, body.model.njoints)]
        nq, nv = body.model.nq, body.model.nv
        out = []
        for i in self.index:
            if i < nq:
                out.append(f"q:{joints[i]}")
            elif i < nq + nv:
                out.append(f"v:{joints[i - nq]}")
            else:
                out.append(f"z:{i - nq - nv}")
        return out

    def reduce(self, state: Array) -> Array:
        """The map's entries of a full ``[q, v, z]``: the pelvis's ground velocity in its
        heading's axes (forward, to the left), so that the entries do not depend on where
        the robot heads."""
        return self._heading(np.array(state, float), 1.0)[self.index]

    def full(self, x: Array, base: Array) -> Array:
        """``base`` (a full ``[q, v, z]`` at the section) with the map's entries set to ``x``
        (:meth:`reduce`'s inverse there)."""
        out = self._heading(np.array(base, float), 1.0)
        out[self.index] = x
        return self._heading(out, -1.0)

    def _heading(self, state: Array, sign: float) -> Array:
        """``state`` with ``(v_x, v_y)`` turned by ``-sign yaw`` (into the heading's axes
        for +1, back for -1)."""
        nq = self.robot.body.model.nq
        yaw = sign * float(state[3])
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = state[nq], state[nq + 1]
        state[nq], state[nq + 1] = c * vx + s * vy, -s * vx + c * vy
        return state

    def run(self, state: Array) -> tuple[Array, float, SimLog]:
        """The full state :attr:`delay` after the ``steps``-th support change from ``state``
        (full ``[q, v, z]`` at ``t0``, a time :attr:`delay` after a support change), the time
        it took [s], and the log."""
        body, ctrl = self.robot.body, self.controller
        nq, nv = body.model.nq, body.model.nv
        q, v, z = state[:nq], state[nq : nq + nv], state[nq + nv :]
        support, lean = ctrl.guards()
        count, last = [0], [math.nan]

        def reset(t: float, qq: Array, vv: Array, zz: Array) -> Reset:
            assert support.reset is not None
            count[0] += 1
            if count[0] == self.steps:
                last[0] = t
            return support.reset(t, qq, vv, zz)

        def stop(t: float, qq: Array, vv: Array, zz: Array) -> float:
            return -1.0 if count[0] < self.steps else t - last[0] - self.delay

        guards = (
            fall_guard(self.robot),
            Guard("support", support.fn, support.direction, reset),
            lean,
            Guard("stride", stop, direction=1.0),
        )
        mode = Mode("walk", body, ctrl, guards, external=self.robot.contact)
        log = simulate(
            {"walk": mode}, "walk", q, v, self.t0 + MAX_STRIDE, z0=z, settings=self.settings,
            t0=self.t0,
        )  # fmt: skip
        if not (log.events and log.events[-1].guard == "stride"):
            raise StrideError(
                f"no stride from t = {self.t0:g} s: {log.status} ({log.message}) after "
                f"{count[0]} support changes"
            )
        x_end = np.concatenate([log.q[-1], log.v[-1], log.z[-1]])
        return x_end, float(log.t[-1]) - self.t0, log

    def __call__(self, x: Array, base: Array) -> Array:
        """``P(x)``: the map's entries after the stride from ``base`` with ``x`` set."""
        x_end, _, _ = self.run(self.full(x, base))
        return self.reduce(x_end)

    def jacobian(
        self, x: Array, base: Array, h: float = FD_STEP, workers: int = 2
    ) -> tuple[Array, Array]:
        """``DP`` at ``x`` by central differences (module docstring) and ``P(x)``; the
        ``2 N + 1`` strides run on ``workers`` processes."""
        steps = self.steps_fd(h)
        points = [np.array(x, float)]
        for i in range(self.size):
            for sign in (1.0, -1.0):
                e = np.array(x, float)
                e[i] += sign * steps[i]
                points.append(e)
        outs = _evaluate(self, points, base, workers)
        J = np.empty((self.size, self.size))
        for i in range(self.size):
            J[:, i] = (outs[1 + 2 * i] - outs[2 + 2 * i]) / (2.0 * steps[i])
        return J, outs[0]

    def steps_fd(self, h: float = FD_STEP) -> Array:
        """Each coordinate's difference step: ``h`` for a position, ``10 h`` for a rate or
        a controller state."""
        nq = self.robot.body.model.nq
        return np.where(self.index < nq, h, 10.0 * h)


#: the map the worker processes evaluate (set before they fork)
_WORK: tuple[StrideMap, Array] | None = None


def _one(x: Array) -> Array:
    assert _WORK is not None
    m, base = _WORK
    return m(x, base)


def _evaluate(m: StrideMap, points: Sequence[Array], base: Array, workers: int) -> list[Array]:
    """``P`` at each of ``points``, on ``workers`` forked processes (one: in this one)."""
    global _WORK
    if workers <= 1:
        return [m(p, base) for p in points]
    _WORK = (m, np.array(base, float))
    try:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            return list(pool.map(_one, points, chunksize=1))
    finally:
        _WORK = None


@dataclass(frozen=True)
class StrideFloquet:
    """The walk's stride map at its fixed point and its multipliers."""

    x: Array
    """the fixed point (the map's entries)"""
    base: Array
    """the full section state it completes"""
    residual: float
    """``|P(x) - x|`` at the fixed point (the map's units mixed: the largest entry)"""
    jacobian: Array
    multipliers: Array
    """by decreasing modulus"""
    vectors: Array
    labels: list[str]
    stride_time: float
    """[s]"""
    h: float
    chord_steps: int

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.multipliers)))

    def leading(self, k: int = 3) -> list[dict[str, Any]]:
        """The ``k`` largest multipliers and the coordinates their vectors move most."""
        rows = []
        for j in range(min(k, len(self.multipliers))):
            w = self.vectors[:, j]
            top = np.argsort(-np.abs(w))[:3]
            rows.append(
                {
                    "multiplier": complex(self.multipliers[j]),
                    "modulus": float(abs(self.multipliers[j])),
                    "moves": [self.labels[i] for i in top],
                }
            )
        return rows


def section_state(m: StrideMap, state: Array, t: float) -> tuple[Array, float]:
    """The full state :attr:`StrideMap.delay` after the first support change after
    ``(t, state)`` (any sample of a walk), and its time: a point of the section."""
    one = StrideMap(m.robot, m.controller, t, steps=1, delay=m.delay, settings=m.settings)
    x_end, dt, _ = one.run(state)
    return x_end, t + dt


def fixed_point(
    m: StrideMap,
    base: Array,
    chord_steps: int = 3,
    h: float = FD_STEP,
    workers: int = 2,
    progress: Callable[[str], None] | None = None,
) -> StrideFloquet:
    """The stride map's fixed point from the section state ``base`` (a walk's, at
    ``m.t0``): ``DP`` once, then up to ``chord_steps`` chord steps ``x -= (DP - I)^-1 (P(x) -
    x)``, then ``DP`` again at the point found, and its multipliers."""
    x = m.reduce(base)
    J, Px = m.jacobian(x, base, h, workers)
    say = progress or (lambda s: None)
    say(f"DP at the walk's state: residual {np.max(np.abs(Px - x)):.3g}")
    steps = 0
    eye = np.eye(m.size)
    for _ in range(chord_steps):
        r = Px - x
        if not np.all(np.abs(r) < 1e-9):
            try:
                dx = np.linalg.solve(J - eye, -r)
            except np.linalg.LinAlgError:
                break
            x = x + dx
            Px = m(x, base)
            steps += 1
            say(f"chord step {steps}: residual {np.max(np.abs(Px - x)):.3g}")
    if steps:  # DP again where the chord steps ended
        J, Px = m.jacobian(x, base, h, workers)
    _, dt, _ = m.run(m.full(x, base))
    w, V = np.linalg.eig(J)
    order = np.argsort(-np.abs(w), kind="stable")
    return StrideFloquet(
        x=x,
        base=m.full(x, base),
        residual=float(np.max(np.abs(Px - x))),
        jacobian=J,
        multipliers=w[order],
        vectors=V[:, order],
        labels=m.labels(),
        stride_time=dt,
        h=h,
        chord_steps=steps,
    )
