"""Walking the five-mass biped in the sagittal plane (thesis section 5.3).

One hybrid mode serves both legs (the two stance models have the same dynamics in the same
coordinates, stance leg first): single support on a passive point foot under the
controller of :mod:`walking.sagittal.controller`; the swing foot's touchdown triggers the
perfectly inelastic impact and the support swap (:class:`rotto_dyn.impact.SwingImpact`,
the old stance foot must leave the ground: this model has no double support), and the
controller's states follow their joints (:func:`~walking.sagittal.controller.swap_states`).

Touchdown is the swing foot reaching the ground ahead of the stance foot (behind, walking
backwards): the guard is ``z + max(0, d - x)`` (``x`` the foot's place along the walking
direction, ``d`` :data:`ARM` of the leg), so the foot just lifted behind does not land
again. A run ends early -- a fall -- when

* the hip sinks below :data:`FALL_HIP` of its standing height (``hip``),
* the torso tips more than :data:`FALL_TORSO` from the vertical (``torso``),
* a knee is hyper-extended by more than :data:`HYPEREXTENSION` (``knee``),
* the swing foot goes :data:`STUMBLE` under the ground short of a step (``stumble``),
* the old stance foot would be pulled into the ground by the impact (``double support``),
* the ground would have to pull the stance foot down (the normal force below zero:
  ``lift``) or hold it with more than the friction coefficient :data:`FRICTION` allows
  (``slip``): checked on the logged samples after the run, which is then cut there (not at
  the instants of impulses: :func:`_ground_violation`).

Every run reports its steps (times, lengths, speed), how the energy tracks its set point,
the torques and the cost of transport; :func:`walk_cycle` gives the stride map's fixed
point and Floquet multipliers with the controller in the loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from rotto_dyn.hybrid import Guard, Mode, Reset, RunEndedError, SimLog, SimulationSettings, simulate
from rotto_dyn.impact import SwingImpact
from rotto_dyn.model import RobotModel, load_model
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.orbit import StepError
from rotto_dyn.params import gravity, parameters
from walking.errors import ControllerError
from walking.orbits import NEUTRAL_TOL
from walking.pushes import push_problem
from walking.sagittal.constraint import StepConstraint, reduced_constraint
from walking.sagittal.controller import SagittalController, WalkParameters, swap_states
from walking.sagittal.measures import (
    FALL_HIP,
    FALL_TORSO,
    HYPEREXTENSION,
    MODE,
    STUMBLE,
    WalkResult,
    _ground_violation,
    _truncated,
    ground_force,
)
from walking.setpoints import StepSchedule, time_pairs

MODEL = "five_mass"
#: the touchdown guard is armed this fraction of the leg ahead of the stance foot
ARM = 0.05
#: the knee stops' stiffness [N m/rad] and damping [N m s/rad] (assumed: 1 deg of
#: hyper-extension under 87 N m)
STOP_STIFFNESS = 5000.0
STOP_DAMPING = 20.0
#: a knee strike is armed once the knee bends this much [rad]
STRIKE_ARM = 1e-9
#: a stance knee within this of straight [rad] is at its stop (:func:`knee_stop`)
KNEE_STOP_TOL = math.radians(1.0)
#: the old stance foot may move down this fast [m/s] after the impact and still leave
LIFT_TOL = 1e-9
#: integration tolerance (rtol = atol) and method of a walk: RK45 at 1e-7 puts the touchdowns
#: of a 10 s walk within 4e-7 s of DOP853's at 1e-8, in 40 % of the time
WALK_TOL = 1e-7
WALK_METHOD = "RK45"
#: the set-point-reaching law's reference at the start, as a fraction of the set point: the
#: proportional law's mean energy over a step is about twice its set point (measured: 1.84,
#: 3.75, 4.33 J at 0.5, 1, 1.5 J), so the walk starts near its cycle; from R = 0 the first
#: steps are slow enough to stall
START_REFERENCE = 0.5
#: the support leg's rate at the standing start [rad/s]
START_RATE = 0.3
#: a walk is simulated in pieces of this many seconds (progress, pushes) [s]
CHUNK = 1.0
#: integration tolerance of the stride map (Newton stops at 100 times it; the differenced
#: monodromy's noise is about it over :data:`walking.orbits.FD_STEP`)
CYCLE_TOL = 1e-8


class WalkError(ControllerError):
    """A walk that cannot be set up (bad set point, duration, push, model)."""


class FallError(StepError, RunEndedError):
    """A reset that ends the walk (a fall at the impact); a step map sees a failed step."""

    def __init__(self, message: str) -> None:
        StepError.__init__(self, message)
        RunEndedError.__init__(self, message)


class WalkInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM during a walk: ``log`` holds the pieces walked to the end (every
    :data:`CHUNK` seconds and at each push), from which :meth:`Walker.run` resumes; None
    if not one piece was done; ``interrupt`` the KeyboardInterrupt it stands for (a
    command line's SIGTERM is a subclass of its own, and says so in its exit code)."""

    def __init__(
        self,
        log: SimLog | None,
        interrupt: KeyboardInterrupt | None = None,
        t: float | None = None,
    ) -> None:
        super().__init__()
        self.log = log
        self.interrupt = interrupt if interrupt is not None else self
        self.t = float(log.t[-1]) if t is None and log is not None else t
        """the time walked to the end of the last piece [s] (None: not one piece)"""


