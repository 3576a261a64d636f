"""How a five-mass walk is judged and measured (thesis section 5.3): what counts as a fall,
the ground's check, the walk's measures (:class:`WalkResult`, :func:`walk_metrics`), and
the tally that takes them piece by piece as the walk goes (:class:`WalkTally`), so that a
walk of hours runs in the memory of a few seconds of it.

Each piece of the walk (:func:`walking.walkers.sagittal.walk.walk_pieces`) is judged and measured
once, in order: the rigid ground's check (the walk is cut where the ground could not hold
the stance foot, and not walked further), the energy and its set point at each sample, the
touchdowns (step times and lengths), the stance foot's place, the energy's mean over each
step, the joints' positive work and largest torques. What the measures of the whole walk
need of its samples is only its end: the steady window (the last :data:`STEADY_STEPS`
steps) and the figure's last seconds. With ``tail=True`` the tally keeps just those samples
(:data:`TAIL_S`, and from the ``STEADY_STEPS + 2``-th last touchdown on) and an
:class:`Overview` of the whole walk in at most :data:`OVERVIEW_BINS` bins for its figure
(each bin's least and largest values); without it, every sample, and the result is the one
:meth:`WalkResult.of` gives for the whole log.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from rotto_dyn.hybrid import Event, SimLog
from rotto_dyn.multibody import Array
from rotto_dyn.params import gravity

if TYPE_CHECKING:
    from walking.walkers.sagittal.walk import Walker
    from walking.walkers.walker import Push

#: the walk's one hybrid mode (either leg in support: the stance leg first)
MODE = "left"
FALL_HIP = 0.6
FALL_TORSO = math.radians(60.0)
HYPEREXTENSION = math.radians(5.0)
STUMBLE = 0.01
"""[m]"""
FRICTION = 0.8
"""friction coefficient of the ground (assumed: rubber on wood)"""
#: the last steps' times spread less than this when the gait has settled [s]
SETTLED_SPREAD = 1e-3
#: the energy band of the transient time (the thesis's 5 %)
BAND = 0.05
#: the steps a steady gait is measured over (the run's last ones)
STEADY_STEPS = 10
#: a pushed walk has recovered once every step's time is within this of its time before the
#: push (relative)
RECOVERY_RTOL = 0.01


#: what each fall guard means (the compliant ground adds ``lift`` and ``slip``)
FALLS = {
    "hip": f"the hip sank below {FALL_HIP:.0%} of its standing height",
    "torso": f"the torso tipped more than {math.degrees(FALL_TORSO):.0f} deg from the vertical",
    "knee": f"a knee hyper-extended by more than {math.degrees(HYPEREXTENSION):.0f} deg",
    "stumble": f"the swing foot went {100 * STUMBLE:.0f} cm into the ground short of a step",
    "lift": "the stance foot left the ground",
    "slip": "the stance foot slid away from where it landed",
}


#: a tally with ``tail=True`` keeps at least the walk's last this many seconds [s] (the
#: figure's stick figures show 4)
TAIL_S = 5.0
#: the overview of a walk (its figure's time series) holds at most this many bins (an axes
#: of the figure is some 500 pixels wide)
OVERVIEW_BINS = 2_000


@dataclass
class Overview:
    """A walk's time series in bins of ``stride`` consecutive samples (its figure's curves):
    each bin's first time and set point, and the energy's and each joint torque's least and
    largest value over the bin (its envelope: what a curve of every sample would cover)."""

    t: Array
    Hs: Array
    H_min: Array
    H_max: Array
    tau_min: Array
    tau_max: Array
    stride: int


@dataclass
class _Chunk:
    log: SimLog
    H: Array
    Hs: Array
    sup: Array
    foot: Array


class WalkTally:
    """The measures of a walk of ``walker`` with ``pushes``, fed its pieces in order by
    :meth:`add` and completed by :meth:`result` (module docstring); ``check_ground``: cut
    the walk where the rigid ground cannot hold the stance foot."""

    def __init__(
        self,
        walker: Walker,
        pushes: Sequence[Push] = (),
        check_ground: bool = True,
        tail: bool = False,
    ) -> None:
        self.walker = walker
        self.pushes = tuple(pushes)
        self.kicks = {float(p.t) for p in pushes}
        self.check_ground = check_ground
        self.tail = tail
        self.kept: list[_Chunk] = []
        self.events: list[Event] = []
        self.step_times: list[float] = []
        self.step_lengths: list[float] = []
        self.step_means: list[float] = []
        """the energy's time average over each step (touchdown to touchdown) [J]"""
        self.work = 0.0
        """the joints' positive mechanical work so far [J]"""
        self.max_torque = np.zeros(0)
        self.samples = 0
        self.wall_s = 0.0
        self.rhs_evals = 0
        self.status = "completed"
        self.message = ""
        self.cut: tuple[str, str] | None = None
        """where the ground could not hold the stance foot: (``lift``/``slip``, why)"""
        self._sums: dict[int, list[float]] = {}  # open steps: [integral of H, pairs]
        self._last: tuple[float, float, float] | None = None  # (t, H, power) of the last sample
        self._place, self._foot_k = 0.0, 0
        self._view: Overview | None = None
        self._stride, self._bins = 1, 0

    @property
    def ended(self) -> bool:
        """The walk ended in a piece taken (a fall, the ground's cut, the simulator)."""
        return self.cut is not None or self.status != "completed"

    @property
    def t(self) -> float:
        """The time of the last sample taken [s] (0 before any)."""
        return float(self.kept[-1].log.t[-1]) if self.kept else 0.0

    # ------------------------------------------------------------------ pieces
    def add(self, piece: SimLog, joined: bool = False, energy: Array | None = None) -> SimLog:
        """Take the next piece of the walk and return its samples taken: a piece's first
        sample repeats the last one of the piece before and is dropped, unless a push
        changed the velocity there (``joined``: ``piece`` continues the samples taken,
        nothing repeated, as a stored log's parts); cut at the ground's first violation.
        ``energy``: ``H`` at the piece's samples [J] (default: the controller's).
        """
        if self.ended:
            raise ValueError("the walk ended: no piece can follow")
        piece, energy = self._taken(piece, joined, energy)
        n = piece.t.size
        if n == 0:
            return piece
        ctrl, qs, vs = self.walker.controller, piece.q, piece.v
        if energy is not None:
            H = np.asarray(energy, float)
        else:
            H = np.array([ctrl.energy(q, v) for q, v in zip(qs, vs, strict=True)])
        Hs = np.array([self.walker.schedule(t) for t in piece.t])
        sup = np.array([ctrl.support(q, v) for q, v in zip(qs, vs, strict=True)]).reshape(n, -1)
        self._touchdowns(piece)
        foot = self._foot_places(piece)
        self._integrals(piece, H)
        big = np.max(np.abs(piece.tau), axis=0)
        self.max_torque = big if self.max_torque.size == 0 else np.maximum(self.max_torque, big)
        if self.tail:
            self._overview(piece, H, Hs)
        self.samples += n
        self.kept.append(_Chunk(piece, H, Hs, sup, foot))
        if self.tail:
            self._trim()
        return piece

    def _taken(
        self, piece: SimLog, joined: bool, energy: Array | None
    ) -> tuple[SimLog, Array | None]:
        """The piece's samples that are taken (:meth:`add`) and their energies; its events,
        times and status counted."""
        if energy is not None and energy.size != piece.t.size:
            energy = None
        if self.samples and not joined and piece.t.size and float(piece.t[0]) not in self.kicks:
            piece = piece.samples(slice(1, None))
            energy = None if energy is None else energy[1:]
        cut = _ground_violation(self.walker, piece, self.kicks) if self.check_ground else None
        if cut is not None:
            i, what, why = cut
            # the run's start sample stays: it began there
            n = max(i, 1) if self.samples == 0 else i
            piece = piece.samples(slice(0, n))
            piece.events = [e for e in piece.events if piece.t.size and e.t <= piece.t[-1]]
            energy = None if energy is None else energy[:n]
            self.cut = (what, why)
        self.events.extend(piece.events)
        self.wall_s += piece.wall_s
        self.rhs_evals += piece.rhs_evals
        if cut is None:
            self.status, self.message = piece.status, piece.message
        return piece, energy

    def _touchdowns(self, piece: SimLog) -> None:
        """The piece's touchdowns: their instants and where the swing foot lands."""
        st = self.walker.stance
        for ev in piece.events:
            if ev.guard != "touchdown":
                continue
            hits = np.flatnonzero(piece.t == ev.t)
            if hits.size:
                self.step_times.append(ev.t)
                x = st.swing_foot_placement(piece.q[int(hits[0])]).translation[0]
                self.step_lengths.append(float(x))

    def _foot_places(self, piece: SimLog) -> Array:
        """The stance foot's world place at each of the piece's samples [m]."""
        n = piece.t.size
        foot = np.zeros(n)
        times, lengths = self.step_times, self.step_lengths
        for i in range(n):
            first = self.samples == 0 and i == 0
            while (
                self._foot_k < len(times)
                and piece.t[i] >= times[self._foot_k]
                and (first or piece.mode[i] == MODE)
            ):
                if not _after_event(piece, i, times[self._foot_k]):
                    break
                self._place += lengths[self._foot_k]
                self._foot_k += 1
            foot[i] = self._place
        return foot

    def _integrals(self, piece: SimLog, H: Array) -> None:
        """The trapezoids between consecutive samples: the energy's integral over each step
        (a step's mean once the step is complete), the joints' power's over the walk."""
        power = np.abs(np.sum(piece.tau * piece.v, axis=1))
        t = np.asarray(piece.t, float)
        if self._last is not None:
            t0, h0, p0 = self._last
            t, Hp, Pp = np.r_[t0, t], np.r_[h0, H], np.r_[p0, power]
        else:
            Hp, Pp = H, power
        dt = np.diff(t)
        self.work += float(np.sum(0.5 * (Pp[1:] + Pp[:-1]) * dt))
        T = np.asarray(self.step_times)
        k = np.searchsorted(T, t[:-1], side="right") - 1
        area = 0.5 * (Hp[1:] + Hp[:-1]) * dt
        for step in np.unique(k[k >= 0]):
            mine = k == step
            acc = self._sums.setdefault(int(step), [0.0, 0.0])
            acc[0] += float(np.sum(area[mine]))
            acc[1] += float(np.count_nonzero(mine))
        while len(self.step_means) < T.size - 1:
            j = len(self.step_means)
            acc = self._sums.pop(j, [0.0, 0.0])
            span = float(T[j + 1] - T[j])
            ok = acc[1] > 0 and span > 0
            self.step_means.append(acc[0] / span if ok else float("nan"))
        self._last = (float(piece.t[-1]), float(H[-1]), float(power[-1]))

    def _overview(self, piece: SimLog, H: Array, Hs: Array) -> None:
        """Fold the piece's samples into the overview's bins (the last bin may be open: the
        piece's first samples complete it); when the bins pass :data:`OVERVIEW_BINS`,
        each two merge and the stride doubles."""
        index = (self.samples + np.arange(piece.t.size)) // self._stride
        starts = np.flatnonzero(np.r_[True, np.diff(index) > 0])
        t, hs = piece.t[starts], Hs[starts]
        lo, hi = np.minimum.reduceat(H, starts), np.maximum.reduceat(H, starts)
        tlo = np.minimum.reduceat(piece.tau, starts, axis=0)
        thi = np.maximum.reduceat(piece.tau, starts, axis=0)
        v = self._view
        if v is not None and index[0] == self._bins - 1:  # the open bin goes on
            v.H_min[-1], v.H_max[-1] = min(v.H_min[-1], lo[0]), max(v.H_max[-1], hi[0])
            v.tau_min[-1] = np.minimum(v.tau_min[-1], tlo[0])
            v.tau_max[-1] = np.maximum(v.tau_max[-1], thi[0])
            t, hs, lo, hi, tlo, thi = t[1:], hs[1:], lo[1:], hi[1:], tlo[1:], thi[1:]
        if v is None:
            v = self._view = Overview(t, hs, lo, hi, tlo, thi, self._stride)
        else:
            v.t, v.Hs = np.r_[v.t, t], np.r_[v.Hs, hs]
            v.H_min, v.H_max = np.r_[v.H_min, lo], np.r_[v.H_max, hi]
            v.tau_min, v.tau_max = np.vstack([v.tau_min, tlo]), np.vstack([v.tau_max, thi])
        self._bins = int(index[-1]) + 1
        if v.t.size > OVERVIEW_BINS:
            # each two bins merge: bin k of the doubled stride is bins 2k and 2k + 1
            pairs = np.arange(0, v.t.size, 2)
            v.t, v.Hs = v.t[pairs], v.Hs[pairs]
            v.H_min = np.minimum.reduceat(v.H_min, pairs)
            v.H_max = np.maximum.reduceat(v.H_max, pairs)
            v.tau_min = np.minimum.reduceat(v.tau_min, pairs, axis=0)
            v.tau_max = np.maximum.reduceat(v.tau_max, pairs, axis=0)
            self._stride *= 2
            v.stride = self._stride
            self._bins = (self._bins + 1) // 2

    def _trim(self) -> None:
        """Drop the pieces no measure of the walk's end needs (``tail``)."""

        keep_from = self.t - TAIL_S
        back = STEADY_STEPS + 2
        keep_from = min(keep_from, self.step_times[-back] if len(self.step_times) >= back else 0)
        while len(self.kept) > 1 and float(self.kept[0].log.t[-1]) < keep_from:
            self.kept.pop(0)

    # ------------------------------------------------------------------ the walk
    def joined(self) -> SimLog | None:
        """The samples kept, one log (the whole walk unless ``tail``); None before any."""
        if not self.kept:
            return None
        logs = [c.log for c in self.kept]
        last = logs[-1]
        t_a, t_b = float(logs[0].t[0]), float(last.t[-1])
        events = self.events if not self.tail else [e for e in self.events if t_a <= e.t <= t_b]
        status = "terminated" if self.cut is not None else self.status
        return replace(
            last,
            t=np.concatenate([lg.t for lg in logs]),
            q=np.vstack([lg.q for lg in logs]),
            v=np.vstack([lg.v for lg in logs]),
            tau=np.vstack([lg.tau for lg in logs]),
            z=np.vstack([lg.z for lg in logs]),
            energy=np.concatenate([lg.energy for lg in logs]),
            mode=[m for lg in logs for m in lg.mode],
            events=list(events),
            status=status,  # type: ignore[arg-type]
            message=self.message,
            wall_s=self.wall_s,
            rhs_evals=self.rhs_evals,
        )

    def result(self, reached: float | None = None) -> WalkResult:
        """The walk's result; ``reached``: the duration [s] a walk that completed reached
        (its message says so)."""

        log = self.joined()
        if log is None:
            raise ValueError("no piece of the walk was taken")
        if reached is not None and self.status == "completed" and self.cut is None:
            self.message = log.message = f"reached t = {reached:g} s"
        status, message, fall = "walking", self.message, None
        if self.status == "terminated":
            ev = self.events[-1] if self.events else None
            fall = ev.guard if ev is not None and ev.mode_to is None else "double support"
            status = "fell"
        elif self.status != "completed":
            status = self.status
        if self.cut is not None:
            status, fall, message = "fell", self.cut[0], self.cut[1]
        elif status == "fell" and fall != "double support":
            # the simulator's "guard NAME at t = ..." counts from the piece's start: say what
            # the guard means instead
            meaning = FALLS.get(str(fall)) if self.message.startswith("guard ") else None
            message = f"fell ({fall}) at t = {log.t[-1]:.3f} s: {meaning or self.message}"
        c = self.kept
        walker = self.walker
        res = WalkResult(
            log,
            status,
            message,
            np.concatenate([x.H for x in c]),
            np.concatenate([x.Hs for x in c]),
            np.concatenate([x.sup[:, 0] for x in c]),
            np.concatenate([x.sup[:, 1] for x in c]),
            np.array(self.step_times),
            np.array(self.step_lengths),
            np.concatenate([x.foot for x in c]),
            self.pushes,
            fall,
            schedule_times=tuple(walker.schedule.times),
            schedule_values=tuple(walker.schedule.values),
        )
        if self.tail:
            res.overview = self._view
        res.metrics = walk_metrics(
            res, walker, np.array(self.step_means), self.work, self.max_torque
        )
        short = _out_of_reach(res, walker) if status == "walking" else None
        if short is not None:
            res.status, res.message = "out of reach", short
            res.metrics.update(status=res.status, message=short)
        return res


