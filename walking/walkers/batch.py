"""Many walks at once: a batch of jobs over worker processes, and what it delivered.

A push table, a basin slice, an armature sweep or a library's walks is a list of independent
simulations; :func:`run_batch` runs them on ``workers`` processes (both cores of a laptop by
default) and returns their rows in the jobs' order with the batch's throughput, simulated
seconds per wall second, against the sum of the walks' own wall times (the speed-up the
processes gave). A job is a plain dict handed to ``fn``, a module-level function (the
processes import it), whose row (a dict) says how long it simulated (``simulated_s``) and
how long it took (``wall_s``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_EXCEPTION, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

from walking.walkers.walker import WalkError

Job = Mapping[str, Any]
Row = dict[str, Any]


@dataclass(frozen=True)
class Batch:
    """The rows of a batch, in the jobs' order, and its throughput."""

    rows: list[Row]
    workers: int
    wall_s: float
    """the batch's wall time [s]"""

    @property
    def simulated_s(self) -> float:
        """Simulated time over all walks [s]."""
        return float(sum(r["simulated_s"] for r in self.rows))

    @property
    def throughput(self) -> float:
        """Simulated seconds per wall second of the whole batch."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("inf")

    @property
    def speedup(self) -> float:
        """The walks' own wall times over the batch's: what the processes gave (at most
        ``workers``)."""
        return float(sum(r["wall_s"] for r in self.rows)) / self.wall_s

    def describe(self) -> str:
        return (
            f"{len(self.rows)} walks, {self.simulated_s:g} s simulated in {self.wall_s:.1f} s of "
            f"wall time on {self.workers} processes: {self.throughput:.3f} simulated s per "
            f"wall s, {self.speedup:.2f}x the walks one after another"
        )


def default_workers() -> int:
    """The processes a batch uses by default: the machine's cores (at least 1)."""
    return max(1, os.cpu_count() or 1)


def run_batch(
    fn: Callable[[Job], Row],
    jobs: Sequence[Job],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Batch:
    """``fn(job)`` for every job on ``workers`` processes (default :func:`default_workers`;
    1 runs them here, one after another); ``progress(done, total)`` after each.

    Raises:
        WalkError: no jobs, a bad worker count, or a row without ``simulated_s`` and
            ``wall_s``; a job's own exception is raised as it was, the batch's other jobs
            cancelled.
    """
    if not jobs:
        raise WalkError("a batch needs at least one job")
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise WalkError(f"a batch needs at least one worker process, not {workers}")
    t0 = time.perf_counter()
    if n == 1:
        rows = []
        for k, job in enumerate(jobs):
            rows.append(fn(job))
            if progress is not None:
                progress(k + 1, len(jobs))
    else:
        rows = _in_processes(fn, jobs, n, progress)
    wall = time.perf_counter() - t0
    for k, r in enumerate(rows):
        if "simulated_s" not in r or "wall_s" not in r:
            raise WalkError(f"job {k}'s row lacks simulated_s or wall_s (it has {sorted(r)})")
    return Batch(rows, n, wall)


def _in_processes(
    fn: Callable[[Job], Row],
    jobs: Sequence[Job],
    workers: int,
    progress: Callable[[int, int], None] | None,
) -> list[Row]:
    with ProcessPoolExecutor(min(workers, len(jobs))) as pool:
        futures: list[Future[Row]] = [pool.submit(fn, job) for job in jobs]
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_EXCEPTION)
                for f in done:
                    if f.exception() is not None:
                        raise f.exception()  # type: ignore[misc]
                if progress is not None:
                    progress(len(futures) - len(pending), len(futures))
        except BaseException:
            for f in pending:
                f.cancel()
            raise
        return [f.result() for f in futures]