@dataclass(frozen=True)
class Push:
    """A horizontal impulse [N s] on the torso at its centre of mass at time ``t`` [s]
    (positive forward)."""

    t: float
    impulse: float

    def __post_init__(self) -> None:
        if not (self.t > 0 and math.isfinite(self.t) and math.isfinite(self.impulse)):
            raise WalkError(f"push at t = {self.t} s of {self.impulse} N s: need t > 0, finite")


class Walker:
    """The five-mass biped's walking mode (module docstring).

    Args:
        constraint: the step constraint (default: the ballistic step of the reduced
            five-mass mechanism of the walk's amplitude,
            :func:`~walking.sagittal.constraint.reduced_constraint`).
        params: the controller's parameters.
        setpoint: the energy set point ``H_s(t)`` [J] (a number or a schedule).
    """

    def __init__(
        self,
        setpoint: float | StepSchedule,
        constraint: StepConstraint | None = None,
        params: WalkParameters | None = None,
        robot: RobotModel | None = None,
    ) -> None:
        self.params = params or WalkParameters()
        self.robot = robot or load_model(MODEL)
        if self.robot.name != MODEL:
            raise WalkError(f"the sagittal walk is for model {MODEL!r}, not {self.robot.name!r}")
        self.stance = self.robot.stance("left")
        self.impact = SwingImpact(self.stance, self.robot.stance("right"))
        if constraint is None:
            constraint = reduced_constraint(self.params.amplitude)
        self.constraint = constraint.scaled(self.params.amplitude)
        self.schedule = _schedule(setpoint)
        self.controller = SagittalController(
            self.stance, self.constraint, self.schedule, self.params
        )
        st = self.stance
        self.leg = float(st.frame_placement(st.neutral(), self.robot.root_link).translation[2])
        self.direction = 1.0 if self.params.direction == "forward" else -1.0
        self.torso_length = float(parameters(MODEL)["l_torso"])
        self.g = gravity()
        self.mode = self._mode(self.controller)

    @property
    def modes(self) -> dict[str, Mode]:
        return {MODE: self.mode}

    def _mode(self, ctrl: SagittalController) -> Mode:
        st, imp, sgn = self.stance, self.impact, self.direction
        armed = ARM * self.leg
        root = st.frame_id(self.robot.root_link)

        def touchdown(t: float, q: Array, v: Array, z: Array) -> float:
            p = st.swing_foot_placement(q).translation
            return float(p[2] + max(0.0, armed - sgn * p[0]))

        def reset(t: float, q: Array, v: Array, z: Array) -> Reset:
            q_new, v_new, lift = imp(q, v)
            v_new = knee_stop(st, q_new, v_new)
            if lift < -LIFT_TOL:
                raise FallError(
                    f"double support at t = {t:.4g} s: the impact would push the old stance "
                    f"foot into the ground ({lift:.3g} m/s); this model has no double support"
                )
            return Reset(MODE, q_new, v_new, ctrl.step_update(t, swap_states(z, ctrl.n_lag)))

        def hip(t: float, q: Array, v: Array, z: Array) -> float:
            pin.framesForwardKinematics(st.model, st.data, q)
            return float(st.data.oMf[root].translation[2]) - FALL_HIP * self.leg

        def torso(t: float, q: Array, v: Array, z: Array) -> float:
            return FALL_TORSO - abs(float(q[0] + q[1] + q[2]))

        def knee(t: float, q: Array, v: Array, z: Array) -> float:
            return min(float(-q[1]), float(q[4])) + HYPEREXTENSION

        def strike(j: int) -> Guard:
            sign = 1.0 if j == 1 else -1.0  # hyper-extension is +q1, -q4

            def fn(t: float, q: Array, v: Array, z: Array) -> float:
                # armed only once the knee is bent: on the stop (locked there by the
                # strike, or pressed on it) it does not fire again
                return float(-sign * q[j]) - STRIKE_ARM

            def lock(t: float, q: Array, v: Array, z: Array) -> Reset:
                q = q.copy()
                q[j] = 0.0  # on the stop: off the guard's zero
                return Reset(MODE, q, knee_stop(st, q, v, j), z.copy())

            return Guard(f"knee strike {j}", fn, -1.0, lock)

        def stumble(t: float, q: Array, v: Array, z: Array) -> float:
            return float(st.swing_foot_placement(q).translation[2]) + STUMBLE

        return Mode(
            MODE,
            st,
            ctrl,
            external=knee_stops,
            guards=(
                Guard("touchdown", touchdown, -1.0, reset),
                strike(1),
                strike(4),
                Guard("hip", hip, -1.0),
                Guard("torso", torso, -1.0),
                Guard("knee", knee, -1.0),
                Guard("stumble", stumble, -1.0),
            ),
        )

    # ------------------------------------------------------------------ states
    def standing(self, rate: float | None = None) -> tuple[Array, Array, Array]:
        """Upright on the left foot (the support leg vertical) in the posture the controller
        asks for there (the swing knee bent, the swing thigh where the constraint puts it,
        the torso between the thighs), the joints at rest (and torque lags, if any, at the
        static torques), tipping the walking way at ``rate`` [rad/s] (default
        :data:`START_RATE`): the start of a walk. From rest exactly the law (4.20) cannot
        start: its ``sign(omega1)`` is a relay of gain ``gamma |H - H_s| Delta_max`` at
        ``omega1 = 0`` (smoothed, a velocity feedback of ~5 rad per rad/s through the stance
        hip's loop), which makes the standing robot chatter."""
        p = self.params
        rate = START_RATE if rate is None else float(rate)
        if not (rate > 0 and math.isfinite(rate)):
            raise WalkError(f"start rate {rate} rad/s must be positive")
        f = self.constraint(0.0)[0]
        k2 = p.knee_max * (1.0 - min(abs(f), p.amplitude) / p.amplitude * (self.direction * f > 0))
        phi2 = f + 0.5 * self.controller.factor * k2
        q = np.array([0.0, 0.0, -0.5 * phi2, -0.5 * phi2, k2])
        g = self.stance.rnea(q, np.zeros(5), np.zeros(5))
        z = np.zeros(self.controller.n_states)
        if self.controller.n_lag:
            z[0:8:2] = g[1:]
        if p.law == "integral":
            z[-3] = START_REFERENCE * self.schedule(0.0)
        v = np.zeros(5)
        v[0] = self.direction * rate
        for _ in range(3):  # the torso at the lean the law asks for at the start
            u = self.controller.lean(0.0, q, v, z)[0]
            q[2], q[3] = -0.5 * phi2 + u, -0.5 * phi2 - u
        # the stance knee resting on its stop, pressed by the loop's preload: the stop's
        # deflection (a fraction of a degree) balances the loop and gravity at the knee, so
        # the first instant has the stop's reaction rather than a knee free to snap into it
        for _ in range(5):
            g = self.stance.rnea(q, np.zeros(5), np.zeros(5))
            tau = self.controller.torque(0.0, q, v, z)
            q[1] = max(float(tau[1] - g[1]) / STOP_STIFFNESS, 0.0)
        # the joints at rest, or moving as their set points do: whichever start the ground
        # holds with the least friction (forward the first, backward the second)
        moving = v.copy()
        for _ in range(5):
            moving[1:] = self.controller.setpoints(0.0, q, moving, z)[1]
        best, need = v, math.inf
        for cand in (v, moving):
            fx, fz = ground_force(self, q, cand, self.controller.torque(0.0, q, cand, z))
            if fz > 0 and abs(fx) / fz < need:
                best, need = cand, abs(fx) / fz
        return q, best, z

    def push(self, q: Array, v: Array, impulse: float) -> Array:
        """The velocity after a horizontal impulse [N s] at the torso's centre of mass
        (stance coordinates; the stance foot held by the ground)."""
        return torso_push(self.stance, self.robot.root_link, self.torso_length, q, v, impulse)

    # ------------------------------------------------------------------ runs
    def run(
        self,
        duration: float,
        start: tuple[Array, Array, Array] | None = None,
        pushes: Sequence[Push] = (),
        settings: SimulationSettings | None = None,
        progress: Callable[[float], None] | None = None,
        resume: SimLog | Iterable[SimLog] | None = None,
        tail: bool = False,
        sink: Callable[[SimLog], None] | None = None,
    ) -> WalkResult:
        """Walk for ``duration`` [s] from ``start`` (default :meth:`standing`), with the
        ``pushes``; ``progress(t)`` is called every :data:`CHUNK` simulated seconds.

        The walk is measured piece by piece as it goes (:class:`~walking.sagittal.measures.
        WalkTally`) and each piece's samples are passed to ``sink`` (a
        :class:`rotto_dyn.logfile.LogWriter`'s ``append``, say). ``tail``: keep only the
        walk's end in the result (``log`` and the per-sample arrays; its figure's time series
        thinned in ``overview``), so a walk of hours runs at the memory of seconds.

        ``resume``: the log of an interrupted walk of this walker (:class:`WalkInterrupted`),
        whole or in consecutive parts (:func:`rotto_dyn.logfile.log_pieces`), continued from
        its last piece, not walked again (its samples go to ``sink`` first); the result is
        the walk that was never interrupted, sample for sample.

        Raises:
            WalkInterrupted: Ctrl-C or SIGTERM, with the pieces walked so far (none kept with
                ``tail``: ``sink`` has them) and the time reached.
        """
        from walking.sagittal.measures import WalkTally

        check_run(duration, pushes, self.stance.total_mass)
        s = settings or SimulationSettings(
            dt_log=2e-3, rtol=WALK_TOL, atol=WALK_TOL, max_events=100_000, method=WALK_METHOD
        )
        tally = WalkTally(self, pushes, tail=tail)
        state, mode, t0 = start if start is not None else self.standing(), MODE, 0.0
        if resume is not None:
            last = None
            for part in [resume] if isinstance(resume, SimLog) else resume:
                taken = tally.add(part, joined=True)
                if sink is not None and taken.t.size:
                    sink(taken)
                last = part
            if last is None or not last.t.size:
                raise WalkError("the walk to resume has no samples")
            t0 = resumable(last, duration, pushes)
            state, mode = (last.q[-1], last.v[-1], last.z[-1]), last.mode[-1]
            if progress is not None:
                progress(t0)
        try:
            for piece in walk_pieces(
                self.modes, mode, state, t0, duration, pushes, s, self.controller, self.push
            ):
                taken = tally.add(piece)
                if sink is not None and taken.t.size:
                    sink(taken)
                if progress is not None:
                    progress(float(piece.t[-1]))
                if tally.ended:
                    break
        except KeyboardInterrupt as stop:
            t = tally.t if tally.kept else None
            raise WalkInterrupted(None if tail else tally.joined(), stop, t) from None
        return tally.result(reached=duration)


