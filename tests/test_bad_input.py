"""Bad input ends within seconds with a non-zero exit and a one-line message, or with a
correct result; nothing on disk is lost or half-written.

Each CLI case runs ``rotto`` in-process and asserts the exit code (2: usage, 3: bad input;
README "Exit codes"), a message on one line with no traceback, the time bound, and that the
folder holding every input and output file is unchanged (names, sizes, contents) unless the
case is meant to write. API cases assert the RottoError subclass and its message.
"""

from __future__ import annotations

import hashlib
import math
import resource
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from ballistic import ProblemError, ShootingSettings, SolveSettings, StepProblem, solve_step
from rotto_dyn import (
    ImpactError,
    ImpactMap,
    Mode,
    OutputError,
    RottoError,
    SimulationError,
    SimulationSettings,
    ViewerError,
    leg_swapped,
    load_model,
    simulate,
)
from rotto_dyn.files import check_output
from walking import ControllerError, StepSchedule
from walking.cli import main
from walking.viz import Motion

#: every case ends within this [s] (the solves that are meant to run stop at their budget)
TIME_BOUND_S = 20.0
FIVE_LINK_Q0 = "0 -12 12 -12 12"  # the thesis's step, absolute angles [deg]


def _snapshot(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        if p.is_file()
        else "dir"
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with a gait file, a simulation log, a junk file and a subfolder."""
    d = tmp_path_factory.mktemp("inputs")
    argv = ["ballistic", "solve", "--absolute", "--q0", FIVE_LINK_Q0, "-o", str(d / "gait.h5")]
    assert main(argv) == 0
    assert main(["simulate", "vlp-swing", "--short", "--save-log", str(d / "log.h5")]) == 0
    (d / "junk.h5").write_text("not an HDF5 file")
    (d / "folder").mkdir()
    return d


# (argv with {d} for the folder, exit code, a fragment of the message)
CLI_CASES: list[tuple[str, int, str]] = [
    # numbers
    ("ballistic solve --T inf --q0 '0 0 0 0 0'", 2, "finite"),
    ("ballistic solve --T nan --q0 '0 0 0 0 0'", 2, "finite"),
    ("ballistic solve --T -1 --q0 '0 0 0 0 0'", 2, "outside"),
    ("ballistic solve --T 0 --q0 '0 0 0 0 0'", 2, "outside"),
    ("ballistic solve --T 1e6 --q0 '0 0 0 0 0'", 2, "outside"),
    ("ballistic solve --T abc --q0 '0 0 0 0 0'", 2, "not a number"),
    ("ballistic solve --q0 '0 0 0 0 100000'", 3, "within +-360 deg"),
    ("ballistic solve --q0 'nan 0 0 0 0'", 3, "finite"),
    ("ballistic solve --q0 'inf 0 0 0 0'", 3, "finite"),
    ("ballistic solve --q0 'a b c d e'", 3, "numbers in degrees"),
    ("ballistic solve --q0 '0 1 2'", 3, "expected 5 angles"),
    ("ballistic solve --q0 ''", 3, "expected 5 angles"),
    ("ballistic solve --step-length 4", 3, "no posture with both feet on the ground"),
    ("ballistic solve --q0 '0 0 0 0 0' --segments 0", 2, "outside"),
    ("ballistic solve --q0 '0 0 0 0 0' --segments 100000", 2, "outside"),
    ("ballistic solve --q0 '0 0 0 0 0' --segments -5", 2, "outside"),
    ("ballistic solve --q0 '0 0 0 0 0' --segments 2.5", 2, "whole number"),
    ("ballistic solve --q0 '0 0 0 0 0' --max-nfev 0", 2, "outside"),
    ("ballistic solve --q0 '0 0 0 0 0' --max-nfev 1e9", 2, "whole number"),
    ("ballistic solve --q0 '0 0 0 0 0' --timeout 0", 2, "outside"),
    ("ballistic solve --q0 '0 0 0 0 0' --timeout nan", 2, "finite"),
    ("ballistic solve --model nope --q0 0", 3, "unknown model"),
    ("ballistic solve --model vlp --q0 '0 0'", 3, "no feet"),
    ("ballistic solve --model rotto --dofs 6 --q0 0", 3, "has no ladder stage '6'"),
    ("ballistic solve --side middle --q0 '0 0 0 0 0'", 2, "invalid choice"),
    ("ballistic solve --absolute --model compass --q0 '0 0'", 3, "--absolute"),
    # postures the robot cannot take
    ("ballistic solve --q0 '-30 0 0 30 0' --qT '-30 0 0 30 0'", 3, "below the ground"),
    ("ballistic solve --q0 '180 0 0 0 0'", 3, "not above the ground"),
    ("ballistic solve --model rotto --dofs 5 --q0 '0 30 0 0 0'", 3, "outside its limits"),
    # feasibility options
    (f"ballistic solve --absolute --q0 '{FIVE_LINK_Q0}' --contact", 3, "pass both"),
    (f"ballistic solve --absolute --q0 '{FIVE_LINK_Q0}' --feasible --solver lm", 3, "IPOPT"),
    ("ballistic solve --bent-knee 7 26", 3, "--model rotto --dofs"),
    ("ballistic solve --model rotto --dofs 5 --bent-knee 7 26 --q0 '0 0 0 0 0'", 3, "leave out"),
    ("ballistic solve --model rotto --dofs 5 --bent-knee 7 99", 2, "outside [-60, 60]"),
    # outputs, checked before any work
    (
        f"ballistic solve --absolute --q0 '{FIVE_LINK_Q0}' -o {{d}}/no/such/x.h5",
        3,
        "does not exist",
    ),
    (f"ballistic solve --absolute --q0 '{FIVE_LINK_Q0}' -o {{d}}/folder", 3, "is a folder"),
    (f"ballistic solve --absolute --q0 '{FIVE_LINK_Q0}' -o {{d}}/log.h5", 3, "rotto.simlog"),
    (
        f"ballistic solve --absolute --q0 '{FIVE_LINK_Q0}' -o {{d}}/junk.h5",
        3,
        "a file rotto does not know",
    ),
    (f"ballistic solve --absolute --q0 '{FIVE_LINK_Q0}' -o {{d}}/gait.h5", 3, "--force"),
    ("ballistic ladder -o {d}/gait.h5", 3, "is a file"),
    # files to read
    ("gait show {d}/log.h5", 3, "no gaits in"),
    ("gait show {d}/junk.h5", 3, "cannot read"),
    ("gait show {d}/missing.h5", 3, "no such file"),
    ("gait show {d}/gait.h5 --group nope", 3, "has no gait 'nope'"),
    ("gait show {d}/gait.h5 --plot {d}/no/such/x.png", 3, "does not exist"),
    ("gait show {d}/gait.h5 --plot {d}/x.bmp", 2, "a figure file ends in"),
    ("log show {d}/gait.h5", 3, "simulation log"),
    ("log show {d}/missing.h5", 3, "{d}/missing.h5"),
    ("log show {d}/junk.h5", 3, "{d}/junk.h5"),
    # scenarios
    ("simulate nope", 3, "unknown scenario 'nope'"),
    ("simulate vlp-swing --all", 2, "not allowed with"),
    ("simulate", 2, "one of the arguments"),
    ("simulate vlp-swing --short --save-log {d}/gait.h5", 3, "rotto.gait"),
    ("simulate vlp-swing --short --save-log {d}/no/such/x.h5", 3, "does not exist"),
    ("simulate vlp-swing --short --save-log {d}/folder", 3, "is a folder"),
    ("simulate vlp-swing --short --plot {d}/no/such/x.png", 3, "does not exist"),
    ("simulate vlp-swing --short --plot {d}/x.txt", 2, "a figure file ends in"),
    # the viewer
    ("export-html {d}/gait.h5 -o {d}/x.html --fps 1e9", 2, "outside"),
    ("export-html {d}/gait.h5 -o {d}/x.html --fps 0", 2, "outside"),
    ("export-html {d}/gait.h5 -o {d}/x.html --fps nan", 2, "finite"),
    ("export-html {d}/gait.h5 -o {d}/x.html --duration 1e6", 2, "outside"),
    ("export-html {d}/gait.h5 -o {d}/x.html --duration -1", 2, "outside"),
    ("export-html {d}/gait.h5 -o {d}/x.html --duration 600 --fps 240", 3, "frames are sampled"),
    ("export-html {d}/gait.h5 -o {d}/no/such/x.html", 3, "does not exist"),
    ("export-html {d}/gait.h5 -o {d}/folder", 3, "is a folder"),
    ("export-html {d}/missing.h5 -o {d}/x.html", 3, "no such file"),
    ("export-html {d}/junk.h5 -o {d}/x.html", 3, "neither a gait file nor a simulation log"),
    ("export-html {d}/gait.h5 -o {d}/x.html --view top", 2, "invalid choice"),
    ("export-html {d}/gait.h5", 2, "required"),
    ("view {d}/gait.h5 --serve nan --no-open", 2, "finite"),
    ("view {d}/gait.h5 --serve -1 --no-open", 2, "outside"),
    ("view {d}/missing.h5 --no-open", 3, "no such file"),
    # checks and references
    ("check --states -5", 2, "outside"),
    ("check --states 0", 2, "outside"),
    ("check --states 1e9", 2, "whole number"),
    ("reference frontal --jobs 0", 2, "outside"),
    ("reference frontal --reading nope", 3, "nope"),
    ("urdf --bogus", 2, "unrecognized arguments"),
    ("models extra", 2, "unrecognized arguments"),
    ("nosuchcommand", 2, "invalid choice"),
]


def run_case(
    folder: Path, line: str, code: int, needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Run one case of a table in-process: its exit code, one line with ``error:`` holding
    ``needle`` and no traceback, within :data:`TIME_BOUND_S`, ``folder`` unchanged."""
    import shlex

    argv = shlex.split(line.replace("{d}", str(folder)))
    before = _snapshot(folder)
    t0 = time.perf_counter()
    try:
        got = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        got = int(exc.code or 0)
    wall = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert got == code, err
    assert wall < TIME_BOUND_S
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if "error:" in ln]
    assert len(lines) == 1, err
    assert needle.replace("{d}", str(folder)) in lines[0], lines[0]
    assert _snapshot(folder) == before


