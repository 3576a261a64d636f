"""Hostile and careless input on every surface built since the first hardening pass: the
robot description ("Your own biped"), the library, the orbit commands, both walks and their
pushes and schedules, the viewer; and the table's own coverage: every command and every
option that takes a value has at least one hostile case in this table,
``tests/test_bad_input.py``'s or ``tests/test_outputs.py``'s.

Each case runs ``rotto`` in-process, as ``tests/test_bad_input.py`` does: the exit code (2
usage, 3 bad input, 1 a run that says what went wrong), one line with ``error:`` and no
traceback, within :data:`TIME_BOUND_S`, and the folder of inputs unchanged (nothing written,
nothing half-written).
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

import pytest
from test_bad_input import CLI_CASES, run_case
from test_outputs import REFUSED

from walking.cli import build_parser, leaves, main

FIVE = "0 -12 12 -12 12"


def _edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.fixture(scope="module")
def d(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder of inputs: a gait, a log, a library, junk, a subfolder; the specs of five_link
    (point feet) and ROTTO (soles), each also broken in one way; URDFs whose meshes are
    missing or name a package nowhere to be found."""
    d = tmp_path_factory.mktemp("surfaces")
    assert main(["ballistic", "solve", "--absolute", "--q0", FIVE, "-o", str(d / "gait.h5")]) == 0
    assert main(["simulate", "vlp-swing", "--short", "--save-log", str(d / "log.h5")]) == 0
    grid = ["library", "build", "five_link", "--grid", "step_length=0.2, T=0.5", "--quiet"]
    assert main([*grid, "--workers", "1", "-o", str(d / "lib.h5")]) == 0
    (d / "junk.h5").write_text("not an HDF5 file")
    (d / "junk.toml").write_text("this is [not toml\n")
    (d / "folder").mkdir()
    assert main(["robot", "init", "five_link", "-o", str(d / "five.toml")]) == 0
    assert main(["robot", "init", "rotto", "-o", str(d / "rotto.toml")]) == 0
    five = (d / "five.toml").read_text()
    rotto = (d / "rotto.toml").read_text()
    pair = '["left_hip_pitch", "right_hip_pitch", 1.0]'
    broken = {
        "wrong_frame": _edit(five, 'frame = "left_foot"', 'frame = "no_such_frame"'),
        "same_foot": _edit(five, 'frame = "right_foot"', 'frame = "left_foot"'),
        "bad_mirror": _edit(five, pair, '["left_hip_pitch", "right_hip_pitch", -1.0]'),
        "foreign_joint": _edit(five, pair, '["left_hip_pitch", "right_elbow", 1.0]'),
        "no_gravity": _edit(five, "gravity = 9.81", "gravity = 0.0"),
        "wall": _edit(five, "slope = 0.0", "slope = 1.6"),
        "nan_armature": five + "\n[armature]\nleft_knee_pitch = nan\n",
        "neg_armature": five + "\n[armature]\nleft_knee_pitch = -0.01\n",
        "no_urdf": _edit(five, "/urdf/five_link.urdf", "/urdf/no_such.urdf"),
        "bowtie": _edit(
            rotto,
            "sole = [[-0.07, -0.055], [0.15, -0.055], [0.15, 0.055], [-0.07, 0.055]]",
            "sole = [[-0.07, -0.055], [0.15, 0.055], [0.15, -0.055], [-0.07, 0.055]]",
        ),
        "sole_away": _edit(
            rotto,
            "sole = [[-0.07, -0.055], [0.15, -0.055], [0.15, 0.055], [-0.07, 0.055]]",
            "sole = [[1.0, 1.0], [1.2, 1.0], [1.2, 1.2], [1.0, 1.2]]",
        ),
    }
    for name, text in broken.items():
        (d / f"{name}.toml").write_text(text)
    urdf = Path(__file__).parents[1] / "urdf" / "five_link.urdf"
    plain = urdf.read_text()
    shape = '<geometry><cylinder radius="0.02" length="0.3"/></geometry>'
    for name, mesh in (
        ("missing_mesh", "meshes/none.stl"),
        ("lost_package", "package://no_such_package/meshes/leg.stl"),
    ):
        text = _edit(plain, shape, f'<geometry><mesh filename="{mesh}"/></geometry>')
        (d / f"{name}.urdf").write_text(text)
    return d


