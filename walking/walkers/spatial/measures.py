"""The measures of ROTTO's 3-D walk (section 5.4.2's): its support changes, speed, energy,
pushes, set-point segments and speed tracking, the summary and the thesis's table beside it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotto_dyn.hybrid import SimLog
from rotto_dyn.multibody import Array
from walking.walkers.spatial.controller import THESIS_KNEE, SpeedCommand, WalkController
from walking.walkers.spatial.robot import Rotto3D
from walking.walkers.walker import (
    Push,
    PushOutcome,
    ThesisRow,
    WalkSummary,
    judged,
)


@dataclass(frozen=True)
class SupportChange:
    """One support change of a walk."""

    t: float
    """when [s]"""
    side: str
    """the new support foot"""
    x: float
    """where it stands [m], along x"""
    length: float
    """how far ahead of the previous support foot [m]"""
    lift: float
    """the swing sole's largest clearance over the stance before [m] (its lowest point)"""
    knee: float
    """the swing knee's largest bend over the stance before [rad]"""


@dataclass(frozen=True)
class WalkRun:
    """A 3-D walk and its measures (section 5.4.2's)."""

    log: SimLog
    steps: list[SupportChange]
    setpoint: Callable[[float], float]
    """the energy set point [J] against time"""
    H: Array
    """[J] per sample"""
    normal: Array
    """vertical reactions [N], ``(samples, 2)``: left, right"""
    com: Array
    """centre of mass [m], ``(samples, 3)``"""
    cop: Array
    """centre of pressure of both soles (the ZMP on flat ground) [m], ``(samples, 2)``, NaN
    off the ground or where the forces come from another engine"""
    support_angle: Array
    """the support leg's sagittal angle [rad] per sample"""
    pushes: tuple[Push, ...] = ()
    constraint: str = ""
    """where the step's ``f`` comes from"""
    schedule_times: tuple[float, ...] = (0.0,)
    """when the energy set point changes [s]"""

    @property
    def forward_steps(self) -> list[SupportChange]:
        """The steps that put the new support foot ahead: more than :data:`FORWARD` [m]."""
        return [s for s in self.steps if s.length > FORWARD]

    def speed(self, since: float = 0.0) -> float:
        """Mean forward speed of the centre of mass from ``since`` to the end [m/s]."""
        speed = self.window_speed(max(since, 0.0), float(self.log.t[-1]))
        return 0.0 if speed is None else speed

    def window_speed(self, a: float, b: float) -> float | None:
        """The centre of mass's mean forward speed from ``a`` to ``b`` [m/s] (None outside
        the run, or over no time)."""
        t = self.log.t
        if a < 0 or b > t[-1] or a > b:
            return None
        i, j = int(np.searchsorted(t, a)), int(np.searchsorted(t, b))
        return float((self.com[j, 0] - self.com[i, 0]) / (t[j] - t[i])) if t[j] > t[i] else None


#: a step moves the support foot forward by more than this [m]
FORWARD = 0.01


def measure(
    robot: Rotto3D, log: SimLog, controller: WalkController, pushes: Sequence[Push] = ()
) -> WalkRun:
    """The measures of a walk's log (pushed by ``pushes``); the vertical reactions are the
    log's own where it has them (``extras["normal"]``, another engine's ground), else rotto's
    ground's."""
    body = robot.body
    given = log.extras.get("normal")
    n = len(log.t)
    H = np.zeros(n)
    normal, com, cop = np.zeros((n, 2)), np.zeros((n, 3)), np.full((n, 2), np.nan)
    low = np.zeros((n, 2))
    support = np.zeros(n)
    for k, (q, v, z) in enumerate(zip(log.q, log.v, log.z, strict=True)):
        H[k] = robot.energy(q, v)
        feet = robot.contact.feet(q, v)
        for i, side in enumerate(("left", "right")):
            normal[k, i] = feet[side].force[2]
            low[k, i] = float(feet[side].points[:, 2].min())
        if given is not None:
            normal[k] = np.asarray(given)[k]
        elif normal[k].sum() > 0:
            pts = np.concatenate([feet[s].points for s in ("left", "right")])
            fz = np.concatenate([feet[s].forces[:, 2] for s in ("left", "right")])
            cop[k] = (fz @ pts[:, :2]) / fz.sum()
        com[k] = body.com(q)
        support[k] = controller.support_angle(q, "right" if z[-3] > 0 else "left")
    knees = {s: body.idx_q(f"{s}_knee_pitch") for s in ("left", "right")}
    steps: list[SupportChange] = []
    changes = [e.t for e in log.events if e.guard == "support"]
    start, side = 0.0, "right"
    x_prev = float(body.frame_placement(log.q[0], "right_sole").translation[0])
    for tc in changes:
        new = "left" if side == "right" else "right"
        k = min(int(np.searchsorted(log.t, tc)), n - 1)
        x = float(body.frame_placement(log.q[k], f"{new}_sole").translation[0])
        span = (log.t >= start) & (log.t <= tc)
        i = 0 if new == "left" else 1
        lift = float(low[span, i].max()) if span.any() else 0.0
        knee = float(log.q[span, knees[new]].max()) if span.any() else 0.0
        steps.append(SupportChange(tc, new, x, x - x_prev, lift, knee))
        start, side, x_prev = tc, new, x
    return WalkRun(
        log,
        steps,
        controller.law.Hs,
        H,
        normal,
        com,
        cop,
        support,
        tuple(pushes),
        controller.constraint.source,
        controller.schedule_times,
    )


