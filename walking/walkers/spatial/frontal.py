"""Frontal swinging of ROTTO (section 5.4.1): chapter 4's energy laws on the whole robot.

Chapter 4's mechanism is a two-link pendulum: a lower part rocking on its feet and a heavy
body the interlink joint leans. ROTTO has no torso roll joint, so its body is moved by the
legs (:class:`Sway`): both hip rolls at ``alpha`` and both ankle rolls at ``-alpha`` keep the
soles parallel to the pelvis and shift the pelvis and everything above it sideways over the
feet. The lower part is the pelvis with the soles, rocking on a sole edge:

* ``phi`` [rad], the frontal angle, is the pelvis roll about the world ``x`` axis (the
  ``base_roll`` coordinate). Positive raises the left side: the right sole carries the robot
  and the left foot is off the ground, as in the thesis's right stance; the sign changes at
  each support change.
* ``alpha`` [rad], the body's lean, is the commanded sway. Positive moves the pelvis to the
  right of the feet (``-y``), a positive rotation of the feet-to-pelvis line about ``x``.

Leaning the body the other way (both hip rolls at ``-alpha`` with the ankles held) was
measured too: with the soles held to the legs, both feet rest on parallel edges with the
legs tilted, and the robot leans onto them and stays there (``phi`` keeps its sign).

The energy ``H`` is the robot's and the ground springs' above standing still
(:meth:`walking.walkers.spatial.Rotto3D.energy`), chapter 4's oscillation energy for the whole
robot. The laws:

* ``intuitive``, (3.83): ``alpha = -gamma (H_s - H) sign(phi)``, the body leaning by the
  energy deficit towards the side it will fall to;
* ``optimal``, (3.80)-(3.81): the lean ``|a| <= alpha* = min(alpha_max, gamma |H_s - H|)``
  that maximizes (a deficit) or minimizes (an excess) ``f(p, a) j1(a)`` on ROTTO reduced to
  chapter 4's two-link pendulum (:class:`walking.walkers.spatial.reduction.EdgeReduction`);
* ``reaching`` (beyond the thesis, the frontal form of the sagittal issue's law): (3.83) on
  a reference ``R`` in place of ``H_s``, with ``R' = k (H_s - H)``, from ``R = H_s``. (3.83)
  alone settles below its set point, where its injection equals the impacts' loss.

Both see ``H`` through a short lag (:class:`FrontalLaw`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rotto_dyn.hybrid import Guard, Mode, SimLog, SimulationSettings, simulate
from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.oscillators.frontal.controllers import STEP_GAIN
from walking.walkers.spatial.robot import TOL, LegGains, Rotto3D, Sway

if TYPE_CHECKING:
    from walking.walkers.spatial.reduction import EdgeReduction

#: gain of (3.83) on ROTTO [rad/J] (assumed: chapter 4's 0.14 rad/J is for a 0.25-0.45 J
#: rocking; ROTTO's rocks at about 1.5 J)
GAMMA = 0.1
#: largest lean [rad] (assumed, a fifth of the hip roll's 0.6 rad range)
ALPHA_MAX = 0.2
#: the half swing the reaching law's rate is scaled by [s] (measured: ROTTO rocks at about
#: 1 s a cycle at 1.5 J)
HALF_SWING = 0.5
#: the reaching law's rate [1/s]: the per-swing gain of :mod:`walking.oscillators.frontal` over a
#: swing
REACH_RATE = STEP_GAIN / HALF_SWING
LAWS = ("intuitive", "optimal", "reaching")
#: the lag of the energy the laws see [s] (assumed: a tenth of a half swing)
TAU_H = 0.05
#: a fall: the pelvis below this height [m] (it stands at 0.6975 m) ...
FALL_HEIGHT = 0.5
#: ... or tilted more than this from upright [rad]
FALL_TILT = math.radians(30.0)


def frontal_angle(q: Array) -> float:
    """``phi`` [rad], the pelvis roll (module docstring)."""
    return float(q[5])


def frontal_rate(v: Array) -> float:
    """``phi'`` [rad/s]."""
    return float(v[5])


