"""The comparison table of ``rotto simulate --compare``: one row per scenario, filled."""

from __future__ import annotations

from walking import all_scenarios, run_scenario
from walking.comparison import ROWS, comparison, markdown


def test_every_scenario_has_a_row_with_a_thesis_number_and_a_convention() -> None:
    names = set(all_scenarios())
    covered = {r.scenario for r in ROWS}
    assert covered == names
    for r in ROWS:
        assert r.thesis and r.convention and r.explanation, r.scenario


def test_rows_fill_from_a_run_and_render_as_markdown() -> None:
    picked = ("vlp-swing", "dp-optimal-down", "frontal-blocked")  # in ROWS order
    results = {n: run_scenario(n, True) for n in picked}
    rows = comparison(results)
    assert [r["scenario"] for r in rows] == list(picked)
    assert all("not in this run" not in r["ours"] for r in rows)
    assert rows[0]["ours"].startswith("1.72799")
    text = markdown(rows)
    assert text.count("\n") == len(rows) + 1
    assert "| frontal-blocked |" in text and "zeno" in text


def test_simulate_compare_prints_the_table_and_puts_it_in_the_json(capsys) -> None:  # type: ignore[no-untyped-def]
    import json

    from walking.cli import main

    assert main(["simulate", "vlp-damp", "--short", "--compare"]) == 0
    text = capsys.readouterr().out
    assert "| vlp-damp |" in text and "(l_min/l_max)^3 = 0.5787" in text
    assert "short runs" in text
    assert main(["simulate", "vlp-damp", "--short", "--compare", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["scenarios"][0]["scenario"] == "vlp-damp"
    assert doc["comparison"][0]["ours"].startswith("0.5787037")
