"""Queries of a library (:class:`Library`): the index read once, a lookup an array search,
the gait at a point polished from the blend of its grid cell or interpolated."""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ballistic.errors import LibraryError
from ballistic.gait import Gait
from ballistic.library.entry import Entry, _row
from ballistic.library.families import family, gait_key
from ballistic.library.point import solve_point
from ballistic.library.settings import BuildSettings
from ballistic.library.states import move_states, node_states, states_at
from ballistic.library.store import _stored_gait, read_library
from ballistic.virtual import fit as fit_virtual
from rotto_dyn.multibody import Array


@dataclass
class Query:
    """A gait fetched from a library at a point (:meth:`Library.query`)."""

    point: dict[str, float]
    nearest: dict[str, Any]
    """the index row of the nearest converged stored gait"""
    distance: float
    """from the point to the nearest stored one, in grid spacings [-]"""
    entry: Entry
    """the polished point (its ``gait``, ``status``, ``residual_norm``), or the
    interpolated motion (status ``interpolated``, its ``residual_norm`` the replay residual
    of that motion)"""
    corners: list[tuple[dict[str, Any], float]] = field(default_factory=list)
    """the stored gaits of the grid cell around the point and their multilinear weights
    (empty when the cell has a corner without a converged gait)"""


class Library:
    """A library file opened for queries: the index is read once, so a lookup is an
    array operation (no file access).

    Raises:
        LibraryError: as :func:`read_library`, or a library without converged gaits.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.info = info = read_library(self.path)
        self.family = fam = family(info.ref)
        self.settings = BuildSettings(**info.settings)
        self.names = list(fam.parameters)
        self.rows = [r for r in info.rows if r["status"] == "converged"]
        if not self.rows:
            raise LibraryError(f"{self.path} holds no converged gait to start from")
        self.values = {k: np.array(info.grid_values(k)) for k in self.names}
        self.scale = np.array(
            [float(np.diff(v).min()) if v.size > 1 else 1.0 for v in self.values.values()]
        )
        self._points = np.array([[float(r[k]) for k in self.names] for r in self.rows])
        self._by_point = {
            tuple(p): r for p, r in zip(self._points.tolist(), self.rows, strict=True)
        }

    def full_point(self, point: Mapping[str, float]) -> dict[str, float]:
        """``point`` with every parameter (a fixed axis fills in its value).

        Raises:
            LibraryError: a parameter the family lacks, a value outside the grid, or a
                varying axis left out.
        """
        unknown = set(point) - set(self.names)
        if unknown:
            raise LibraryError(
                f"{self.info.family} libraries take {sorted(self.names)}, not {sorted(unknown)}"
            )
        full: dict[str, float] = {}
        for name, values in self.values.items():
            lo, hi = float(values[0]), float(values[-1])
            if name in point:
                v = float(point[name])
                if not lo - 1e-12 <= v <= hi + 1e-12:
                    raise LibraryError(
                        f"{name} = {v:g} is outside the library's grid: it spans "
                        + (f"[{lo:g}, {hi:g}]" if hi > lo else f"only {lo:g}")
                    )
                full[name] = min(max(v, lo), hi)
            elif values.size == 1:
                full[name] = lo
            else:
                raise LibraryError(f"give {name}: the library's grid spans [{lo:g}, {hi:g}]")
        return full

    def distance(self, row: Mapping[str, Any], full: Mapping[str, float]) -> float:
        """From ``full`` to a row's point, in grid spacings."""
        d = [(float(row[k]) - full[k]) / s for k, s in zip(self.names, self.scale, strict=True)]
        return float(np.hypot.reduce(d)) if d else 0.0

    def lookup(self, full: Mapping[str, float]) -> dict[str, Any]:
        """The index row of the converged gait nearest to a full point (in grid spacings)."""
        x = np.array([full[k] for k in self.names])
        d2 = np.sum(((self._points - x) / self.scale) ** 2, axis=1)
        return self.rows[int(np.argmin(d2))]

    def cell(self, full: Mapping[str, float]) -> list[tuple[dict[str, Any], float]]:
        """The converged gaits at the corners of the grid cell around ``full`` and their
        multilinear weights (corners of zero weight left out); empty when a corner of
        nonzero weight has no converged gait."""
        axes: list[list[tuple[float, float]]] = []
        for name, values in self.values.items():
            x = full[name]
            i = int(np.clip(np.searchsorted(values, x) - 1, 0, max(values.size - 2, 0)))
            if values.size == 1:
                axes.append([(float(values[0]), 1.0)])
                continue
            lo, hi = float(values[i]), float(values[i + 1])
            w = (x - lo) / (hi - lo)
            axes.append([(c, wc) for c, wc in ((lo, 1.0 - w), (hi, w)) if wc > 1e-12])
        out = []
        for combo in itertools.product(*axes):
            row = self._by_point.get(tuple(c for c, _ in combo))
            if row is None:
                return []
            out.append((row, float(np.prod([w for _, w in combo]))))
        return out

    def gait(self, key: str) -> Gait:
        """The stored gait under ``key``."""
        return _stored_gait(self.path, key)

    def blend(
        self,
        full: Mapping[str, float],
        corners: Sequence[tuple[dict[str, Any], float]],
        s: Array | None = None,
    ) -> Array:
        """States at ``full`` and the normalised times ``s`` (default: the shooting nodes):
        those of each corner's gait (:func:`states_at`) moved to the point
        (:func:`move_states`), blended by the weights."""
        fam = self.family
        if s is None:
            s = np.linspace(0.0, 1.0, self.settings.segments + 1)
        problem = fam.problem(full)
        states = np.zeros((len(s), 2 * problem.n))
        for row, w in corners:
            old = fam.problem({k: float(row[k]) for k in self.names})
            states += w * move_states(old, problem, states_at(self.gait(row["key"]), s))
        return states

    def query(self, point: Mapping[str, float], interpolate: bool = False) -> Query:
        """The gait at ``point``. Polished (default): LM at the exact point from the
        gaits of the grid cell around it, blended (:meth:`blend`), or from the nearest
        gait when the cell has a gap; then continuation from the nearest, as a build's
        warm start. ``interpolate``: no solve; the zero-torque motion from the blended
        ``v(0)`` of the cell's gaits, which misses the exact step's end by its replay
        residual.

        Raises:
            LibraryError: as :meth:`full_point`; ``interpolate`` at a point whose cell has a
                corner without a converged gait.
        """
        full = self.full_point(point)
        nearest = self.lookup(full)
        corners = self.cell(full)
        near = {k: float(nearest[k]) for k in self.names}
        if interpolate:
            if not corners:
                raise LibraryError(
                    f"cannot interpolate at {full}: a corner of its grid cell has no converged "
                    "gait; fetch the polished gait instead (without --interpolate)"
                )
            return Query(
                full,
                nearest,
                self.distance(nearest, full),
                self._interpolated(full, corners),
                corners,
            )
        if corners:
            seed = self.blend(full, corners)
            entry = solve_point(self.family.ref, full, self.settings, seed, full, fallback=False)
            if entry.status != "converged":
                entry = self._polish_from(full, nearest, near)
        else:
            entry = self._polish_from(full, nearest, near)
        return Query(full, nearest, self.distance(nearest, full), entry, corners)

    def _polish_from(
        self, full: dict[str, float], row: dict[str, Any], at: dict[str, float]
    ) -> Entry:
        seed = node_states(self.gait(row["key"]), self.settings.segments)
        return solve_point(self.family.ref, full, self.settings, seed, at)

    def _interpolated(
        self, full: dict[str, float], corners: Sequence[tuple[dict[str, Any], float]]
    ) -> Entry:
        from ballistic.feasibility import feasibility

        t0 = time.perf_counter()
        fam, N = self.family, self.settings.segments
        problem = fam.problem(full)
        samples = N * -(-(self.settings.samples - 1) // N) + 1
        s = np.linspace(0.0, 1.0, samples)
        x = self.blend(full, corners, s)
        key = gait_key(fam, full, self.settings)
        per = (samples - 1) // N
        gait = Gait.from_samples(
            problem, s * problem.T, x[:, : problem.n], x[:, problem.n :], name=key,
            solver="multilinear interpolation", restarts=[i * per for i in range(N)],
            extras={
                "point": full,
                "family": fam.name,
                "interpolated_from": [{"key": c["key"], "weight": w} for c, w in corners],
            },
        )  # fmt: skip
        report = feasibility(gait)
        gait.extras["feasibility"] = report.as_dict()
        gait.extras["virtual_constraints"] = fit_virtual(gait).as_dict()
        entry = Entry(
            key, full, "interpolated", f"multilinear blend of {len(corners)} stored gaits",
            True, 0, time.perf_counter() - t0, gait.replay_residual, gait,
        )  # fmt: skip
        entry.row = _row(entry, report)
        return entry


def query(path: str | Path, point: Mapping[str, float], interpolate: bool = False) -> Query:
    """:meth:`Library.query` on a library file opened for this one query."""
    return Library(path).query(point, interpolate)
