"""``rotto ballistic solve``, ``rotto gait show`` and their errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from walking.cli import main


def test_solve_writes_a_gait_and_show_reads_it(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "g.h5"
    code = main(
        [
            "ballistic",
            "solve",
            "--model",
            "five_link",
            "--T",
            "0.5",
            "--absolute",
            "--q0",
            "0 -2 2 -2 2",
            "--solver",
            "ms",
            "--json",
            "-o",
            str(out),
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["converged"] and summary["residual_norm"] <= 1e-9
    assert out.exists()
    png = tmp_path / "g.png"
    assert main(["gait", "show", str(out), "--json", "--plot", str(png)]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown[0]["model"] == "five_link" and shown[0]["energy_drift"] < 1e-8
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["ballistic", "solve", "--q0", "0 1 2"], "expected 5 angles"),
        (["ballistic", "solve", "--model", "vlp", "--q0", "0 0"], "no feet"),
        (["ballistic", "solve", "--model", "nope", "--q0", "0"], "unknown model"),
    ],
)
def test_bad_input_exits_3_with_a_message(argv: list[str], needle: str, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(argv) == 3
    assert needle in capsys.readouterr().err


def test_unconverged_solve_exits_1_and_writes_nothing(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "never.h5"
    code = main(
        [
            "ballistic",
            "solve",
            "--absolute",
            "--q0",
            "0 -12 12 -12 12",
            "--T",
            "0.5",
            "--solver",
            "lm",
            "--segments",
            "1",
            "--json",
            "-o",
            str(out),
            "--max-nfev",
            "3",
        ]
    )
    assert code == 1
    assert not json.loads(capsys.readouterr().out)["converged"]
    assert not out.exists()
