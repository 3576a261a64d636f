"""Walking the five-mass biped in the sagittal plane (thesis section 5.3).

One hybrid mode serves both legs (the two stance models have the same dynamics in the same
coordinates, stance leg first): single support on a passive point foot under the
controller of :mod:`walking.walkers.sagittal.controller`; the swing foot's touchdown triggers the
perfectly inelastic impact and the support swap (:class:`rotto_dyn.impact.SwingImpact`,
the old stance foot must leave the ground: this model has no double support), and the
controller's states follow their joints (:func:`~walking.walkers.sagittal.controller.swap_states`).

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
the torques and the cost of transport; :func:`walking.walkers.sagittal.family.walk_cycle` gives the
stride map's fixed point and Floquet multipliers with the controller in the loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from rotto_dyn.hybrid import Guard, Mode, Reset, RunEndedError, SimLog, SimulationSettings
from rotto_dyn.impact import SwingImpact
from rotto_dyn.model import RobotModel, load_model
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.orbit import StepError
from rotto_dyn.params import gravity, parameters
from walking.setpoints import StepSchedule, time_pairs
from walking.walkers.engines import RottoEngine, WalkInterrupted, resume_point
from walking.walkers.sagittal.constraint import StepConstraint, reduced_constraint
from walking.walkers.sagittal.controller import SagittalController, WalkParameters, swap_states
from walking.walkers.sagittal.measures import (
    FALL_HIP,
    FALL_TORSO,
    HYPEREXTENSION,
    MODE,
    STUMBLE,
    WalkResult,
    ground_force,
)
from walking.walkers.walker import Push, PushOutcome, WalkError, WalkStart, WalkSummary, check_walk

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


class FallError(StepError, RunEndedError):
    """A reset that ends the walk (a fall at the impact); a step map sees a failed step."""

    def __init__(self, message: str) -> None:
        StepError.__init__(self, message)
        RunEndedError.__init__(self, message)


class Walker:
    """The five-mass biped's walking mode (module docstring).

    Args:
        constraint: the step constraint (default: the ballistic step of the reduced
            five-mass mechanism of the walk's amplitude,
            :func:`~walking.walkers.sagittal.constraint.reduced_constraint`).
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

    # ------------------------------------------------------------------ as a walker
    #: the walker's name (:class:`walking.walkers.walker.Walker`)
    name = "five-mass"

    @property
    def mass(self) -> float:
        return float(self.stance.total_mass)

    def start(self) -> WalkStart:
        return WalkStart(MODE, *self.standing())

    def settings(self) -> SimulationSettings:
        return SimulationSettings(
            dt_log=2e-3, rtol=WALK_TOL, atol=WALK_TOL, max_events=100_000, method=WALK_METHOD
        )

    def before_piece(self, t0: float, mode: str, z: Array) -> None:
        pass

    def push_velocity(self, q: Array, v: Array, push: Push, mode: str) -> Array:
        return self.push(q, v, push.along_heading())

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
        ``pushes``; ``progress(t)`` is called every :data:`~walking.walkers.engines.CHUNK` simulated
        seconds (and at each push).

        The walk is measured piece by piece as it goes (:class:`~walking.walkers.sagittal.measures.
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
        from walking.walkers.sagittal.measures import WalkTally

        check_walk(duration, pushes, self.mass)
        for p in pushes:
            p.along_heading()  # a sideways push is refused before the walk
        tally = WalkTally(self, pushes, tail=tail)
        begin = WalkStart(MODE, *(start if start is not None else self.standing()))
        t0 = 0.0
        if resume is not None:
            last = None
            for part in [resume] if isinstance(resume, SimLog) else resume:
                taken = tally.add(part, joined=True)
                if sink is not None and taken.t.size:
                    sink(taken)
                last = part
            t0, begin = resume_point(last, duration, pushes)
            if progress is not None:
                progress(t0)
        try:
            for piece in RottoEngine(settings).pieces(self, duration, pushes, t0, begin):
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


def walk_summary(m: Mapping[str, Any], engine: str = "rotto") -> WalkSummary:
    """The common measures of a five-mass walk from its metrics ``m`` (``result.metrics``,
    with :func:`~walking.walkers.sagittal.family.walk_cycle`'s ``orbit`` where computed); ``m``
    itself the extras. A push is survived when the walk did not fall after it."""
    st, en = m.get("steady") or {}, m.get("energy") or {}
    mult = (m.get("orbit") or {}).get("multipliers")
    T, fell = m["duration_s"], m["status"] == "fell"
    pushes = tuple(
        PushOutcome(p["t_s"], p["impulse_N_s"], 0.0, None if p["t_s"] >= T else not fell)
        for p in m.get("pushes", ())
    )
    return WalkSummary(
        walker=Walker.name,
        engine=engine,
        status=m["status"],
        message=m["message"],
        duration_s=T,
        wall_s=m["wall_s"],
        steps=m["steps"],
        distance_m=m["distance_m"],
        step_length_m=st.get("step_length_m"),
        step_time_s=st.get("step_time_s"),
        speed_m_s=st.get("speed_m_s"),
        mean_energy_J=en.get("mean_J"),
        pushes=pushes,
        multipliers=None if not mult else tuple(complex(a, b) for a, b in mult),
        extras=dict(m),
    )
