"""The one output rule of every writer (:func:`rotto_dyn.files.claim_output`), command by command.

Before any work, a command refuses to write over its own input, into a folder, over a file of
another kind (never, whatever the options), or over a file of its own kind without
``--force``; a refused command leaves every file as it was. Each case is a mutation that
breaks it: the writer's check dropped (its file replaced), or the check made after the work
(the command runs first: the test's short budget and the untouched file say so).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from conftest import rotto_here

from ballistic import RunSettings, StepProblem, build_library, library_family, parse_grid
from ballistic.gait import Gait
from ballistic.solve import solve_step
from rotto_dyn import leg_swapped, load_model
from rotto_dyn.errors import OutputError
from rotto_dyn.files import claim_output, file_kind


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One file of each kind: a gait, a simulation log, a library, an HTML page, a figure,
    a spec, a CSV export, and a text file rotto does not know."""
    d = tmp_path_factory.mktemp("outputs")
    st = load_model("five_link").stance("left")
    q0 = np.radians([-12.0, 0.0, 12.0, 12.0, 0.0])
    problem = StepProblem(st, q0, leg_swapped(st, q0), 0.5)
    Gait.from_solution(problem, solve_step(problem)).save(d / "gait.h5")
    assert (
        rotto_here("simulate", "vlp-swing", "--short", "--save-log", str(d / "log.h5")).returncode
        == 0
    )
    axes = parse_grid("step_length=0.2, T=0.5", library_family("five_link").parameters)
    build_library("five_link", axes, d / "lib.h5", run=RunSettings(workers=1, progress=False))
    assert rotto_here("export-html", str(d / "gait.h5"), "-o", str(d / "page.html")).returncode == 0
    assert (
        rotto_here("gait", "show", str(d / "gait.h5"), "--plot", str(d / "fig.png")).returncode == 0
    )
    assert rotto_here("robot", "init", "five_link", "-o", str(d / "spec.toml")).returncode == 0
    assert (
        rotto_here("library", "export", str(d / "lib.h5"), "-o", str(d / "lib.csv")).returncode == 0
    )
    got = ("library", "get", str(d / "lib.h5"), "--step-length", "0.2", "--T", "0.5")
    assert rotto_here(*got, "-o", str(d / "got.h5")).returncode == 0
    (d / "notes.txt").write_text("my own notes\n")
    return {
        "gait": d / "gait.h5",
        "log": d / "log.h5",
        "library": d / "lib.h5",
        "html": d / "page.html",
        "figure": d / "fig.png",
        "toml": d / "spec.toml",
        "csv": d / "lib.csv",
        "notes": d / "notes.txt",
        "got": d / "got.h5",
    }


def test_every_kind_is_told_apart(files: dict[str, Path]) -> None:
    kinds = {name: file_kind(p) for name, p in files.items()}
    assert kinds == {
        "gait": "rotto.gait",
        "log": "rotto.simlog",
        "library": "rotto.library",
        "html": "html",
        "figure": "figure",
        "toml": "toml",
        "csv": "csv",
        "notes": "unknown",
        "got": "rotto.gait",
    }


def _digest(files: dict[str, Path]) -> dict[str, str]:
    return {n: hashlib.sha256(p.read_bytes()).hexdigest() for n, p in files.items()}


#: (command line with {gait}, {log}, ... placeholders, what the message says); each is
#: refused before any work, with exit 3 (exit 2, argparse's, when a --plot name's extension
#: already says it cannot be a figure)
REFUSED = [
    # its own input
    ("export-html {gait} -o {gait}", "this command's input"),
    ("export-html {gait} -o {gait} --force", "this command's input"),
    ("library export {library} -o {library} --format csv", "this command's input"),
    ("library get {library} --step-length 0.2 --T 0.5 -o {library}", "this command's input"),
    ("log show {log} --plot {log}", "a figure file ends in .png"),
    ("library info {library} --plot {library}", "a figure file ends in .png"),
    # a file of another kind, even with --force
    ("export-html {gait} -o {figure} --force", "is a figure file"),
    ("export-html {gait} -o {notes} --force", "a file rotto does not know"),
    ("library export {library} -o {html} --format csv --force", "is a html file"),
    ("gait show {gait} --plot {toml} --force", "a figure file ends in .png"),
    ("walk five-mass --save-log {gait} --force", "is a rotto.gait file"),
    ("orbit find compass_gait -o {library} --force", "is a rotto.library file"),
    ("simulate vlp-swing --short --plot {csv} --force", "a figure file ends in .png"),
    ("robot init five_link -o {gait} --force", "a robot spec file ends in .toml"),
    ("library build five_link --grid T=0.5 -o {gait}", "is a rotto.gait file"),
    ("ballistic solve --q0 '-10 0 10 10 0' -o {log}", "is a rotto.simlog file"),
    # a file of the same kind, without --force
    ("export-html {gait} -o {html}", "pass --force"),
    ("library export {library} -o {csv}", "pass --force"),
    ("gait show {gait} --plot {figure}", "pass --force"),
    ("robot init five_link -o {toml}", "pass --force"),
    ("walk five-mass --save-log {log}", "pass --force"),
    ("library get {library} --step-length 0.2 --T 0.5 -o {got}", "already holds a gait 'gait'"),
]


@pytest.mark.parametrize(("line", "needle"), REFUSED, ids=[c for c, _ in REFUSED])
def test_writers_refuse_before_any_work(files: dict[str, Path], line: str, needle: str) -> None:
    import shlex

    before = _digest(files)
    argv = shlex.split(line.format(**{k: str(v) for k, v in files.items()}))
    r = rotto_here(*argv)
    assert r.returncode == (2 if "a figure file ends in" in needle else 3), r.stdout + r.stderr
    assert needle in r.stderr, r.stderr
    assert _digest(files) == before  # nothing replaced, nothing added to
    assert not list(files["gait"].parent.glob(".*.tmp"))


def test_force_replaces_a_file_of_the_same_kind(files: dict[str, Path], tmp_path: Path) -> None:
    page = tmp_path / "page.html"
    page.write_bytes(files["html"].read_bytes())
    r = rotto_here("export-html", str(files["gait"]), "-o", str(page), "--force", "--fps", "10")
    assert r.returncode == 0, r.stderr
    assert file_kind(page) == "html" and page.read_bytes() != files["html"].read_bytes()


def test_the_rule_refuses_a_folder_and_a_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="is a folder"):
        claim_output(tmp_path, "html")
    with pytest.raises(OutputError, match="does not exist"):
        claim_output(tmp_path / "no" / "page.html", "html")
    assert claim_output(tmp_path / "new.html", "html") == tmp_path / "new.html"