# ---------------------------------------------------------------------- results
@dataclass
class WalkResult:
    """A walk and its measures (SI units)."""

    log: SimLog
    status: str
    """``"walking"`` (the run reached its end), ``"fell"``, or the simulator's status"""
    message: str
    H: Array
    """energy above standing still at each sample [J]"""
    Hs: Array
    """the set point at each sample [J]"""
    phi1: Array
    omega1: Array
    step_times: Array
    """instants of the touchdowns [s]"""
    step_lengths: Array
    """signed distance from the stance foot to the landing foot at each touchdown [m]"""
    foot_x: Array
    """world place of the stance foot at each sample [m]"""
    pushes: tuple[Push, ...] = ()
    fall: str | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    schedule_times: tuple[float, ...] = (0.0,)
    """when the set point changes [s]"""
    schedule_values: tuple[float, ...] = (0.0,)
    world_log: SimLog | None = None
    """a walk on compliant ground: the floating model's log (:mod:`.compliant`)"""
    overview: Overview | None = None
    """a walk measured as it went (:meth:`Walker.run` with ``tail=True``): its whole time
    series thinned for a figure; ``log`` and the per-sample arrays then hold only its end
    (:class:`~walking.walkers.sagittal.measures.WalkTally`)"""

    def setpoint_at(self, t: float) -> float:
        k = max(0, int(np.searchsorted(self.schedule_times, t, side="right")) - 1)
        return float(self.schedule_values[k])

    @classmethod
    def of(
        cls,
        walker: Walker,
        log: SimLog,
        pushes: Sequence[Push],
        check_ground: bool = True,
        energy: Array | None = None,
    ) -> WalkResult:
        """The measures of ``log``; ``check_ground``: cut it where the rigid ground could
        not hold the stance foot (:func:`_ground_violation`; a compliant ground's own
        contact forces need no such check); ``energy``: ``H`` at the log's samples [J]
        (default: the controller's, from the stance coordinates)."""
        tally = WalkTally(walker, pushes, check_ground)
        tally.add(log, joined=True, energy=energy)
        return tally.result()

    @property
    def fell(self) -> bool:
        return self.status == "fell"


