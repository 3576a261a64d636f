"""Building a library (:func:`build`): the grid's chains solved on a Dask cluster, each
point committed to the journal as it comes back, the journal merged into the library."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ballistic.errors import LibraryError
from ballistic.gait import Gait
from ballistic.library.cluster import _start_client, check_scheduler
from ballistic.library.entry import Entry
from ballistic.library.families import Family, FamilyRef, family, gait_key
from ballistic.library.grid import Axis, chains
from ballistic.library.journal import (
    _check_compatible,
    _journal,
    build_lock,
    commit,
    journal_dir,
    merge,
    stored_rows,
)
from ballistic.library.point import solve_point
from ballistic.library.settings import BuildSettings, RunSettings
from ballistic.library.states import node_states
from ballistic.library.store import _stored_gait, read_library
from rotto_dyn.errors import RottoError
from rotto_dyn.multibody import Array


@dataclass
class BuildReport:
    """What a build did."""

    path: Path
    total: int
    """grid points"""
    already: int
    """found stored (library or journal) and not recomputed"""
    computed: int
    converged: int
    failed: int
    wall_s: float
    statuses: dict[str, int] = field(default_factory=dict)
    """status -> points, over the whole grid"""

    @property
    def stored(self) -> int:
        """grid points with a record in the library (converged or failed)"""
        return self.total - self.statuses.get("missing", 0)


class BuildInterrupted(KeyboardInterrupt):
    """A build stopped by an interrupt (Ctrl-C, or a signal its caller turns into one) once
    the points it had committed were merged into the library, which is complete and valid:
    :attr:`report` says what it holds, and the same build again computes only the rest;
    :attr:`interrupt` is the KeyboardInterrupt (or subclass) that stopped it."""

    def __init__(self, report: BuildReport, interrupt: KeyboardInterrupt) -> None:
        super().__init__(f"{report.stored} of {report.total} grid points stored")
        self.report = report
        self.interrupt = interrupt


def build(
    family_name: str | FamilyRef,
    axes: Sequence[Axis],
    path: str | Path,
    settings: BuildSettings | None = None,
    run: RunSettings | None = None,
    on_entry: Callable[[Entry], None] | None = None,
) -> BuildReport:
    """Build (or complete) the library ``path`` of ``family_name`` over ``axes`` (module
    docstring). ``on_entry`` is called with each point as it is committed.

    Raises:
        LibraryError: a grid point without a problem, a library of another family or other
            settings at ``path``, another build holding its lock, a scheduler address that
            is malformed or does not answer (:func:`check_scheduler`).
        BuildInterrupted: a KeyboardInterrupt during the build, once what was committed is
            in the library (nothing is written when nothing was).
    """
    from rotto_dyn.files import check_output

    settings = settings or BuildSettings()
    run = run or RunSettings()
    fam = family(family_name)
    path = check_output(path)  # an existing file must be a library: _check_compatible
    if run.scheduler:
        check_scheduler(run.scheduler)
    t0 = time.perf_counter()
    grid = chains(axes)[1]
    keyed = [[(gait_key(fam, p, settings), p) for p in c] for c in grid]
    report = BuildReport(path, sum(len(c) for c in grid), 0, 0, 0, 0, 0.0)
    try:
        with build_lock(path):
            _check_compatible(path, fam, settings)
            for chain in grid:  # every point must make a problem before any work
                for point in chain:
                    fam.problem(point)
            done = stored_rows(path, clean=True)
            report.already = sum(1 for c in keyed for k, _ in c if k in done)
            try:
                if report.already < report.total:
                    _run(fam, keyed, done, path, settings, run, report, on_entry)
            except KeyboardInterrupt:  # what was committed goes into the library
                if _journal(path)[1]:
                    merge(path, fam, settings)
                raise
            merge(path, fam, settings)
    except KeyboardInterrupt as exc:
        _tally(report, keyed, t0)
        raise BuildInterrupted(report, exc) from None
    _tally(report, keyed, t0)
    return report


def _tally(report: BuildReport, keyed: list[list[tuple[str, dict[str, float]]]], t0: float) -> None:
    """The statuses of the grid's points as the library holds them, and the wall time."""
    path = report.path
    try:
        final = {r["key"]: r for r in read_library(path).rows} if path.exists() else {}
    except LibraryError:  # not a library (an interrupt before that was checked): none stored
        final = {}
    for c in keyed:
        for k, _ in c:
            st = final.get(k, {}).get("status", "missing")
            report.statuses[st] = report.statuses.get(st, 0) + 1
    report.wall_s = time.perf_counter() - t0


