"""Gait libraries (project issue 12): a small five-link grid built on a LocalCluster, every
gait exact by an independent replay, a build killed mid-way and run again, the lock, bad
files and bad grids.

References: the independent replay of each gait (LSODA on the CRBA dynamics,
:attr:`ballistic.gait.Gait.replay_deviation_q`), the mirror boundary condition, the
thesis's observation that the step's energy rises with the step length (section 5.2.3), and
a clean build of the same grid for the killed one.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from ballistic.library import (
    BuildSettings,
    LibraryError,
    build_lock,
    family,
    gait_key,
    load_gait,
    parse_grid,
    read_library,
    stored_rows,
)
from rotto_dyn.mirror import leg_swapped

GRID = "step_length=0.1:0.3:4, T=0.35:0.5:5"
#: boundary residual of a stored gait [rad] (the solver's tolerance)
RESIDUAL_TOL = 1e-9
#: independent replay (LSODA + CRBA) against the samples [rad] (tests/test_gait.py)
REPLAY_TOL_Q = 3e-8


def _rotto(*args: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "walking.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("library") / "five_link.h5"
    r = _rotto("library", "build", "five_link", "--grid", GRID, "-o", str(path), "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["computed"] == 20 and summary["already_stored"] == 0
    return path


def test_grid_text_becomes_axes() -> None:
    axes = parse_grid("step_length=0.1:0.4:16, T=0.5", family("five_link").parameters)
    assert [a.name for a in axes] == ["step_length", "T"]
    assert axes[0].size == 16 and axes[0].values[0] == 0.1 and axes[0].values[-1] == 0.4
    assert axes[1].values == (0.5,)
    allowed = family("five_link").parameters
    for text, needle in [
        ("speed=1:2:3", "unknown"),
        ("T=0.5:0.4:3", "lo 0.5 > hi 0.4"),
        ("T=0.3:0.5:0", "at least 1"),
        ("T=0.3:0.5", "is not lo:hi:n"),
        ("T=0.3:0.5:2.5", "is not lo:hi:n"),
        ("T=nan", "finite"),
        ("T=0.4, T=0.5", "twice"),
        ("", "empty grid"),
        ("step_length", "name=lo:hi:n"),
    ]:
        with pytest.raises(LibraryError, match=needle):
            parse_grid(text, allowed)


@pytest.mark.slow
def test_every_gait_is_exact_and_the_energy_rises_with_the_step(library: Path) -> None:
    info = read_library(library)
    assert info.family == "five_link" and len(info.rows) == 20
    assert all(r["status"] == "converged" for r in info.rows)
    fam = family("five_link")
    assert info.parameters_hash == fam.parameters_hash
    for r in info.rows:
        point = {k: r[k] for k in fam.parameters}
        assert r["key"] == gait_key(fam, point, BuildSettings())
        g = load_gait(library, r["key"])
        assert g.residual_norm <= RESIDUAL_TOL and r["residual"] <= RESIDUAL_TOL
        assert g.replay_deviation_q <= REPLAY_TOL_Q
        st = g.stance_model()
        np.testing.assert_allclose(g.q[-1], leg_swapped(st, g.q[0]), atol=RESIDUAL_TOL)
        assert g.T == pytest.approx(point["T"])
    # section 5.2.3: at a given step time a longer step takes more energy
    for T in info.grid_values("T"):
        line = sorted((r for r in info.rows if r["T"] == T), key=lambda r: r["step_length"])
        energies = [r["energy"] for r in line]
        assert all(b > a for a, b in zip(energies, energies[1:], strict=False)), (T, energies)
    # the chains were warm-started: only each chain's first point is a cold start
    assert sum(1 for r in info.rows if not r["warm"]) <= 4 + sum(
        1 for r in info.rows if "solved cold" in r.get("message", "")
    )


@pytest.mark.slow
def test_a_killed_build_resumes_without_recomputing(library: Path, tmp_path: Path) -> None:
    path = tmp_path / "killed.h5"
    args = ["library", "build", "five_link", "--grid", GRID, "-o", str(path), "--quiet"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "walking.cli", *args, "--checkpoint", "0.5"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 240
    stored: dict[str, dict] = {}
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.3)
        try:
            stored = stored_rows(path)
        except LibraryError:  # the library is being renamed into place this instant
            continue
        if len(stored) >= 6:
            break
    assert proc.poll() is None, "the build ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    stored = stored_rows(path)  # what survived the kill: library and journal
    assert 6 <= len(stored) < 20
    r = _rotto(*args, "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["already_stored"] == len(stored)
    assert summary["computed"] == 20 - len(stored)
    final = {x["key"]: x for x in read_library(path).rows}
    clean = {x["key"]: x for x in read_library(library).rows}
    assert set(final) == set(clean) and all(x["status"] == "converged" for x in final.values())
    for key in final:
        np.testing.assert_allclose(
            load_gait(path, key).v[0], load_gait(library, key).v[0], atol=1e-8
        )


def test_a_second_build_is_refused_while_one_runs(tmp_path: Path) -> None:
    path = tmp_path / "busy.h5"
    with build_lock(path):
        r = _rotto("library", "build", "five_link", "--grid", "T=0.4", "-o", str(path))
    assert r.returncode == 3 and "being built by another process" in r.stderr, r.stderr
    assert not path.exists()


@pytest.mark.slow
def test_bad_files_and_foreign_libraries_are_refused(library: Path, tmp_path: Path) -> None:
    junk = tmp_path / "junk.h5"
    junk.write_text("not HDF5")
    r = _rotto("library", "info", str(junk))
    assert r.returncode == 3 and "cannot read" in r.stderr
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["format"] = "rotto.gait"
    r = _rotto("library", "info", str(other))
    assert r.returncode == 3 and "not a rotto gait library" in r.stderr
    r = _rotto("library", "build", "five_link", "--grid", "T=0.4", "-o", str(other))
    assert r.returncode == 3 and "not a rotto gait library" in r.stderr
    r = _rotto("library", "build", "five_mass", "--grid", "T=0.4", "-o", str(library))
    assert r.returncode == 3 and "cannot take gaits of five_mass" in r.stderr
    new = str(tmp_path / "new.h5")
    r = _rotto("library", "build", "five_link", "--grid", "step_length=2.0", "-o", new)
    assert r.returncode == 3 and "twice the leg" in r.stderr
    r = _rotto("library", "info", str(library), "--plot", str(tmp_path / "map.png"))
    assert r.returncode == 0 and (tmp_path / "map.png").stat().st_size > 0
    assert "20 converged" in r.stdout


@pytest.mark.slow
def test_a_query_polishes_the_nearest_gait_at_the_exact_point(
    library: Path, tmp_path: Path
) -> None:
    out = tmp_path / "gait.h5"
    r = _rotto(
        "library", "get", str(library), "--step-length", "0.23", "--T", "0.41", "-o", str(out),
        "--json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["status"] == "converged" and summary["residual_norm"] <= RESIDUAL_TOL
    assert 0.0 < summary["distance_grid_steps"] <= 1.0
    from ballistic.gait import Gait

    g = Gait.load(out)
    fam = family("five_link")
    problem = fam.problem({"step_length": 0.23, "T": 0.41})
    np.testing.assert_allclose(g.q[0], problem.q0, atol=1e-12)
    np.testing.assert_allclose(g.q[-1], problem.qT, atol=RESIDUAL_TOL)
    assert g.replay_deviation_q <= REPLAY_TOL_Q
    for args, needle in [
        (("--step-length", "0.5", "--T", "0.4"), "outside the library's grid"),
        (("--step-length", "0.2"), "give T"),
    ]:
        r = _rotto("library", "get", str(library), *args)
        assert r.returncode == 3 and needle in r.stderr, r.stderr


@pytest.mark.slow
def test_exports_hold_the_index_and_the_gaits(library: Path, tmp_path: Path) -> None:
    import csv

    from scipy.io import loadmat

    info = read_library(library)
    rows = {r["key"]: r for r in info.rows}
    for ext in ("csv", "npz", "mat"):
        r = _rotto("library", "export", str(library), "-o", str(tmp_path / f"lib.{ext}"))
        assert r.returncode == 0, r.stderr
    with (tmp_path / "lib.csv").open() as f:
        table = list(csv.DictReader(f))
    assert {t["key"] for t in table} == set(rows)
    for t in table:
        assert float(t["energy"]) == pytest.approx(rows[t["key"]]["energy"], rel=1e-12)
    z = np.load(tmp_path / "lib.npz")
    m = loadmat(tmp_path / "lib.mat")
    for key in list(rows)[:5]:
        g = load_gait(library, key)
        np.testing.assert_array_equal(z[f"g_{key}_q"], g.q)
        np.testing.assert_array_equal(m[f"g_{key}"]["q"][0, 0], g.q)
    r = _rotto("library", "export", str(library), "-o", str(tmp_path / "lib.xlsx"))
    assert r.returncode == 3 and "unknown export format" in r.stderr
    # every gait carries its virtual constraints, and the index their fit error
    g = load_gait(library, next(iter(rows)))
    vc = g.extras["virtual_constraints"]
    assert vc["degree"] == 6 and len(vc["coefficients"]) == len(g.joint_names)
    assert all(np.isfinite(r["bezier_error"]) for r in info.rows)