def _after_event(log: SimLog, i: int, t_ev: float) -> bool:
    """Sample ``i`` is after the touchdown at ``t_ev`` (the log holds the instant twice:
    before and after the reset)."""
    if log.t[i] > t_ev:
        return True
    same = np.flatnonzero(log.t == t_ev)
    return bool(same.size > 1 and i == same[-1])


def _truncated(log: SimLog, n: int) -> SimLog:
    n = max(n, 1)  # the start sample stays: the run began there
    t_end = float(log.t[n - 1])
    return replace(
        log.samples(slice(0, n)),
        events=[e for e in log.events if e.t <= t_end],
        status="terminated",
    )


def ground_force(walker: Walker, q: Array, v: Array, tau: Array) -> Array:
    """The ground's force on the stance foot [N] (x, z) at a state with joint torques
    ``tau``: the robot's mass times its centre of mass's acceleration, plus its weight."""
    st = walker.stance
    a = pin.aba(st.model, st.data, q, v, tau)
    pin.centerOfMass(st.model, st.data, q, v, a)
    m = st.total_mass
    acc = np.asarray(st.data.acom[0])
    return np.array([m * acc[0], m * (acc[2] + walker.g)])


def _ground_violation(
    walker: Walker, log: SimLog, kicks: Collection[float] = ()
) -> tuple[int, str, str] | None:
    """The first sample at which the rigid ground cannot hold the stance foot. The
    instants of impulses -- touchdowns, knee strikes, pushes (``kicks``) -- are not
    judged: there the ground's force is an impulse, and the loops' torques jump with the
    velocities (the walk's actuators have no lag); the samples after them are."""
    skip = {float(e.t) for e in log.events} | {float(k) for k in kicks}
    for i in range(log.t.size):
        if float(log.t[i]) in skip:
            continue
        fx, fz = ground_force(walker, log.q[i], log.v[i], log.tau[i])
        if fz < 0.0:
            return (
                i,
                "lift",
                (
                    f"the stance foot lifts at t = {log.t[i]:.3f} s: the ground would have to pull "
                    f"it down ({fz:.3g} N)"
                ),
            )
        if abs(fx) > FRICTION * fz:
            return (
                i,
                "slip",
                (
                    f"the stance foot slips at t = {log.t[i]:.3f} s: |f_x| / f_z = "
                    f"{abs(fx) / fz:.3g} > friction coefficient {FRICTION}"
                ),
            )
    return None


