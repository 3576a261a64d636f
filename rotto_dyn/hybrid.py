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
``zeno_events`` events fall within ``zeno_window`` seconds. A state that blows up (a rate
above ``max_speed``, or not finite) ends it with status ``"diverged"``, and a run over its
wall-clock budget with ``"timeout"``; both say when and where.

A run that stops making progress ends with status ``"stalled"`` instead of hanging:
``stall_events`` events within ``stall_window`` seconds (time does not advance between
them: a reset that leaves the state on a guard that fires again at once, as an inelastic
impact does for a body pressed against its stop; a Zeno accumulation spaces its events far
wider, 0.4 ms at the end of the frontal run above), or ``stall_steps`` accepted integration
steps in a row shorter than ``min_step`` (the step size collapsed: a right-hand side too
stiff or too rough for the integrator). The budget and the step size are checked after
every accepted step, by a terminal event of the integrator, so that a run stopped inside a
segment keeps its samples up to there.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Literal, Protocol

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from rotto_dyn.contact import ContactModel
from rotto_dyn.errors import RottoError
from rotto_dyn.multibody import Array, MultiBody

Status = Literal[
    "completed", "zeno", "terminated", "max_events", "failed", "diverged", "timeout", "stalled"
]
#: statuses of a run that ended as its hybrid system says (not cut short by a failure)
FINISHED: tuple[Status, ...] = ("completed", "zeno", "terminated")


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
GuardGradientFn = Callable[[float, Array, Array, Array], Array]
ResetJacobianFn = Callable[[float, Array, Array, Array], Array]


@dataclass(frozen=True)
class Guard:
    """``fn(t, q, v, z) = 0`` crossed in ``direction`` (+1 upwards, -1 downwards, 0 both)
    triggers ``reset``; without a reset the run ends (status ``"terminated"``).

    Step maps and periodic orbits (:mod:`rotto_dyn.orbit`) also use the guard's gradient
    and the reset's Jacobian; where a guard does not give them they are taken by central
    differences (and the orbit says so)."""

    name: str
    fn: GuardFn
    direction: float = 0.0
    reset: ResetFn | None = None
    gradient: GuardGradientFn | None = None
    """``d fn / d(q, v, z)`` at a state, a vector of the state's size"""
    reset_jacobian: ResetJacobianFn | None = None
    """``d(q', v', z') / d(q, v, z)`` of the reset at a state on the guard"""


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