def check_run(duration: float, pushes: Sequence[Push], mass: float | None = None) -> None:
    """A walk's duration [s] and pushes must make sense (on a robot of ``mass`` [kg], if
    given, no push beyond :data:`walking.pushes.MAX_PUSH_SPEED`)."""
    if not (math.isfinite(duration) and duration > 0):
        raise WalkError(f"duration {duration} s must be positive and finite")
    for p in pushes:
        if p.t >= duration:
            raise WalkError(f"push at t = {p.t} s is after the walk's end ({duration} s)")
        why = push_problem(p.impulse, mass) if mass is not None else None
        if why is not None:
            raise WalkError(why)


def piece_ends(duration: float, pushes: Sequence[Push]) -> list[float]:
    """Where the pieces of a walk of ``duration`` [s] end: every :data:`CHUNK` seconds and
    at each push."""
    return sorted({*(p.t for p in pushes), *np.arange(CHUNK, duration, CHUNK).tolist(), duration})


def resumable(log: SimLog, duration: float, pushes: Sequence[Push]) -> float:
    """The time [s] an interrupted walk's ``log`` goes on from: the end of one of the walk's
    pieces, reached as the simulation went.

    Raises:
        WalkError: it ends elsewhere, or not as a completed piece does.
    """
    t0 = float(log.t[-1])
    if t0 not in piece_ends(duration, pushes) or log.status != "completed" or t0 >= duration:
        raise WalkError(
            f"the walk to resume ends at t = {t0:g} s ({log.status}), not at the end "
            f"of a piece of this walk (every {CHUNK:g} s and at each push)"
        )
    return t0


