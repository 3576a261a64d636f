"""What every walker of chapter 5 shares: its shape, its pushes, its summary and its table.

A *walker* is a robot with its walking controller, written as a hybrid system: the modes
it walks in (flows, guards, resets: touchdowns, falls), the state it starts from standing,
the integrator settings its flows need, what a push does to its velocity, and how its log
is measured. An *engine* (:mod:`walking.walkers.engines`) takes a walker and runs it: rotto's own
hybrid integrator for any walker, MuJoCo's for ROTTO in 3-D. The walk is then measured by
the walker and summed up in one :class:`WalkSummary`, whatever the walker and the engine.

Units are SI and angles radians throughout; degrees appear only where text is read or
written (:func:`parse_push`, the command line, plots).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from rotto_dyn.hybrid import Mode, SimLog, SimulationSettings
from rotto_dyn.multibody import Array
from walking.errors import ControllerError
from walking.walkers.pushes import push_problem


class WalkError(ControllerError):
    """A walk that cannot be set up (bad set point, duration, push, model)."""


#: a push's direction within this of the heading (or of its opposite) is in a planar
#: walker's plane [rad]
IN_PLANE = 1e-9


@dataclass(frozen=True)
class Push:
    """A horizontal impulse of ``impulse`` [N s] at the centre of mass of ``body`` at time
    ``t`` [s], ``direction`` [rad] from the walker's heading at that instant (0 forward,
    pi/2 to its left); a negative impulse pushes the other way."""

    t: float
    impulse: float
    direction: float = 0.0
    body: str = "torso"

    def __post_init__(self) -> None:
        if not (self.t > 0 and math.isfinite(self.t)):
            raise WalkError(f"push at t = {self.t} s: the time must be positive, finite")
        if not (math.isfinite(self.impulse) and math.isfinite(self.direction)):
            raise WalkError(
                f"push of {self.impulse} N s towards {math.degrees(self.direction)} deg: "
                "must be finite"
            )

    def vector(self, yaw: float) -> Array:
        """The impulse in world axes [N s] for a walker heading ``yaw`` [rad]."""
        a = yaw + self.direction
        return self.impulse * np.array([math.cos(a), math.sin(a), 0.0])

    def along_heading(self) -> float:
        """The impulse along the heading [N s] (forward positive), for a walker that moves
        in its sagittal plane only.

        Raises:
            WalkError: the push has a sideways part, which a planar walker cannot take.
        """
        c = math.cos(self.direction)
        if abs(abs(c) - 1.0) > IN_PLANE:
            raise WalkError(
                f"push at t = {self.t:g} s towards {math.degrees(self.direction):g} deg: a "
                "planar walker is pushed along its heading only (0 or 180 deg)"
            )
        return self.impulse * (1.0 if c > 0 else -1.0)


def parse_push(text: str) -> Push:
    """``"T:N"`` (forward) or ``"T:N:DEG"``: ``N`` [N s] at ``T`` [s], ``DEG`` [deg] from the
    heading (90 to the walker's left), read into a :class:`Push` (radians)."""
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        values = [float(x) for x in parts]
    except ValueError:
        raise WalkError(
            f"push {text!r}: write 'T:N' or 'T:N:DEG' (time [s], impulse [N s], direction "
            "[deg] from the heading, 90 to the left), e.g. '8:5' or '8:3:90'"
        ) from None
    direction = math.radians(values[2]) if len(values) == 3 else 0.0
    return Push(values[0], values[1], direction)


def check_walk(duration: float, pushes: Sequence[Push], mass: float | None = None) -> None:
    """A walk's duration [s] and pushes must make sense: the duration positive and finite,
    every push inside the walk and, on a walker of ``mass`` [kg] if given, a push rather than
    a crash (:data:`walking.walkers.pushes.MAX_PUSH_SPEED`).

    Raises:
        WalkError: naming what is wrong.
    """
    if not (math.isfinite(duration) and duration > 0):
        raise WalkError(f"duration {duration} s must be positive and finite")
    for p in pushes:
        if p.t >= duration:
            raise WalkError(f"push at t = {p.t} s is after the walk's end ({duration} s)")
        why = push_problem(p.impulse, mass) if mass is not None else None
        if why is not None:
            raise WalkError(why)


@dataclass(frozen=True)
class WalkStart:
    """Where a walk starts: the mode and the state ``(q, v, z)`` (``z`` the controller's)."""

    mode: str
    q: Array
    v: Array
    z: Array


@runtime_checkable
class Walker(Protocol):
    """A robot with its walking controller, as an engine runs it (module docstring)."""

    #: the walker's name on the command line and in results ("five-mass", "rotto")
    name: str

    @property
    def mass(self) -> float:
        """The robot's mass [kg] (what a push may be depends on it)."""
        ...

    @property
    def modes(self) -> Mapping[str, Mode]:
        """The hybrid modes of the walk (its flows, guards and resets)."""
        ...

    def start(self) -> WalkStart:
        """The state the walk starts from: standing, as the controller asks for it."""
        ...

    def settings(self) -> SimulationSettings:
        """The integrator settings the walk's flows need."""
        ...

    def before_piece(self, t0: float, mode: str, z: Array) -> None:
        """Called by an engine before each piece of the walk from ``t0`` [s] in ``mode``."""
        ...

    def push_velocity(self, q: Array, v: Array, push: Push, mode: str) -> Array:
        """The velocity right after ``push`` from ``(q, v)`` in ``mode``."""
        ...


@runtime_checkable
class Engine(Protocol):
    """A simulator that runs a walker (:mod:`walking.walkers.engines`)."""

    #: the engine's name on the command line and in results ("rotto", "mujoco")
    name: str

    def run(
        self,
        walker: Walker,
        duration: float,
        pushes: Sequence[Push] = (),
        progress: Any = None,
    ) -> SimLog:
        """The walker's walk from standing for ``duration`` [s], pushed by ``pushes``;
        ``progress(t)`` called as it goes."""
        ...


@dataclass(frozen=True)
class PushOutcome:
    """What became of one push."""

    t: float
    """when [s]"""
    impulse: float
    """how hard [N s]"""
    direction: float
    """towards [rad] from the heading"""
    survived: bool | None
    """walked on after it (None: the walk ended before it)"""


@dataclass(frozen=True)
class WalkSummary:
    """A walk's common measures, whatever the walker and the engine (SI units); what only one
    walker measures is in ``extras``."""

    walker: str
    engine: str
    status: str
    """``"walking"`` (reached its end), ``"fell"``, or the simulator's status"""
    message: str
    duration_s: float
    """the time walked [s]"""
    wall_s: float
    """the wall time it took [s]"""
    steps: int
    """support changes that put the new foot ahead (or behind, walking backward)"""
    distance_m: float
    """how far the walker went along its heading [m]"""
    step_length_m: float | None
    """mean step over the steady part [m] (None: no steps there)"""
    step_time_s: float | None
    """mean time between steps over the steady part [s]"""
    speed_m_s: float | None
    """mean speed over the steady part [m/s]"""
    mean_energy_J: float | None
    """mean energy of the walk's energy law over the steady part [J]"""
    pushes: tuple[PushOutcome, ...] = ()
    multipliers: tuple[complex, ...] | None = None
    """the stride map's Floquet multipliers, where computed"""
    extras: Mapping[str, Any] = field(default_factory=dict)

    @property
    def fell(self) -> bool:
        return self.status == "fell"

    @property
    def pushes_survived(self) -> int:
        return sum(1 for p in self.pushes if p.survived)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.duration_s / self.wall_s if self.wall_s > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        """The common measures as plain data (the multipliers as ``[re, im]`` pairs, the
        push directions in radians; ``extras`` left out: they are the walker's own)."""
        out = {k: v for k, v in asdict(self).items() if k not in ("extras", "multipliers")}
        out["pushes"] = [asdict(p) for p in self.pushes]
        out["pushes_survived"] = self.pushes_survived
        out["multipliers"] = (
            None
            if self.multipliers is None
            else [[float(m.real), float(m.imag)] for m in self.multipliers]
        )
        return out


#: the verdicts of a thesis row
VERDICTS = ("agrees", "differs", "below", "above", "measured", "not measured")


@dataclass(frozen=True)
class ThesisRow:
    """One of the thesis's figures beside the walk's, with the verdict computed from the run.

    ``verdict``: ``"agrees"`` or ``"differs"`` against a stated tolerance, ``"below"`` or
    ``"above"`` an "up to" figure, ``"measured"`` where the thesis gives no tolerance to
    judge by (the difference is reported as measured), ``"not measured"`` where the walk
    has no such figure."""

    quantity: str
    thesis: float
    ours: float | None
    unit: str
    verdict: str
    where: str = ""
    """which part of the walk (a set point's segment), if not the whole"""
    why: str = ""
    """why it differs, where that is known"""

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict {self.verdict!r}: one of {', '.join(VERDICTS)}")

    @property
    def difference(self) -> float | None:
        """(ours - thesis) / thesis (None: not measured)."""
        return None if self.ours is None else (self.ours - self.thesis) / self.thesis

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "difference": self.difference}


