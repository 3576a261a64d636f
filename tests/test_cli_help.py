"""Every ``rotto`` command explains itself: each option and argument has a help text, each
command a description, and each help page ends with the exit codes."""

from __future__ import annotations

import argparse

import pytest

from walking.cli import build_parser, main
from walking.cli.options import EXIT_CODES


def parsers(
    p: argparse.ArgumentParser, path: tuple[str, ...] = ()
) -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    out = [(path, p)]
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out += parsers(sub, (*path, name))
    return out


ALL = parsers(build_parser())


def undocumented(p: argparse.ArgumentParser) -> list[str]:
    missing = []
    for action in p._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if not (action.help and action.help.strip()):
            missing.append("/".join(action.option_strings) or action.dest)
    return missing


def test_there_are_commands_to_check() -> None:
    names = {" ".join(path) for path, _ in ALL}
    assert {"ballistic solve", "simulate", "log show", "reference frontal", "urdf"} <= names


@pytest.mark.parametrize("path,parser", ALL, ids=[" ".join(p) or "rotto" for p, _ in ALL])
def test_every_option_has_help(path: tuple[str, ...], parser: argparse.ArgumentParser) -> None:
    assert undocumented(parser) == []
    assert parser.description, "a command without a description"


@pytest.mark.parametrize("path", [p for p, _ in ALL], ids=[" ".join(p) or "rotto" for p, _ in ALL])
def test_help_pages_end_with_the_exit_codes(
    path: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        main([*path, "--help"])
    assert exc.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    assert " ".join(EXIT_CODES.split()) in out


def test_the_check_can_fail() -> None:
    p = argparse.ArgumentParser(description="x")
    p.add_argument("--quiet", action="store_true")
    assert undocumented(p) == ["--quiet"]


def test_a_reader_that_leaves_ends_the_command_quietly() -> None:
    """``rotto ... | head``: the pipe closes before the output is written; the command stops
    with 141 (128 + SIGPIPE) and no traceback."""
    import os
    import subprocess
    import sys

    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first byte
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "walking.cli", "simulate", "--list"],
            stdout=w,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
            check=False,
        )
    finally:
        os.close(w)
    assert proc.returncode == 141, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
