"""An independent analytic hybrid simulator of the frontal two-link mechanism (chapter 4).

It shares no code with Pinocchio, the URDF or the project's hybrid simulator
:mod:`rotto_dyn.hybrid`: the continuous dynamics are the thesis's equations (3.49)-(3.50)
(:meth:`rotto_dyn.analytic.lagrangian.TwoLinkPendulum.frontal`, parameters (3.82)), integrated by
scipy's ``solve_ivp`` with event functions; the touchdown of the swing foot (``phi``
crossing 0) fires the impact of section 4.2. It serves two purposes:

* reading ``A`` (the physical model) reproduces the project's Pinocchio scenarios
  ``frontal-blocked``, ``frontal-pd`` and ``frontal-intuitive``
  (:mod:`walking.oscillators.frontal.scenarios`)
  by another route, which ``tests/test_frontal_reference.py`` checks;
* the other readings try the ways the thesis's text can be read where it is ambiguous or
  contradicts itself, to see whether any of them gives its claims: the PD-held mechanism
  damps 2.5 times slower than the welded one (section 4.2, Fig. 4.8; "twice as slow" in
  section 4.5), and the intuitive law (3.83) reaches its energy set points 0.25 J and 0.4 J
  (Fig. 4.18). ``rotto reference frontal`` prints the table.

Coordinates. The state is in the *stance* coordinates of the thesis: ``phi_t >= 0`` during
a stance, ``alpha_t`` the inter-link angle measured from OB as in (3.42)-(3.50), so the
body is upright at ``alpha_t = gamma1``; ``x = [phi_t, alpha_t, phi_t', alpha_t', M, M']``
with ``(M, M')`` the torque lag's state. ``side`` is +1 in the right stance, -1 in the left;
the project's physical angles are ``phi = side phi_t`` and
``body_roll = side (alpha_t - gamma1)`` (:mod:`walking.oscillators.frontal.controllers`).

A *reading* (:class:`Reading`) fixes what the text leaves open:

* ``impact_map``: ``"exact"`` is :func:`rotto_dyn.analytic.lagrangian.frontal_impact_reference`, the
  matrix form of (3.60)-(3.71) (and, for the welded body, the same impact restricted to a
  rigid mechanism, :func:`welded_impact`); ``"printed"`` is the closed form (3.72)-(3.73)
  (:func:`rotto_dyn.analytic.lagrangian.frontal_impact_thesis`, with ``alpha'+ = 0`` when welded);
* ``psi_offset``: added to the body roll to give the ``psi`` passed to the map (0: ``psi``
  is the body's absolute angle, as (3.54) defines it; ``gamma1``: ``psi = alpha_t``);
* ``transfer``: at the support swap, ``"mirror"`` applies the physical mirror
  (``alpha_t -> 2 gamma1 - alpha_t``, the torque changes sign in stance coordinates);
  ``"same"`` keeps ``alpha_t`` and the controller's state literally unchanged (the single
  model of section 4.2 read as if the coordinates carried over);
* ``body_zero``: the body angle the controller holds (``alpha_s = 0``), the welded and the
  initial posture, and the energy's zero: ``"roll"`` is the upright body
  (``alpha_t = gamma1``), ``"ob"`` is the body along OB (``alpha_t = 0``, the alpha of 4.1).

The energy ``H`` is the total energy (3.43)-(3.45) minus that of the rest posture in double
support (``phi_t = 0``, body at ``body_zero``). The actuator chain is that of section 4.4
(:mod:`walking.actuators`): PD (3.74) with ``K_p = 200``, ``K_D = 10`` on the inter-link
angle, set point limited to 10 deg, command and torque limited to 5 N m (3.75), second-order
torque lag ``T = 9 ms``, ``xi = 0.707``. Laws: ``"blocked"`` (body welded, one DOF),
``"pd"`` (``alpha_s = 0``, Fig. 4.8), ``"intuitive"`` ((3.83)
``alpha_s = -gamma (H_s - H) sign(phi)``, ``gamma = 0.14 rad/J``, which in stance
coordinates is ``-gamma (H_s - H)``).

Impacts that accumulate (the Zeno behaviour of Fig. 4.5) end in double support: the
welded mechanism is then at rest (status ``"rest"``); the free one stays in double support,
its body moving on the fixed lower part, until the stance acceleration about either foot
turns positive. Every run terminates: the number of impacts is capped (``max_impacts``),
and a run that stops advancing in time ends with status ``"stalled"``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from scipy.integrate import solve_ivp

from rotto_dyn.analytic.lagrangian import (
    FrontalImpactParameters,
    TwoLinkPendulum,
    frontal_impact_reference,
    frontal_impact_thesis,
    frontal_kinetic_matrix,
)
from rotto_dyn.errors import RottoError

Array = np.ndarray

PENDULUM = TwoLinkPendulum.frontal()
IMPACT = FrontalImpactParameters.from_parameters()
GAMMA1 = PENDULUM.gamma1

#: initial pivot angle of Figs. 4.5 and 4.8 [rad], released at rest in the right stance
PHI0 = math.radians(3.0)
#: actuator chain of section 4.4: PD gains (3.74), set-point and torque limits (3.75),
#: torque lag time constant [s] and damping
K_P, K_D, ALPHA_MAX, M_MAX = 200.0, 10.0, math.radians(10.0), 5.0
T_LAG, XI_LAG = 0.009, 0.707
#: gain of the intuitive law (3.83) [rad/J]
GAMMA = 0.14
#: the run ends (status "fell") when phi_t or the body roll reaches this [rad]
FALL_ANGLE = math.radians(30.0)

#: a post-impact pivot velocity at most this [rad/s] drives the new swing foot into the
#: ground: the impact repeats, or (below ``REST_SPEED``) the mechanism is in double support
LIFT_SPEED = 1e-9
REST_SPEED = 1e-7
#: repeated impacts at one instant before the mechanism counts as in double support
MAX_REPEATS = 60
#: ten impacts within this time [s] also count as an accumulation (double support)
ZENO_WINDOW = 1e-5
#: loop iterations without progress in time before the run ends "stalled"
MAX_IDLE = 200
MAX_STEP = 0.005  # [s] integrator step limit (the actuator lag is 9 ms)

Law = Literal["blocked", "pd", "intuitive"]
LAWS: tuple[str, ...] = ("blocked", "pd", "intuitive")


class FrontalReferenceError(RottoError, ValueError):
    """A bad argument to the reference simulator (non-positive duration, tolerance, cap)."""


class UnknownReadingError(RottoError, KeyError):
    """A reading or law name the reference simulator does not know."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