@dataclass(frozen=True)
class SimulationSettings:
    """How :func:`simulate` integrates and when it stops."""

    dt_log: float = 1e-3
    """spacing of the logged samples [s] (event instants are logged too)"""
    rtol: float = 1e-10
    """relative tolerance of the integrator"""
    atol: float = 1e-10
    """absolute tolerance of the integrator"""
    max_events: int = 10_000
    """stop after this many events (status ``"max_events"``)"""
    zeno_events: int = 20
    """Zeno: this many events ..."""
    zeno_window: float = 1e-2
    """... within this many seconds [s] end the run (status ``"zeno"``)"""
    max_step: float = math.inf
    """largest integration step [s]"""
    method: str = "DOP853"
    """the integrator (a ``scipy.integrate.solve_ivp`` method)"""
    jacobian: Literal["differences", "model"] = "differences"
    """how an implicit method (``BDF``, ``Radau``, ``LSODA``) gets the flow's Jacobian for
    its Newton iteration: ``"differences"``, scipy's finite differences of the whole
    right-hand side (one per state); ``"model"``, Pinocchio's ABA derivatives with the
    torques' derivatives (:func:`flow_jacobian`). The result's accuracy is the error
    control's either way: the Jacobian only sets how fast Newton's iteration converges"""
    max_speed: float = 1e4
    """a joint rate above this [rad/s or m/s] means the run blew up (status ``"diverged"``)"""
    timeout_s: float = 3600.0
    """wall-clock budget [s] (status ``"timeout"``), checked after every integration step"""
    stall_events: int = 10
    """stalled: this many events ..."""
    stall_window: float = 1e-9
    """... within this many seconds [s] end the run (status ``"stalled"``)"""
    min_step: float = 1e-8
    """stalled: integration steps shorter than this [s] ... (a sliding friction that
    chatters takes steps far below it without end; a healthy run, a stiff compliant
    ground's included, takes a few in a row at a touchdown: BENCHMARKS.md)"""
    stall_steps: int = 1000
    """... this many times in a row end the run (status ``"stalled"``)"""

    def __post_init__(self) -> None:
        positive = {
            "dt_log": self.dt_log,
            "rtol": self.rtol,
            "atol": self.atol,
            "zeno_window": self.zeno_window,
            "max_step": self.max_step,
            "max_speed": self.max_speed,
            "timeout_s": self.timeout_s,
            "stall_window": self.stall_window,
            "min_step": self.min_step,
        }
        for name, value in positive.items():
            if not value > 0 or math.isnan(value):
                raise SimulationError(f"simulation setting {name} = {value}: must be positive")
        counts = {
            "max_events": self.max_events,
            "zeno_events": self.zeno_events,
            "stall_events": self.stall_events,
            "stall_steps": self.stall_steps,
        }
        for name, count in counts.items():
            if count < 1:
                raise SimulationError(f"simulation setting {name} = {count}: must be at least 1")
        if self.jacobian not in ("differences", "model"):
            raise SimulationError(
                f"simulation setting jacobian = {self.jacobian!r}: 'differences' or 'model'"
            )
        if self.min_step >= self.max_step:
            raise SimulationError(
                f"min_step = {self.min_step:g} s must be below max_step = {self.max_step:g} s"
            )


@dataclass
class SimLog:
    """Dense log of a hybrid run; ``mode[i]`` names the mode of sample ``i``.

    The result convention of rotto: ``status`` and :attr:`converged` (here: the run
    finished as its hybrid system says), ``message``, ``wall_s``, ``extras``.
    """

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
    extras: dict[str, object] = field(default_factory=dict)
    bodies: dict[str, MultiBody] = field(default_factory=dict, repr=False)
    """the model of each mode that occurs in the log (to place, show or save it)"""

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    @property
    def converged(self) -> bool:
        """The run ended as its hybrid system says: completed, Zeno or a terminal guard."""
        return self.status in FINISHED

    def samples(self, index: slice | Array) -> SimLog:
        """The log of the samples ``index`` picks (a slice or a boolean mask), its events,
        status and the rest as they were."""
        mode = (
            self.mode[index]
            if isinstance(index, slice)
            else [m for m, k in zip(self.mode, index, strict=True) if k]
        )
        return replace(
            self,
            t=self.t[index],
            q=self.q[index],
            v=self.v[index],
            tau=self.tau[index],
            z=self.z[index],
            energy=self.energy[index],
            mode=mode,
        )


def joint_torque(mode: Mode, t: float, q: Array, v: Array, z: Array) -> Array:
    """The joint torques of ``mode`` at a state: its controller's, minus the viscous
    friction, plus the external forces."""
    tau = np.zeros(mode.body.nv)
    if mode.controller is not None:
        tau = tau + mode.controller.torque(t, q, v, z)
    friction = mode.friction
    # a number is tested as one, an array by its own method (np.any costs twice as much:
    # this runs at every right-hand side)
    if friction != 0.0 if isinstance(friction, float | int) else np.asarray(friction).any():
        tau = tau - np.asarray(friction) * v
    if mode.external is not None:
        tau = tau + mode.external(t, q, v)
    return tau


class _Recorder:
    """The samples of a run as it goes."""

    def __init__(self) -> None:
        self.t: list[float] = []
        self.q: list[Array] = []
        self.v: list[Array] = []
        self.z: list[Array] = []
        self.tau: list[Array] = []
        self.energy: list[float] = []
        self.mode: list[str] = []

    def add(self, t: float, q: Array, v: Array, z: Array, m: Mode) -> None:
        self.t.append(t)
        self.q.append(q.copy())
        self.v.append(v.copy())
        self.z.append(z.copy())
        self.tau.append(joint_torque(m, t, q, v, z))
        self.energy.append(m.body.total_energy(q, v))
        self.mode.append(m.name)