def walk_pieces(
    modes: dict[str, Mode],
    mode: str,
    start: tuple[Array, Array, Array],
    t0: float,
    duration: float,
    pushes: Sequence[Push],
    settings: SimulationSettings,
    controller: SagittalController,
    push: Callable[[Array, Array, float], Array],
    before: Callable[[str, Array], None] | None = None,
) -> Iterator[SimLog]:
    """The pieces of a walk of ``modes`` from ``start`` in ``mode`` at ``t0`` (0, or the end
    of a piece of this walk: :func:`piece_ends`; a push there is given first) to
    ``duration`` [s], each simulated in turn (``push(q, v, impulse)`` gives the velocity
    after a push, ``before(mode, z)`` is called before each piece), until one does not
    complete."""
    q, v, z = start
    kicks = {p.t: p.impulse for p in pushes}
    if t0 in kicks:
        v = push(q, v, kicks[t0])
    try:
        for t_end in (c for c in piece_ends(duration, pushes) if c > t0):
            controller.t0 = t0
            if before is not None:
                before(mode, z)
            log = _shifted(simulate(modes, mode, q, v, t_end - t0, z, settings), t0)
            yield log
            if log.status != "completed" or t_end >= duration:
                return
            q, v, z, mode = log.q[-1], log.v[-1], log.z[-1], log.mode[-1]
            if t_end in kicks:
                v = push(q, v, kicks[t_end])
            t0 = t_end
    finally:
        controller.t0 = 0.0


