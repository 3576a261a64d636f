"""Batches of walks on worker processes (:mod:`walking.walkers.batch`): the same rows as the
walks run one after another, in the jobs' order; the throughput is what the rows say; a
failing job stops the batch with its own error; bad batches are refused."""

from __future__ import annotations

import time

import numpy as np
import pytest
from test_extending import RimlessWheel

from walking.walkers import WalkError
from walking.walkers.batch import run_batch
from walking.walkers.engines import RottoEngine

#: the wheel's start rates [rad/s]: four different walks
RATES = (1.2, 1.4, 1.6, 1.8)


def _wheel(job: dict) -> dict:  # type: ignore[type-arg]
    """A job: the rimless wheel rolling ``seconds`` from ``rate``."""
    if job.get("fail"):
        raise RuntimeError(f"job {job['rate']} failed on purpose")
    t0 = time.perf_counter()
    log = RottoEngine().run(RimlessWheel(job["rate"]), job["seconds"])
    steps = sum(1 for e in log.events if e.guard == "touchdown")
    row = {"simulated_s": job["seconds"], "wall_s": time.perf_counter() - t0}
    return row | {"rate": job["rate"], "q_end": log.q[-1].tolist(), "steps": steps}


def test_a_batch_on_processes_is_the_walks_one_after_another() -> None:
    jobs = [{"rate": r, "seconds": 3.0} for r in RATES]
    parallel = run_batch(_wheel, jobs, workers=2)
    serial = run_batch(_wheel, jobs, workers=1)
    assert [r["rate"] for r in parallel.rows] == list(RATES)  # the jobs' order
    for a, b in zip(parallel.rows, serial.rows, strict=True):
        assert a["q_end"] == b["q_end"] and a["steps"] == b["steps"]  # to the bit
    assert len({tuple(r["q_end"]) for r in parallel.rows}) == len(RATES)  # four walks
    assert parallel.simulated_s == pytest.approx(3.0 * len(RATES))
    assert parallel.throughput == pytest.approx(parallel.simulated_s / parallel.wall_s)
    total = sum(r["wall_s"] for r in parallel.rows)
    assert parallel.speedup == pytest.approx(total / parallel.wall_s)
    assert "simulated s per wall s" in parallel.describe()
    seen: list[tuple[int, int]] = []
    run_batch(_wheel, jobs[:2], workers=1, progress=lambda k, n: seen.append((k, n)))
    assert seen == [(1, 2), (2, 2)]


def test_a_failing_job_stops_the_batch_with_its_error() -> None:
    jobs = [{"rate": 1.4, "seconds": 1.0}, {"rate": 0.0, "seconds": 1.0, "fail": True}]
    with pytest.raises(RuntimeError, match="failed on purpose"):
        run_batch(_wheel, jobs, workers=2)


def test_bad_batches_are_refused() -> None:
    with pytest.raises(WalkError, match="at least one job"):
        run_batch(_wheel, [])
    with pytest.raises(WalkError, match="worker"):
        run_batch(_wheel, [{"rate": 1.4, "seconds": 1.0}], workers=0)
    with pytest.raises(WalkError, match="lacks simulated_s"):
        run_batch(lambda job: {"x": np.nan}, [{}], workers=1)