class _RunStopError(Exception):
    """Ends a run early with a status and a message."""

    def __init__(self, status: Status, message: str) -> None:
        super().__init__(message)
        self.status: Status = status
        self.message = message


class _Watch:
    """A terminal event of the integrator, evaluated once per accepted step: it ends the
    segment when the run's wall-clock budget is spent or when ``stall_steps`` steps in a
    row were shorter than ``min_step``. It is then ``t_cut - t`` with ``t_cut`` inside the
    last step (the integrator locates a sign change), so the segment ends there with its
    samples; :attr:`stop` says why."""

    terminal = True
    direction = -1.0

    def __init__(self, s: SimulationSettings, wall0: float) -> None:
        self.s = s
        self.wall0 = wall0
        self.begin("", 0.0)

    def begin(self, mode: str, t: float) -> None:
        """A new segment in ``mode`` from ``t``."""
        self.mode = mode
        self.t_last = t
        self.short = 0
        self.t_short = t
        self.t_cut: float | None = None
        self.stop: tuple[Status, str] | None = None

    def __call__(self, t: float, y: Array) -> float:
        if self.t_cut is not None:
            return self.t_cut - t
        if t <= self.t_last:  # the integrator's call at the segment's start
            return 1.0
        s = self.s
        if t - self.t_last < s.min_step:
            if self.short == 0:
                self.t_short = self.t_last
            self.short += 1
        else:
            self.short = 0
        if time.perf_counter() - self.wall0 > s.timeout_s:
            self.stop = ("timeout", f"wall-clock budget {s.timeout_s:g} s spent at t = {t:.6g} s")
        elif self.short >= s.stall_steps:
            self.stop = (
                "stalled",
                f"stalled: {self.short} integration steps in a row shorter than "
                f"{s.min_step:g} s advanced t by {t - self.t_short:.3g} s in mode {self.mode} "
                f"at t = {t:.6g} s (the step size collapsed: a right-hand side too stiff or "
                "too rough for the integrator)",
            )
        if self.stop is None:
            self.t_last = t
            return 1.0
        self.t_cut = 0.5 * (self.t_last + t)
        return self.t_cut - t


class RunEndedError(_RunStopError):
    """Raised by a guard's reset to end the run there (status ``"terminated"``, the log
    kept up to the event) with ``message`` saying why: a fall found at an impact."""

    def __init__(self, message: str) -> None:
        super().__init__("terminated", message)


def _flow(m: Mode, counter: list[int]) -> Callable[[float, Array], Array]:
    """``d/dt (q, v, z)`` in mode ``m`` (ABA with the controller's torques)."""
    n, model, data = m.body.nv, m.body.model, m.body.data

    def f(tt: float, y: Array) -> Array:
        counter[0] += 1
        qq, vv, zz = y[:n], y[n : 2 * n], y[2 * n :]
        a = pin.aba(model, data, qq, vv, joint_torque(m, tt, qq, vv, zz))
        dz = m.controller.dz(tt, qq, vv, zz) if (m.controller and zz.size) else zz * 0.0
        return np.concatenate([vv, a, dz])

    return f


#: the ``solve_ivp`` methods that use a Jacobian
IMPLICIT = ("BDF", "Radau", "LSODA")
#: relative step of the finite differences of the controller in :func:`flow_jacobian`
#: (the square root of the double's precision, as scipy's differences of the flow)
FD_STEP = 1.5e-8


