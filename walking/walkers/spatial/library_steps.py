"""ROTTO's 3-D walk paced by a step taken from a gait library (project issue 27).

A library of ROTTO's ballistic steps (``rotto library build rotto --stage 15 --feasible``)
holds steps over step length and step time. :func:`library_step` picks the one a walk
takes: among the stored gaits that are feasible (every check of
:mod:`ballistic.feasibility`) and whose support leg sweeps monotonically (so that the
inter-leg angle is a function of it,
:func:`walking.walkers.sagittal.constraint.rotto_step_constraint`),
the nearest to the commanded step length and step time, each measured in its grid's spacing.
The walk then takes that step's shape as its constraint (4.21) at the step's own amplitude
(:attr:`LibraryStep.shape`): with ``r = 1`` its support leg sweeps the step's angle, not
:data:`walking.walkers.spatial.controller.STEP_AMPLITUDE`.

A stored step is a zero-torque motion between two double-support postures; the walk is
the frontal rocking paced (4.22), which sets how far the legs actually sweep (``r``): the
step length walked is measured, not assumed to be the library's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ballistic.gait import Gait
from ballistic.library import Library, LibraryError
from walking.walkers.sagittal.constraint import (
    ConstraintError,
    StepConstraint,
    rotto_step_constraint,
)

#: a command leaves out step length: the thesis's 9 cm step (section 5.4.2) [m]
DEFAULT_STEP_LENGTH = 0.09
#: a command leaves out step time: the ladder's step time [s] (ballistic.ladder.LadderGoals)
DEFAULT_STEP_TIME = 0.35


@dataclass(frozen=True)
class LibraryStep:
    """The step a walk takes from a library."""

    gait: Gait
    row: dict[str, Any]
    """its index row (grid point, feasibility, energy, ...)"""
    constraint: StepConstraint
    distance: float
    """from the command, in grid spacings (0: a stored point)"""
    passed_over: int
    """feasible gaits nearer the command whose support leg does not sweep monotonically"""

    @property
    def step_length(self) -> float:
        return float(self.row["step_length"])

    @property
    def step_time(self) -> float:
        return float(self.row["T"])

    def shape(self) -> Any:
        """The walk's step shape at this step's own amplitude (the rest as default)."""
        from walking.walkers.spatial.controller import StepShape

        return StepShape(amplitude=self.constraint.amplitude)

    def describe(self) -> str:
        return (
            f"library step {self.row['key']}: {100 * self.step_length:.3g} cm in "
            f"{self.step_time:.3g} s, amplitude {math.degrees(self.constraint.amplitude):.3g} "
            f"deg, ballistic energy {float(self.row['energy']):.4g} J"
        )


def library_step(
    path: str | Path, step_length: float | None = None, step_time: float | None = None
) -> LibraryStep:
    """The step a walk takes from the library ``path`` (module docstring).

    Raises:
        LibraryError: not a library of ROTTO's steps, or no feasible gait in it makes a step
            constraint.
    """
    lib = Library(path)
    if lib.info.model.partition(":")[0] != "rotto" or "step_length" not in lib.names:
        raise LibraryError(
            f"{path} is a library of {lib.info.family!r}: the 3-D walk takes ROTTO's steps "
            "(`rotto library build rotto --stage 15 --feasible ...`)"
        )
    want = {
        "step_length": DEFAULT_STEP_LENGTH if step_length is None else float(step_length),
        "T": DEFAULT_STEP_TIME if step_time is None else float(step_time),
    }
    spacing = dict(zip(lib.names, lib.scale, strict=True))

    def distance(row: dict[str, Any]) -> float:
        return math.hypot(
            *((float(row[k]) - v) / float(spacing.get(k, 1.0)) for k, v in want.items())
        )

    feasible = sorted((r for r in lib.rows if r.get("feasible") == 1), key=distance)
    if not feasible:
        raise LibraryError(f"{path} holds no feasible gait (`rotto library info {path}`)")
    for k, row in enumerate(feasible):
        gait = lib.gait(row["key"])
        try:
            constraint = rotto_step_constraint(gait)
        except ConstraintError:
            continue
        return LibraryStep(gait, row, constraint, distance(row), k)
    raise LibraryError(
        f"none of the {len(feasible)} feasible gaits of {path} makes a step constraint: the "
        "support leg turns back within every step (longer steps in shorter times sweep it "
        "monotonically)"
    )


#: the stance time a speed command is turned into a step length with [s]: the walk's half
#: rocking cycle (measured 0.49-0.53 s at 1.5-1.8 J,
#: :data:`walking.walkers.spatial.frontal.HALF_SWING`)
STANCE_TIME = 0.5
#: a change of the speed command is made along a ramp this long [s] (assumed: four steps;
#: measured, a step from 0.06 to 0.09 m/s at once threw the robot over within 3.5 s)
SPEED_RAMP = 2.0


@dataclass(frozen=True)
class SpeedPlan:
    """A walk commanded by speed through a library (``rotto walk rotto --library LIB
    --speed T:V,...``). Each speed ``v_k`` of the command, from ``times[k]`` on, takes the
    library's step nearest ``v_k`` :data:`STANCE_TIME` long (:func:`library_step`): its
    shape is the walk's constraint (4.21) from the first support change in the segment.
    The step's size is the command's: ``v_k`` times the stance time the walk expects (its
    clock's, :class:`walking.walkers.spatial.controller.WalkController`), as an inter-leg angle
    (:func:`walking.walkers.spatial.controller.step_angle`), times a scale ``g`` that an integral
    loop on
    the speed walked moves: ``g' = SPEED_RATE (v_k - v) / v_k`` once the robot steps
    (``v`` the pelvis's forward speed low-passed over ``SPEED_TIME``, ``g`` in
    ``SCALE_RANGE``, from 1; the loop runs from ``LOOP_START``: the constants of
    :mod:`walking.walkers.spatial.walk`, whose controller runs the loop). A change of speed is
    made along a ramp (:data:`SPEED_RAMP`) and each stance takes the command at its start.
    The walk's ``r`` of (4.22) then only brings the step in
    while the rocking starts (:data:`walking.walkers.spatial.controller.STEPPING`): the legs sweep
    what
    the command asks, not what the rocking's size would."""

    times: tuple[float, ...]
    speeds: tuple[float, ...]
    steps: tuple[LibraryStep, ...]

    def segment(self, t: float) -> int:
        """The index of the command at ``t``."""
        k = 0
        for i, ti in enumerate(self.times):
            if t >= ti:
                k = i
        return k

    def speed(self, t: float) -> float:
        """The command at ``t`` [m/s]: each change along a straight ramp of
        :data:`SPEED_RAMP` seconds from the speed before."""
        k = self.segment(t)
        if k == 0:
            return self.speeds[0]
        u = min(1.0, (t - self.times[k]) / SPEED_RAMP)
        return self.speeds[k - 1] + u * (self.speeds[k] - self.speeds[k - 1])

    def describe(self) -> str:
        return "; ".join(
            f"from {ti:g} s {v:g} m/s: {s.describe()}"
            for ti, v, s in zip(self.times, self.speeds, self.steps, strict=True)
        )


#: the speeds a plan takes [m/s]: forward walking within the thesis's reach and twice it
SPEEDS = (0.0, 0.3)


def parse_speeds(text: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``"T:V,T:V,..."`` (times [s] from 0, forward speeds [m/s]) as times and speeds."""
    from walking.setpoints import StepSchedule, time_pairs

    pairs = time_pairs(text)
    if pairs is None:
        raise LibraryError(
            f"speed command {text!r}: write times and speeds as 'T:V,T:V,...' [s:m/s], e.g. "
            "'0:0.05,10:0.1'"
        )
    times, values = pairs
    try:
        s = StepSchedule(values, times)
    except Exception as err:  # noqa: BLE001 - ControllerError, said as the speed's problem
        raise LibraryError(f"speed command {text!r}: {err}") from None
    bad = [v for v in s.values if not SPEEDS[0] < v <= SPEEDS[1]]
    if bad:
        raise LibraryError(
            f"speed command {text!r}: speeds {bad} m/s outside ({SPEEDS[0]:g}, {SPEEDS[1]:g}]"
        )
    return tuple(s.times), tuple(s.values)


def speed_plan(path: str | Path, text: str, step_time: float | None = None) -> SpeedPlan:
    """The :class:`SpeedPlan` of the command ``text`` (:func:`parse_speeds`) through the
    library ``path``: per speed ``v``, the step :func:`library_step` takes for the length
    ``v`` :data:`STANCE_TIME` in ``step_time`` (a ballistic step's time, default
    :data:`DEFAULT_STEP_TIME`: the walk's stance time is its rocking's, not the step's)."""
    times, speeds = parse_speeds(text)
    steps = tuple(library_step(path, v * STANCE_TIME, step_time) for v in speeds)
    return SpeedPlan(times, speeds, steps)