#: a push's effect is measured over this long before and after it [s]
PUSH_WINDOW = 3.0


def push_outcomes(run: WalkRun) -> list[dict[str, Any]]:
    """Per push: its time [s], impulse [N s] and direction [deg]; whether the robot fell
    after it (and how long after); the forward steps taken after it; the heading at it
    [deg]; and the forward speed over :data:`PUSH_WINDOW` before it and over the window
    that starts one window after it [m/s] (None where the run does not cover it)."""
    rows = []
    t, log = run.log.t, run.log
    fell = log.status == "terminated"
    for p in run.pushes:
        row: dict[str, Any] = {
            "t_s": p.t,
            "impulse_N_s": p.impulse,
            "direction_deg": math.degrees(p.direction),
        }
        if t[-1] <= p.t:
            row.update(outcome="not reached")
            rows.append(row)
            continue
        k = int(np.searchsorted(t, p.t))
        yaw = float(log.q[k, 3])
        row["steps_after"] = sum(1 for s in run.forward_steps if s.t > p.t)
        before = run.window_speed(p.t - PUSH_WINDOW, p.t)
        after = run.window_speed(p.t + PUSH_WINDOW, p.t + 2 * PUSH_WINDOW)
        row.update(speed_before_m_s=before, speed_after_m_s=after, heading_deg=math.degrees(yaw))
        if fell:
            row.update(outcome="fell", fell_after_s=float(t[-1] - p.t))
        else:
            row.update(outcome="walked on")
        rows.append(row)
    return rows


#: a schedule's segment is measured over its last this many seconds [s] (measured at 1.5 J
#: from standing: the steps reach their length about 6.5 s in, 3.5 s after the first step)
SEGMENT_WINDOW = 3.0


def segments(run: WalkRun) -> list[dict[str, Any]]:
    """Per energy set point of the schedule (from its time to the next one's, or the run's
    end): the set point [J], and over the segment's last :data:`SEGMENT_WINDOW` seconds (or
    its second half, if shorter; the walk has settled there) the forward speed [m/s], the
    mean energy [J] and the forward steps' mean length [m] (None without steps there)."""
    t_end = float(run.log.t[-1])
    edges = [*run.schedule_times, math.inf]
    rows = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if a >= t_end:
            break
        b = min(b, t_end)
        mid = max(0.5 * (a + b), b - SEGMENT_WINDOW)
        k = (run.log.t >= mid) & (run.log.t <= b)
        lengths = [s.length for s in run.forward_steps if mid <= s.t <= b]
        rows.append(
            {
                "from_s": a,
                "to_s": b,
                "window_s": mid,
                "setpoint_J": run.setpoint(mid),
                "speed_m_s": run.window_speed(mid, b),
                "mean_energy_J": float(run.H[k].mean()) if k.any() else None,
                "step_length_m": float(np.mean(lengths)) if lengths else None,
            }
        )
    return rows


#: a walk commanded by speed tracks it within this, relative (project issue 27)
TRACKING = 0.20


def speed_tracking(run: WalkRun, plan: SpeedCommand) -> list[dict[str, Any]]:
    """Per speed of ``plan``'s command (from its time to the next one's, or the run's end):
    the speed commanded and the one walked over the segment's last :data:`SEGMENT_WINDOW`
    seconds (or its second half, if shorter) [m/s], their relative difference and whether
    it is within :data:`TRACKING`; the library step the segment took."""
    t_end = float(run.log.t[-1])
    edges = [*plan.times, math.inf]
    rows = []
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        if a >= t_end:
            break
        b = min(b, t_end)
        mid = max(0.5 * (a + b), b - SEGMENT_WINDOW)
        walked = run.window_speed(mid, b)
        want = plan.speeds[k]
        error = None if walked is None else (walked - want) / want
        lengths = [s.length for s in run.forward_steps if mid <= s.t <= b]
        rows.append(
            {
                "from_s": a,
                "to_s": b,
                "window_s": mid,
                "commanded_m_s": want,
                "speed_m_s": walked,
                "error": error,
                "tracked": error is not None and abs(error) <= TRACKING,
                "step_length_m": float(np.mean(lengths)) if lengths else None,
                "library_step": plan.steps[k].row["key"],
                "library_step_length_m": plan.steps[k].step_length,
            }
        )
    return rows


#: section 5.4.2's figures of the robot: a 9 cm step, the swing foot 3 cm up, the knee bent
#: 7 deg, the support leg 3 deg from the vertical, up to 0.5 km/h
THESIS = {
    "step_length_m": 0.09,
    "foot_lift_m": 0.03,
    "knee_deg": math.degrees(THESIS_KNEE),
    "support_leg_deg": 3.0,
    "speed_km_h": 0.5,
}
#: the steady part of a walk: its second half
STEADY = 0.5