def _seed_from(path: Path, key: str, segments: int) -> Array | None:
    """The node states of a stored converged point (journal first, then the library)."""
    j = journal_dir(path) / f"{key}.h5"
    try:
        gait = Gait.load(j) if j.exists() else _stored_gait(path, key)
    except RottoError:
        return None
    return node_states(gait, segments)


class _Chains:
    """The chains of a build on a Dask client: a chain's next point is submitted only when
    the one before it has come back, seeded by its node states (or by a stored point's)."""

    def __init__(
        self,
        client: Any,
        fam: Family,
        keyed: list[list[tuple[str, dict[str, float]]]],
        done: dict[str, dict[str, Any]],
        path: Path,
        settings: BuildSettings,
    ) -> None:
        self.client, self.fam, self.keyed, self.done = client, fam, keyed, done
        self.path, self.settings = path, settings
        self.cursor = [0] * len(keyed)
        """next point of each chain"""
        self.chain_of: dict[Any, int] = {}
        """the chain of each submitted task, by its key"""
        self.seeds: list[tuple[Array | None, dict[str, float] | None]] = [(None, None)] * len(keyed)
        """each chain's seed: its last point's node states and that point (None, None after
        a failure: the next point starts cold)"""

    def solved(self, c: int, seed: Array | None, p: dict[str, float] | None) -> None:
        """Chain ``c``'s point ``p`` is done (``seed``: its node states, None if it failed)."""
        self.seeds[c] = (seed, p if seed is not None else None)
        self.cursor[c] += 1

    def advance(self, c: int) -> Any:
        """Skip the stored points of chain ``c`` (their node states seed the next) and submit
        its next point, or return None when the chain is done."""
        chain, cursor, done = self.keyed[c], self.cursor, self.done
        while cursor[c] < len(chain) and chain[cursor[c]][0] in done:
            k, p = chain[cursor[c]]
            ok = done[k].get("status") == "converged"
            self.solved(c, _seed_from(self.path, k, self.settings.segments) if ok else None, p)
        if cursor[c] >= len(chain):
            return None
        _, p = chain[cursor[c]]
        seed, seed_point = self.seeds[c]
        fut = self.client.submit(
            solve_point, self.fam.ref, p, self.settings, seed, seed_point, pure=False, retries=2
        )
        self.chain_of[fut.key] = c
        return fut


def _run(
    fam: Family,
    keyed: list[list[tuple[str, dict[str, float]]]],
    done: dict[str, dict[str, Any]],
    path: Path,
    settings: BuildSettings,
    run: RunSettings,
    report: BuildReport,
    on_entry: Callable[[Entry], None] | None,
) -> None:
    from distributed import as_completed
    from tqdm import tqdm

    with ExitStack() as closing:  # on the way out: the bar, the client, the cluster
        client = _start_client(closing, run.scheduler, run.workers)
        todo = sum(1 for c in keyed for k, _ in c if k not in done)
        bar = closing.enter_context(
            tqdm(total=todo, unit="gait", disable=not run.progress, dynamic_ncols=True)
        )
        last_merge = time.perf_counter()
        chains = _Chains(client, fam, keyed, done, path, settings)
        pending = as_completed(
            [f for f in (chains.advance(c) for c in range(len(keyed))) if f is not None]
        )
        for fut in pending:
            c = chains.chain_of.pop(fut.key)
            entry: Entry = fut.result()
            commit(path, entry)
            done[entry.key] = {"status": entry.status}
            report.computed += 1
            if entry.status == "converged":
                report.converged += 1
            else:
                report.failed += 1
            chains.solved(c, entry.seed(settings.segments), entry.point)
            bar.update(1)
            bar.set_postfix(converged=report.converged, failed=report.failed)
            if on_entry is not None:
                on_entry(entry)
            nxt = chains.advance(c)
            if nxt is not None:
                pending.add(nxt)
            if time.perf_counter() - last_merge > run.checkpoint_s:
                merge(path, fam, settings)
                last_merge = time.perf_counter()
