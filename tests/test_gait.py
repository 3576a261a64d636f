"""Gaits: the replay of a solved step is ballistic, files round-trip exactly, plots draw.

Reference problem: the five-link biped's 2 degree leg-swap step in T = 0.5 s (section
5.2.1), solved by 4-segment multiple shooting.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest

from ballistic.errors import GaitError
from ballistic.gait import Gait, list_gaits
from ballistic.linear import LinearisedModel
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from rotto_dyn.errors import RottoError
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import load_model
from walking.viz import plots

#: relative energy drift of the replay [-]
ENERGY_TOL = 1e-8
#: replay torques [N m]
TORQUE_TOL = 1e-8
#: boundary conditions of the replay [rad] and swing-foot height at both ends [m]
BOUNDARY_TOL = 1e-9


@pytest.fixture(scope="module")
def solved() -> tuple[StepProblem, BVPResult]:
    st = load_model("five_link").stance("left")
    a = np.radians(2.0)
    q0 = np.array([-a, 0.0, a, a, 0.0])
    p = StepProblem(st, q0, leg_swapped(st, q0), 0.5)
    v0 = LinearisedModel(st).initial_velocity(p.q0, p.qT, p.T)
    res = solve_lm(p, p.pack(v0), ShootingSettings(segments=4))
    assert res.converged, res.message
    return p, res


@pytest.fixture(scope="module")
def gait(solved: tuple[StepProblem, BVPResult]) -> Gait:
    p, res = solved
    return Gait.from_solution(p, res, samples=101, extras={"stage": "five_link 2 deg"})


def test_replay_is_ballistic(gait: Gait, solved: tuple[StepProblem, BVPResult]) -> None:
    p, res = solved
    assert gait.energy_drift() < ENERGY_TOL
    assert gait.max_torque() < TORQUE_TOL
    assert gait.replay_residual < BOUNDARY_TOL
    np.testing.assert_allclose(gait.q[-1], p.qT, atol=BOUNDARY_TOL, rtol=0)
    np.testing.assert_array_equal(gait.q[0], p.q0)
    np.testing.assert_array_equal(gait.v[0], res.v0)
    # a leg swap starts and ends with the swing foot on the ground
    assert abs(gait.swing_foot[0, 2]) < BOUNDARY_TOL
    assert abs(gait.swing_foot[-1, 2]) < BOUNDARY_TOL


def test_metadata(gait: Gait, solved: tuple[StepProblem, BVPResult]) -> None:
    p, res = solved
    st = p.body
    assert gait.model == "five_link" and gait.stance_side == "left"
    assert gait.parameters_hash == load_model("five_link").parameters_hash
    assert gait.joint_names == st.joint_names and gait.locked == {}
    assert gait.converged and gait.solver == res.solver and gait.settings == res.settings
    assert gait.t[0] == 0.0 and gait.t[-1] == gait.T == res.T
    assert gait.q.shape == gait.torque.shape == (101, st.nv) and gait.com.shape == (101, 3)
    assert not gait.q.flags.writeable
    assert gait.stance_model().joint_names == st.joint_names


def test_save_load_round_trip(gait: Gait, tmp_path: Path) -> None:
    path = tmp_path / "gaits.h5"
    group = gait.save(path)
    loaded = Gait.load(path)
    assert loaded == gait
    for key in ("t", "q", "v", "energy", "com", "swing_foot", "torque"):
        a, b = getattr(loaded, key), getattr(gait, key)
        assert a.dtype == b.dtype and np.array_equal(a, b), key
    assert loaded.settings == gait.settings and loaded.extras == gait.extras
    assert loaded.created == gait.created and loaded.package_version == gait.package_version
    with h5py.File(path, "r") as f:  # self-describing
        assert f[group].attrs["format"] == "rotto.gait"
        assert f[group]["torque"].attrs["unit"] == "N m"


def test_two_gaits_in_one_file(gait: Gait, tmp_path: Path) -> None:
    path = tmp_path / "gaits.h5"
    other = replace(gait, name="slow", T=2 * gait.T, t=2 * gait.t)
    gait.save(path)
    other.save(path)
    assert list_gaits(path) == [gait.name, "slow"]
    assert Gait.load(path, "slow") == other
    assert Gait.load(path, gait.name) == gait
    with pytest.raises(GaitError, match="pass group="):
        Gait.load(path)
    with pytest.raises(GaitError, match="already has a group"):
        other.save(path)
    other.save(path, overwrite=True)
    assert list_gaits(path) == [gait.name, "slow"]


def test_missing_group_names_the_available_ones(gait: Gait, tmp_path: Path) -> None:
    path = tmp_path / "gaits.h5"
    gait.save(path, group="a")
    gait.save(path, group="b")
    with pytest.raises(RottoError) as exc:
        Gait.load(path, "c")
    assert "'c'" in str(exc.value) and "['a', 'b']" in str(exc.value)
    with pytest.raises(GaitError, match="cannot read"):
        Gait.load(tmp_path / "absent.h5")


def test_failed_write_leaves_the_file_intact(gait: Gait, tmp_path: Path) -> None:
    path = tmp_path / "gaits.h5"
    gait.save(path)
    before = path.read_bytes()
    bad = replace(gait, name="bad", extras={"solver": object()})
    with pytest.raises(GaitError, match="JSON"):
        bad.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["gaits.h5"]


def test_unconverged_result_is_refused(solved: tuple[StepProblem, BVPResult]) -> None:
    p, res = solved
    failed = replace(res, converged=False, residual_norm=1e-3, message="max_nfev reached")
    with pytest.raises(GaitError, match="did not converge"):
        Gait.from_solution(p, failed)
    kept = Gait.from_solution(p, failed, samples=5, allow_unconverged=True)
    assert not kept.converged


def test_changed_parameters_are_detected(gait: Gait) -> None:
    stale = replace(gait, parameters_hash="0123456789abcdef")
    with pytest.raises(GaitError) as exc:
        stale.stance_model()
    assert "0123456789abcdef" in str(exc.value) and gait.parameters_hash in str(exc.value)


def test_plots_draw(gait: Gait, tmp_path: Path) -> None:
    st = gait.stance_model()
    figures = {
        "joints": plots.joint_angles(gait.t, gait.q, gait.joint_names),
        "phase": plots.phase_portrait(gait.q, gait.v, gait.joint_names),
        "sagittal": plots.stick_figure(st, gait.q[::25], "sagittal"),
        "frontal": plots.stick_figure(st, gait.q[::25], "frontal"),
        "com": plots.com_projection(gait.com, st.sole_polygon()),
        "energy": plots.energy(gait.t, gait.energy),
    }
    for name, fig in figures.items():
        out = tmp_path / f"{name}.png"
        fig.savefig(out, dpi=40)  # small: the test checks drawing, not looks
        assert out.stat().st_size > 0, name
    report = tmp_path / "report.png"
    plots.gait_report(gait, report, dpi=40)
    assert report.stat().st_size > 0