@dataclass(frozen=True)
class Reading:
    """One way of reading the thesis's frontal model (module docstring)."""

    name: str
    description: str
    impact_map: Literal["exact", "printed"] = "exact"
    psi_offset: float = 0.0
    """[rad] added to the body roll to give the map's ``psi``"""
    transfer: Literal["mirror", "same"] = "mirror"
    body_zero: Literal["roll", "ob"] = "roll"

    @property
    def alpha_zero(self) -> float:
        """``alpha_t`` of the held, welded, initial and zero-energy body posture [rad]."""
        return GAMMA1 if self.body_zero == "roll" else 0.0


READINGS: dict[str, Reading] = {
    r.name: r
    for r in (
        Reading("A_exact_mirror", "physical model: exact map (3.60)-(3.71), mirror swap"),
        Reading(
            "B1_printed_mirror_psi=roll",
            "printed map (3.72)-(3.73), psi = body roll",
            impact_map="printed",
        ),
        Reading(
            "B1b_printed_mirror_psi=alpha_t",
            "printed map, psi = alpha_t (from OB)",
            impact_map="printed",
            psi_offset=GAMMA1,
        ),
        Reading("B2_exact_same", "exact map, alpha_t and torque kept at the swap", transfer="same"),
        Reading(
            "B3_printed_same",
            "printed map, alpha_t and torque kept at the swap",
            impact_map="printed",
            transfer="same",
        ),
        Reading(
            "B3b_printed_same_psi=alpha_t",
            "printed map with psi = alpha_t, alpha_t kept at the swap",
            impact_map="printed",
            psi_offset=GAMMA1,
            transfer="same",
        ),
        Reading(
            "C2_ob_same",
            "exact map, alpha from OB (4.1) held/zero, alpha_t kept at the swap",
            transfer="same",
            body_zero="ob",
        ),
    )
}


