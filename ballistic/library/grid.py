"""Grids of a gait library: the axes of a family's parameters and the chains a build
follows (:func:`chains`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ballistic.errors import LibraryError

#: the most grid points a library takes (and a grid axis holds): each is a solve of about a
#: second on a worker and some 50 kB of file, so this is a day's build on a small cluster
#: and a file of gigabytes; a larger family is several libraries
MAX_GRID_POINTS = 100_000


@dataclass(frozen=True)
class Axis:
    """One grid axis: a parameter of the family and its values."""

    name: str
    values: tuple[float, ...]

    @property
    def size(self) -> int:
        return len(self.values)


def parse_grid(text: str, allowed: Mapping[str, str]) -> list[Axis]:
    """Axes from ``"name=lo:hi:n, name=lo:hi:n"`` (``n`` values from ``lo`` to ``hi``,
    ends included; ``name=value`` for one value). ``allowed`` maps each parameter a family
    takes to its unit.

    Raises:
        LibraryError: an unknown or repeated name, a malformed or non-finite range, n < 1.
    """
    axes: list[Axis] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        name, sep, spec = (s.strip() for s in part.partition("="))
        if not sep or not name:
            raise LibraryError(f"grid entry {part!r}: write name=lo:hi:n or name=value")
        if name not in allowed:
            raise LibraryError(
                f"grid axis {name!r} unknown; this family takes "
                + ", ".join(f"{k} [{u}]" for k, u in allowed.items())
            )
        if any(a.name == name for a in axes):
            raise LibraryError(f"grid axis {name!r} given twice")
        fields = spec.split(":")
        try:
            values: tuple[float, ...]
            if len(fields) == 1:
                values = (float(fields[0]),)
            elif len(fields) == 3:
                lo, hi, n = float(fields[0]), float(fields[1]), int(fields[2])
                if n < 1:
                    raise LibraryError(f"grid axis {name}: n = {n}; give at least 1 value")
                if n > MAX_GRID_POINTS:
                    raise LibraryError(
                        f"grid axis {name}: n = {n} is more than a library takes "
                        f"({MAX_GRID_POINTS} grid points); split the range into several "
                        "libraries"
                    )
                if lo > hi:
                    raise LibraryError(f"grid axis {name}: lo {lo:g} > hi {hi:g}")
                values = tuple(float(x) for x in np.linspace(lo, hi, n))
            else:
                raise ValueError(spec)
        except ValueError:
            raise LibraryError(
                f"grid entry {part!r}: {spec!r} is not lo:hi:n (numbers, n an integer) or a value"
            ) from None
        if not all(math.isfinite(v) for v in values):
            raise LibraryError(f"grid axis {name}: values must be finite, not {spec!r}")
        axes.append(Axis(name, values))
        total = math.prod(a.size for a in axes)
        if total > MAX_GRID_POINTS:
            raise LibraryError(
                f"grid of {' x '.join(str(a.size) for a in axes)} = {total} points: more than "
                f"a library takes ({MAX_GRID_POINTS} grid points); split it into several "
                "libraries"
            )
    if not axes:
        raise LibraryError("empty grid: give at least one axis, e.g. 'step_length=0.1:0.4:16'")
    return axes


def chains(axes: Sequence[Axis]) -> tuple[str, list[list[dict[str, float]]]]:
    """The grid cut into chains along the step-time axis (``T`` if present, else the
    last axis): the axis's name and, for each value of the others, its points in order."""
    along = "T" if any(a.name == "T" for a in axes) else axes[-1].name
    others = [a for a in axes if a.name != along]
    line = next(a for a in axes if a.name == along)
    out = []
    for combo in np.ndindex(*[a.size for a in others]) if others else [()]:
        base = {a.name: a.values[i] for a, i in zip(others, combo, strict=True)}
        out.append([{**base, along: v} for v in line.values])
    return along, out