def _out_of_reach(res: WalkResult, walker: Walker) -> str | None:
    """Why the set point is out of the walker's reach, or None: over the whole steady window
    (the last :data:`STEADY_STEPS` steps after the last set-point change or push) the energy
    stayed more than ``1 / gamma`` below the set point, the band beyond which (4.20) asks
    for its full lean ``Delta_max``: the energy law gave all it has and the energy did not
    come up. A walk that ends so is not one at its set point."""
    steady, energy = res.metrics.get("steady"), res.metrics.get("energy")
    gamma = walker.controller.params.gamma
    if not steady or not energy or gamma <= 0:
        return None
    t_a = steady["from_s"]
    late = res.log.t >= t_a
    gap = res.Hs[late] - res.H[late]
    if gap.size == 0 or float(np.min(gap)) <= 1.0 / gamma:
        return None
    return (
        f"over the last {steady['steps']} steps the energy stayed {float(np.min(gap)):.3g} J "
        f"or more below the set point {energy['setpoint_J']:.4g} J (mean "
        f"{energy['mean_J']:.4g} J), beyond the 1/gamma = {1.0 / gamma:.3g} J at which the "
        "energy law (4.20) leans fully forward: it gave all it has and the energy did not "
        "come up"
    )


def walk_metrics(
    res: WalkResult, walker: Walker, means: Array, work: float, max_torque: Array
) -> dict[str, Any]:
    """The measures of a walk (see :class:`WalkResult`); the steady figures over the last
    :data:`STEADY_STEPS` steps after the last set-point change or push. What needs every
    sample comes measured (:class:`~walking.walkers.sagittal.measures.WalkTally`): the energy's mean
    over each step [J], the joints' positive work [J] and each joint's largest torque
    [N m]."""
    log = res.log
    st = walker.stance
    n = res.step_times.size
    out: dict[str, Any] = {
        "status": res.status,
        "message": res.message,
        "fall": res.fall,
        "duration_s": float(log.t[-1]) if log.t.size else 0.0,
        "steps": int(n),
        "distance_m": float(np.sum(res.step_lengths)),
        "wall_s": log.wall_s,
    }
    dt = np.diff(res.step_times)
    out["step_time_s"] = dt.tolist()
    out["step_length_m"] = res.step_lengths.tolist()
    since = max([0.0, *[t for t in walker.schedule.times], *[p.t for p in res.pushes]])
    steady: Any = np.flatnonzero(res.step_times[1:] > since)[-STEADY_STEPS:] if n > 1 else []
    if len(steady) >= 2:
        T = dt[steady]
        L = res.step_lengths[1:][steady]
        out["steady"] = {
            "steps": len(steady),
            "from_s": float(res.step_times[steady[0]]),
            "step_time_s": float(np.mean(T)),
            "step_time_spread_s": float(np.ptp(T)),
            "step_length_m": float(np.mean(L)),
            "speed_m_s": float(np.sum(L) / np.sum(T)),
            "frequency_hz": float(1.0 / np.mean(T)),
            "settled": bool(np.ptp(T) < SETTLED_SPREAD),
        }
        t_a, t_b = res.step_times[steady[0]], res.step_times[steady[-1] + 1]
        late = (log.t >= t_a) & (log.t <= t_b)
        H, Hs = res.H[late], res.Hs[late]
        tt = log.t[late]
        mean_H = float(np.trapezoid(H, tt) / (tt[-1] - tt[0]))
        out["energy"] = {
            "setpoint_J": float(Hs[-1]),
            "mean_J": mean_H,
            "steady_error_J": mean_H - float(Hs[-1]),
            "relative_error": (mean_H - float(Hs[-1])) / float(Hs[-1]) if Hs[-1] else None,
            "ripple_J": float(np.ptp(H)),
        }
        # step-to-step variation of the energy right after each touchdown
        after = [
            float(np.interp(t, log.t, res.H)) for t in res.step_times[steady[0] : steady[-1] + 2]
        ]
        out["energy"]["step_to_step_J"] = (
            float(np.max(np.abs(np.diff(after)))) if len(after) > 1 else None
        )
    out["segments"] = segment_metrics(res)
    out["pushes"] = push_recovery(res)
    # the energy's mean over each step, and when it enters the 5 % band for good
    out["step_mean_energy_J"] = np.asarray(means, float).tolist()
    out["transient_time_s"] = _band_time(res, np.asarray(means, float))
    # torques and the cost of transport: positive mechanical work of the joints
    dist = abs(out["distance_m"])
    weight = st.total_mass * gravity()
    out["work_J"] = float(work)
    out["cost_of_transport"] = work / (weight * dist) if dist > 1e-3 else None
    names = ["pivot", "stance knee", "stance hip", "swing hip", "swing knee"]
    out["max_torque_N_m"] = {
        name: float(max_torque[j]) if len(max_torque) else 0.0
        for j, name in enumerate(names)
        if j > 0
    }
    return out


