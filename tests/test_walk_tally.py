"""A five-mass walk measured as it goes (issue 26, "Long runs"): a walk of hours must run at
the memory of its last seconds, and say the same as the walk kept whole.

Expected values come from the whole walk's log computed the plain way, here in the tests:
each step's mean energy is the trapezoid of the energy over the samples from one touchdown
to the next, divided by the step's time; the work is the trapezoid of the joints' absolute
power; the log written piece by piece is the one the pieces joined in memory give
(:func:`walking.walkers.sagittal.walk.run_pieces`), sample for sample; a log read back in parts is
the log read whole.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest

from rotto_dyn.hybrid import SimulationSettings
from rotto_dyn.logfile import LogWriter, load_log, log_pieces, save_log
from walking.walkers.engines import CHUNK, RottoEngine
from walking.walkers.sagittal import measures as tally_module
from walking.walkers.sagittal.measures import STEADY_STEPS, TAIL_S
from walking.walkers.sagittal.walk import WALK_METHOD, WALK_TOL, Walker, parse_schedule
from walking.walkers.walker import Push

#: the walk: a set-point step at 6 s and a push between two piece ends (a piece ends there)
DURATION = 14.0
SCHEDULE = "0:1.0,6:1.3"
PUSHES = (Push(2.5, 1.0),)
#: measures that differ only in the order their sums are taken [relative]
SUM_RTOL = 1e-12
#: what the measures do not share: the wall time
UNSHARED = {"wall_s"}


def _walker() -> Walker:
    return Walker(parse_schedule(SCHEDULE))


@pytest.fixture(scope="module")
def walks():  # type: ignore[no-untyped-def]
    """The walk kept whole, and measured as it went with only its end kept."""
    whole = _walker().run(DURATION, pushes=PUSHES)
    end = _walker().run(DURATION, pushes=PUSHES, tail=True)
    assert whole.status == end.status == "walking", whole.message
    return whole, end


def _close(a, b, path: str = "") -> None:  # type: ignore[no-untyped-def]
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            if k not in UNSHARED:
                _close(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, list) and a and isinstance(a[0], dict):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, (list, float)) and not isinstance(a, bool):
        np.testing.assert_allclose(a, b, rtol=SUM_RTOL, atol=0, err_msg=path)
    else:
        assert a == b, path


def test_the_walk_measured_as_it_goes_says_what_the_whole_walk_says(walks) -> None:  # type: ignore[no-untyped-def]
    whole, end = walks
    _close(whole.metrics, end.metrics)
    assert end.metrics["steady"]["steps"] == STEADY_STEPS
    # its end is the whole walk's end, sample for sample
    n = end.log.t.size
    assert n < whole.log.t.size / 2
    for key in ("t", "q", "v", "tau", "z"):
        np.testing.assert_array_equal(getattr(end.log, key), getattr(whole.log, key)[-n:])
    for key in ("H", "Hs", "phi1", "omega1", "foot_x"):
        np.testing.assert_array_equal(getattr(end, key), getattr(whole, key)[-n:])
    np.testing.assert_array_equal(end.step_times, whole.step_times)


def test_the_end_kept_is_the_steady_window_and_the_last_seconds(walks) -> None:  # type: ignore[no-untyped-def]
    whole, end = walks
    kept_from = float(end.log.t[0])
    assert kept_from <= whole.metrics["steady"]["from_s"]
    assert kept_from <= float(whole.log.t[-1]) - TAIL_S
    # no more than a piece beyond what those need
    need = min(float(whole.log.t[-1]) - TAIL_S, float(whole.step_times[-STEADY_STEPS - 2]))
    assert kept_from >= need - CHUNK


def test_each_steps_mean_energy_and_the_work_from_the_whole_log(walks) -> None:  # type: ignore[no-untyped-def]
    whole, end = walks
    t, H = whole.log.t, whole.H
    means = []
    for a, b in zip(whole.step_times[:-1], whole.step_times[1:], strict=True):
        k = (t >= a) & (t <= b)
        means.append(np.trapezoid(H[k], t[k]) / (b - a))
    for m in (whole.metrics, end.metrics):
        np.testing.assert_allclose(m["step_mean_energy_J"], means, rtol=SUM_RTOL)
    power = np.abs(np.sum(whole.log.tau * whole.log.v, axis=1))
    work = np.trapezoid(power, t)
    assert end.metrics["work_J"] == pytest.approx(work, rel=SUM_RTOL)
    largest = np.max(np.abs(whole.log.tau), axis=0)
    assert list(end.metrics["max_torque_N_m"].values()) == pytest.approx(largest[1:], abs=0)


def test_the_overview_is_the_envelope_of_the_whole_walk_in_bounded_bins(
    walks,  # type: ignore[no-untyped-def]
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    whole, _ = walks
    bound = 400
    monkeypatch.setattr(tally_module, "OVERVIEW_BINS", bound)
    end = _walker().run(DURATION, pushes=PUSHES, tail=True)
    view = end.overview
    assert view is not None
    stride = view.stride
    assert stride > 1 and stride & (stride - 1) == 0  # doubled as it went: a power of two
    assert bound / 2 < view.t.size <= bound
    # bin k: the whole walk's samples k * stride to (k + 1) * stride
    starts = np.arange(0, whole.log.t.size, stride)
    assert view.t.size == starts.size
    np.testing.assert_array_equal(view.t, whole.log.t[starts])
    np.testing.assert_array_equal(view.Hs, whole.Hs[starts])
    np.testing.assert_array_equal(view.H_min, np.minimum.reduceat(whole.H, starts))
    np.testing.assert_array_equal(view.H_max, np.maximum.reduceat(whole.H, starts))
    tau = whole.log.tau
    np.testing.assert_array_equal(view.tau_min, np.minimum.reduceat(tau, starts, axis=0))
    np.testing.assert_array_equal(view.tau_max, np.maximum.reduceat(tau, starts, axis=0))


def test_the_log_written_as_it_goes_is_the_joined_log(tmp_path: Path) -> None:
    walker = _walker()
    # the pieces joined in memory, as a walk kept whole was written before
    s = SimulationSettings(
        dt_log=2e-3, rtol=WALK_TOL, atol=WALK_TOL, max_events=100_000, method=WALK_METHOD
    )
    duration = 4.0
    joined = RottoEngine(s).run(walker, duration, PUSHES)
    reference = save_log(tmp_path / "joined.h5", joined)
    streamed = tmp_path / "streamed.h5"
    with LogWriter(streamed, name="five-mass walk") as writer:
        res = _walker().run(duration, pushes=PUSHES, tail=True, sink=writer.append)
        writer.close(res.log.status, res.log.message, metrics=res.metrics)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    with h5py.File(reference, "r") as a, h5py.File(streamed, "r") as b:
        for key in ("t", "q", "v", "tau", "z", "energy", "mode"):
            np.testing.assert_array_equal(a[key][()], b[key][()], err_msg=key)
        assert a.attrs["events"] == b.attrs["events"]
    # at the push the log holds the instant twice: before and after it
    t = load_log(streamed).log.t
    assert np.count_nonzero(t == PUSHES[0].t) == 2


def test_a_log_read_in_parts_is_the_log_read_whole(tmp_path: Path) -> None:
    res = _walker().run(3.0, pushes=PUSHES)
    path = save_log(tmp_path / "walk.h5", res.log)
    whole = load_log(path).log
    parts = [p.log for p in log_pieces(path, samples=97)]
    assert len(parts) > 10
    for key in ("t", "q", "v", "tau", "z", "energy"):
        np.testing.assert_array_equal(
            np.concatenate([getattr(p, key) for p in parts]), getattr(whole, key), err_msg=key
        )
    assert [m for p in parts for m in p.mode] == whole.mode
    assert [e for p in parts for e in p.events] == whole.events
    # never split between the two samples of one instant (an impact's two sides)
    for a, b in zip(parts[:-1], parts[1:], strict=True):
        assert a.t[-1] < b.t[0]
    assert parts[-1].status == whole.status and parts[-1].message == whole.message


def test_a_walk_resumed_from_its_stored_parts_is_the_uninterrupted_walk(tmp_path: Path) -> None:
    whole = _walker().run(6.0, pushes=PUSHES)
    stop = int(np.flatnonzero(whole.log.t == 3.0)[-1]) + 1  # the end of the third piece
    head = whole.log
    first = replace(
        head.samples(slice(0, stop)),
        events=[e for e in head.events if e.t <= 3.0],
        status="completed",
    )
    stored = save_log(tmp_path / "first.h5", first)
    again = tmp_path / "again.h5"
    with LogWriter(again) as writer:
        res = _walker().run(
            6.0,
            pushes=PUSHES,
            resume=(p.log for p in log_pieces(stored, samples=200)),
            tail=True,
            sink=writer.append,
        )
        writer.close(res.log.status, res.log.message)
    _close(whole.metrics, res.metrics)
    back = load_log(again).log
    for key in ("t", "q", "v", "tau", "z"):
        np.testing.assert_array_equal(getattr(back, key), getattr(whole.log, key), err_msg=key)
    assert back.events == whole.log.events