ROBOT = "--foot left=left_foot --foot right=right_foot"
# (argv with {d} for the folder, exit code, a fragment of the one-line message)
SURFACE_CASES: list[tuple[str, int, str]] = [
    # ---- the robot description: --robot, --foot, --package-dir, spec files
    ("robot show {d}/wrong_frame.toml", 3, "no_such_frame"),
    ("robot show {d}/same_foot.toml", 3, "left_foot"),
    ("robot show {d}/bad_mirror.toml", 3, "does not mirror"),
    ("robot show {d}/foreign_joint.toml", 3, "right_elbow"),
    ("robot show {d}/no_gravity.toml", 3, "gravity"),
    ("robot show {d}/wall.toml", 3, "slope"),
    ("robot show {d}/nan_armature.toml", 3, "armature"),
    ("robot show {d}/neg_armature.toml", 3, "armature"),
    ("robot show {d}/no_urdf.toml", 3, "no_such.urdf"),
    ("robot show {d}/bowtie.toml", 3, "not convex"),
    ("robot show {d}/sole_away.toml", 3, "sole"),
    ("robot show {d}/junk.toml", 3, "junk.toml"),
    ("robot show nope_robot", 3, "nope_robot"),
    ("robot show five_link --package-dir {d}/gait.h5", 3, "is a file"),
    ("robot show {d}/lost_package.urdf --package-dir {d}/nowhere", 3, "nowhere"),
    ("robot show five_link --foot left", 3, "--foot left=FRAME"),
    ("robot show five_link --foot left=left_foot", 3, "name both feet"),
    ("robot init five_link --foot left=a --foot right=b -o {d}/new.toml", 3, "'a'"),
    ("robot init five_link --package-dir {d}/nowhere -o {d}/new.toml", 3, "nowhere"),
    ("robot list --bogus", 2, "unrecognized arguments"),
    ("check --robot {d}/bad_mirror.toml", 3, "does not mirror"),
    ("check --model {d}/junk.toml", 3, "junk.toml"),
    ("check --robot five_link --foot right=x", 3, "name both feet"),
    ("check --robot {d}/lost_package.urdf --package-dir {d}/gait.h5", 3, "is a file"),
    (f"ballistic solve --robot {{d}}/wall.toml --absolute --q0 '{FIVE}'", 3, "slope"),
    ("ballistic solve --robot five_link --foot left=x --foot right=y", 3, "'x'"),
    ("ballistic solve --robot {d}/lost_package.urdf --package-dir {d}/nope", 3, "nope"),
    ("ballistic solve --height -1", 2, "outside"),
    ("ballistic solve --height nan", 2, "finite"),
    ("ballistic solve --clearance -0.1", 2, "outside"),
    ("ballistic solve --jacobian magic", 2, "invalid choice"),
    ("ballistic ladder --model five_mass -o {d}/gait.h5", 3, "is a file"),
    ("ballistic ladder --robot {d}/bowtie.toml", 3, "not convex"),
    ("ballistic ladder --robot five_link --foot left=a", 3, "name both feet"),
    ("ballistic ladder --package-dir {d}/nope --robot {d}/lost_package.urdf", 3, "nope"),
    ("ballistic ladder --side middle", 2, "invalid choice"),
    ("ballistic ladder --timeout 0", 2, "outside"),
    ("ballistic ladder --timeout nan", 2, "finite"),
    ("demo --model {d}/no_gravity.toml -o {d}/demo", 3, "gravity"),
    ("demo --robot five_link --foot left=a -o {d}/demo", 3, "name both feet"),
    ("demo --robot {d}/lost_package.urdf --package-dir {d}/nope -o {d}/demo", 3, "nope"),
    ("demo -o {d}/gait.h5", 3, "gait.h5"),
    # ---- the library
    ("library build five_link --grid 'T=0.3:0.6:100000000' -o {d}/big.h5", 3, "points"),
    ("library build five_link --grid 'T=abc' -o {d}/x.h5", 3, "T=abc"),
    ("library build five_link --grid 'nope=0.1' -o {d}/x.h5", 3, "nope"),
    ("library build nope_model --grid 'T=0.5' -o {d}/x.h5", 3, "nope_model"),
    ("library build {d}/bad_mirror.toml --grid 'T=0.5' -o {d}/x.h5", 3, "does not mirror"),
    (
        "library build five_link --foot left=a --foot right=b --grid 'T=0.5' -o {d}/x.h5",
        3,
        "'a'",
    ),
    (
        "library build {d}/lost_package.urdf --package-dir {d}/nope --grid T=0.5 -o {d}/x.h5",
        3,
        "nope",
    ),
    ("library build five_link --stage 99 --grid 'T=0.5' -o {d}/x.h5", 3, "99"),
    ("library build five_link --grid 'T=0.5' -o {d}/x.h5 --workers 0", 2, "outside"),
    ("library build five_link --grid 'T=0.5' -o {d}/x.h5 --workers 1e9", 2, "whole number"),
    ("library build five_link --grid 'T=0.5' -o {d}/x.h5 --scheduler 'not an address'", 3, "sch"),
    ("library build five_link --grid 'T=0.5' -o {d}/x.h5 --timeout 0", 2, "outside"),
    ("library build five_link --grid 'T=0.5' -o {d}/x.h5 --timeout nan", 2, "finite"),
    ("library build five_link --grid 'T=0.5' -o {d}/x.h5 --checkpoint 0", 2, "outside"),
    ("library build five_link --grid 'T=0.5' -o {d}/folder", 3, "is a folder"),
    ("library info {d}/junk.h5", 3, "junk.h5"),
    ("library info {d}/folder", 3, "folder"),
    ("library info {d}/lib.h5 --quantity colour", 2, "invalid choice"),
    ("library get {d}/lib.h5 --step-length nan --T 0.5", 2, "finite"),
    ("library get {d}/lib.h5 --step-length 0.2 --T 0.5 --bending inf", 2, "finite"),
    ("library get {d}/lib.h5 --step-length 9 --T 0.5", 3, "step_length"),
    ("library get {d}/gait.h5 --step-length 0.2 --T 0.5", 3, "not a rotto gait library"),
    ("library export {d}/lib.h5 -o {d}/x.csv --format xlsx", 2, "invalid choice"),
    ("library export {d}/missing.h5 -o {d}/x.csv", 3, "missing.h5"),
    # ---- the orbit commands
    ("orbit find compass_gait --slope 90", 2, "outside"),
    ("orbit find compass_gait --slope nan", 2, "finite"),
    ("orbit find compass_gait --guess 'a,b'", 3, "--guess"),
    ("orbit find compass_gait --guess '0.1,0.2'", 3, "--guess"),
    ("orbit find compass_gait --period 0", 2, "outside"),
    ("orbit find compass_gait --period 1.5", 2, "whole number"),
    ("orbit find compass_gait --periods 1000", 2, "outside"),
    ("orbit find nope_walker", 3, "nope_walker"),
    ("orbit find five_link --foot left=a --foot right=b", 3, "'a'"),
    ("orbit find {d}/lost_package.urdf --package-dir {d}/nope", 3, "nope"),
    ("orbit find compass_gait -o {d}/folder", 3, "is a folder"),
    ("orbit continue compass_gait --to 4 --slope inf", 2, "finite"),
    ("orbit continue compass_gait --to nan", 2, "finite"),
    ("orbit continue compass_gait", 2, "required"),
    ("orbit continue compass_gait --to 4 --guess 'x'", 3, "--guess"),
    ("orbit continue compass_gait --to 4 --ds 0", 2, "outside"),
    ("orbit continue compass_gait --to 4 --max-points 0", 2, "outside"),
    ("orbit continue compass_gait --to 4 --plot {d}/x.txt", 2, "a figure file ends in"),
    ("orbit continue compass_gait --to 4 -o {d}/folder", 3, "is a folder"),
    ("orbit continue compass_gait --to 4 -o {d}/gait.h5", 3, "is a rotto.gait file"),
    ("orbit continue nope_walker --to 4", 3, "nope_walker"),
    ("orbit basin compass_gait --slope -90", 2, "outside"),
    ("orbit basin compass_gait --guess '1,2,3,4,5,6,7'", 3, "--guess"),
    ("orbit basin compass_gait --coords nope,other", 3, "nope"),
    ("orbit basin compass_gait --scale -1", 2, "outside"),
    ("orbit basin compass_gait --samples 0", 2, "outside"),
    ("orbit basin compass_gait --samples 1e12", 2, "whole number"),
    ("orbit basin compass_gait --seed x", 2, "whole number"),
    ("orbit basin compass_gait --max-steps 0", 2, "outside"),
    ("orbit basin compass_gait --plot {d}/x.bmp", 2, "a figure file ends in"),
    # ---- the five-mass walk
    ("walk five-mass --gait {d}/missing.h5", 3, "missing.h5"),
    ("walk five-mass --gait {d}/log.h5", 3, "log.h5"),
    ("walk five-mass --gait {d}/gait.h5 --group nope", 3, "nope"),
    ("walk five-mass --constraint wiggly", 2, "invalid choice"),
    ("walk five-mass --energy 0", 2, "outside"),
    ("walk five-mass --energy nan", 2, "finite"),
    ("walk five-mass --energy 1 --schedule 0:1", 2, "not allowed with"),
    ("walk five-mass --schedule '5:1,2:1'", 3, "schedule"),
    ("walk five-mass --schedule '0:-1'", 3, "energy set point"),
    ("walk five-mass --schedule '0:nan'", 3, "schedule"),
    ("walk five-mass --law fuzzy", 2, "invalid choice"),
    ("walk five-mass --direction sideways", 2, "invalid choice"),
    ("walk five-mass --ground ice", 2, "invalid choice"),
    ("walk five-mass --amplitude 0", 2, "outside"),
    ("walk five-mass --amplitude 90", 2, "outside"),
    ("walk five-mass --knee-max -5", 2, "outside"),
    ("walk five-mass --duration 0", 2, "outside"),
    ("walk five-mass --duration 1e9", 2, "outside"),
    ("walk five-mass --push '1:1e6'", 3, "push"),
    ("walk five-mass --push=-1:1", 3, "push"),
    ("walk five-mass --push 'soon:1'", 3, "push"),
    ("walk five-mass --push '40:1' --duration 10", 3, "push"),
    ("walk five-mass --plot {d}/walk.txt", 2, "a figure file ends in"),
    ("walk five-mass --save-log {d}/folder", 3, "is a folder"),
    ("walk five-mass --family '0:1'", 3, "family"),
    ("walk five-mass --family-plot {d}/f.gif", 2, "a figure file ends in"),
    # ---- ROTTO's walk
    ("walk rotto --gait {d}/junk.h5", 3, "junk.h5"),
    ("walk rotto --gait {d}/gait.h5 --group nope", 3, "nope"),
    ("walk rotto --constraint wiggly", 2, "invalid choice"),
    ("walk rotto --library {d}/lib.h5", 3, "takes ROTTO's steps"),
    ("walk rotto --library {d}/junk.h5", 3, "junk.h5"),
    ("walk rotto --library {d}/lib.h5 --gait {d}/gait.h5", 2, "not allowed with"),
    ("walk rotto --step-length 0.09", 2, "from --library"),
    ("walk rotto --step-time 0.3", 2, "from --library"),
    ("walk rotto --library {d}/lib.h5 --step-length -1", 2, "outside"),
    ("walk rotto --library {d}/lib.h5 --step-time nan", 2, "finite"),
    ("walk rotto --speed 0:0.05", 2, "from --library"),
    ("walk rotto --library {d}/lib.h5 --speed 0:0.05 --step-length 0.09", 2, "--step-length"),
    ("walk rotto --library {d}/lib.h5 --speed fast", 3, "speed command"),
    ("walk rotto --library {d}/lib.h5 --speed 0:0.5", 3, "outside"),
    ("walk rotto --library {d}/lib.h5 --speed 0:-0.05", 3, "outside"),
    ("walk rotto --library {d}/lib.h5 --speed 5:0.05", 3, "start at 0"),
    ("walk rotto --library {d}/lib.h5 --speed 0:nan", 3, "finite"),
    ("walk rotto --library {d}/lib.h5 --speed 0:0.05", 3, "takes ROTTO's steps"),
    ("walk rotto --energy -1", 2, "outside"),
    ("walk rotto --schedule '0:1,0:2'", 3, "schedule"),
    ("walk rotto --law fuzzy", 2, "invalid choice"),
    ("walk rotto --engine bullet", 2, "invalid choice"),
    ("walk rotto --ground ice", 2, "invalid choice"),
    ("walk rotto --slope 30", 2, "outside"),
    ("walk rotto --slope nan", 2, "finite"),
    ("walk rotto --turn 90", 2, "outside"),
    ("walk rotto --turn inf", 2, "finite"),
    ("walk rotto --armature -0.1", 2, "outside"),
    ("walk rotto --armature nan", 2, "finite"),
    ("walk rotto --duration 0", 2, "outside"),
    ("walk rotto --push '1:1e6'", 3, "push"),
    ("walk rotto --push '1:1:nan'", 3, "push"),
    ("walk rotto --plot {d}/w.jpeg", 2, "a figure file ends in"),
    ("walk rotto --save-log {d}/gait.h5", 3, "is a rotto.gait file"),
    # ---- the viewer
    ("view {d}/bad_mirror.toml --no-open", 3, "does not mirror"),
    (f"view five_link {ROBOT} --foot left=x --no-open", 3, "'x'"),
    ("view {d}/lost_package.urdf --package-dir {d}/nope --no-open", 3, "nope"),
    ("view {d}/gait.h5 --gait nope --no-open", 3, "nope"),
    ("view {d}/lost_package.urdf --no-open", 3, "no_such_package"),
    ("view {d}/missing_mesh.urdf --no-open --serve 1", 3, "none.stl"),
    ("view {d}/gait.h5 --duration 0 --no-open", 2, "outside"),
    ("view {d}/gait.h5 --fps -1 --no-open", 2, "outside"),
    ("view {d}/gait.h5 --view sideways --no-open", 2, "invalid choice"),
    ("export-html {d}/missing_mesh.urdf -o {d}/x.html", 3, "none.stl"),
    ("export-html {d}/lost_package.urdf -o {d}/x.html", 3, "no_such_package"),
    ("export-html {d}/lost_package.urdf --package-dir {d}/nope -o {d}/x.html", 3, "nope"),
    ("export-html five_link --foot left=a --foot right=b -o {d}/x.html", 3, "'a'"),
    ("export-html {d}/gait.h5 --gait nope -o {d}/x.html", 3, "nope"),
]


