"""Gait libraries (project issue 12): a small five-link grid built on a LocalCluster, every
gait exact by an independent replay, a build killed mid-way and run again, a worker killed
mid-build, the lock, bad files and bad grids, queries (polished and interpolated) and a
library of ROTTO's sagittal steps.

References: the independent replay of each gait (LSODA on the CRBA dynamics,
:attr:`ballistic.gait.Gait.replay_deviation_q`), the mirror boundary condition, the
thesis's observation that the step's energy rises with the step length (section 5.2.3), and
a clean build of the same grid for the killed one.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import rotto_here

from ballistic.library import (
    BuildSettings,
    Library,
    LibraryError,
    build_lock,
    family,
    gait_key,
    load_gait,
    move_states,
    node_states,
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
    """The command in its own process: the builds, which the tests kill or lock (the
    commands that read, export, query or refuse run in this one: :func:`conftest.rotto_here`)."""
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
    """Mutations caught: a refused build that removes the lock of the build it was refused by,
    or a build that leaves its lock file behind."""
    path = tmp_path / "busy.h5"
    lock = tmp_path / "busy.h5.lock"
    with build_lock(path):
        r = _rotto("library", "build", "five_link", "--grid", "T=0.4", "-o", str(path))
        assert lock.exists()  # the holder's, left alone by the refused build
    assert r.returncode == 3 and f"being built by process {os.getpid()}" in r.stderr, r.stderr
    assert not path.exists() and not lock.exists()


@pytest.mark.slow
def test_bad_files_and_foreign_libraries_are_refused(library: Path, tmp_path: Path) -> None:
    junk = tmp_path / "junk.h5"
    junk.write_text("not HDF5")
    r = rotto_here("library", "info", str(junk))
    assert r.returncode == 3 and "cannot read" in r.stderr
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["format"] = "rotto.gait"
    r = rotto_here("library", "info", str(other))
    assert r.returncode == 3 and "not a rotto gait library" in r.stderr
    r = rotto_here("library", "build", "five_link", "--grid", "T=0.4", "-o", str(other))
    assert r.returncode == 3 and "is a rotto.gait file" in r.stderr
    r = rotto_here("library", "build", "five_mass", "--grid", "T=0.4", "-o", str(library))
    assert r.returncode == 3 and "cannot take gaits of five_mass" in r.stderr
    new = str(tmp_path / "new.h5")
    r = rotto_here("library", "build", "five_link", "--grid", "step_length=2.0", "-o", new)
    assert r.returncode == 3 and "twice the leg" in r.stderr
    r = rotto_here("library", "info", str(library), "--plot", str(tmp_path / "map.png"))
    assert r.returncode == 0 and (tmp_path / "map.png").stat().st_size > 0
    assert "20 converged" in r.stdout


@pytest.mark.slow
def test_a_query_polishes_the_nearest_gait_at_the_exact_point(
    library: Path, tmp_path: Path
) -> None:
    out = tmp_path / "gait.h5"
    r = rotto_here(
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
        r = rotto_here("library", "get", str(library), *args)
        assert r.returncode == 3 and needle in r.stderr, r.stderr


@pytest.mark.slow
def test_exports_hold_the_index_and_the_gaits(library: Path, tmp_path: Path) -> None:
    import csv

    from scipy.io import loadmat

    info = read_library(library)
    rows = {r["key"]: r for r in info.rows}
    for ext in ("csv", "npz", "mat"):
        r = rotto_here("library", "export", str(library), "-o", str(tmp_path / f"lib.{ext}"))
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
    r = rotto_here("library", "export", str(library), "-o", str(tmp_path / "lib.xlsx"))
    assert r.returncode == 3 and "unknown export format" in r.stderr
    # every gait carries its virtual constraints, and the index their fit error
    g = load_gait(library, next(iter(rows)))
    vc = g.extras["virtual_constraints"]
    assert vc["degree"] == 6 and len(vc["coefficients"]) == len(g.joint_names)
    assert all(np.isfinite(r["bezier_error"]) for r in info.rows)


@pytest.mark.slow
def test_killing_a_worker_mid_build_loses_nothing(library: Path, tmp_path: Path) -> None:
    import psutil

    path = tmp_path / "worker_killed.h5"
    proc = subprocess.Popen(
        [sys.executable, "-m", "walking.cli", "library", "build", "five_link", "--grid", GRID,
         "-o", str(path), "--quiet", "--json", "--workers", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 240
    killed = None
    while time.monotonic() < deadline and proc.poll() is None and killed is None:
        time.sleep(0.3)
        try:
            if len(stored_rows(path)) < 3:
                continue
        except LibraryError:
            continue
        # the LocalCluster's workers are spawned children of the build (its nannies stay in
        # the build's own process)
        workers = [
            c
            for c in psutil.Process(proc.pid).children(recursive=True)
            if "spawn_main" in " ".join(c.cmdline()) or "forkserver" in " ".join(c.cmdline())
        ]
        if workers:
            killed = workers[0].pid
            workers[0].send_signal(signal.SIGKILL)
    assert killed is not None, "no worker process was found to kill before the build ended"
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert not psutil.pid_exists(killed) or psutil.Process(killed).status() == "zombie"
    summary = json.loads(out)
    assert summary["computed"] == 20 and summary["statuses"] == {"converged": 20}, summary
    final = {x["key"]: x for x in read_library(path).rows}
    clean = {x["key"]: x for x in read_library(library).rows}
    assert set(final) == set(clean)
    for key in final:
        np.testing.assert_allclose(
            load_gait(path, key).v[0], load_gait(library, key).v[0], atol=1e-8
        )


#: a point inside a cell of GRID (spacing 0.2/3 m x 0.0375 s)
INSIDE = {"step_length": 0.23, "T": 0.41}


@pytest.mark.slow
def test_lookup_and_interpolation_in_a_grid_cell(library: Path) -> None:
    lib = Library(library)
    rng = np.random.default_rng(12)
    rows = read_library(library).rows
    sl, T = lib.values["step_length"], lib.values["T"]
    for _ in range(20):  # the cached lookup agrees with a search of every row
        x = {"step_length": rng.uniform(sl[0], sl[-1]), "T": rng.uniform(T[0], T[-1])}
        full = lib.full_point(x)
        brute = min(
            rows,
            key=lambda r: (
                ((r["step_length"] - x["step_length"]) / np.diff(sl).min()) ** 2
                + ((r["T"] - x["T"]) / np.diff(T).min()) ** 2
            ),
        )
        assert lib.lookup(full)["key"] == brute["key"]
    full = lib.full_point(INSIDE)
    corners = lib.cell(full)
    # multilinear weights: the products of the two axes' linear weights
    i, j = np.searchsorted(sl, INSIDE["step_length"]) - 1, np.searchsorted(T, INSIDE["T"]) - 1
    ws = (INSIDE["step_length"] - sl[i]) / (sl[i + 1] - sl[i])
    wt = (INSIDE["T"] - T[j]) / (T[j + 1] - T[j])
    expected = {
        (sl[i], T[j]): (1 - ws) * (1 - wt), (sl[i + 1], T[j]): ws * (1 - wt),
        (sl[i], T[j + 1]): (1 - ws) * wt, (sl[i + 1], T[j + 1]): ws * wt,
    }  # fmt: skip
    assert len(corners) == 4
    for row, w in corners:
        assert w == pytest.approx(expected[(row["step_length"], row["T"])], rel=1e-12)
    exact = lib.query(INSIDE)
    assert exact.entry.status == "converged" and exact.entry.residual_norm <= RESIDUAL_TOL
    e = exact.entry.gait
    assert e is not None and e.replay_deviation_q <= REPLAY_TOL_Q
    interp = lib.query(INSIDE, interpolate=True)
    g = interp.entry.gait
    assert interp.entry.status == "interpolated" and g is not None and not g.converged
    problem = lib.family.problem(full)
    np.testing.assert_allclose(g.q[0], problem.q0, atol=1e-12)
    np.testing.assert_allclose(g.q[-1], problem.qT, atol=RESIDUAL_TOL)
    # a blend is not ballistic, and says so: its replay misses, it needs torque
    assert g.replay_residual > 1e3 * RESIDUAL_TOL and g.max_torque() > 1e-3
    # ... but it is closer to the exact gait than the nearest stored gait moved there
    near = exact.nearest
    old = lib.family.problem({k: near[k] for k in lib.names})
    moved = move_states(old, problem, np.hstack([lib.gait(near["key"]).q, lib.gait(near["key"]).v]))
    err_blend = float(np.max(np.abs(g.q - e.q)))
    err_nearest = float(np.max(np.abs(moved[:, : problem.n] - e.q)))
    assert err_blend < 0.5 * err_nearest, (err_blend, err_nearest)
    # at a grid point the blend is the stored gait
    row = rows[7]
    at = lib.query({k: row[k] for k in ("step_length", "T")}, interpolate=True)
    assert at.entry.gait is not None
    np.testing.assert_allclose(at.entry.gait.q, load_gait(library, row["key"]).q, atol=1e-12)
    r = rotto_here(
        "library", "get", str(library), "--step-length", "0.23", "--T", "0.41", "--interpolate",
        "--json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["status"] == "interpolated" and len(summary["corners"]) == 4
    assert summary["residual_norm"] == pytest.approx(g.replay_residual, rel=1e-6)


def test_node_states_are_the_samples_at_the_nodes() -> None:
    from ballistic.gait import Gait
    from ballistic.solve import SolveSettings, solve_step

    p = family("five_link").problem({"step_length": 0.2, "T": 0.4})
    res = solve_step(p, "auto", SolveSettings(segments=4))
    g = Gait.from_solution(p, res, samples=201)
    x = node_states(g, 4)
    for k, i in enumerate((0, 50, 100, 150, 200)):
        np.testing.assert_allclose(x[k], np.concatenate([g.q[i], g.v[i]]), atol=1e-13)
    # moved to the same problem they stay; moved to a neighbour they meet its boundaries
    np.testing.assert_allclose(move_states(p, p, x), x, atol=1e-15)
    q = family("five_link").problem({"step_length": 0.22, "T": 0.43})
    m = move_states(p, q, x)
    np.testing.assert_allclose(m[0, : q.n], q.q0, atol=1e-15)
    # (the gait's own end is q(T) of its replay, within its residual of p.qT)
    np.testing.assert_allclose(m[-1, : q.n], q.qT, atol=RESIDUAL_TOL)


@pytest.mark.slow
def test_a_library_of_rotto_sagittal_steps(tmp_path: Path) -> None:
    import yourdfpy

    from rotto_dyn.params import urdf_dir

    urdf = yourdfpy.URDF.load(str(urdf_dir() / "rotto.urdf"), load_meshes=False)
    knee_limits = {
        j: (urdf.joint_map[j].limit.lower, urdf.joint_map[j].limit.upper)
        for j in ("left_knee_pitch", "right_knee_pitch")
    }
    path = tmp_path / "rotto.h5"
    r = _rotto(
        "library", "build", "rotto", "--grid", "step_length=0.1:0.14:3, T=0.33:0.37:2",
        "-o", str(path), "--json", "--workers", "1",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    info = read_library(path)
    assert info.model == "rotto" and len(info.rows) == 6
    assert all(x["status"] == "converged" for x in info.rows), info.rows
    for x in info.rows:
        g = load_gait(path, x["key"])
        assert g.residual_norm <= RESIDUAL_TOL and g.replay_deviation_q <= REPLAY_TOL_Q
        st = g.stance_model()
        np.testing.assert_allclose(g.q[-1], leg_swapped(st, g.q[0]), atol=RESIDUAL_TOL)
        # what the robot can do: its knees within the URDF's limits (read here from the
        # file; the stance chain runs from the foot up, which flips the stance knee's sign),
        # its swing sole off the ground
        assert x["worst_margin"] > 0.0 and x["clearance"] > 0.0
        stance_knee = -g.q[:, g.joint_names.index("left_knee_pitch")]
        swing_knee = g.q[:, g.joint_names.index("right_knee_pitch")]
        for knee, joint in ((stance_knee, "left_knee_pitch"), (swing_knee, "right_knee_pitch")):
            lo, hi = knee_limits[joint]
            assert np.all(knee > lo) and np.all(knee < hi), (joint, knee.min(), knee.max())
    # a longer step at the same step time takes more energy (section 5.2.3)
    for T in info.grid_values("T"):
        line = sorted((x for x in info.rows if x["T"] == T), key=lambda x: x["step_length"])
        assert all(b["energy"] > a["energy"] for a, b in zip(line, line[1:], strict=False))