@pytest.mark.parametrize("line,code,needle", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_bad_input(
    files: Path, line: str, code: int, needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run_case(files, line, code, needle, capsys)


def test_an_existing_gait_is_replaced_only_with_force(files: Path, tmp_path: Path) -> None:
    target = tmp_path / "gait.h5"
    shutil.copy(files / "gait.h5", target)
    argv = ["ballistic", "solve", "--absolute", "--q0", FIVE_LINK_Q0, "-o", str(target)]
    assert main(argv) == 3
    assert main([*argv, "--force"]) == 0
    assert main(["gait", "show", str(target)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gait.h5"]  # no temporary left


def test_the_frame_cap_holds_under_a_memory_limit(files: Path, tmp_path: Path) -> None:
    """The frame count is refused before anything is sampled: under a 3 GiB address-space
    cap (importing everything takes about 1 GiB of it) the run ends with the message, not
    a MemoryError or the kernel's kill."""
    cap = 3 * 1024**3

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    out = tmp_path / "x.html"
    args = ["export-html", str(files / "gait.h5"), "-o", str(out), "--duration", "600"]
    r = subprocess.run(
        [sys.executable, "-m", "walking.cli", *args, "--fps", "240"],
        capture_output=True,
        text=True,
        preexec_fn=limit,
        timeout=120,
    )
    assert r.returncode == 3, r.stderr
    assert "frames are sampled" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


# ---------------------------------------------------------------------------- the API
def _five_link() -> tuple[object, np.ndarray]:
    st = load_model("five_link").stance("left")
    return st, np.radians([-12.0, 0.0, 12.0, 12.0, 0.0])


def _step(**kw: object) -> StepProblem:
    st, q0 = _five_link()
    args: dict[str, object] = {"q0": q0, "qT": leg_swapped(st, q0), "T": 0.5}  # type: ignore[arg-type]
    args.update(kw)
    return StepProblem(st, **args)  # type: ignore[arg-type]


def _impact_in_the_air() -> None:
    st = load_model("five_link").stance("left")
    q = np.radians([0.0, 0.0, 0.0, 0.0, -60.0])  # swing knee bent: the foot 12.5 cm up
    ImpactMap(st)(q, np.zeros(st.nv))


def _blow_up() -> None:
    body = load_model("double_pendulum")
    mode = Mode("m", body, external=lambda t, q, v: np.full(body.nv, 1e9))
    log = simulate({"m": mode}, "m", np.zeros(2), np.zeros(2), 10.0)
    raise SimulationError(f"status {log.status}: {log.message}")


API_CASES: list[tuple[str, Callable[[], object], type[RottoError], str]] = [
    ("T inf", lambda: _step(T=math.inf), ProblemError, "must be in (0, 10]"),
    ("T nan", lambda: _step(T=math.nan), ProblemError, "must be in (0, 10]"),
    ("q0 nan", lambda: _step(q0=np.full(5, np.nan)), ProblemError, "finite"),
    ("q0 huge", lambda: _step(q0=np.full(5, 1e5)), ProblemError, "within"),
    ("q0 short", lambda: _step(q0=np.zeros(4)), ProblemError, "shape"),
    ("v0_fixed inf", lambda: _step(v0_fixed=np.full(5, np.inf)), ProblemError, "finite"),
    (
        "swing foot under the ground",
        lambda: _step(q0=np.radians([-30.0, 0, 0, 30.0, 0])),
        ProblemError,
        "below the ground",
    ),
    ("max_nfev 0", lambda: ShootingSettings(max_nfev=0), ProblemError, "max_nfev"),
    ("segments huge", lambda: ShootingSettings(segments=100_000), ProblemError, "segments"),
    ("timeout 0", lambda: ShootingSettings(timeout_s=0.0), ProblemError, "timeout_s"),
    ("impact in the air", _impact_in_the_air, ImpactError, "from the ground"),
    (
        "simulate t_end inf",
        lambda: simulate(
            {"m": Mode("m", load_model("vlp"))}, "m", np.zeros(2), np.zeros(2), math.inf
        ),
        SimulationError,
        "t_end",
    ),
    (
        "simulate nan state",
        lambda: simulate({"m": Mode("m", load_model("vlp"))}, "m", [np.nan, 0.0], [0.0, 0.0], 1.0),
        SimulationError,
        "non-finite",
    ),
    ("dt_log 0", lambda: SimulationSettings(dt_log=0.0), SimulationError, "dt_log"),
    ("blow-up", _blow_up, SimulationError, "status diverged"),
    (
        "schedule times",
        lambda: StepSchedule((1.0, 2.0), (0.0, 0.0)),
        ControllerError,
        "must start at 0 and increase",
    ),
    ("output is a folder", lambda: check_output(Path("/tmp")), OutputError, "is a folder"),
    (
        "too many frames",
        lambda: Motion("five_link", np.array([0.0, 1e4]), np.zeros((2, 11))).frame_indices(30.0),
        ViewerError,
        "frames are sampled",
    ),
]


@pytest.mark.parametrize("name,call,error,needle", API_CASES, ids=[c[0] for c in API_CASES])
def test_api_bad_input(
    name: str, call: Callable[[], object], error: type[RottoError], needle: str
) -> None:
    t0 = time.perf_counter()
    with pytest.raises(error) as exc:
        call()
    assert time.perf_counter() - t0 < TIME_BOUND_S
    assert needle in str(exc.value)
    assert "\n" not in str(exc.value)


def test_python_lists_work_where_arrays_do() -> None:
    st, q0 = _five_link()
    p = StepProblem(st, list(q0), list(leg_swapped(st, q0)), 0.5)  # type: ignore[arg-type]
    assert isinstance(p.q0, np.ndarray)
    zero = [0.0] * st.nv
    np.testing.assert_allclose(st.rnea(list(q0), zero, zero), st.rnea(q0, np.zeros(5), np.zeros(5)))


def test_a_solve_over_its_budget_stops_and_says_so() -> None:
    t0 = time.perf_counter()
    res = solve_step(_step(), "ms", SolveSettings(timeout_s=0.05))
    assert time.perf_counter() - t0 < TIME_BOUND_S
    assert not res.converged
    assert "time budget" in res.message


# ---------------------------------------------------------------------------- fuzzing
def _fuzz_text(valid: object = None) -> object:
    """Numbers as a user types them: any float (nan, inf, huge), any integer, oddities,
    and (half the time, when given) values from the range that works."""
    from hypothesis import strategies as st

    floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
    special = st.sampled_from(["nan", "inf", "-inf", "1e309", "-0", "0x10", "", "1,5", "abc"])
    wild = st.one_of(floats.map(repr), st.integers(-(10**12), 10**12).map(str), special)
    if valid is None:
        return wild
    return st.one_of(wild, valid.map(str))  # type: ignore[attr-defined]


def _fuzz_settings(examples: int) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """Reproducible hypothesis settings: derandomized, ``examples`` runs, no deadline."""
    from hypothesis import HealthCheck, settings

    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.function_scoped_fixture],
    )


def _run_fuzzed(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    t0 = time.perf_counter()
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    assert time.perf_counter() - t0 < TIME_BOUND_S
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert code in (0, 1, 2, 3), err
    if code in (2, 3):
        assert len([ln for ln in err.splitlines() if "error:" in ln]) == 1, err
    return code, err


def test_fuzzed_viewer_numbers_give_a_page_or_a_clear_error(
    files: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hypothesis import example, given
    from hypothesis import strategies as st

    out = tmp_path / "x.html"

    @_fuzz_settings(40)
    @given(
        fps=_fuzz_text(st.floats(0.5, 60.0)),
        duration=_fuzz_text(st.floats(0.1, 3.0)),
    )  # type: ignore[arg-type]
    @example(fps="30", duration="1.0")
    @example(fps="240", duration="600")
    def run(fps: str, duration: str) -> None:
        out.unlink(missing_ok=True)
        argv = ["export-html", str(files / "gait.h5"), "-o", str(out)]
        code, _ = _run_fuzzed([*argv, "--fps", fps, "--duration", duration], capsys)
        if code == 0:
            assert out.stat().st_size > 100_000  # Meshcat's viewer alone is 0.85 MB
        else:
            assert not out.exists()
        assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["x.html"])

    run()


def test_fuzzed_solver_numbers_give_a_result_or_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hypothesis import example, given
    from hypothesis import strategies as st

    out = tmp_path / "step.h5"

    @_fuzz_settings(25)
    @given(
        T=_fuzz_text(st.floats(0.05, 1.0)),
        segments=_fuzz_text(st.integers(1, 8)),
        nfev=_fuzz_text(st.integers(1, 4)),
    )  # type: ignore[arg-type]
    @example(T="0.5", segments="4", nfev="3")
    @example(T="0.05", segments="1", nfev="1")
    def run(T: str, segments: str, nfev: str) -> None:
        out.unlink(missing_ok=True)
        argv = ["ballistic", "solve", "--solver", "ms", "--absolute", "--q0", FIVE_LINK_Q0]
        argv += ["--T", T, "--segments", segments, "--max-nfev", nfev, "--timeout", "3"]
        code, _ = _run_fuzzed([*argv, "-o", str(out), "--force"], capsys)
        seen.append(code)
        # a solve either converged and wrote a gait, or wrote nothing
        assert out.exists() == (code == 0)

    seen: list[int] = []
    run()
    assert 1 in seen and 2 in seen  # solves that ran, and numbers refused


def test_the_api_never_turns_one_kind_of_file_into_another(files: Path, tmp_path: Path) -> None:
    from ballistic import Gait
    from rotto_dyn import load_log, save_log

    for name in ("gait.h5", "log.h5"):
        shutil.copy(files / name, tmp_path / name)
    before = _snapshot(tmp_path)
    gait = Gait.load(tmp_path / "gait.h5")
    log = load_log(tmp_path / "log.h5").log
    with pytest.raises(OutputError, match="rotto.simlog"):
        gait.save(tmp_path / "log.h5", group="other")
    with pytest.raises(OutputError, match="rotto.gait"):
        save_log(tmp_path / "gait.h5", log)
    assert _snapshot(tmp_path) == before