def judged(
    quantity: str,
    thesis: float,
    ours: float | None,
    unit: str,
    tolerance: float,
    up_to: bool = False,
    why: str = "",
    where: str = "",
) -> ThesisRow:
    """A row judged against ``tolerance`` (relative); ``up_to``: the thesis's figure is the
    top of a range, and the verdict says whether ours is below or above it."""
    if ours is None:
        verdict = "not measured"
    else:
        diff = (ours - thesis) / thesis
        if abs(diff) <= tolerance:
            verdict = "agrees"
        elif up_to:
            verdict = "below" if diff < 0 else "above"
        else:
            verdict = "differs"
    return ThesisRow(
        quantity, thesis, ours, unit, verdict, where, why if verdict != "agrees" else ""
    )


def thesis_table(rows: Sequence[ThesisRow], section: str) -> str:
    """The rows as a Markdown table headed by the thesis's ``section``."""
    lines = [
        f"| quantity (section {section}) | thesis | ours | difference | verdict |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        name = f"{r.quantity} ({r.where})" if r.where else r.quantity
        ours = "-" if r.ours is None else f"{r.ours:.3g} {r.unit}"
        diff = "-" if r.difference is None else f"{100 * r.difference:+.1f} %"
        verdict = r.verdict + (f": {r.why}" if r.why else "")
        lines.append(f"| {name} | {r.thesis:g} {r.unit} | {ours} | {diff} | {verdict} |")
    return "\n".join(lines)