@pytest.mark.parametrize("line,code,needle", SURFACE_CASES, ids=[c[0] for c in SURFACE_CASES])
def test_surface_bad_input(
    d: Path, line: str, code: int, needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run_case(d, line, code, needle, capsys)


def _cases() -> list[list[str]]:
    return [shlex.split(c[0]) for c in (*CLI_CASES, *REFUSED, *SURFACE_CASES)]


def test_every_command_has_a_hostile_case() -> None:
    cases = _cases()
    bare = [p.prog.split()[1:] for p in leaves(build_parser())]
    missing = [" ".join(w) for w in bare if not any(c[: len(w)] == w for c in cases)]
    assert not missing, f"commands without a hostile case: {missing}"


def test_every_option_that_takes_a_value_has_a_hostile_case() -> None:
    """An option a user can give a value to (a number, a file, a choice, a text format) is
    attacked at least once, on each command that takes it."""
    cases = _cases()
    missing = []
    for p in leaves(build_parser()):
        words = p.prog.split()[1:]
        mine = [c for c in cases if c[: len(words)] == words]
        for a in p._actions:
            if isinstance(a, argparse._HelpAction) or a.nargs == 0 or not a.option_strings:
                continue
            if not any(flag in c for c in mine for flag in a.option_strings):
                missing.append(f"{p.prog} {a.option_strings[-1]}")
    assert not missing, f"{len(missing)} options without a hostile case: {missing}"