def flow_jacobian(m: Mode) -> Callable[[float, Array], Array]:
    """``d/dy`` of mode ``m``'s flow ``y' = (v, a, z')`` at ``(t, y)``, for an implicit
    integrator: ``a = ABA(q, v, tau)`` differentiated by Pinocchio
    (``computeABADerivatives``, the torques held) and, through ``M^-1``, the torques'
    own derivatives: the viscous friction's exactly, the external forces' from
    :meth:`rotto_dyn.contact.ContactModel.derivatives` where they are a contact model
    (:meth:`rotto_dyn.contact3d.SoleContact.derivatives`: analytic) and by forward
    differences otherwise, the controller's torques and state rates by forward
    differences of the controller alone (a fraction of a right-hand side's cost). Needs
    ``nq == nv``, as :func:`simulate` does."""
    n, model, data = m.body.nv, m.body.model, m.body.data
    ctrl, ext = m.controller, m.external
    ext_derivatives = ext.derivatives if isinstance(ext, ContactModel) else None
    friction = np.broadcast_to(np.asarray(m.friction, float), (n,))

    def parts(tt: float, y: Array) -> tuple[Array, Array]:
        """the controller's torques and rates, the external forces where differenced"""
        qq, vv, zz = y[:n], y[n : 2 * n], y[2 * n :]
        tau = ctrl.torque(tt, qq, vv, zz) if ctrl is not None else np.zeros(n)
        if ext is not None and ext_derivatives is None:
            tau = tau + ext(tt, qq, vv)
        dz = ctrl.dz(tt, qq, vv, zz) if (ctrl is not None and zz.size) else zz * 0.0
        return tau, dz

    def jac(tt: float, y: Array) -> Array:
        y = np.asarray(y, float)
        N = y.size
        qq, vv = y[:n], y[n : 2 * n]
        tau0, dz0 = parts(tt, y)
        dtau, ddz = np.zeros((n, N)), np.zeros((N - 2 * n, N))
        if ctrl is not None or (ext is not None and ext_derivatives is None):
            for j in range(N):
                h = FD_STEP * max(1.0, abs(float(y[j])))
                yj = y.copy()
                yj[j] += h
                tau, dz = parts(tt, yj)
                dtau[:, j] = (tau - tau0) / h
                ddz[:, j] = (dz - dz0) / h
        tau_total = tau0 - friction * vv
        dtau[:, n : 2 * n] -= np.diag(friction)
        if ext is not None and ext_derivatives is not None:
            tau_total = tau_total + ext(tt, qq, vv)
            dq, dv = ext_derivatives(tt, qq, vv)
            dtau[:, :n] += dq
            dtau[:, n : 2 * n] += dv
        dadq, dadv, minv = pin.computeABADerivatives(model, data, qq, vv, tau_total)
        minv = np.triu(minv) + np.triu(minv, 1).T
        out = np.zeros((N, N))
        out[:n, n : 2 * n] = np.eye(n)
        out[n : 2 * n] = minv @ dtau
        out[n : 2 * n, :n] += dadq
        out[n : 2 * n, n : 2 * n] += dadv
        out[2 * n :] = ddz
        return out

    return jac


def _guard_events(m: Mode) -> list[Callable[[float, Array], float]]:
    n = m.body.nv
    out: list[Callable[[float, Array], float]] = []
    for g in m.guards:

        def ev(tt: float, y: Array, fn: GuardFn = g.fn) -> float:
            return fn(tt, y[:n], y[n : 2 * n], y[2 * n :])

        ev.terminal = True  # type: ignore[attr-defined]
        ev.direction = g.direction  # type: ignore[attr-defined]
        out.append(ev)
    return out


def _blow_up_event(m: Mode, limit: float) -> Callable[[float, Array], float]:
    """Crosses zero (and ends the segment) when a joint rate exceeds ``limit``."""
    n = m.body.nv

    def ev(tt: float, y: Array) -> float:
        speed = float(np.max(np.abs(y[n : 2 * n]))) if n else 0.0
        return limit - speed if math.isfinite(speed) else -1.0

    ev.terminal = True  # type: ignore[attr-defined]
    ev.direction = -1.0  # type: ignore[attr-defined]
    return ev


