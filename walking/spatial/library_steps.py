"""ROTTO's 3-D walk paced by a step taken from a gait library (project issue 27).

A library of ROTTO's ballistic steps (``rotto library build rotto --stage 15 --feasible``)
holds steps over step length and step time. :func:`library_step` picks the one a walk
takes: among the stored gaits that are feasible (every check of
:mod:`ballistic.feasibility`) and whose support leg sweeps monotonically (so that the
inter-leg angle is a function of it, :func:`walking.sagittal.constraint.rotto_step_constraint`),
the nearest to the commanded step length and step time, each measured in its grid's spacing.
The walk then takes that step's shape as its constraint (4.21) at the step's own amplitude
(:attr:`LibraryStep.shape`): with ``r = 1`` its support leg sweeps the step's angle, not
:data:`walking.spatial.walk.STEP_AMPLITUDE`.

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
from walking.sagittal.constraint import ConstraintError, StepConstraint, rotto_step_constraint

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
        from walking.spatial.walk import StepShape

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