@dataclass(frozen=True)
class FrontalLaw:
    """The lean ``alpha(t, q, v, z)`` of a law of :data:`LAWS` (module docstring), on the
    energy seen through a first-order lag ``tau_H h' = H - h``.

    The lag is needed: with the laws on ``H`` itself the stiff loops close an algebraic
    loop (a rise of ``H`` moves ``alpha``, the legs' work on the move raises ``H``).
    Measured on a 3-D walk: the stance foot slipped, ``H`` rose from 1.0 to 1.4 J in 10 ms,
    and the loops then put 1 kW into the sway until ``H`` reached 10.8 J.

    States: ``h`` [J], then ``R`` [J] for the reaching law. The optimal law needs the
    robot's ``reduction`` (:func:`frontal_law` builds it)."""

    H: Callable[[Array, Array], float]
    Hs: Callable[[float], float]
    law: str = "intuitive"
    gamma: float = GAMMA
    alpha_max: float = ALPHA_MAX
    reach_rate: float = REACH_RATE
    tau_H: float = TAU_H
    reduction: EdgeReduction | None = None

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ControllerError(f"unknown frontal law {self.law!r}; choose one of {LAWS}")
        if self.law == "optimal" and self.reduction is None:
            raise ControllerError("the optimal law needs the robot's EdgeReduction")
        if not (self.gamma > 0 and 0 < self.alpha_max <= 0.6 and self.reach_rate > 0):
            raise ControllerError(
                f"frontal law gamma = {self.gamma} > 0, alpha_max = {self.alpha_max} in "
                f"(0, 0.6] rad (the hip roll's range), reach_rate = {self.reach_rate} > 0"
            )
        if not self.tau_H > 0:
            raise ControllerError(f"the energy's lag tau_H = {self.tau_H} s must be positive")

    @property
    def n_states(self) -> int:
        return 2 if self.law == "reaching" else 1

    def start(self, t: float = 0.0, H0: float = 0.0) -> Array:
        """The states at the start: ``h = H0`` (the energy at the start), ``R = H_s(t)``."""
        return np.array([H0, self.Hs(t)]) if self.law == "reaching" else np.array([H0])

    def alpha(self, t: float, q: Array, v: Array, z: Array, side: float | None = None) -> float:
        """The lean [rad]; ``side`` (+1 right, -1 left) stands for ``sign(phi)`` where the
        caller keeps the support side itself."""
        ref = float(z[1]) if self.law == "reaching" else self.Hs(t)
        s = side if side is not None else (float(np.sign(frontal_angle(q))) or 1.0)
        if self.law == "optimal" and self.reduction is not None:
            dH = ref - float(z[0])
            if dH == 0.0:
                return 0.0
            a_star = min(self.alpha_max, self.gamma * abs(dH))
            return self.reduction.optimal(q, s, a_star, dH > 0)
        a = -self.gamma * (ref - float(z[0])) * s
        return float(np.clip(a, -self.alpha_max, self.alpha_max))

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        dh = (self.H(q, v) - float(z[0])) / self.tau_H
        if self.law != "reaching":
            return np.array([dh])
        return np.array([dh, self.reach_rate * (self.Hs(t) - float(z[0]))])


def frontal_law(
    robot: Rotto3D,
    Hs: Callable[[float], float],
    law: str = "intuitive",
    gamma: float = GAMMA,
    posture: Array | None = None,
) -> FrontalLaw:
    """The frontal law ``law`` on ``robot``'s energy, its reduction (for the optimal law)
    about ``posture`` (default :meth:`Rotto3D.bent`)."""
    reduction = None
    if law == "optimal":
        from walking.walkers.spatial.reduction import EdgeReduction

        reduction = EdgeReduction(robot, robot.bent() if posture is None else posture)
    return FrontalLaw(robot.energy, Hs, law, gamma, reduction=reduction)


