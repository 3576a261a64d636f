"""Solving one grid point, as a build's task and a query's polish: warm from a neighbour's
gait (LM, through midpoints, then continuation), cold when that fails."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ballistic.continuation import Homotopy, continue_branch
from ballistic.errors import IntegrationError, LibraryError
from ballistic.gait import Gait
from ballistic.library.entry import Entry, _row
from ballistic.library.families import Family, FamilyRef, family, gait_key
from ballistic.library.settings import BuildSettings
from ballistic.library.states import _solution_states, move_states, warm_start
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from ballistic.virtual import fit as fit_virtual
from rotto_dyn.errors import RottoError
from rotto_dyn.multibody import Array

#: times a warm step that LM cannot take at once is halved (natural-parameter
#: continuation; each half again): measured on the five-link grid, the chain at 0.38 m
#: failed from T = 0.55 to 0.575 s and a cold start then found another branch
WARM_HALVINGS = 2
#: evaluation budget of each warm LM solve: a warm solve that converges takes under 10
#: Jacobians; one that fails would spend the whole ``max_nfev`` before the halving
WARM_MAX_NFEV = 40


def _warm_lm(
    fam: Family,
    old_point: dict[str, float],
    seed: Array,
    point: dict[str, float],
    s: ShootingSettings,
    depth: int = 0,
) -> tuple[BVPResult, int]:
    """LM at ``point`` from the node states ``seed`` of the solution at ``old_point``
    (:func:`warm_start`); if it fails, through the midpoint of the two, up to
    :data:`WARM_HALVINGS` times. Returns the result at ``point`` and the Jacobians spent."""
    old, new = fam.problem(old_point), fam.problem(point)
    z0, nodes = warm_start(old, new, seed)
    budget = replace(s, max_nfev=min(s.max_nfev, WARM_MAX_NFEV))
    res = solve_lm(new, z0, budget, nodes if s.segments > 1 else None)
    its = res.njev
    if res.converged or depth >= WARM_HALVINGS or old_point == point:
        return res, its
    mid = {k: 0.5 * (old_point[k] + point[k]) for k in point}
    at_mid, i_mid = _warm_lm(fam, old_point, seed, mid, s, depth + 1)
    its += i_mid
    if not at_mid.converged:
        return res, its
    states = _solution_states(fam.problem(mid), at_mid, s.segments)
    at_point, i_point = _warm_lm(fam, mid, states, point, s, depth + 1)
    return (at_point if at_point.converged else res), its + i_point


def solve_point(
    family_name: str | FamilyRef,
    point: dict[str, float],
    settings: BuildSettings,
    seed: Array | None = None,
    seed_point: dict[str, float] | None = None,
    fallback: bool = True,
) -> Entry:
    """Solve one grid point (a Dask task): warm by LM from ``seed`` (the node states of the
    neighbour ``seed_point``'s gait, :func:`node_states`, moved to this point by
    :func:`warm_start`; through midpoints if LM fails, :data:`WARM_HALVINGS`), then by
    continuation from the neighbour; cold (``solve_step(..., "auto")``) without a seed or
    when both fail. ``fallback=False``: LM from the seed only. Never raises for a point
    that cannot be solved: its entry says why (``status``, ``message``).

    (A secant predictor through the chain's last two solutions was tried and measured
    worse: on the five-link chain at 0.3 m, T = 0.38-0.5 s, LM from it took 196 Jacobians
    and 13.6 s against 86 and 5.8 s from the neighbour's own ``v(0)``.)"""
    t0 = time.perf_counter()
    try:
        return _solve_point(family_name, point, settings, seed, seed_point, fallback)
    except (RottoError, ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        fam = family(family_name)
        full = dict(fam.full_point(point))
        status = "unstable" if "replay" in str(exc) else "error"
        return Entry(
            gait_key(fam, point, settings), full, status, f"{type(exc).__name__}: {exc}",
            seed is not None, 0, time.perf_counter() - t0, math.inf,
        )  # fmt: skip


@dataclass
class _Outcome:
    """What the solves of one grid point have come to so far."""

    status: str = "not converged"
    message: str = ""
    iterations: int = 0
    warm: bool = False
    res: BVPResult | None = None

    def note(self, text: str) -> None:
        """Add ``text`` to the message."""
        self.message = (self.message + "; " if self.message else "") + text


def _solve_point(
    family_name: str | FamilyRef,
    point: dict[str, float],
    settings: BuildSettings,
    seed: Array | None,
    seed_point: dict[str, float] | None,
    fallback: bool,
) -> Entry:
    """:func:`solve_point`'s work: warm (:func:`_warm`), else cold (:func:`_cold`), then the
    entry of what came of it (the errors it raises :func:`solve_point` turns into entries)."""
    t0 = time.perf_counter()
    fam = family(family_name)
    key = gait_key(fam, point, settings)
    s = ShootingSettings(
        segments=settings.segments,
        max_nfev=settings.max_nfev,
        timeout_s=settings.timeout_s,
        stop_at=settings.stop_at,
    )
    out = _Outcome()
    try:
        problem = fam.problem(point)
        if seed is not None and seed_point is not None:
            seed = _warm(out, fam, problem, point, seed, seed_point, s, fallback)
        if (out.res is None or not out.res.converged) and (fallback or seed is None):
            _cold(out, fam, problem, point, settings, seed, seed_point)
    except IntegrationError as exc:
        out.status, out.message, out.res = "blow-up", str(exc), None
    wall = time.perf_counter() - t0
    res = out.res
    if res is None or not res.converged:
        return Entry(
            key, dict(fam.full_point(point)), out.status, out.message, out.warm,
            out.iterations, wall, math.inf,
        )  # fmt: skip
    return _converged(fam, problem, point, settings, key, res, out, wall)


def _warm(
    out: _Outcome,
    fam: Family,
    problem: StepProblem,
    point: dict[str, float],
    seed: Array,
    seed_point: dict[str, float],
    s: ShootingSettings,
    fallback: bool,
) -> Array:
    """LM from the neighbour's node states (:func:`_warm_lm`), then (``fallback``)
    continuation from the neighbour; returns the seed as an array.

    Raises:
        LibraryError: a seed of the wrong number of node states.
    """
    out.warm = True
    old = fam.problem(seed_point)
    seed = np.asarray(seed, float)
    if len(seed) != s.segments + 1:
        raise LibraryError(f"a seed of {len(seed)} node states for {s.segments} segments")
    res, its = _warm_lm(fam, fam.full_point(seed_point), seed, fam.full_point(point), s)
    out.iterations += its
    out.res = res
    if not res.converged and not fallback:
        out.message = f"warm start failed: {res.message}"
        out.res = None
    elif not res.converged:
        cont = continue_branch(Homotopy(old, problem), seed[0, problem.n :], s)
        out.iterations += cont.steps
        if cont.final is not None and cont.final.converged:
            out.res = cont.final
        else:
            out.status = "fold" if cont.turning_points else "not converged"
            out.message = f"warm start failed: {cont.message}"
            out.res = None
    return seed


def _cold(
    out: _Outcome,
    fam: Family,
    problem: StepProblem,
    point: dict[str, float],
    settings: BuildSettings,
    seed: Array | None,
    seed_point: dict[str, float] | None,
) -> None:
    """The point solved cold (:meth:`Family.cold`); with a seed, the message says how far
    the cold solution lies from the neighbour's."""
    cold = fam.cold(point, settings)
    # IPOPT's iterations and the Jacobians of its LM polish (or of the fallbacks)
    out.iterations += cold.njev + int(cold.extras.get("ipopt", {}).get("iterations", 0))
    if cold.converged:
        note = "solved cold"
        if seed is not None and seed_point is not None:
            # how far the cold solution is from the neighbour's, moved here: large
            # when it lies on another branch of the family
            moved = move_states(fam.problem(seed_point), problem, seed)
            got = _solution_states(problem, cold, settings.segments)
            gap = float(np.max(np.abs(got[:-1] - moved[:-1])))
            note += f", {gap:.2g} (rad, rad/s) from its neighbour's gait moved here"
        out.res, out.warm = cold, False
        out.note(note)
    elif out.res is None:
        out.note(f"cold start: {cold.message}")


def _converged(
    fam: Family,
    problem: StepProblem,
    point: dict[str, float],
    settings: BuildSettings,
    key: str,
    res: BVPResult,
    out: _Outcome,
    wall: float,
) -> Entry:
    """The entry of a solved point: its gait sampled, checked for feasibility and fitted
    with virtual constraints, and its index row."""
    from ballistic.feasibility import feasibility

    extras = {"point": fam.full_point(point), "family": fam.name}
    # sampled segment by segment from the multiple-shooting nodes (Gait.restarts): one shot
    # from v(0) amplifies its rounding over the whole step (measured on the 16 x 15
    # five-link grid: 69 steps missed their end by > 1e-9 rad, and 24 more that met it left
    # the independent replay up to 3.5e-6 rad off)
    gait = Gait.from_solution(
        problem, res, name=key, samples=settings.samples, extras=extras, replay="segments"
    )
    report = feasibility(gait)
    gait.extras["feasibility"] = report.as_dict()
    gait.extras["virtual_constraints"] = fit_virtual(gait).as_dict()
    entry = Entry(
        key,
        dict(fam.full_point(point)),
        "converged",
        out.message or res.message,
        out.warm,
        out.iterations,
        wall,
        res.residual_norm,
        gait,
    )
    entry.row = _row(entry, report)
    return entry
