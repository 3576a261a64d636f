"""The measures of a five-mass walk, taken piece by piece as it is walked
(:class:`WalkTally`), so that a walk of hours runs in the memory of a few seconds of it.

Each piece of the walk (:func:`walking.sagittal.walk.walk_pieces`) is judged and measured
once, in order: the rigid ground's check (the walk is cut where the ground could not hold
the stance foot, and not walked further), the energy and its set point at each sample, the
touchdowns (step times and lengths), the stance foot's place, the energy's mean over each
step, the joints' positive work and largest torques. What the measures of the whole walk
need of its samples is only its end: the steady window (the last
:data:`~walking.sagittal.walk.STEADY_STEPS` steps) and the figure's last seconds. With
``tail=True`` the tally keeps just those samples (:data:`TAIL_S`, and from the
``STEADY_STEPS + 2``-th last touchdown on) and an :class:`Overview` of the whole walk in at
most :data:`OVERVIEW_BINS` bins for its figure (each bin's least and largest values);
without it, every sample, and the result is the one
:meth:`WalkResult.of <walking.sagittal.walk.WalkResult.of>` gives for the whole log.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from rotto_dyn.hybrid import Event, SimLog
from rotto_dyn.multibody import Array

if TYPE_CHECKING:
    from walking.sagittal.walk import Push, Walker, WalkResult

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
        from walking.sagittal.walk import MODE, _after_event, _ground_violation

        if self.ended:
            raise ValueError("the walk ended: no piece can follow")
        walker = self.walker
        ctrl, st = walker.controller, walker.stance
        if energy is not None and energy.size != piece.t.size:
            energy = None
        if self.samples and not joined and piece.t.size and float(piece.t[0]) not in self.kicks:
            piece = piece.samples(slice(1, None))
            energy = None if energy is None else energy[1:]
        cut = _ground_violation(walker, piece, self.kicks) if self.check_ground else None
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
        n = piece.t.size
        if n == 0:
            return piece
        qs, vs = piece.q, piece.v
        if energy is not None:
            H = np.asarray(energy, float)
        else:
            H = np.array([ctrl.energy(q, v) for q, v in zip(qs, vs, strict=True)])
        Hs = np.array([walker.schedule(t) for t in piece.t])
        sup = np.array([ctrl.support(q, v) for q, v in zip(qs, vs, strict=True)]).reshape(n, -1)
        # the touchdowns: their instants and where the swing foot lands
        for ev in piece.events:
            if ev.guard != "touchdown":
                continue
            hits = np.flatnonzero(piece.t == ev.t)
            if hits.size:
                self.step_times.append(ev.t)
                x = st.swing_foot_placement(qs[int(hits[0])]).translation[0]
                self.step_lengths.append(float(x))
        # the stance foot's place at each sample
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
        # the trapezoids between consecutive samples: the energy's integral over each step,
        # the joints' power's over the walk
        power = np.abs(np.sum(piece.tau * piece.v, axis=1))
        t = np.asarray(piece.t, float)
        if self._last is not None:
            t0, h0, p0 = self._last
            t, Hp, Pp = np.r_[t0, t], np.r_[h0, H], np.r_[p0, power]
        else:
            Hp, Pp = H, power
        dt = np.diff(t)
        self.work += float(np.sum(0.5 * (Pp[1:] + Pp[:-1]) * dt))
        T = np.asarray(times)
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
        big = np.max(np.abs(piece.tau), axis=0)
        self.max_torque = big if self.max_torque.size == 0 else np.maximum(self.max_torque, big)
        if self.tail:
            self._overview(piece, H, Hs)
        self.samples += n
        self.kept.append(_Chunk(piece, H, Hs, sup, foot))
        if self.tail:
            self._trim()
        return piece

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
        from walking.sagittal.walk import STEADY_STEPS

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
        from walking.sagittal.walk import FALLS, WalkResult, _out_of_reach, walk_metrics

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