def _check_modes(modes: Mapping[str, Mode], mode: str) -> None:
    if mode not in modes:
        raise SimulationError(f"unknown mode {mode!r}; modes are {sorted(modes)}")
    for m in modes.values():
        if m.body.nq != m.body.nv:
            raise SimulationError(f"mode {m.name}: nq != nv; use a stance or fixed-base model")


def _initial_state(m: Mode, q0: Array, v0: Array, z0: Array | None) -> tuple[Array, Array, Array]:
    q = m.body.check_q(q0).copy()
    v = m.body.check_v(v0).copy()
    nz = m.controller.n_states if m.controller is not None else 0
    z = np.zeros(nz) if z0 is None else np.asarray(z0, float).copy()
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(z))):
        raise SimulationError(f"non-finite initial state q = {q}, v = {v}, z = {z}")
    return q, v, z


def simulate(
    modes: Mapping[str, Mode],
    mode: str,
    q0: Array,
    v0: Array,
    t_end: float,
    z0: Array | None = None,
    settings: SimulationSettings | None = None,
    t0: float = 0.0,
) -> SimLog:
    """Simulate from ``(q0, v0)`` in ``mode`` until ``t_end`` [s] or until the run stops.

    Args:
        modes: the modes by name.
        mode: the initial mode.
        z0: initial controller states (default zeros).
        settings: tolerances, logging and the stopping rules (:class:`SimulationSettings`).
        t0: the time [s] the state is at (a run continued in pieces: controllers and
            guards see the time of the whole run).
    """
    s = settings or SimulationSettings()
    if not (math.isfinite(t0) and t0 >= 0):
        raise SimulationError(f"t0 = {t0} s: must be a finite time, not negative")
    if not (math.isfinite(t_end) and t_end > t0):
        raise SimulationError(f"t_end = {t_end} s: must be a finite time after t0 = {t0:g} s")
    _check_modes(modes, mode)
    cur = modes[mode]
    q, v, z = _initial_state(cur, q0, v0, z0)
    rec = _Recorder()
    events: list[Event] = []
    rhs = [0]
    t = float(t0)
    wall0 = time.perf_counter()
    watch = _Watch(s, wall0)
    status: Status = "completed"
    message = f"reached t = {t_end} s"
    try:
        while t < t_end:
            if time.perf_counter() - wall0 > s.timeout_s:
                raise _RunStopError(
                    "timeout", f"wall-clock budget {s.timeout_s:g} s spent at t = {t:.6g} s"
                )
            m = cur
            t, q, v, z, fired = _segment(m, t, t_end, q, v, z, s, rec, rhs, watch)
            if fired is None:
                break
            cur, q, v, z = _apply_event(modes, m, fired, t, q, v, z, rec, events)
            _check_event_limits(events, t, s)
    except _RunStopError as stop:
        status, message = stop.status, stop.message
    return SimLog(
        t=np.array(rec.t),
        q=np.array(rec.q),
        v=np.array(rec.v),
        tau=np.array(rec.tau),
        z=np.array(rec.z),
        energy=np.array(rec.energy),
        mode=rec.mode,
        events=events,
        status=status,
        message=message,
        wall_s=time.perf_counter() - wall0,
        rhs_evals=rhs[0],
        bodies={name: modes[name].body for name in dict.fromkeys(rec.mode)},
    )