def run_pieces(
    modes: dict[str, Mode],
    mode: str,
    start: tuple[Array, Array, Array],
    duration: float,
    pushes: Sequence[Push],
    settings: SimulationSettings,
    controller: SagittalController,
    push: Callable[[Array, Array, float], Array],
    progress: Callable[[float], None] | None = None,
    before: Callable[[str, Array], None] | None = None,
    resume: SimLog | None = None,
) -> SimLog:
    """Simulate ``modes`` from ``start`` in ``mode`` for ``duration`` [s] in pieces
    (:func:`walk_pieces`), calling ``progress(t)`` after each; the pieces joined into one
    log. ``resume``: the pieces of an interrupted run, to go on from
    (:class:`WalkInterrupted` carries them)."""
    check_run(duration, pushes)
    kicks = {p.t for p in pushes}
    logs: list[SimLog] = []
    t0 = 0.0
    if resume is not None:
        t0 = resumable(resume, duration, pushes)
        logs.append(resume)
        start, mode = (resume.q[-1], resume.v[-1], resume.z[-1]), resume.mode[-1]
        if progress is not None:
            progress(t0)
    try:
        for log in walk_pieces(
            modes, mode, start, t0, duration, pushes, settings, controller, push, before
        ):
            logs.append(log)
            if progress is not None:
                progress(float(log.t[-1]))
    except KeyboardInterrupt as stop:
        raise WalkInterrupted(_joined(logs, kicks) if logs else None, stop) from None
    log = _joined(logs, kicks)
    if log.status == "completed":
        log = replace(log, message=f"reached t = {duration:g} s")
    return log


