"""``rotto orbit find|continue|basin``, orbit files and their viewing."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rotto_dyn.orbit_file import is_orbit_file, load_orbit
from walking.cli import main
from walking.cli.view import load_motion

#: the rimless wheel's reference slope, 0.08 rad, in the command line's degrees
WHEEL_SLOPE_DEG = math.degrees(0.08)


def _json(capsys) -> dict:  # type: ignore[no-untyped-def]
    return json.loads(capsys.readouterr().out)


def test_find_prints_the_rimless_wheel_with_its_closed_forms(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["orbit", "find", "rimless_wheel", "--slope", str(WHEEL_SLOPE_DEG), "--json"]) == 0
    out = _json(capsys)
    assert out["converged"] and out["stable"]
    closed = out["closed_form"]
    assert closed["agrees_1e-10"] and closed["multiplier_error"] < 1e-10
    assert len(out["multipliers"]) == 1
    assert main(["orbit", "find", "rimless_wheel", "--slope", str(WHEEL_SLOPE_DEG)]) == 0
    text = capsys.readouterr().out
    assert "closed forms" in text and ": agrees" in text


def test_find_writes_an_orbit_file_that_walks_down_the_slope(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "compass.h5"
    code = main(
        ["orbit", "find", "compass_gait", "--slope", "3", "-o", str(path), "--periods", "3"]
    )
    assert code == 0
    assert is_orbit_file(path)
    saved = load_orbit(path)
    assert saved.meta["model"] == "compass_gait"
    assert saved.meta["slope"] == pytest.approx(math.radians(3.0))
    assert saved.meta["parameters_hash"] and saved.meta["package_version"]
    assert saved.stable and saved.multipliers.shape == (3,)
    # the walked motion: three steps, each advancing by the distance between the feet at
    # the impact, 2 l sin(th) with l = 1 m and th the stance angle after it
    motion = load_motion(str(path))
    assert motion.slope == pytest.approx(math.radians(3.0))
    assert len(motion.supports) == 2  # the third impact falls on the motion's last instant
    stride = 2 * 1.0 * math.sin(abs(saved.x[0]))
    robot = motion.robot
    foot = robot.frame_placement(motion.q[-1], "left_foot").translation
    other = robot.frame_placement(motion.q[-1], "right_foot").translation
    assert min(foot[0], other[0]) == pytest.approx(2 * stride, abs=1e-6)
    # a second write is refused before any work unless --force, which replaces it
    before = path.read_bytes()
    assert main(["orbit", "find", "compass_gait", "-o", str(path), "--json"]) == 3
    assert "pass --force" in capsys.readouterr().err and path.read_bytes() == before
    again = ["orbit", "find", "compass_gait", "--slope", "3.5", "-o", str(path), "--force"]
    assert main([*again, "--json"]) == 0
    capsys.readouterr()
    assert load_orbit(path).meta["slope"] == pytest.approx(math.radians(3.5))


def test_continue_finds_the_period_doubling_and_draws_the_diagram(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    png = tmp_path / "bif.png"
    argv = ["orbit", "continue", "compass_gait", "--slope", "4", "--to", "4.6"]
    assert main([*argv, "--plot", str(png), "--json", "--quiet"]) == 0
    out = _json(capsys)
    (branch,) = out["branches"]
    kinds = [(b["kind"], b["slope_deg"]) for b in branch["bifurcations"]]
    assert len(kinds) == 1 and kinds[0][0] == "period_doubling"
    assert 4.0 < kinds[0][1] < 4.6
    assert png.stat().st_size > 10_000


def test_basin_is_seeded_and_sums_to_one(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    argv = ["orbit", "basin", "compass_gait", "--samples", "8", "--seed", "3", "--json", "--quiet"]
    assert main(argv) == 0
    first = _json(capsys)
    assert sum(first["fractions"].values()) == pytest.approx(1.0)
    assert main(argv) == 0
    again = _json(capsys)
    assert again["outcomes"] == first["outcomes"]
    np.testing.assert_array_equal(again["perturbations"], first["perturbations"])
    # tiny perturbations all return: the orbit is stable
    tiny = ["orbit", "basin", "compass_gait", "--samples", "4", "--scale", "1e-4", "--json"]
    assert main([*tiny, "--quiet"]) == 0
    assert _json(capsys)["fractions"]["converges"] == 1.0


def test_find_reports_a_scenario_cycle(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["orbit", "find", "vlp-friction", "--json"]) == 0
    out = _json(capsys)
    assert out["converged"] and out["stable"] and out["returns"] == 2


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["orbit", "find", "no_such_walker"], "no_such_walker"),
        (["orbit", "find", "vlp-swing"], "does not end on a cycle"),
        (["orbit", "find", "five_link"], "no guess"),
        (["orbit", "find", "compass_gait", "--guess", "1,2"], "has 2 numbers"),
        (["orbit", "basin", "compass_gait", "--coords", "hip_pitch,nope"], "nope"),
        (["orbit", "continue", "vlp-friction", "--to", "4"], "bundled walker"),
    ],
)
def test_bad_input_is_named(argv: list[str], message: str, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(argv) == 3
    assert message in capsys.readouterr().err