def _segment(
    m: Mode,
    t: float,
    t_end: float,
    q: Array,
    v: Array,
    z: Array,
    s: SimulationSettings,
    rec: _Recorder,
    rhs: list[int],
    watch: _Watch,
) -> tuple[float, Array, Array, Array, Guard | None]:
    """Integrate in mode ``m`` from ``t`` to the next guard or ``t_end``; log the samples.
    Returns the end state and the guard that fired (None at ``t_end``)."""
    n = m.body.nv
    guards = _guard_events(m)
    watch.begin(m.name, t)
    sol = solve_ivp(
        _flow(m, rhs),
        (t, t_end),
        np.concatenate([q, v, z]),
        method=s.method,
        rtol=s.rtol,
        atol=s.atol,
        events=[*guards, _blow_up_event(m, s.max_speed), watch],
        dense_output=True,
        max_step=s.max_step,
        **({"jac": flow_jacobian(m)} if s.jacobian == "model" and s.method in IMPLICIT else {}),
    )
    t_stop = float(sol.t[-1])
    if sol.sol is not None:  # the samples up to where it stopped, failed or not
        for ti in np.arange(t, t_stop, s.dt_log) if t_stop > t else np.array([t]):
            yy = sol.sol(ti)
            rec.add(float(ti), yy[:n], yy[n : 2 * n], yy[2 * n :], m)
    if sol.status == -1:
        raise _RunStopError(
            "failed",
            f"integration failed in mode {m.name} at t = {t_stop:.6g} s (the segment began at "
            f"t = {t:.6g} s): {sol.message}",
        )
    y_end = sol.y[:, -1]
    q, v, z = y_end[:n].copy(), y_end[n : 2 * n].copy(), y_end[2 * n :].copy()
    ng = len(guards)
    blown = sol.status == 1 and sol.t_events[ng].size > 0
    if blown or not np.all(np.isfinite(y_end)):
        raise _RunStopError(
            "diverged",
            f"the state blew up in mode {m.name} at t = {t_stop:.6g} s "
            f"(largest rate {np.max(np.abs(v)):.3g}, limit {s.max_speed:g}; q = "
            f"{np.array2string(q, precision=4)})",
        )
    rec.add(t_stop, q, v, z, m)
    if watch.stop is not None:
        raise _RunStopError(*watch.stop)
    if sol.status == 0:
        return t_stop, q, v, z, None
    fired = next(i for i, te in enumerate(sol.t_events[:ng]) if te.size)
    return t_stop, q, v, z, m.guards[fired]


def _apply_event(
    modes: Mapping[str, Mode],
    m: Mode,
    g: Guard,
    t: float,
    q: Array,
    v: Array,
    z: Array,
    rec: _Recorder,
    events: list[Event],
) -> tuple[Mode, Array, Array, Array]:
    """The reset of guard ``g`` at ``t``: the new mode and state (logged)."""
    e_before = m.body.total_energy(q, v)
    if g.reset is None:
        events.append(Event(t, g.name, m.name, None, e_before, e_before))
        raise _RunStopError("terminated", f"guard {g.name} at t = {t:.6g} s")
    r = g.reset(t, q, v, z)
    if r.mode not in modes:
        raise SimulationError(f"guard {g.name} resets to unknown mode {r.mode!r}")
    cur = modes[r.mode]
    q, v = cur.body.check_q(r.q).copy(), cur.body.check_v(r.v).copy()
    if r.z is not None:
        z = np.asarray(r.z, float).copy()
    events.append(Event(t, g.name, m.name, cur.name, e_before, cur.body.total_energy(q, v)))
    rec.add(t, q, v, z, cur)
    return cur, q, v, z


def _check_event_limits(events: list[Event], t: float, s: SimulationSettings) -> None:
    if len(events) >= s.max_events:
        raise _RunStopError("max_events", f"{s.max_events} events by t = {t:.6g} s")
    k = s.stall_events
    if len(events) >= k and t - events[-k].t < s.stall_window:
        guards = ", ".join(dict.fromkeys(e.guard for e in events[-k:]))
        raise _RunStopError(
            "stalled",
            f"stalled: {k} events ({guards}) within {t - events[-k].t:.3g} s at t = {t:.6g} s "
            "(the state a reset leaves is on a guard that fires again at once)",
        )
    k = s.zeno_events
    if len(events) >= k and t - events[-k].t < s.zeno_window:
        raise _RunStopError(
            "zeno",
            f"Zeno: {k} events within {t - events[-k].t:.3g} s ending at t = {t:.6g} s",
        )
