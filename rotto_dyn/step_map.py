"""Step (Poincare) maps of hybrid systems: the state after a step, and its exact monodromy.

A *step* starts in a mode of a hybrid system (:mod:`rotto_dyn.hybrid`) at a state
``x = [q, v, z]`` and ends right after the ``returns``-th firing of the *section* guard
whose reset leads back to the start mode (the impact of a walker, with its support swap);
the step map is ``P(x)``, the state after that reset. Other guards may fire on the way
(their resets are applied, their saltation matrices enter the Jacobian); a guard without a
reset (a fall) ends the step with :class:`StepError`. ``P`` is defined on the whole state
space around an orbit (flow to the section, then reset), so no chart of the section is
needed; its periodic orbits and their Floquet multipliers are in :mod:`rotto_dyn.orbit`.
A guard that is zero where a segment starts (the literature's compass gait touchdown,
``th1 + th2 = 0``, holds right after the impact too) is armed only once the motion has
left it, so it cannot fire again at once.

The exact monodromy is the product, along the step, of the variational flows
``Phi' = A(x) Phi`` (``A`` from ``pin.computeABADerivatives`` and the controller's torque
Jacobian), the saltation matrices of the events passed on the way,
``S = DR + (f+ - DR f-) grad(g)^T / (grad(g) . f-)``, and at the section the reset's
Jacobian composed with the projection along the flow onto the guard,
``DR (I - f- grad(g)^T / (grad(g) . f-))``. The guards' gradients and the resets'
Jacobians come from the guards (:class:`rotto_dyn.hybrid.Guard`); where a guard does not
give them, or a controller gives no torque Jacobian, central differences of those algebraic
maps are used and :attr:`StepResult.exact` is False. :meth:`StepMap.monodromy_fd` differences the
whole step map instead (the baseline).

Time restarts at 0 at every step: the modes' controllers should not depend on the clock
(a step map of a clocked system is not autonomous). A clocked system (a forcing of period
``T``) has instead the fixed-period map: ``StepMap(modes, mode, None, period=T)`` maps the
state to the state ``T`` later, through any events; its multipliers are all the eigenvalues
of its monodromy (no flow direction is in the kernel).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from rotto_dyn.errors import RottoError
from rotto_dyn.hybrid import Guard, Mode, joint_torque
from rotto_dyn.multibody import Array

#: relative step of the central differences of algebraic maps (guards, resets, controllers)
#: where no exact derivative is given: the error is ~ 1e-14 / h + h^2 ~ 1e-9
ALGEBRAIC_FD_STEP = 1e-6
#: a guard within this of zero at a segment's start (the state a reset left on it) ...
ON_GUARD = 1e-12
#: ... is armed only after this time [s], when the motion has left it
ARM_TIME = 1e-9
#: a crossing with |grad(g) . f| below this (relative to |grad(g)| |f|) grazes the guard
GRAZING = 1e-9


class OrbitError(RottoError):
    """A step map or periodic orbit that cannot be computed (bad sizes, no orbit found)."""


class StepError(OrbitError):
    """A step that does not reach its section: a fall (a terminal guard), a blow-up, a
    grazing contact, no section crossing within the time limit."""


@dataclass(frozen=True)
class StepSettings:
    """How a step is integrated and when it is given up."""

    rtol: float = 1e-13
    """relative tolerance of the integrator (DOP853) for the state and the variational flow"""
    atol: float = 1e-13
    """absolute tolerance of the integrator"""
    max_time: float = 10.0
    """a step that has not reached its section after this time [s] fails"""
    max_events: int = 100
    """a step with more events than this fails (Zeno)"""
    max_speed: float = 1e4
    """a rate above this [rad/s] means the step blew up"""
    method: str = "DOP853"
    """the ``scipy.integrate.solve_ivp`` method (``LSODA`` for a stiff system such as a
    compliant ground; the exact monodromy's variational flow is integrated with it too)"""
    min_time: float = 1e-6
    """the section does not fire within this time [s] of a step's start: a start a hair
    before it (a Newton iterate) then returns after a whole period, not at once, so the map
    is continuous across its section; the mode's other guards fire as in a run"""

    def __post_init__(self) -> None:
        if not (0.0 <= self.min_time < self.max_time):
            raise OrbitError(f"min_time = {self.min_time!r} s: must be in [0, max_time)")
        for name in ("rtol", "atol", "max_time", "max_speed"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise OrbitError(f"step setting {name} = {value!r}: must be positive and finite")
        if self.max_events < 1:
            raise OrbitError(f"max_events = {self.max_events}: must be at least 1")


@dataclass(frozen=True)
class StepEvent:
    t: float
    """time since the step's start [s]"""
    guard: str
    mode_from: str
    mode_to: str
    x_before: Array = field(repr=False, default_factory=lambda: np.zeros(0))
    """the state just before the event (in ``mode_from``)"""


@dataclass
class StepResult:
    """One application of the step map."""

    x: Array
    """the state after the step (in the start mode)"""
    duration: float
    """the step's time [s]"""
    events: list[StepEvent]
    monodromy: Array | None = None
    """``dP/dx`` (None unless asked for)"""
    exact: bool = True
    """the monodromy used no finite differences (every guard and controller gave its
    derivatives)"""
    nfev: int = 0
    """right-hand-side evaluations"""


# --------------------------------------------------------------------- flows of modes
class _ModeFlow:
    """``x' = F(x)`` of a mode and its Jacobian ``A = dF/dx``, ``x = [q, v, z]``."""

    def __init__(self, mode: Mode) -> None:
        self.mode = mode
        body = mode.body
        if body.nq != body.nv:
            raise OrbitError(f"mode {mode.name}: nq != nv; use a stance or fixed-base model")
        self.n = body.nv
        self.nz = mode.controller.n_states if mode.controller is not None else 0
        self.size = 2 * self.n + self.nz
        c = mode.controller
        self.exact = (c is None or hasattr(c, "jacobian")) and mode.external is None

    def split(self, x: Array) -> tuple[Array, Array, Array]:
        n = self.n
        return x[:n], x[n : 2 * n], x[2 * n :]

    def f(self, t: float, x: Array) -> Array:
        q, v, z = self.split(x)
        m = self.mode
        a = pin.aba(m.body.model, m.body.data, q, v, joint_torque(m, t, q, v, z))
        dz = m.controller.dz(t, q, v, z) if (m.controller is not None and self.nz) else z * 0.0
        return np.concatenate([v, a, dz])

    def _torque_jacobian(self, t: float, x: Array) -> tuple[Array, Array]:
        """``d tau / dx`` (n x N) and ``d z' / dx`` (nz x N) of the controller, the external
        forces and the friction."""
        m, n, nz = self.mode, self.n, self.nz
        dtau = np.zeros((n, self.size))
        ddz = np.zeros((nz, self.size))
        if np.any(m.friction):
            dtau[:, n : 2 * n] -= np.diag(np.broadcast_to(np.asarray(m.friction, float), (n,)))
        c = m.controller
        if c is not None and hasattr(c, "jacobian"):
            q, v, z = self.split(x)
            jt, jz = c.jacobian(t, q, v, z)
            dtau += np.asarray(jt, float).reshape(n, self.size)
            ddz += np.asarray(jz, float).reshape(nz, self.size)
        if (c is not None and not hasattr(c, "jacobian")) or m.external is not None:
            # the controller's and external forces' own part, by central differences
            def parts(y: Array) -> Array:
                q, v, z = self.split(y)
                tau = np.zeros(n)
                if c is not None and not hasattr(c, "jacobian"):
                    tau = tau + c.torque(t, q, v, z)
                if m.external is not None:
                    tau = tau + m.external(t, q, v)
                dz = c.dz(t, q, v, z) if (c is not None and nz) else np.zeros(nz)
                if c is not None and hasattr(c, "jacobian"):
                    dz = np.zeros(nz)
                return np.concatenate([tau, dz])

            jac = _central(parts, x)
            dtau += jac[:n]
            ddz += jac[n:]
        return dtau, ddz

    def jacobian(self, t: float, x: Array) -> Array:
        m, n = self.mode, self.n
        q, v, z = self.split(x)
        tau = joint_torque(m, t, q, v, z)
        da_dq, da_dv, minv = pin.computeABADerivatives(m.body.model, m.body.data, q, v, tau)
        A = np.zeros((self.size, self.size))
        A[:n, n : 2 * n] = np.eye(n)
        A[n : 2 * n, :n] = da_dq
        A[n : 2 * n, n : 2 * n] = da_dv
        if m.controller is not None or m.external is not None or np.any(m.friction):
            minv = np.triu(minv) + np.triu(minv, 1).T
            dtau, ddz = self._torque_jacobian(t, x)
            A[n : 2 * n] += minv @ dtau
            A[2 * n :] = ddz
        return A


def _central(fn: Callable[[Array], Array], x: Array, rel: float = ALGEBRAIC_FD_STEP) -> Array:
    """Central differences of an algebraic map (the baseline where no derivative is given)."""
    x = np.asarray(x, float)
    cols = []
    for i in range(x.size):
        h = rel * max(1.0, abs(x[i]))
        e = np.zeros(x.size)
        e[i] = h
        cols.append((np.asarray(fn(x + e)) - np.asarray(fn(x - e))) / (2.0 * h))
    return np.array(cols).T


def _guard_event(flow: _ModeFlow, g: Guard) -> Callable[..., float]:
    """The guard ``g`` as a terminal ``solve_ivp`` event on the (augmented) state."""
    N = flow.size

    def ev(tt: float, y: Array) -> float:
        q, v, z = flow.split(y[:N])
        return float(g.fn(tt, q, v, z))

    ev.terminal = True  # type: ignore[attr-defined]
    ev.direction = g.direction  # type: ignore[attr-defined]
    return ev


def _blow_up_event(flow: _ModeFlow, max_speed: float) -> Callable[..., float]:
    """A terminal event: a rate above ``max_speed`` [rad/s] (or a non-finite one)."""

    def blow_up(tt: float, y: Array) -> float:
        rate = float(np.max(np.abs(y[flow.n : 2 * flow.n]))) if flow.n else 0.0
        return max_speed - rate if math.isfinite(rate) else -1.0

    blow_up.terminal = True  # type: ignore[attr-defined]
    return blow_up


def _augmented(
    flow: _ModeFlow, x0: Array, Phi: Array | None
) -> tuple[Array, Callable[[float, Array], Array]]:
    """The start and right-hand side to integrate: the state alone, or with ``Phi`` given,
    the state and the variational flow ``Phi' = A(x) Phi`` (flattened after it)."""
    if Phi is None:
        return x0, flow.f
    N, k = flow.size, Phi.shape[1]

    def variational(tt: float, y: Array) -> Array:
        xx = y[:N]
        P = y[N:].reshape(N, k)
        return np.concatenate([flow.f(tt, xx), (flow.jacobian(tt, xx) @ P).ravel()])

    return np.concatenate([x0, Phi.ravel()]), variational


def _segment_end(sol: Any, N: int, Phi: Array | None) -> tuple[float, Array, Array | None]:
    """The time, state and (with ``Phi``) variational flow where an integration stopped."""
    y_end = sol.y[:, -1]
    Phi_end = None if Phi is None else y_end[N:].reshape(N, Phi.shape[1])
    return float(sol.t[-1]), y_end[:N].copy(), Phi_end


def _fired(sol: Any) -> int:
    """The index of the guard event that stopped an integration (the last event is the
    blow-up's)."""
    return next(i for i, te in enumerate(sol.t_events[:-1]) if te.size)


# ------------------------------------------------------------------------ step map
class StepMap:
    """The step map of a hybrid system (see the module docstring).

    Args:
        modes: the modes by name (their guards and resets).
        mode: the mode a step starts and ends in.
        section: the name of the guard whose firing ends a step (when its reset returns
            to ``mode``).
        returns: steps per map application: 2 for an orbit over both legs of a walker
            whose steps alternate between two modes, or for a period-2 orbit.
        settings: integration and give-up rules (:class:`StepSettings`).
    """

    def __init__(
        self,
        modes: Mapping[str, Mode],
        mode: str,
        section: str | None,
        returns: int = 1,
        settings: StepSettings | None = None,
        period: float | None = None,
    ) -> None:
        if mode not in modes:
            raise OrbitError(f"unknown mode {mode!r}; the modes are {sorted(modes)}")
        if section is None:
            if period is None or not (math.isfinite(period) and period > 0):
                raise OrbitError(
                    f"a map without a section needs a fixed period > 0 [s], not {period!r}"
                )
        elif period is not None:
            raise OrbitError("give a section or a fixed period, not both")
        elif not any(g.name == section for m in modes.values() for g in m.guards):
            names = sorted({g.name for m in modes.values() for g in m.guards})
            raise OrbitError(f"no guard is named {section!r}; the guards are {names}")
        if returns < 1:
            raise OrbitError(f"returns = {returns}: a step map returns at least once")
        self.modes = dict(modes)
        self.mode = mode
        self.section = section
        self.returns = returns
        self.period = period
        """the fixed period [s] of a map without a section (a clocked system: ``P(x)`` is
        the state after ``returns`` periods, whatever events happen on the way)"""
        self.settings = settings or StepSettings()
        self._flows = {name: _ModeFlow(m) for name, m in self.modes.items()}
        self.size = self._flows[mode].size
        """the size of the state ``x = [q, v, z]`` of the start mode"""

    def repeated(self, k: int) -> StepMap:
        """``P^k``: the same system's map applied ``k`` times (``k * returns`` returns)."""
        return StepMap(
            self.modes, self.mode, self.section, k * self.returns, self.settings, self.period
        )

    def state(self, q: Array, v: Array, z: Array | None = None) -> Array:
        """``x = [q, v, z]`` of the start mode (``z`` default zeros)."""
        fl = self._flows[self.mode]
        body = self.modes[self.mode].body
        parts = [body.check_q(q), body.check_v(v), np.zeros(fl.nz) if z is None else z]
        return np.concatenate([np.asarray(p, float) for p in parts])

    def split(self, x: Array) -> tuple[Array, Array, Array]:
        return self._flows[self.mode].split(self._check(x))

    def vector_field(self, x: Array) -> Array:
        """``f(x)`` of the start mode at the step's start (t = 0)."""
        return self._flows[self.mode].f(0.0, self._check(x))

    def _check(self, x: Array) -> Array:
        x = np.asarray(x, float)
        if x.shape != (self.size,):
            raise OrbitError(
                f"a state of mode {self.mode} has {self.size} entries [q, v, z]; got shape "
                f"{x.shape}"
            )
        if not np.all(np.isfinite(x)):
            raise OrbitError(f"non-finite state {x}")
        return x

    def __call__(self, x: Array) -> Array:
        return self.step(x).x

    def step(self, x: Array, monodromy: bool = False) -> StepResult:
        """One application of the map from ``x``; with ``monodromy`` also ``dP/dx``."""
        x = self._check(x).copy()
        s = self.settings
        name, t, returns, nfev = self.mode, 0.0, 0, 0
        events: list[StepEvent] = []
        Phi = np.eye(self.size) if monodromy else None
        exact = True
        while True:
            if len(events) >= s.max_events:
                raise StepError(
                    f"{len(events)} events in one step by t = {t:.6g} s without the section "
                    f"{self.section!r} (StepSettings.max_events)"
                )
            flow = self._flows[name]
            exact = exact and flow.exact
            t, x_minus, Phi, guard, n_eval = self._segment(flow, t, x, Phi)
            nfev += n_eval
            mode = self.modes[name]
            if guard is None:  # a fixed-period map at its period
                if name != self.mode:
                    raise StepError(
                        f"after the period {t:.6g} s the system is in mode {name}, not in "
                        f"the start mode {self.mode}: no fixed-period map there"
                    )
                return StepResult(x_minus, t, events, Phi, exact and monodromy, nfev)
            if guard.reset is None:
                raise StepError(
                    f"the step ends at guard {guard.name!r} of mode {name} at t = {t:.6g} s "
                    "(a terminal guard: the walker fell)"
                )
            q, v, z = flow.split(x_minus)
            r = guard.reset(t, q, v, z)
            if r.mode not in self.modes:
                raise OrbitError(f"guard {guard.name} resets to unknown mode {r.mode!r}")
            new = self._flows[r.mode]
            x_plus = np.concatenate(
                [
                    np.asarray(r.q, float),
                    np.asarray(r.v, float),
                    z if r.z is None else np.asarray(r.z, float),
                ]
            )
            closing = guard.name == self.section and r.mode == self.mode
            final = closing and returns + 1 == self.returns
            if Phi is not None:
                S, algebraic_exact = self._event_matrix(
                    mode, flow, new, guard, t, x_minus, x_plus, final
                )
                exact = exact and algebraic_exact
                Phi = S @ Phi
            events.append(StepEvent(t, guard.name, name, r.mode, x_minus))
            if closing:
                returns += 1
            if final:
                return StepResult(x_plus, t, events, Phi, exact and monodromy, nfev)
            name, x = r.mode, x_plus

    def _segment(
        self, flow: _ModeFlow, t0: float, x0: Array, Phi: Array | None
    ) -> tuple[float, Array, Array | None, Guard | None, int]:
        """Integrate in one mode to its next guard crossing (with the variational flow
        when ``Phi`` is given); a fixed-period map also stops at its period (guard None)."""
        s, N = self.settings, flow.size
        mode = flow.mode
        t_end = s.max_time if self.period is None else self.period * self.returns
        if t0 >= t_end:
            raise StepError(f"no section crossing within {t_end:g} s (StepSettings.max_time)")
        guards = [_guard_event(flow, g) for g in mode.guards]
        blow_up = _blow_up_event(flow, s.max_speed)
        y0, rhs = _augmented(flow, x0, Phi)
        t0, y0, nfev = self._step_off(flow, rhs, t0, y0)
        if t0 < s.min_time and self.section is not None:
            # before min_time only the section is disarmed: the mode's other guards (a knee
            # striking its stop early in the step) fire and reset as they do in a walk
            kept = [
                (ev, g) for ev, g in zip(guards, mode.guards, strict=True) if g.name != self.section
            ]
            pre = self._integrate(mode, rhs, t0, s.min_time, y0, [ev for ev, _ in kept], blow_up)
            nfev += int(pre.nfev)
            if pre.status == 1:  # a guard other than the section fired
                t, x, Phi_end = _segment_end(pre, N, Phi)
                return t, x, Phi_end, kept[_fired(pre)][1], nfev
            t0, y0 = s.min_time, pre.y[:, -1]
        sol = self._integrate(mode, rhs, t0, t_end, y0, guards, blow_up)
        nfev += int(sol.nfev)
        t, x, Phi_end = _segment_end(sol, N, Phi)
        if sol.status == 0:
            if self.period is not None:
                return t, x, Phi_end, None, nfev
            raise StepError(
                f"no guard of mode {mode.name} fired within {t_end:g} s of the step's start "
                "(StepSettings.max_time): the motion never reaches its section"
            )
        return t, x, Phi_end, mode.guards[_fired(sol)], nfev

    def _step_off(
        self, flow: _ModeFlow, rhs: Callable[[float, Array], Array], t0: float, y0: Array
    ) -> tuple[float, Array, int]:
        """A segment that starts on a guard (the state a reset left there: the event just
        happened, or the section a step starts on) steps off it for :data:`ARM_TIME` before
        the guard is armed, so it cannot fire again at once, whichever way the motion leaves
        it; the time, the state and the evaluations after that."""
        s = self.settings
        q0, v0, z0 = flow.split(y0[: flow.size])
        on_guard = [g for g in flow.mode.guards if abs(float(g.fn(t0, q0, v0, z0))) <= ON_GUARD]
        if not (on_guard or (t0 == 0.0 and s.min_time > 0.0)):
            return t0, y0, 0
        pre = solve_ivp(rhs, (t0, t0 + ARM_TIME), y0, method=s.method, rtol=s.rtol, atol=s.atol)
        return t0 + ARM_TIME, pre.y[:, -1], int(pre.nfev)

    def _integrate(
        self,
        mode: Mode,
        rhs: Callable[[float, Array], Array],
        t0: float,
        t1: float,
        y0: Array,
        guards: list[Callable[..., float]],
        blow_up: Callable[..., float],
    ) -> Any:
        """``solve_ivp`` from ``t0`` to ``t1`` stopping at the first of ``guards``; a failed
        integration or a blow-up raises :class:`StepError`."""
        s = self.settings
        sol = solve_ivp(
            rhs, (t0, t1), y0, method=s.method, rtol=s.rtol, atol=s.atol, events=[*guards, blow_up]
        )
        if sol.status == -1:
            raise StepError(
                f"integration failed in mode {mode.name} at t = {t0:.6g} s: {sol.message}"
            )
        if sol.t_events[-1].size or not np.all(np.isfinite(sol.y[:, -1])):
            raise StepError(
                f"the state blew up in mode {mode.name} at t = {float(sol.t[-1]):.6g} s "
                f"(a rate above {s.max_speed:g})"
            )
        return sol

    def _event_matrix(
        self,
        mode: Mode,
        flow: _ModeFlow,
        new: _ModeFlow,
        guard: Guard,
        t: float,
        x_minus: Array,
        x_plus: Array,
        final: bool,
    ) -> tuple[Array, bool]:
        """The saltation matrix of an event (or, at the section, the reset's Jacobian
        composed with the projection along the flow onto the guard); whether it is exact."""
        exact = True
        q, v, z = flow.split(x_minus)
        if guard.gradient is not None:
            grad = np.asarray(guard.gradient(t, q, v, z), float).reshape(flow.size)
        else:
            exact = False
            grad = _central(lambda y: np.array([guard.fn(t, *flow.split(y))]), x_minus)[0]
        assert guard.reset is not None
        if guard.reset_jacobian is not None:
            DR = np.asarray(guard.reset_jacobian(t, q, v, z), float).reshape(new.size, flow.size)
        else:
            exact = False
            reset = guard.reset

            def mapped(y: Array) -> Array:
                qq, vv, zz = flow.split(y)
                r = reset(t, qq, vv, zz)
                return np.concatenate([r.q, r.v, zz if r.z is None else r.z])

            DR = _central(mapped, x_minus)
        f_minus = flow.f(t, x_minus)
        rate = float(grad @ f_minus)
        if abs(rate) <= GRAZING * np.linalg.norm(grad) * np.linalg.norm(f_minus):
            raise StepError(
                f"the motion grazes guard {guard.name!r} of mode {mode.name} at t = {t:.6g} s "
                f"(d g/dt = {rate:.3g}): the step map is not differentiable there"
            )
        if final:
            S = DR @ (np.eye(flow.size) - np.outer(f_minus, grad) / rate)
        else:
            f_plus = new.f(t, x_plus)
            S = DR + np.outer(f_plus - DR @ f_minus, grad) / rate
        return S, exact

    def monodromy_fd(self, x: Array, h: float = 1e-4, order: Literal[2, 4] = 4) -> Array:
        """``dP/dx`` by central differences of the whole map (the baseline): fourth order,
        ``(-P(x+2h) + 8 P(x+h) - 8 P(x-h) + P(x-2h)) / 12h`` for each coordinate (4 N steps,
        truncation ~ h^4), or second order (2 N steps, ~ h^2); the integrator's noise is
        ~ tol / h."""
        x = self._check(x)
        cols = []
        for i in range(self.size):
            e = np.zeros(self.size)
            e[i] = h
            if order == 2:
                cols.append((self(x + e) - self(x - e)) / (2.0 * h))
            else:
                cols.append(
                    (-self(x + 2 * e) + 8 * self(x + e) - 8 * self(x - e) + self(x - 2 * e))
                    / (12.0 * h)
                )
        return np.array(cols).T
