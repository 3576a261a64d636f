"""Hybrid simulation: continuous zero- or controlled-torque flow, guards, reset maps.

A :class:`Mode` is a model (a stance model, a pendulum, a model with joints locked) with a
controller and guards; a guard is a scalar function of the state whose zero crossing (in a
given direction) triggers its reset: a new mode and state, e.g. the impact map with the
support swap of section 4.2, or a length switch of the variable-length pendulum (2.12).
Between events the motion follows ``M(q) a + h(q, v) = tau`` (Pinocchio ABA) with ``tau``
from the controller minus viscous joint friction; controller and actuator states ``z``
integrate alongside.

Zeno behaviour (events accumulating in finite time, as for the frontal mechanism with its
pelvis joint blocked, Fig. 4.5) ends the run with status ``"zeno"``: when
``zeno_events`` events fall within ``zeno_window`` seconds.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from rotto_dyn.errors import RottoError
from rotto_dyn.multibody import Array, MultiBody

Status = Literal["completed", "zeno", "terminated", "max_events", "failed"]


class SimulationError(RottoError):
    """A hybrid system that cannot be simulated (bad modes, sizes, states)."""


class Controller(Protocol):
    """Joint torques from the state; ``n_states`` internal states (actuators, filters)."""

    n_states: int

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array: ...

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array: ...


@dataclass(frozen=True)
class Reset:
    """Where a guard sends the system."""

    mode: str
    q: Array
    v: Array
    z: Array | None = None
    """controller states after the event (default: unchanged)"""


GuardFn = Callable[[float, Array, Array, Array], float]
ResetFn = Callable[[float, Array, Array, Array], Reset]


@dataclass(frozen=True)
class Guard:
    """``fn(t, q, v, z) = 0`` crossed in ``direction`` (+1 upwards, -1 downwards, 0 both)
    triggers ``reset``; without a reset the run ends (status ``"terminated"``)."""

    name: str
    fn: GuardFn
    direction: float = 0.0
    reset: ResetFn | None = None


@dataclass(frozen=True)
class Mode:
    name: str
    body: MultiBody
    controller: Controller | None = None
    guards: tuple[Guard, ...] = ()
    friction: Array | float = 0.0
    """viscous friction [N m s] per DOF (or one value for all): ``tau -= friction * v``"""
    external: Callable[[float, Array, Array], Array] | None = None
    """extra generalized forces (e.g. a constant disturbing torque at the pivot) [N m]"""


@dataclass
class Event:
    t: float
    guard: str
    mode_from: str
    mode_to: str | None
    energy_before: float
    energy_after: float


@dataclass
class SimLog:
    """Dense log of a hybrid run; ``mode[i]`` names the mode of sample ``i``."""

    t: Array
    q: Array
    v: Array
    tau: Array
    z: Array
    energy: Array
    mode: list[str]
    events: list[Event]
    status: Status
    message: str
    wall_s: float
    rhs_evals: int = 0
    info: dict[str, object] = field(default_factory=dict)
    bodies: dict[str, MultiBody] = field(default_factory=dict, repr=False)
    """the model of each mode that occurs in the log (to place, show or save it)"""

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0


def _torque(mode: Mode, t: float, q: Array, v: Array, z: Array) -> Array:
    tau = np.zeros(mode.body.nv)
    if mode.controller is not None:
        tau = tau + mode.controller.torque(t, q, v, z)
    if np.any(mode.friction):
        tau = tau - np.asarray(mode.friction) * v
    if mode.external is not None:
        tau = tau + mode.external(t, q, v)
    return tau


def simulate(
    modes: Mapping[str, Mode],
    mode: str,
    q0: Array,
    v0: Array,
    t_end: float,
    z0: Array | None = None,
    dt_log: float = 1e-3,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    max_events: int = 10_000,
    zeno_events: int = 20,
    zeno_window: float = 1e-2,
    max_step: float = np.inf,
) -> SimLog:
    """Simulate from ``(q0, v0)`` in ``mode`` until ``t_end`` or until the run stops.

    Args:
        modes: the modes by name.
        mode: the initial mode.
        dt_log: spacing of the logged samples [s] (event instants are logged too).
        rtol, atol: integrator tolerances (DOP853).
        max_events: stop after this many events (status ``"max_events"``).
        zeno_events, zeno_window: Zeno detection (module docstring).
    """
    if mode not in modes:
        raise SimulationError(f"unknown mode {mode!r}; modes are {sorted(modes)}")
    for m in modes.values():
        if m.body.nq != m.body.nv:
            raise SimulationError(f"mode {m.name}: nq != nv; use a stance or fixed-base model")
    cur = modes[mode]
    q = cur.body.check_q(q0).copy()
    v = cur.body.check_v(v0).copy()
    nz = cur.controller.n_states if cur.controller is not None else 0
    z = np.zeros(nz) if z0 is None else np.asarray(z0, float).copy()
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(z))):
        raise SimulationError("non-finite initial state")
    t = 0.0
    wall0 = time.perf_counter()
    ts: list[float] = []
    qs: list[Array] = []
    vs: list[Array] = []
    zs: list[Array] = []
    taus: list[Array] = []
    es: list[float] = []
    ms: list[str] = []
    events: list[Event] = []
    rhs = [0]
    status: Status = "completed"
    message = f"reached t = {t_end} s"

    def log(tt: float, qq: Array, vv: Array, zz: Array, m: Mode) -> None:
        ts.append(tt)
        qs.append(qq.copy())
        vs.append(vv.copy())
        zs.append(zz.copy())
        taus.append(_torque(m, tt, qq, vv, zz))
        es.append(m.body.total_energy(qq, vv))
        ms.append(m.name)

    while t < t_end:
        m = cur
        n = m.body.nv
        model, data = m.body.model, m.body.data

        def f(
            tt: float,
            y: Array,
            m: Mode = m,
            n: int = n,
            model: pin.Model = model,
            data: pin.Data = data,
        ) -> Array:
            rhs[0] += 1
            qq, vv, zz = y[:n], y[n : 2 * n], y[2 * n :]
            tau = _torque(m, tt, qq, vv, zz)
            a = pin.aba(model, data, qq, vv, tau)
            dz = m.controller.dz(tt, qq, vv, zz) if (m.controller and zz.size) else zz * 0.0
            return np.concatenate([vv, a, dz])

        def make_event(g: Guard, n: int = n) -> Callable[[float, Array], float]:
            def ev(tt: float, y: Array) -> float:
                return g.fn(tt, y[:n], y[n : 2 * n], y[2 * n :])

            ev.terminal = True  # type: ignore[attr-defined]
            ev.direction = g.direction  # type: ignore[attr-defined]
            return ev

        evs = [make_event(g) for g in m.guards]
        y0 = np.concatenate([q, v, z])
        sol = solve_ivp(
            f,
            (t, t_end),
            y0,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            events=evs or None,
            dense_output=True,
            max_step=max_step,
        )
        if sol.status == -1:
            status, message = "failed", f"integration failed in mode {m.name}: {sol.message}"
            break
        t_stop = float(sol.t[-1])
        grid = np.arange(t, t_stop, dt_log) if t_stop > t else np.array([t])
        for ti in grid:
            yy = sol.sol(ti)
            log(float(ti), yy[:n], yy[n : 2 * n], yy[2 * n :], m)
        y_end = sol.y[:, -1]
        if not np.all(np.isfinite(y_end)):
            status, message = "failed", f"non-finite state in mode {m.name} at t = {t_stop:.6g}"
            break
        q, v, z = y_end[:n].copy(), y_end[n : 2 * n].copy(), y_end[2 * n :].copy()
        t = t_stop
        if sol.status == 0:
            log(t, q, v, z, m)
            break
        # an event: which guard fired
        fired = next(i for i, te in enumerate(sol.t_events) if te.size)
        g = m.guards[fired]
        log(t, q, v, z, m)
        e_before = m.body.total_energy(q, v)
        if g.reset is None:
            events.append(Event(t, g.name, m.name, None, e_before, e_before))
            status, message = "terminated", f"guard {g.name} at t = {t:.6g} s"
            break
        r = g.reset(t, q, v, z)
        if r.mode not in modes:
            raise SimulationError(f"guard {g.name} resets to unknown mode {r.mode!r}")
        cur = modes[r.mode]
        q, v = cur.body.check_q(r.q).copy(), cur.body.check_v(r.v).copy()
        if r.z is not None:
            z = np.asarray(r.z, float).copy()
        events.append(Event(t, g.name, m.name, cur.name, e_before, cur.body.total_energy(q, v)))
        log(t, q, v, z, cur)
        if len(events) >= max_events:
            status, message = "max_events", f"{max_events} events by t = {t:.6g} s"
            break
        if len(events) >= zeno_events and t - events[-zeno_events].t < zeno_window:
            status = "zeno"
            message = (
                f"Zeno: {zeno_events} events within {t - events[-zeno_events].t:.3g} s "
                f"ending at t = {t:.6g} s"
            )
            break
    return SimLog(
        t=np.array(ts),
        q=np.array(qs),
        v=np.array(vs),
        tau=np.array(taus),
        z=np.array(zs),
        energy=np.array(es),
        mode=ms,
        events=events,
        status=status,
        message=message,
        wall_s=time.perf_counter() - wall0,
        rhs_evals=rhs[0],
        bodies={m: modes[m].body for m in dict.fromkeys(ms)},
    )