def reading(name: str | Reading) -> Reading:
    """The reading called ``name`` (a :class:`Reading` passes through)."""
    if isinstance(name, Reading):
        return name
    try:
        return READINGS[name]
    except KeyError:
        raise UnknownReadingError(
            f"unknown reading {name!r}; valid readings: {', '.join(READINGS)}"
        ) from None


def _end_status(sol: Any, fall_event: int) -> str | None:
    """``"solver_failed"`` or ``"fell"`` when an integration segment ends the run."""
    if sol.status < 0:
        return "solver_failed"
    if sol.status == 1 and sol.t_events[fall_event].size:
        return "fell"
    return None


# --------------------------------------------------------------------------- impacts
def welded_impact(prm: FrontalImpactParameters, psi: float, dphi: float) -> float:
    """``phi'+`` of the welded mechanism (body at absolute angle ``psi``) landing on F.

    The free coordinates ``z = [x, y, phi, psi]`` and kinetic-energy matrix of (3.60) as in
    :func:`rotto_dyn.analytic.lagrangian.frontal_impact_reference`, restricted to the rigid
    mechanism ``psi' = phi'``; F's velocity vanishes after the impact (3.65), O carries no impulse.
    """
    ob, g1 = prm.OB, prm.gamma1
    M = frontal_kinetic_matrix(prm, psi)
    S = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    M_w = S.T @ M @ S  # z = S [x, y, phi]
    J_F = np.array([[1.0, 0.0, ob * math.cos(g1)], [0.0, 1.0, ob * math.sin(g1)]])
    w_minus = np.array([-ob * math.cos(g1) * dphi, ob * math.sin(g1) * dphi, dphi])
    K = np.block([[M_w, -J_F.T], [J_F, np.zeros((2, 2))]])
    sol = np.linalg.solve(K, np.concatenate([M_w @ w_minus, np.zeros(2)]))
    return float(sol[2])


def impact_map(
    rd: Reading, alpha_t: float, dphi: float, dalpha: float, blocked: bool = False
) -> tuple[float, float]:
    """``(phi_t'+, alpha_t'+)`` in the old stance's coordinates at ``phi_t = 0``."""
    psi = alpha_t - GAMMA1 + rd.psi_offset
    if blocked:
        if rd.impact_map == "exact":
            return welded_impact(IMPACT, psi, dphi), 0.0
        return frontal_impact_thesis(IMPACT, psi, dphi, 0.0)[0], 0.0
    if rd.impact_map == "exact":
        dp, da, _ = frontal_impact_reference(IMPACT, psi, dphi, dalpha)
        return dp, da
    return frontal_impact_thesis(IMPACT, psi, dphi, dalpha)


def _swap(rd: Reading, x: Array) -> Array:
    """The state in the new stance's coordinates (``phi_t = 0`` at the swap)."""
    y = x.copy()
    y[2] = -y[2]
    y[3] = -y[3]
    if rd.transfer == "mirror":
        y[1] = 2.0 * GAMMA1 - y[1]
        y[4], y[5] = -y[4], -y[5]
    return y


