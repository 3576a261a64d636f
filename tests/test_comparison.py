"""The comparison table of ``rotto simulate --compare``: one row per scenario, filled."""

from __future__ import annotations

from walking.comparison import ROWS, comparison, markdown
from walking.simulate_cli import load_scenarios


def test_every_scenario_has_a_row_with_a_thesis_number_and_a_convention() -> None:
    names = set(load_scenarios())
    covered = {r.scenario for r in ROWS}
    assert covered == names
    for r in ROWS:
        assert r.thesis and r.convention and r.explanation, r.scenario


def test_rows_fill_from_a_run_and_render_as_markdown() -> None:
    scenarios = load_scenarios()
    picked = ("vlp-swing", "dp-optimal-down", "frontal-blocked")  # in ROWS order
    results = {n: scenarios[n][1](True) for n in picked}
    rows = comparison(results)
    assert [r["scenario"] for r in rows] == list(picked)
    assert all("not in this run" not in r["ours"] for r in rows)
    assert rows[0]["ours"].startswith("1.72799")
    text = markdown(rows)
    assert text.count("\n") == len(rows) + 1
    assert "| frontal-blocked |" in text and "zeno" in text
