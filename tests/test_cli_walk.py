"""``rotto walk five-mass``: the walk's report, its figure and log, the thesis comparison,
and bad input."""

from __future__ import annotations

import json
import math
from dataclasses import fields, replace

import pytest

from walking.cli import main
from walking.cli.view import load_motion
from walking.walkers.sagittal.constraint import reduced_step
from walking.walkers.walker import WalkSummary

#: what both walkers' ``summary`` holds
SUMMARY_KEYS = {f.name for f in fields(WalkSummary)} - {"extras"} | {"pushes_survived"}


def test_walk_reports_steps_and_writes_figure_and_log(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    png, h5 = tmp_path / "walk.png", tmp_path / "walk.h5"
    argv = ["walk", "five-mass", "--duration", "4", "--no-orbit", "--quiet", "--compare"]
    assert main([*argv, "--plot", str(png), "--save-log", str(h5), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "walking" and out["steps"] >= 6
    assert len(out["step_time_s"]) == out["steps"] - 1
    assert out["segments"][0]["setpoint_J"] == 1.0
    rows = out["thesis"]
    assert rows[0]["thesis"] == 0.54 and rows[0]["ours"] is not None
    assert rows[0]["verdict"] == "measured" and rows[0]["where"].startswith("set point 1")
    summary = out["summary"]  # the walkers' common summary (walking.walkers.walker.WalkSummary)
    assert set(summary) == SUMMARY_KEYS
    assert summary["walker"] == "five-mass" and summary["engine"] == "rotto"
    assert summary["steps"] == out["steps"] and summary["distance_m"] == out["distance_m"]
    assert summary["speed_m_s"] == out["steady"]["speed_m_s"]
    assert png.stat().st_size > 10_000
    motion = load_motion(h5)
    assert motion.t[-1] > 3.9 and not motion.compliant
    html = tmp_path / "walk.html"
    assert main(["export-html", str(h5), "-o", str(html)]) == 0
    assert html.stat().st_size > 10_000


def test_walk_table_output(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["walk", "five-mass", "--duration", "2", "--no-orbit", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "status" in text and "walking" in text and "largest torques" in text


def test_bad_inputs_give_clear_errors(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    missing = tmp_path / "none.h5"
    assert main(["walk", "five-mass", "--gait", str(missing), "--duration", "1"]) == 3
    assert "none.h5" in capsys.readouterr().err
    other = tmp_path / "other.h5"
    replace(reduced_step(), model="rimless_wheel", extras={}).save(other)
    assert main(["walk", "five-mass", "--gait", str(other), "--duration", "1"]) == 3
    assert "rimless_wheel" in capsys.readouterr().err
    assert main(["walk", "five-mass", "--schedule", "0:1,oops", "--duration", "1"]) == 3
    assert "schedule" in capsys.readouterr().err
    assert main(["walk", "five-mass", "--family", "1:0:0.1", "--duration", "1"]) == 3
    assert "family" in capsys.readouterr().err
    try:
        main(["walk", "five-mass", "--energy", "-1"])
    except SystemExit as exc:  # argparse: a usage error
        assert exc.code == 2
    else:
        raise AssertionError("a negative energy set point was accepted")


def test_walk_on_wood_reports_the_ground_and_plays(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    h5 = tmp_path / "wood.h5"
    argv = ["walk", "five-mass", "--ground", "wood", "--duration", "2", "--quiet", "--json"]
    assert main([*argv, "--save-log", str(h5)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "walking" and out["steps"] >= 2
    assert out["ground"]["surface"] == "wood" and out["ground"]["static_sink_m"] > 0
    assert "orbit" not in out and "rigid" in out["orbit_note"]
    motion = load_motion(h5)  # the floating model's log: the robot in the world
    assert motion.t[-1] > 1.9
    # the feet sink into the compliant ground: that is not marked as a violation
    assert motion.compliant and motion.violations()["ground"].size == 0
    with pytest.raises(SystemExit) as exc:
        main(["walk", "five-mass", "--ground", "ice", "--duration", "1"])
    assert exc.value.code == 2


def test_walk_rotto_reports_writes_and_plays(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """`rotto walk rotto`: ROTTO rocks and starts stepping in 3 s (measured: 10 support
    changes, the first forward step), pushed sideways half a second before the end; the
    report, the thesis's table, the figure, and a log that `rotto export-html` plays."""
    png, h5, html = tmp_path / "w.png", tmp_path / "w.h5", tmp_path / "w.html"
    argv = ["walk", "rotto", "--duration", "3", "--quiet", "--compare", "--json"]
    assert main([*argv, "--plot", str(png), "--save-log", str(h5), "--push", "2.5:1:90"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["pushes"][0]["outcome"] == "walked on"
    assert out["pushes"][0]["direction_deg"] == 90.0
    assert out["status"] == "walking" and out["engine"] == "rotto" and out["law"] == "reaching"
    assert out["support_changes"] >= 4 and out["duration_s"] == pytest.approx(3.0)
    assert [r["quantity"] for r in out["thesis"]][0] == "step_length_m"
    summary = out["summary"]
    assert set(summary) == SUMMARY_KEYS
    assert summary["walker"] == "rotto" and summary["steps"] == out["forward_steps"]
    assert summary["pushes"][0]["survived"] is True and summary["pushes_survived"] == 1
    assert summary["pushes"][0]["direction"] == pytest.approx(math.pi / 2)
    assert png.stat().st_size > 10_000
    assert main(["export-html", str(h5), "-o", str(html)]) == 0
    assert html.stat().st_size > 10_000
    motion = load_motion(h5)
    assert motion.compliant and motion.t[-1] > 2.9


def test_walk_rotto_bad_inputs(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["walk", "rotto", "--push", "2:1", "--duration", "1"]) == 3
    assert "after the walk's end" in capsys.readouterr().err
    assert main(["walk", "rotto", "--push", "1:x", "--duration", "1"]) == 3
    assert "T:N:DEG" in capsys.readouterr().err
    # what a walker does not have is a usage error of its own parser (exit 2)
    for argv, needle in (
        (["walk", "rotto", "--ground", "rigid"], "invalid choice: 'rigid'"),
        (["walk", "five-mass", "--law", "optimal"], "invalid choice: 'optimal'"),
        (["walk", "five-mass", "--engine", "mujoco"], "an option of rotto walk rotto"),
    ):
        with pytest.raises(SystemExit) as exc:
            main([*argv, "--duration", "1"])
        assert exc.value.code == 2
        assert needle in capsys.readouterr().err


#: relative difference of the steady speed and step of two walks with the energy law
#: saturated [-] (measured 6e-6; within reach, 1 J to 3 J changes the speed by 40 %)
SATURATED = 1e-4


def test_a_set_point_out_of_reach_is_not_walking(capsys) -> None:  # type: ignore[no-untyped-def]
    """--energy 30 J, far beyond what the five-mass walker holds: the energy law (4.20)
    leans fully forward throughout and the walk is the same whatever the set point above
    reach (30 J and 60 J give the same steady walk to 1e-4: the law is saturated), so
    the walk ends "out of reach" with exit 1, not "walking" with exit 0."""
    runs = []
    for hs in ("30", "60"):
        argv = ["walk", "five-mass", "--energy", hs, "--duration", "9", "--no-orbit", "--json"]
        assert main([*argv, "--quiet"]) == 1
        m = json.loads(capsys.readouterr().out)
        assert m["status"] == "out of reach" and "leans fully forward" in m["message"]
        assert m["energy"]["mean_J"] < float(hs) - 1.0
        runs.append(m)
    # the same walk but where omega1 crosses zero, inside the smoothed sign(omega1)'s width
    last = [r["step_length_m"][-1] for r in runs]
    assert last[0] == pytest.approx(last[1], rel=SATURATED)
    assert runs[0]["steady"]["speed_m_s"] == pytest.approx(
        runs[1]["steady"]["speed_m_s"], rel=SATURATED
    )


def test_walk_rotto_takes_f_from_the_ladders_step(rotto_gait_file, capsys) -> None:  # type: ignore[no-untyped-def]
    """``--gait`` with ROTTO's 15-DOF ladder step: (4.21)'s ``f`` is that step's."""
    argv = ["walk", "rotto", "--duration", "2", "--quiet", "--json", "--gait", str(rotto_gait_file)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "walking"
    assert out["constraint"].startswith("ROTTO ballistic step rotto15 (15 DOF)")