# --------------------------------------------------------------------------- energy
def energy(rd: Reading, phi: Array, alpha: Array, dphi: Array, dalpha: Array) -> Array:
    """``H`` [J] (vectorised): total energy above the rest posture in double support."""
    tp = PENDULUM
    c = np.cos(alpha)
    j1 = tp.a11 + tp.a22 + 2.0 * tp.a12 * c
    j2 = tp.a22 + tp.a12 * c
    T = 0.5 * (j1 * dphi**2 + 2.0 * j2 * dphi * dalpha + tp.a22 * dalpha**2)
    V = (
        tp.b11 * np.cos(phi - tp.gamma0)
        + tp.b12 * np.cos(phi - tp.gamma1)
        + tp.b13 * np.cos(phi + alpha - tp.gamma2)
    )
    return np.asarray(T + V - tp.potential_energy(np.array([0.0, rd.alpha_zero])))


# --------------------------------------------------------------------------- simulation
@dataclass(frozen=True)
class Impact:
    """One impact: its time [s] and the energy ``H`` [J] just before and after."""

    t: float
    H_before: float
    H_after: float
    dphi_before: float
    """[rad/s] pivot velocity before, in the old stance's coordinates"""
    dphi_after: float
    """[rad/s] after, in the new stance's coordinates"""


@dataclass
class Run:
    """A simulated run; arrays are per sample, the state in stance coordinates."""

    reading: Reading
    law: str
    t: Array
    phi_t: Array
    alpha_t: Array
    dphi_t: Array
    dalpha_t: Array
    torque: Array
    """torque lag state ``M`` in stance coordinates [N m] (the applied torque is it
    clipped to ``M_MAX``)"""
    side: Array
    H: Array
    impacts: list[Impact] = field(default_factory=list)
    status: str = "completed"
    """``completed`` (t_end reached), ``rest`` (welded body at rest in double support),
    ``fell``, ``max_impacts``, ``stalled`` or ``solver_failed``"""

    @property
    def phi(self) -> Array:
        """The project's physical pivot angle [rad] (meaningful for the mirror transfer)."""
        return np.asarray(self.side * self.phi_t)

    @property
    def body_roll(self) -> Array:
        """The project's physical body roll [rad] (meaningful for the mirror transfer)."""
        return np.asarray(self.side * (self.alpha_t - GAMMA1))

    @property
    def t_end(self) -> float:
        return float(self.t[-1])


def _check(ok: bool, what: str) -> None:
    if not ok:
        raise FrontalReferenceError(what)


