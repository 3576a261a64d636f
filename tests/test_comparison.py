"""The comparison table of ``rotto simulate --compare``: one row per scenario, each verdict
computed from the run, so that a different number gives a different verdict."""

from __future__ import annotations

import dataclasses
import json
from typing import Any

import numpy as np
import pytest

from rotto_dyn.hybrid import Event, SimLog
from walking import all_scenarios, run_scenario
from walking.oscillators.comparison import ROWS, SIM_TIME_RTOL, comparison, markdown
from walking.oscillators.scenarios import ScenarioResult


def _log(t: np.ndarray, energy: np.ndarray, phi: np.ndarray | None = None) -> SimLog:
    """A log with the samples a verdict reads: times, energies, the angle, no events."""
    q = np.zeros((t.size, 2)) if phi is None else np.column_stack([phi, np.zeros_like(phi)])
    zeros = np.zeros_like(q)
    return SimLog(
        t, q, zeros, zeros, np.zeros((t.size, 0)), energy, ["m"] * t.size, [], "completed", "", 0.0
    )


def _result(
    name: str, metrics: dict[str, Any], log: SimLog, setpoint: Any = None
) -> ScenarioResult:
    return ScenarioResult(name, "", log, setpoint, metrics)


def _verdict(res: ScenarioResult) -> str:
    (row,) = comparison({res.name: res})
    return row["verdict"]


def _doctored(res: ScenarioResult, **metrics: Any) -> ScenarioResult:
    return dataclasses.replace(res, metrics={**res.metrics, **metrics})


def _dp_down(transient_s: float | None, swings: int | None, start_J: float = 2.0) -> ScenarioResult:
    """``dp-optimal-down`` as a 12 s run from ``start_J`` to a 1 J set point."""
    t = np.linspace(0.0, 12.0, 1201)
    energy = 1.0 + (start_J - 1.0) * np.exp(-t)
    metrics = {"transient_times_s": [transient_s], "transient_swings": [swings]}
    return _result("dp-optimal-down", metrics, _log(t, energy), np.ones_like(t))


# --------------------------------------------------------------------------- the table
def test_every_scenario_has_a_row_with_a_thesis_number_and_a_convention() -> None:
    names = set(all_scenarios())
    covered = {r.scenario for r in ROWS}
    assert covered == names
    for r in ROWS:
        assert r.thesis and r.convention and r.note, r.scenario


def test_rows_fill_from_a_run_and_render_as_markdown() -> None:
    picked = ("vlp-swing", "dp-optimal-down", "frontal-blocked")  # in ROWS order
    results = {n: run_scenario(n, True) for n in picked}
    rows = comparison(results)
    assert [r["scenario"] for r in rows] == list(picked)
    assert all("not in this run" not in r["ours"] + r["verdict"] for r in rows)
    assert rows[0]["ours"].startswith("1.72799")
    assert rows[0]["verdict"].startswith("agrees: worst of")
    # the welded mechanism: finite time, ever faster, the rigid body's impact loss
    blocked = rows[2]["verdict"]
    assert blocked.startswith("agrees"), blocked
    assert "dies out in finite time: yes" in blocked and "ever faster" in blocked
    text = markdown(rows)
    assert text.count("\n") == len(rows) + 1
    assert "| frontal-blocked |" in text and "zeno" in text and "| verdict |" in text


