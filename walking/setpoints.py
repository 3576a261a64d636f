"""Set points: what an energy (or angle) controller tracks as a function of time.

A set point is any callable ``t -> value``; :class:`StepSchedule` is the piecewise-constant
one every scenario of chapters 2-4 uses (energy levels in J, or angles in rad).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from walking.errors import ControllerError

Setpoint = Callable[[float], float]


@dataclass(frozen=True)
class StepSchedule:
    """Piecewise constant: ``values[k]`` from ``times[k]`` [s] on, until ``times[k+1]``.

    ``times`` start at 0 and increase; the last value is held for ever (and the first one
    before 0).
    """

    values: Sequence[float]
    times: Sequence[float] = (0.0,)

    def __post_init__(self) -> None:
        values = tuple(float(x) for x in self.values)
        times = tuple(float(x) for x in self.times)
        if not values or len(values) != len(times):
            raise ControllerError(
                f"a step schedule needs one value per time, got values {values} and times {times}"
            )
        if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ControllerError(f"step-schedule times {times} must start at 0 and increase")
        if not all(math.isfinite(x) for x in values + times):
            raise ControllerError(f"step-schedule values {values} and times {times} must be finite")
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "times", times)

    @classmethod
    def from_durations(cls, values: Sequence[float], durations: Sequence[float]) -> StepSchedule:
        """``values[k]`` for ``durations[k]`` [s] each, one after the other."""
        if len(values) != len(durations) or not all(d > 0 for d in durations):
            raise ControllerError(
                f"need one positive duration per value, got {tuple(values)} and {tuple(durations)}"
            )
        return cls(values, tuple(np.cumsum((0.0, *durations[:-1])).tolist()))

    def __call__(self, t: float) -> float:
        if len(self.times) == 1:
            return float(self.values[0])
        k = bisect.bisect_right(self.times, t) - 1
        return float(self.values[max(k, 0)])


def time_pairs(text: str) -> tuple[list[float], list[float]] | None:
    """``"t:x,t:x,..."`` as its times and values, None where it is not so written (the
    caller says what it expected)."""
    try:
        pairs = [item.split(":") for item in text.split(",") if item.strip()]
        return [float(a) for a, _ in pairs], [float(b) for _, b in pairs]
    except ValueError:
        return None