def simulate(
    rd: str | Reading,
    law: str = "blocked",
    *,
    setpoint: float | Callable[[float], float] = 0.25,
    gamma: float = GAMMA,
    t_end: float = 20.0,
    max_impacts: int = 3000,
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> Run:
    """Release the mechanism at ``phi_t = 3 deg`` at rest in the right stance.

    Args:
        rd: a reading or its name (:data:`READINGS`).
        law: ``"blocked"``, ``"pd"`` or ``"intuitive"`` (module docstring).
        setpoint: energy set point ``H_s`` [J] of the intuitive law, or ``H_s(t)``.
        gamma: gain of the intuitive law [rad/J].
        t_end: duration [s].
        max_impacts: the run ends (status ``"max_impacts"``) after this many impacts.
    """
    rd = reading(rd)
    if law not in LAWS:
        raise UnknownReadingError(f"unknown law {law!r}; valid laws: {', '.join(LAWS)}")
    _check(t_end > 0 and math.isfinite(t_end), f"t_end = {t_end} s must be > 0")
    _check(max_impacts >= 1, f"max_impacts = {max_impacts} must be >= 1")
    _check(rtol > 0 and atol > 0, "rtol and atol must be > 0")
    _check(math.isfinite(gamma), f"gamma = {gamma} must be finite")
    if callable(setpoint):
        Hs = setpoint
    else:
        level = float(setpoint)

        def Hs(t: float) -> float:
            return level

    return _Simulation(rd, law, Hs, gamma, t_end, max_impacts, rtol, atol).run()


#: a terminal event of ``solve_ivp``, ``g(t, x)``
_Event = Callable[[float, Array], float]


@dataclass
class _Course:
    """A run as it goes: the time [s], the state, the stance side (+1, -1), whether in
    double support, and the samples and impacts so far."""

    x: Array
    t: float = 0.0
    side: float = 1.0
    in_ds: bool = False
    ts: list[Array] = field(default_factory=list)
    xs: list[Array] = field(default_factory=list)
    sides: list[Array] = field(default_factory=list)
    impacts: list[Impact] = field(default_factory=list)

    def record(self, sol: Any) -> None:
        """Keep the samples of an integration segment, on the current side."""
        self.ts.append(sol.t)
        self.xs.append(sol.y.T)
        self.sides.append(np.full(sol.t.size, self.side))


class _Simulation:
    def __init__(
        self,
        rd: Reading,
        law: str,
        Hs: Callable[[float], float],
        gamma: float,
        t_end: float,
        max_impacts: int,
        rtol: float,
        atol: float,
    ) -> None:
        self.rd, self.law, self.Hs, self.gamma = rd, law, Hs, gamma
        self.t_end, self.max_impacts = t_end, max_impacts
        self.ivp: dict[str, Any] = dict(method="DOP853", rtol=rtol, atol=atol, max_step=MAX_STEP)
        self.blocked = law == "blocked"

    # ---- continuous dynamics
    def H(self, x: Array) -> float:
        return float(energy(self.rd, x[0], x[1], x[2], x[3]))

    def _lag(self, t: float, x: Array) -> tuple[float, float]:
        """``(applied torque, M'')`` of the actuator chain."""
        alpha_s = 0.0
        if self.law == "intuitive":
            alpha_s = -self.gamma * (self.Hs(t) - self.H(x))
        alpha_s = float(np.clip(alpha_s, -ALPHA_MAX, ALPHA_MAX))
        err = alpha_s - (x[1] - self.rd.alpha_zero)
        u = float(np.clip(K_P * err - K_D * x[3], -M_MAX, M_MAX))
        ddM = (u - x[4] - 2.0 * XI_LAG * T_LAG * x[5]) / T_LAG**2
        return float(np.clip(x[4], -M_MAX, M_MAX)), ddM

    def stance(self, t: float, x: Array) -> Array:
        q, w = x[:2], x[2:4]
        tp = PENDULUM
        if self.blocked:
            M = tp.mass_matrix(q)
            h = tp.bias(q, np.array([w[0], 0.0]))
            return np.array([w[0], 0.0, -h[0] / M[0, 0], 0.0, 0.0, 0.0])
        tau, ddM = self._lag(t, x)
        acc = np.linalg.solve(tp.mass_matrix(q), np.array([0.0, tau]) - tp.bias(q, w))
        return np.array([w[0], w[1], acc[0], acc[1], x[5], ddM])

    def double_support(self, t: float, x: Array) -> Array:
        """Both feet down: the lower part fixed, the body turning on it."""
        y = x.copy()
        y[0] = y[2] = 0.0
        tau, ddM = self._lag(t, y)
        h = PENDULUM.bias(np.array([0.0, y[1]]), np.array([0.0, y[3]]))
        return np.array([0.0, y[3], 0.0, (tau - h[1]) / PENDULUM.a22, y[5], ddM])

    def lift_accelerations(self, t: float, x: Array) -> tuple[float, float]:
        """``phi_t''`` of the stance on O (the current foot) and on F, from double support."""
        y = x.copy()
        y[0] = y[2] = 0.0
        return float(self.stance(t, y)[2]), float(self.stance(t, _swap(self.rd, y))[2])

    # ---- hybrid loop
    def run(self) -> Run:
        stance_events, double_support_events = self._events()
        c = _Course(np.array([PHI0, self.rd.alpha_zero, 0.0, 0.0, 0.0, 0.0]))
        status = "completed"
        idle = 0
        while c.t < self.t_end:
            t_start = c.t
            if c.in_ds:
                ended = self._double_support_phase(c, double_support_events)
            else:
                ended = self._stance_phase(c, stance_events)
            if ended:
                status = ended
                break
            idle = idle + 1 if c.t - t_start < 1e-12 else 0
            if idle > MAX_IDLE:
                status = "stalled"
                break
        return self._result(c, status)

    def _events(self) -> tuple[tuple[_Event, ...], tuple[_Event, ...]]:
        """The loop's terminal events: in single support the swing foot's touchdown and a
        fall; in double support the lift of O, of F, and a fall."""

        def touchdown(t: float, x: Array) -> float:
            return float(x[0])

        def fall(t: float, x: Array) -> float:
            return FALL_ANGLE - max(abs(x[0]), abs(x[1] - GAMMA1))

        def lift_o(t: float, x: Array) -> float:
            return self.lift_accelerations(t, x)[0]

        def lift_f(t: float, x: Array) -> float:
            return self.lift_accelerations(t, x)[1]

        touchdown.terminal, touchdown.direction = True, -1  # type: ignore[attr-defined]
        fall.terminal = True  # type: ignore[attr-defined]
        lift_o.terminal, lift_o.direction = True, 1  # type: ignore[attr-defined]
        lift_f.terminal, lift_f.direction = True, 1  # type: ignore[attr-defined]
        return (touchdown, fall), (lift_o, lift_f, fall)

    def _double_support_phase(self, c: _Course, events: tuple[_Event, ...]) -> str | None:
        """Both feet down: lift O or F at once if its acceleration says so, else integrate
        until one lifts (or the run ends: its status)."""
        if self.blocked:
            return "rest"  # the welded mechanism has come to rest
        a_o, a_f = self.lift_accelerations(c.t, c.x)
        if a_o > 0:
            c.in_ds = False
        elif a_f > 0:
            c.x, c.side, c.in_ds = _swap(self.rd, c.x), -c.side, False
        else:
            span = (c.t, self.t_end)
            sol = solve_ivp(self.double_support, span, c.x, events=events, **self.ivp)
            c.record(sol)
            c.t, c.x = float(sol.t[-1]), sol.y[:, -1].copy()
            c.x[0] = c.x[2] = 0.0
            ended = _end_status(sol, fall_event=2)
            if ended:
                return ended
            if sol.status == 1 and sol.t_events[1].size:
                c.x, c.side = _swap(self.rd, c.x), -c.side
            c.in_ds = False
        return None

    def _stance_phase(self, c: _Course, events: tuple[_Event, ...]) -> str | None:
        """One foot down: integrate to the touchdown and apply its impact(s); double support
        follows a chatter of impacts (the run's status if it ends)."""
        sol = solve_ivp(self.stance, (c.t, self.t_end), c.x, events=events, **self.ivp)
        c.record(sol)
        c.t, c.x = float(sol.t[-1]), sol.y[:, -1].copy()
        ended = _end_status(sol, fall_event=1)
        if ended:
            return ended
        if sol.status == 1 and sol.t_events[0].size:
            c.side, c.in_ds = self._impacts(c.t, c.x, c.side, c.impacts)
            if len(c.impacts) >= self.max_impacts:
                return "max_impacts"
            if len(c.impacts) >= 10 and c.impacts[-1].t - c.impacts[-10].t < ZENO_WINDOW:
                c.in_ds = True
                c.x[2] = 0.0
        return None

    def _result(self, c: _Course, status: str) -> Run:
        t_all = np.concatenate(c.ts) if c.ts else np.array([0.0])
        x_all = np.vstack(c.xs) if c.xs else c.x[None, :]
        H = energy(self.rd, x_all[:, 0], x_all[:, 1], x_all[:, 2], x_all[:, 3])
        return Run(
            self.rd,
            self.law,
            t_all,
            x_all[:, 0],
            x_all[:, 1],
            x_all[:, 2],
            x_all[:, 3],
            x_all[:, 4],
            np.concatenate(c.sides) if c.sides else np.array([1.0]),
            H,
            c.impacts,
            status,
        )

    def _impacts(
        self, t: float, x: Array, side: float, impacts: list[Impact]
    ) -> tuple[float, bool]:
        """Impact(s) at the touchdown, in place on ``x``: repeated while the new swing foot
        is driven into the ground. Returns the new side and whether in double support."""
        for _ in range(MAX_REPEATS):
            x[0] = 0.0
            H_before, dphi_before = self.H(x), float(x[2])
            x[2], x[3] = impact_map(self.rd, x[1], x[2], x[3], self.blocked)
            x[:] = _swap(self.rd, x)
            side = -side
            impacts.append(Impact(t, H_before, self.H(x), dphi_before, float(x[2])))
            if x[2] > LIFT_SPEED or len(impacts) >= self.max_impacts:
                return side, False
            if abs(x[2]) < REST_SPEED:
                break
        x[2] = 0.0
        return side, True


# --------------------------------------------------------------------------- metrics
def decay_time(run: Run, fraction: float = 0.1) -> float:
    """Time [s] for ``H`` to fall below ``fraction`` of its start (inf: never)."""
    below = np.flatnonzero(run.H < fraction * run.H[0])
    return float(run.t[below[0]]) if below.size else math.inf


def mean_energy(run: Run, t0: float, t1: float) -> float:
    """Time average of ``H`` over ``[t0, t1]`` [J] (nan if the run has no samples there)."""
    m = (run.t >= t0) & (run.t <= t1)
    if m.sum() < 2:
        return math.nan
    t, h = run.t[m], run.H[m]
    return float(np.trapezoid(h, t) / (t[-1] - t[0]))


#: the protocol of the table: durations [s] and the intuitive law's set points [J]
BLOCKED_END, PD_END, INTUITIVE_END = 120.0, 60.0, 8.0
SETPOINTS = (0.25, 0.4)
#: the thesis's claims: PD damps 2.5 x slower than blocked (Fig. 4.8; 2 x in section 4.5),
#: (3.83) reaches its set points (Fig. 4.18). A reading "reproduces" them when the
#: slowdown is in SLOWDOWN_RANGE and each mean energy is within SETPOINT_RTOL of its set
#: point: deliberately generous bands.
THESIS_SLOWDOWN = 2.5
SLOWDOWN_RANGE = (1.5, 3.5)
SETPOINT_RTOL = 0.2


def _task(name: str, law: str, setpoint: float) -> dict[str, Any]:
    if law == "blocked":
        r = simulate(name, "blocked", t_end=BLOCKED_END)
    elif law == "pd":
        r = simulate(name, "pd", t_end=PD_END)
    else:
        r = simulate(name, "intuitive", setpoint=setpoint, t_end=INTUITIVE_END, max_impacts=2000)
    out: dict[str, Any] = {"status": r.status, "impacts": len(r.impacts)}
    if r.impacts:
        out["first_impact_ratio"] = r.impacts[0].H_after / r.impacts[0].H_before
    out["decay10_s"] = decay_time(r)
    out["mean_energy_4_8_s_J"] = mean_energy(r, INTUITIVE_END / 2, INTUITIVE_END)
    return out


Progress = Callable[[int, int, str], None]


def readings_table(
    names: Sequence[str] | None = None, jobs: int = 1, progress: Progress | None = None
) -> list[dict[str, Any]]:
    """For each reading: blocked decay (first impact's energy ratio, time to 10 % of
    ``H0``, 120 s), PD decay (time to 10 %, 60 s) and its ratio to the blocked one, the
    intuitive law's mean energy over 4-8 s of an 8 s run at each of :data:`SETPOINTS`.
    ``progress(done, total, what)`` is called after each run."""
    names = list(names) if names is not None else list(READINGS)
    for n in names:
        reading(n)
    _check(jobs >= 1, f"jobs = {jobs} must be >= 1")
    tasks = [(n, "blocked", 0.0) for n in names] + [(n, "pd", 0.0) for n in names]
    tasks += [(n, "intuitive", h) for n in names for h in SETPOINTS]
    res: dict[tuple[str, str, float], dict[str, Any]] = {}

    def done(task: tuple[str, str, float], out: dict[str, Any]) -> None:
        res[task] = out
        if progress is not None:
            name, law, h = task
            progress(
                len(res), len(tasks), f"{name} {law}" + (f" {h} J" if law == "intuitive" else "")
            )

    if jobs == 1:
        for task in tasks:
            done(task, _task(*task))
    else:
        with ProcessPoolExecutor(jobs) as pool:
            futures = {pool.submit(_task, *task): task for task in tasks}
            for fut in as_completed(futures):
                done(futures[fut], fut.result())
    rows = []
    for n in names:
        b, p = res[(n, "blocked", 0.0)], res[(n, "pd", 0.0)]
        tb, tp = b["decay10_s"], p["decay10_s"]
        slowdown = tp / tb if math.isfinite(tb) and math.isfinite(tp) and tb > 0 else None
        means = {h: res[(n, "intuitive", h)]["mean_energy_4_8_s_J"] for h in SETPOINTS}
        reaches = all(abs(m - h) <= SETPOINT_RTOL * h for h, m in means.items())
        rd = READINGS[n]
        rows.append(
            {
                "reading": n,
                "description": rd.description,
                "reading_options": asdict(rd),
                "blocked_first_impact_ratio": b.get("first_impact_ratio"),
                "blocked_decay10_s": tb,
                "blocked_status": b["status"],
                "pd_decay10_s": tp,
                "pd_status": p["status"],
                "pd_over_blocked_decay": slowdown,
                "intuitive_mean_J": {str(h): m for h, m in means.items()},
                "intuitive_status": {str(h): res[(n, "intuitive", h)]["status"] for h in SETPOINTS},
                "reproduces_thesis": bool(
                    slowdown is not None
                    and SLOWDOWN_RANGE[0] <= slowdown <= SLOWDOWN_RANGE[1]
                    and reaches
                ),
            }
        )
    return rows


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "-"
    return "inf" if math.isinf(x) else f"{x:.{digits}f}"


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    head = (
        "| reading | blocked E+/E- | blocked t10 [s] | PD t10 [s] | PD/blocked "
        "| (3.83) H at 0.25 J | (3.83) H at 0.4 J | thesis? |"
    )
    lines = [head, "|" + "---|" * 8]
    for r in rows:
        tb = f"{_fmt(r['blocked_decay10_s'])} ({r['blocked_status']})"
        tp = f"{_fmt(r['pd_decay10_s'])} ({r['pd_status']})"
        h = [
            f"{_fmt(r['intuitive_mean_J'][str(s)])} ({r['intuitive_status'][str(s)]})"
            for s in SETPOINTS
        ]
        lines.append(
            f"| {r['reading']} | {_fmt(r['blocked_first_impact_ratio'], 4)} | {tb} | {tp} "
            f"| {_fmt(r['pd_over_blocked_decay'])} | {h[0]} | {h[1]} "
            f"| {'yes' if r['reproduces_thesis'] else 'no'} |"
        )
    return "\n".join(lines)


def conclusion(rows: Sequence[dict[str, Any]]) -> str:
    good = [r["reading"] for r in rows if r["reproduces_thesis"]]
    claim = (
        f"thesis: PD damps {THESIS_SLOWDOWN} x slower than blocked and (3.83) reaches "
        f"{' J and '.join(str(s) for s in SETPOINTS)} J"
    )
    if not good:
        return f"{claim}; none of the {len(rows)} readings reproduces both."
    return f"{claim}; reproduced by {', '.join(good)}."