def test_simulate_compare_prints_the_table_and_puts_it_in_the_json(capsys) -> None:  # type: ignore[no-untyped-def]
    from walking.cli import main

    assert main(["simulate", "vlp-damp", "--short", "--compare"]) == 0
    text = capsys.readouterr().out
    assert "| vlp-damp |" in text and "(l_min/l_max)^3 = 0.5787" in text
    assert "short runs" in text
    assert main(["simulate", "vlp-damp", "--short", "--compare", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    (row,) = doc["comparison"]
    assert doc["scenarios"][0]["scenario"] == "vlp-damp"
    assert row["ours"].startswith("0.5787037")
    assert row["verdict"].startswith("agrees: worst of") and "vs thesis 0.5787" in row["verdict"]


# --------------------------------------------------------------------------- can fail
def test_a_doctored_closed_form_ratio_differs() -> None:
    """The relay ratio (2.14): one ratio 1 % off turns the verdict."""
    res = run_scenario("vlp-damp", True)
    assert _verdict(res).startswith("agrees")
    ratios = list(res.metrics["one_minus_cos_ratio"])
    ratios[1] *= 1.01
    verdict = _verdict(_doctored(res, one_minus_cos_ratio=ratios))
    assert verdict.startswith("differs") and "differs by +0.00579" in verdict, verdict


def test_a_transient_time_agrees_within_its_tolerance_and_differs_outside() -> None:
    """Table 3.1, 2 -> 1 J in 4 s / 5 oscillations, tolerance SIM_TIME_RTOL."""
    inside = _verdict(_dp_down(4.0 * (1 + 0.9 * SIM_TIME_RTOL), 5))
    assert inside.startswith("agrees"), inside
    outside = _verdict(_dp_down(4.0 * (1 + 1.1 * SIM_TIME_RTOL), 5))
    assert outside.startswith("differs") and "time: differs by +0.88 s" in outside, outside
    swings = _verdict(_dp_down(4.0, 7))
    assert swings.startswith("differs") and "swings: differs by +2" in swings, swings
    never = _verdict(_dp_down(None, None))
    assert never.startswith("differs") and "never within 5 % of 1 J" in never, never


def test_a_step_started_elsewhere_is_not_comparable() -> None:
    """The short runs start a step from rest at another level than the thesis."""
    verdict = _verdict(_dp_down(4.0, 5, start_J=1.5))
    assert verdict.startswith("not comparable") and "starts the step at 1.5 J" in verdict


def test_a_qualitative_claim_is_computed_from_the_metrics() -> None:
    """vlp-friction: below the set point and periodic; each part can turn."""
    t = np.linspace(0.0, 20.0, 201)
    orbit = {
        "converged": True,
        "residual": 1e-10,
        "period_s": 1.5,
        "multipliers": [[0.3, 0.0], [0.2, 0.0]],
        "spectral_radius": 0.3,
        "margin": 0.7,
        "stable": True,
        "neutral": False,
        "method": "exact flow",
    }
    base = {"steady_energy_error_J": -0.04, "periodic_orbit": True, "orbit": orbit}
    res = _result("vlp-friction", base, _log(t, np.zeros_like(t)))
    verdict = _verdict(res)
    assert verdict.startswith("agrees") and "|multipliers| 0.3, 0.2" in verdict, verdict
    above = _verdict(_doctored(res, steady_energy_error_J=0.01))
    assert above.startswith("differs") and "energy below the set point: no" in above
    unstable = {**orbit, "multipliers": [[1.2, 0.0]], "spectral_radius": 1.2, "stable": False}
    aperiodic = _verdict(_doctored(res, periodic_orbit=False, orbit=unstable))
    assert aperiodic.startswith("differs") and "orbitally stable cycle" in aperiodic
    assert "|multipliers| 1.2" in aperiodic and "unstable" in aperiodic, aperiodic


def test_the_pd_slowdown_verdict_follows_the_number() -> None:
    t = np.linspace(0.0, 2.0, 21)
    metrics = {
        "damping_slowdown_vs_blocked": 2.4,
        "decay_time_10pct_s": 1.0,
        "blocked_decay_time_10pct_s": 0.4,
    }
    res = _result("frontal-pd", metrics, _log(t, np.linspace(1.0, 0.0, t.size)))
    assert _verdict(res).startswith("agrees: slowdown within range")
    faster = _verdict(_doctored(res, damping_slowdown_vs_blocked=0.0632))
    assert faster.startswith("differs") and "PD damps 15.8 times faster than blocked" in faster


def test_impacts_that_slow_down_are_not_ever_faster() -> None:
    """Figs. 4.5-4.6 from the impact times: shrinking intervals agree, growing ones not."""

    def blocked(times: list[float]) -> ScenarioResult:
        t = np.linspace(0.0, times[-1], 101)
        events = [Event(s, "touchdown", "right", "left", 1.0, 0.9622969809653) for s in times]
        log = dataclasses.replace(_log(t, np.zeros_like(t)), events=events, status="zeno")
        return _result("frontal-blocked", {"status": "zeno", "impacts": len(times)}, log)

    shrinking = list(np.cumsum(0.9 ** np.arange(12)))
    assert _verdict(blocked(shrinking)).startswith("agrees")
    growing = list(np.cumsum(1.1 ** np.arange(12)))
    verdict = _verdict(blocked(growing))
    assert verdict.startswith("differs") and "the same stance's last): no (0 of 9)" in (verdict)


def test_the_first_impact_loss_is_checked_against_the_rigid_body() -> None:
    res = run_scenario("frontal-blocked", True)
    ev = res.log.events
    assert "first impact E+/E- vs the rigid-body impact: within" in _verdict(res)
    lossless = dataclasses.replace(ev[0], energy_after=ev[0].energy_before)
    log = dataclasses.replace(res.log, events=[lossless, *ev[1:]])
    verdict = _verdict(dataclasses.replace(res, log=log))
    assert verdict.startswith("differs") and "rigid-body impact: differs by +0.0377" in verdict


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.scenario)
def test_no_verdict_is_fixed_text(row: Any) -> None:
    """Every row's verdict reads the run: on a run with none of its metrics it says so
    instead of printing a conclusion."""
    t = np.linspace(0.0, 1.0, 11)
    empty = _result(row.scenario, {}, _log(t, np.zeros_like(t)), None)
    (filled,) = comparison({row.scenario: empty})
    assert filled["verdict"].startswith("not comparable: (not in this run"), filled["verdict"]