@dataclass
class SwingController:
    """Position loops on the leg joints at a posture plus the frontal law's lean
    (:class:`rotto_dyn.hybrid.Controller`)."""

    robot: Rotto3D
    law: FrontalLaw
    posture: Array

    def __post_init__(self) -> None:
        self.sway = Sway.of(self.robot)
        self.n_states = self.law.n_states

    @property
    def gains(self) -> LegGains:
        """The loops' gains (:class:`walking.walkers.spatial.robot.LoopController`): the robot's."""
        return self.robot.gains

    def setpoints(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return self.sway.apply(self.posture.copy(), self.law.alpha(t, q, v, z))

    leg_setpoints = setpoints

    def torque(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return loop_torques(self.robot, self.setpoints(t, q, v, z), q, v)

    def dz(self, t: float, q: Array, v: Array, z: Array) -> Array:
        return self.law.dz(t, q, v, z)


def loop_torques(robot: Rotto3D, ref: Array, q: Array, v: Array) -> Array:
    """(3.74)-(3.75) on the twelve leg joints."""
    g: LegGains = robot.gains
    j = robot.legs
    tau = np.zeros(robot.body.nv)
    tau[j] = np.clip(g.K_p * (ref - q[j]) - g.K_D * v[j], -g.M_max, g.M_max)
    return tau


def fall_guard(robot: Rotto3D) -> Guard:
    """Ends a run when the robot falls: the pelvis below :data:`FALL_HEIGHT` or tilted more
    than :data:`FALL_TILT` (pitch or roll)."""

    def margin(t: float, q: Array, v: Array, z: Array) -> float:
        return min(float(q[2]) - FALL_HEIGHT, FALL_TILT - max(abs(q[4]), abs(q[5])))

    return Guard("fall", margin, direction=-1.0)


def setpoint(Hs: float | Callable[[float], float], ramp: float = 0.0) -> Callable[[float], float]:
    """The energy set point as a function of time [J]: ``Hs`` (a constant or a function of
    time), scaled by a straight ramp from 0 to 1 over the first ``ramp`` [s]."""
    if not (math.isfinite(ramp) and ramp >= 0):
        raise ControllerError(f"set-point ramp {ramp} s must be finite and >= 0")
    if callable(Hs):
        given = Hs
    else:
        if not (math.isfinite(Hs) and Hs >= 0):
            raise ControllerError(f"energy set point {Hs} J must be finite and >= 0")
        value = float(Hs)

        def given(t: float) -> float:
            return value

    length = float(ramp)
    if length == 0:
        return given

    def fn(t: float) -> float:
        return given(t) * min(1.0, t / length)

    return fn


def default_settings(dt_log: float = 5e-3) -> SimulationSettings:
    """The integration of a frontal or 3-D run: BDF at :data:`walking.walkers.spatial.robot.TOL`
    with the model's Jacobian (:func:`rotto_dyn.hybrid.flow_jacobian`; BENCHMARKS.md:
    half the right-hand sides of scipy's differences, and Radau and LSODA slower)."""
    return SimulationSettings(rtol=TOL, atol=TOL, method="BDF", dt_log=dt_log, jacobian="model")


@dataclass(frozen=True)
class SwingRun:
    """A frontal swinging run: the log and its measures."""

    log: SimLog
    Hs: Callable[[float], float]
    H: Array
    """[J] per sample"""
    phi: Array
    """[rad] per sample"""
    phi_rate: Array
    """[rad/s] per sample"""
    normal: Array
    """vertical reactions [N], ``(samples, 2)``: left, right"""

    @property
    def t(self) -> Array:
        return self.log.t

    def crossings(self) -> Array:
        """Times of the support changes [s]: ``phi`` through zero."""
        t, p = self.t, self.phi
        k = np.nonzero(np.sign(p[1:]) * np.sign(p[:-1]) < 0)[0]
        return t[k] - p[k] * (t[k + 1] - t[k]) / (p[k + 1] - p[k])

    def cycle_means(self) -> tuple[Array, Array]:
        """(end times [s], mean ``H`` [J]) of each full oscillation (two support changes)."""
        c = self.crossings()
        ends, means = [], []
        for a, b in zip(c[:-2:2], c[2::2], strict=True):
            m = (self.t >= a) & (self.t < b)
            if m.sum() > 1:
                ends.append(b)
                means.append(float(np.trapezoid(self.H[m], self.t[m]) / (self.t[m][-1] - a)))
        return np.array(ends), np.array(means)

    def lift_times(self, threshold: float = 1.0) -> Array:
        """Per foot, the time it spent off the ground [s] (reaction below ``threshold`` N)."""
        dt = np.gradient(self.t)
        return np.array([float(dt[self.normal[:, k] < threshold].sum()) for k in (0, 1)])


def swing(
    robot: Rotto3D,
    Hs: float | Callable[[float], float],
    duration: float,
    law: str = "intuitive",
    gamma: float = GAMMA,
    q0: Array | None = None,
    v0: Array | None = None,
    settings: SimulationSettings | None = None,
) -> SwingRun:
    """ROTTO swinging in the frontal plane for ``duration`` [s] under ``law`` towards the
    energy set point ``Hs`` [J] (a number or a function of time), its knees slightly bent
    (:meth:`Rotto3D.bent`), from standing still at its equilibrium (or from ``(q0, v0)``)."""
    if not duration > 0:
        raise ControllerError(f"duration {duration} s must be positive")
    Hs_fn = setpoint(Hs)
    posture = robot.bent()
    flaw = frontal_law(robot, Hs_fn, law, gamma, posture)
    ctrl = SwingController(robot, flaw, posture)
    q = robot.equilibrium(posture) if q0 is None else np.asarray(q0, float)
    v = np.zeros(robot.body.nv) if v0 is None else np.asarray(v0, float)
    mode = Mode("swing", robot.body, ctrl, (fall_guard(robot),), external=robot.contact)
    s = settings or default_settings()
    z0 = flaw.start(0.0, robot.energy(q, v))
    log = simulate({"swing": mode}, "swing", q, v, duration, z0=z0, settings=s)
    return measure(robot, log, Hs_fn)


def measure(robot: Rotto3D, log: SimLog, Hs: Callable[[float], float]) -> SwingRun:
    """The frontal measures of a run of ``robot``."""
    H = np.array([robot.energy(q, v) for q, v in zip(log.q, log.v, strict=True)])
    normal = np.array(
        [
            [robot.contact.feet(q, v)[s].force[2] for s in ("left", "right")]
            for q, v in zip(log.q, log.v, strict=True)
        ]
    )
    return SwingRun(
        log, Hs, H, log.q[:, 5].copy(), log.v[:, 5].copy(), normal.reshape(len(log.t), 2)
    )