def torso_push(
    body: MultiBody, root: str, torso_length: float, q: Array, v: Array, impulse: float
) -> Array:
    """The velocity of ``body`` after a horizontal impulse [N s] at the torso's centre of
    mass (half ``torso_length`` up the ``root`` link), through the body's inertia: its
    ``x`` row of the point's Jacobian, ``dv = M^-1 J_x^T impulse``."""
    fid = body.frame_id(root)
    J = pin.computeFrameJacobian(
        body.model, body.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    R = body.data.oMf[fid].rotation
    a = R @ np.array([0.0, 0.0, 0.5 * torso_length])
    Jx = J[0] - (a[1] * J[5] - a[2] * J[4])  # x row of J_lin - [a]x J_ang
    return np.asarray(v + np.linalg.solve(body.mass_matrix(q), Jx * impulse))


def knee_stops(t: float, q: Array, v: Array) -> Array:
    """The knees' mechanical stops at straight [N m]: a stiff spring and damper
    (:data:`STOP_STIFFNESS`, :data:`STOP_DAMPING`) acting only on a hyper-extended knee
    (a knee reaching the stop is stopped by a knee strike first),
    part of the mechanism, not of the controller (a straight knee held by a position loop
    alone buckles backwards under the hip's reaction)."""
    tau = np.zeros(5)
    if q[1] > 0.0:  # stance knee: flexion is -q1
        tau[1] = -STOP_STIFFNESS * q[1] - STOP_DAMPING * v[1]
    if q[4] < 0.0:  # swing knee: flexion is +q4
        tau[4] = -STOP_STIFFNESS * q[4] - STOP_DAMPING * v[4]
    return tau


def knee_stop(st: Any, q: Array, v: Array, j: int = 1) -> Array:
    """A knee reaching its mechanical stop (``j = 1`` the stance knee, ``4`` the swing
    knee): straight (or hyper-extended) and moving further into hyper-extension, it is
    stopped inelastically, a knee strike (an impulsive moment at the knee that zeroes its
    rate: the velocity closest to ``v`` in the kinetic metric with ``dq_j = 0``, the stance
    foot held); otherwise ``v`` unchanged."""
    sign = 1.0 if j == 1 else -1.0  # hyper-extension is +q1, -q4
    if sign * q[j] < -KNEE_STOP_TOL or sign * v[j] <= 0.0:
        return v
    Minv_e = np.linalg.solve(st.mass_matrix(q), np.eye(5)[j])
    return np.asarray(v - Minv_e * (v[j] / Minv_e[j]))


def _schedule(setpoint: float | StepSchedule) -> StepSchedule:
    sched = setpoint if isinstance(setpoint, StepSchedule) else StepSchedule((float(setpoint),))
    for h in sched.values:
        if not (h >= 0 and math.isfinite(h)):
            raise WalkError(
                f"energy set point {h} J: the energy above standing still must be >= 0 J"
            )
    return sched


def parse_schedule(text: str) -> StepSchedule:
    """``"t:J,t:J,..."`` (times [s] from 0, energies [J]) as a schedule."""
    pairs = time_pairs(text)
    if pairs is None:
        raise WalkError(
            f"schedule {text!r}: write times and energies as 't:J,t:J,...', e.g. '0:2,10:3'"
        )
    times, values = pairs
    return _schedule(StepSchedule(values, times))


def parse_push(text: str) -> Push:
    """``"T:N"``: a push of ``N`` [N s] at ``T`` [s]."""
    try:
        t, n = (float(x) for x in text.split(":"))
    except ValueError:
        raise WalkError(
            f"push {text!r}: write 'T:N' (time [s], impulse [N s]), e.g. '12:8'"
        ) from None
    return Push(t, n)


def _shifted(log: SimLog, t0: float) -> SimLog:
    if t0 == 0.0:
        return log
    events = [replace(e, t=e.t + t0) for e in log.events]
    return replace(log, t=log.t + t0, events=events)


def _joined(logs: list[SimLog], kicks: Collection[float] = ()) -> SimLog:
    """One log of consecutive pieces; a piece's first sample repeats the last one of the
    piece before, and is dropped unless a push changed the velocity there."""
    if len(logs) == 1:
        return logs[0]
    keep = [np.ones(logs[0].t.size, bool)]
    for lg in logs[1:]:
        k = np.ones(lg.t.size, bool)
        if lg.t.size and float(lg.t[0]) not in kicks:
            k[0] = False
        keep.append(k)
    last = logs[-1]
    return replace(
        last,
        t=np.concatenate([lg.t[k] for lg, k in zip(logs, keep, strict=True)]),
        q=np.vstack([lg.q[k] for lg, k in zip(logs, keep, strict=True)]),
        v=np.vstack([lg.v[k] for lg, k in zip(logs, keep, strict=True)]),
        tau=np.vstack([lg.tau[k] for lg, k in zip(logs, keep, strict=True)]),
        z=np.vstack([lg.z[k] for lg, k in zip(logs, keep, strict=True)]),
        energy=np.concatenate([lg.energy[k] for lg, k in zip(logs, keep, strict=True)]),
        mode=[
            m
            for lg, k in zip(logs, keep, strict=True)
            for m, kk in zip(lg.mode, k, strict=True)
            if kk
        ],
        events=[e for lg in logs for e in lg.events],
        wall_s=sum(lg.wall_s for lg in logs),
        rhs_evals=sum(lg.rhs_evals for lg in logs),
    )


def walk_cycle(walker: Walker, result: WalkResult, tolerance: float = CYCLE_TOL) -> dict[str, Any]:
    """The stride map's fixed point and Floquet multipliers at the walk's last set point,
    with the controller in the loop (the map from right after one touchdown to right after
    the next), from the run's state right after its last touchdown: :func:`walk_family` at
    that one set point, as ``periodic_orbit`` (found and orbitally stable) and ``orbit``
    (the figures :func:`walking.orbits.describe` prints)."""
    if result.step_times.size < 3:
        return {
            "periodic_orbit": False,
            "orbit": {"converged": False, "message": "fewer than 3 steps"},
        }
    row = walk_family(walker, result, [float(walker.schedule.values[-1])], tolerance, 0.0)[0]
    orbit = {k: v for k, v in row.items() if k != "setpoint_J"}
    if row.get("converged"):
        rho = row["spectral_radius"]
        orbit.update(
            stable=rho < 1.0 - NEUTRAL_TOL,
            neutral=abs(rho - 1.0) <= NEUTRAL_TOL,
            margin=1.0 - rho,
            method="fd",
            section="touchdown",
        )
    return {"periodic_orbit": bool(orbit.get("stable", False)), "orbit": orbit}


def cycle_walker(walker: Walker, setpoint: float) -> tuple[SagittalController, Mode]:
    """The walker's controller and mode with the set point held at ``setpoint`` [J]."""
    ctrl = SagittalController(walker.stance, walker.constraint, lambda t: setpoint, walker.params)
    return ctrl, walker._mode(ctrl)


def walk_family(
    walker: Walker,
    result: WalkResult,
    setpoints: Sequence[float],
    tolerance: float = CYCLE_TOL,
    settle: float = 8.0,
) -> list[dict[str, Any]]:
    """The family of gaits over ``setpoints`` [J] (the thesis law's or ours, as the walker's
    parameters say): at each set point in turn the walk goes on from the last gait's state
    for ``settle`` seconds with that set point held, and the stride map's fixed point is
    found by Newton from its last touchdown (Newton from the neighbour's fixed point alone
    fails already 0.2 J away: the knee strikes come and go along the family and the map is
    only piecewise smooth). Per set point: whether a fixed point was found, its period (the
    step time) [s], step length [m] and speed [m/s], the mean energy over the step [J], the
    multipliers and their largest modulus, and whether the rigid ground holds the gait
    (the ground check of one period). Where Newton fails, the walk settles as long again and
    Newton tries once more; a set point without a fixed point is reported as such and the
    family goes on from the walk's state (with ``settle = 0``: it stops there). The family
    stops at the first set point where the walk falls."""
    from rotto_dyn.orbit import find_orbit
    from walking.orbits import CHORD, FD_STEP, NEWTON_FACTOR, Cycle

    if result.step_times.size < 3:
        raise WalkError("the walk has fewer than 3 steps: no gait to continue from")
    log = result.log
    i = int(np.flatnonzero(log.t == float(result.step_times[-1]))[-1])
    x = np.concatenate([log.q[i], log.v[i], log.z[i]])
    period = float(np.mean(np.diff(result.step_times)[-3:]))
    rows: list[dict[str, Any]] = []
    for hs in setpoints:
        ctrl, mode = cycle_walker(walker, float(hs))
        row: dict[str, Any] = {"setpoint_J": float(hs)}
        orbit = None
        # at most two tries: settle, Newton; if Newton fails, settle as long again and retry
        for _attempt in range(2 if settle > 0 else 1):
            if settle > 0:
                walk = simulate(
                    {MODE: mode}, MODE, x[:5], x[5:10], settle, x[10:], _cycle_settings()
                )
                tds = [e.t for e in walk.events if e.guard == "touchdown"]
                if walk.status != "completed" or len(tds) < 3:
                    row.update(converged=False, message=f"the walk at {hs:g} J: {walk.message}")
                    rows.append(row)
                    return rows  # the walk fell: the family ends here
                j = int(np.flatnonzero(walk.t == tds[-1])[-1])
                x = np.concatenate([walk.q[j], walk.v[j], walk.z[j]])
                period = float(np.mean(np.diff(tds)[-3:]))
            cyc = Cycle({MODE: mode}, MODE, "touchdown", x, period=period, tolerance=tolerance)
            try:
                orbit = find_orbit(
                    cyc.step_map(),
                    x,
                    tol=NEWTON_FACTOR * tolerance,
                    max_iterations=20,
                    monodromy="fd",
                    fd_step=FD_STEP,
                    fd_order=2,
                    chord_refresh=CHORD,
                )
            except StepError as exc:
                row.update(converged=False, message=str(exc))
                orbit = None
                continue
            row.update(
                converged=orbit.converged,
                message=orbit.message,
                residual=orbit.residual,
                iterations=orbit.iterations,
                state=orbit.x.tolist(),
            )
            if orbit.converged:
                break
        if orbit is None or not orbit.converged:
            # no fixed point found here (the map is only piecewise smooth where knee strikes
            # come and go); the walk goes on from where it settled to the next set point
            rows.append(row)
            if settle > 0:
                continue
            break
        x, period = orbit.x, orbit.period
        q, v, z = x[:5], x[5:10], x[10:]
        one = simulate({MODE: mode}, MODE, q, v, 1.2 * period, z, _cycle_settings())
        td = [e for e in one.events if e.guard == "touchdown"]
        k = int(np.flatnonzero(one.t == td[0].t)[0]) if td else -1
        length = float(walker.stance.swing_foot_placement(one.q[k]).translation[0])
        cut = _ground_violation(walker, _truncated(one, k + 1)) if td else None
        energies = [ctrl.energy(qq, vv) for qq, vv in zip(one.q[:k], one.v[:k], strict=True)]
        row.update(
            period_s=period,
            step_length_m=length,
            speed_m_s=length / period,
            spectral_radius=orbit.floquet.spectral_radius,
            stable=bool(orbit.floquet.spectral_radius < 1.0),
            multipliers=[[float(m.real), float(m.imag)] for m in orbit.floquet.multipliers],
            ground=cut[2] if cut else "held",
            mean_energy_J=float(np.mean(energies)) if energies else None,
        )
        rows.append(row)
    return rows


def family_both_ways(
    walker: Walker, result: WalkResult, setpoints: Sequence[float], settle: float = 8.0
) -> list[dict[str, Any]]:
    """:func:`walk_family` over ``setpoints`` [J] from the walk's last set point: downwards
    through those below it, then upwards through the others (each way from the walk's own
    gait); the rows sorted by set point."""
    here = float(walker.schedule.values[-1])
    down = sorted((h for h in setpoints if h < here), reverse=True)
    up = sorted(h for h in setpoints if h >= here)
    rows: list[dict[str, Any]] = []
    for part in (down, up):
        if part:
            rows += walk_family(walker, result, part, settle=settle)
    return sorted(rows, key=lambda r: r["setpoint_J"])


def parse_family(text: str) -> list[float]:
    """``"A:B:STEP"`` (energies [J], ``A <= B``, ``STEP > 0``) as the set points from ``A`` to
    ``B``."""
    try:
        a, b, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise WalkError(f"family {text!r}: write 'A:B:STEP' [J], e.g. '0:1.6:0.2'") from None
    if not (0 <= a <= b and step > 0 and math.isfinite(b) and (b - a) / step <= 100):
        raise WalkError(f"family {text!r}: need 0 <= A <= B and STEP > 0, at most 100 points")
    n = int(math.floor((b - a) / step + 1e-9)) + 1
    return [round(a + k * step, 12) for k in range(n)]


def _cycle_settings() -> SimulationSettings:
    return SimulationSettings(
        dt_log=1e-3, rtol=WALK_TOL, atol=WALK_TOL, max_events=100, method=WALK_METHOD
    )