def push_recovery(res: WalkResult, steps: int = 5) -> list[dict[str, Any]]:
    """Per push: the impulse [N s] and its time [s], the mean step time over the ``steps``
    steps before it [s], and whether the walk recovered: the touchdown after which every
    step's time stays within :data:`RECOVERY_RTOL` of that mean: ``steps``, the steps
    after the push that were off by more (the disturbed ones), and ``time_s``, from the
    push to the first steady step's start (``recovered`` False: the walk fell, or had not
    settled back by its end)."""
    rows = []
    dt, ends = np.diff(res.step_times), res.step_times[1:]
    for p in res.pushes:
        row: dict[str, Any] = {"t_s": p.t, "impulse_N_s": p.along_heading()}
        before = np.flatnonzero(ends <= p.t)[-steps:]
        after = np.flatnonzero(ends > p.t)
        if before.size < 2:
            row.update(recovered=None, message="fewer than 2 steps before the push")
            rows.append(row)
            continue
        ref = float(np.mean(dt[before]))
        row["step_time_before_s"] = ref
        ok = np.abs(dt[after] - ref) <= RECOVERY_RTOL * ref
        if res.fell and res.log.t[-1] > p.t:
            row.update(
                recovered=False, message=f"fell ({res.fall}) {res.log.t[-1] - p.t:.2f} s after it"
            )
        elif after.size < 2 or not ok[-1]:
            row.update(recovered=False, message="not back to its step time by the walk's end")
        else:
            bad = np.flatnonzero(~ok)
            k = int(bad[-1]) + 1 if bad.size else 0
            # the step from step_times[after[k]] on is the first of the steady ones
            row.update(
                recovered=True,
                steps=k,
                time_s=float(res.step_times[after[k]] - p.t),
                message="recovered",
            )
        rows.append(row)
    return rows