def _yaw_rate(log: SimLog, since: float) -> float:
    """The heading's mean rate from ``since`` to the end [deg/s] (0 over no time)."""
    if not len(log.t) or log.t[-1] <= since:
        return 0.0
    i = int(np.searchsorted(log.t, since))
    return math.degrees(float(log.q[-1, 3] - log.q[i, 3]) / float(log.t[-1] - log.t[i]))


def summary(run: WalkRun, engine: str, wall_s: float) -> dict[str, Any]:
    """The walk's measures (a fall is a status), over its steady second half."""
    log = run.log
    T = float(log.t[-1]) if len(log.t) else 0.0
    since = STEADY * T
    late = [s for s in run.forward_steps if s.t >= since]
    k = log.t >= since
    fell = log.status == "terminated"
    m: dict[str, Any] = {
        "engine": engine,
        "status": "fell" if fell else ("walking" if log.status == "completed" else log.status),
        "message": log.message,
        "duration_s": T,
        "wall_s": wall_s,
        "support_changes": len(run.steps),
        "forward_steps": len(run.forward_steps),
        "distance_m": float(run.com[-1, 0] - run.com[0, 0]) if len(log.t) else 0.0,
        "steady_from_s": since,
        "speed_m_s": run.speed(since),
        "yaw_end_deg": math.degrees(float(log.q[-1, 3])) if len(log.t) else 0.0,
        "yaw_rate_deg_s": _yaw_rate(log, since),
        "max_frontal_deg": math.degrees(float(np.max(np.abs(log.q[k, 5])))) if k.any() else 0.0,
        "support_leg_deg": math.degrees(float(np.max(np.abs(run.support_angle[k]))))
        if k.any()
        else 0.0,
        "mean_energy_J": float(run.H[k].mean()) if k.any() else math.nan,
        "peak_normal_N": float(run.normal.max()) if len(log.t) else 0.0,
    }
    if run.pushes:
        m["pushes"] = push_outcomes(run)
    if len(run.schedule_times) > 1:
        m["segments"] = segments(run)
    if late:
        m.update(
            step_length_m=float(np.mean([s.length for s in late])),
            step_time_s=float(np.mean(np.diff([s.t for s in late]))) if len(late) > 1 else None,
            foot_lift_m=float(np.mean([s.lift for s in late])),
            knee_deg=math.degrees(float(np.mean([s.knee for s in late]))),
        )
    return m


#: the units of section 5.4.2's figures
THESIS_UNITS = {
    "step_length_m": "m",
    "foot_lift_m": "m",
    "knee_deg": "deg",
    "support_leg_deg": "deg",
    "speed_km_h": "km/h",
}


def thesis_rows(m: Mapping[str, Any]) -> list[ThesisRow]:
    """Ours beside section 5.4.2's figures, each judged within :data:`AGREES` (the speed, the
    top of the thesis's range, below or above it)."""
    ours = {
        "step_length_m": m.get("step_length_m"),
        "foot_lift_m": m.get("foot_lift_m"),
        "knee_deg": m.get("knee_deg"),
        "support_leg_deg": m.get("support_leg_deg"),
        "speed_km_h": 3.6 * m["speed_m_s"],
    }
    return [
        judged(
            key,
            ref,
            ours[key],
            THESIS_UNITS[key],
            AGREES,
            up_to=key == "speed_km_h",
            why=THESIS_WHY.get(key, ""),
        )
        for key, ref in THESIS.items()
    ]


def walk_summary(m: Mapping[str, Any]) -> WalkSummary:
    """The common measures of a 3-D walk from its :func:`summary` ``m``; ``m`` itself the
    extras."""
    outcome = {"walked on": True, "fell": False, "not reached": None}
    pushes = tuple(
        PushOutcome(
            p["t_s"], p["impulse_N_s"], math.radians(p["direction_deg"]), outcome[p["outcome"]]
        )
        for p in m.get("pushes", ())
    )
    return WalkSummary(
        walker="rotto",
        engine=m["engine"],
        status=m["status"],
        message=m["message"],
        duration_s=m["duration_s"],
        wall_s=m["wall_s"],
        steps=m["forward_steps"],
        distance_m=m["distance_m"],
        step_length_m=m.get("step_length_m"),
        step_time_s=m.get("step_time_s"),
        speed_m_s=m["speed_m_s"],
        mean_energy_J=None if math.isnan(m["mean_energy_J"]) else m["mean_energy_J"],
        pushes=pushes,
        extras=dict(m),
    )


#: a walk's figure agrees with the thesis's within this, relative
AGREES = 0.30
#: why a figure may differ from the thesis's, where it is known (measured, see the constants)
THESIS_WHY = {
    "knee_deg": "the walk bends the swing knee 35 deg (KNEE): with the thesis's 7 deg the swing"
    " sole clears the ground by 5 mm, the steps scuff and the robot fell at 13.0 s",
}