def segment_metrics(res: WalkResult, steps: int = 5) -> list[dict[str, Any]]:
    """Per set point of the schedule (from its time to the next one's): the set point [J],
    and over the segment's last ``steps`` steps the mean step time [s], step length [m] and
    speed [m/s] (None where the segment has fewer than 2 steps)."""
    edges = [*res.schedule_times, math.inf]
    rows = []
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        if a > res.log.t[-1]:
            break
        ends = res.step_times[1:]
        inside = np.flatnonzero((ends > a) & (ends <= b))[-steps:]
        row: dict[str, Any] = {
            "from_s": a,
            "to_s": min(b, float(res.log.t[-1])),
            "setpoint_J": float(res.schedule_values[k]),
        }
        if inside.size >= 2:
            T = np.diff(res.step_times)[inside]
            L = res.step_lengths[1:][inside]
            row.update(
                step_time_s=float(np.mean(T)),
                step_length_m=float(np.mean(L)),
                speed_m_s=float(np.sum(L) / np.sum(T)),
                steps=int(inside.size),
            )
        rows.append(row)
    return rows


def _band_time(res: WalkResult, means: Array, band: float = BAND) -> float | None:
    """Time from the last set-point change to the touchdown after which every step's mean
    energy stays within ``band`` of the set point [s] (None: never)."""
    if means.size == 0:
        return None
    ends = res.step_times[1:]
    change = max([0.0, *[x for x in res.schedule_times if x <= res.log.t[-1]]])
    hs = np.array([res.setpoint_at(x) for x in ends])
    inside = np.abs(means - hs) <= band * np.abs(hs)
    late = ends > change
    if not late.any():
        return None
    idx = np.flatnonzero(late)
    ok = inside[idx]
    if not ok[-1]:
        return None
    first = idx[0]
    bad = np.flatnonzero(~ok)
    start = idx[bad[-1] + 1] if bad.size else first
    return float(ends[start] - change)
