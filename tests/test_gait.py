"""Gaits: the replay of a solved step is ballistic, its checks fail on motions that are not,
files round-trip exactly (version-1 files still load), plots draw.

Reference problem: the five-link biped's 2 degree leg-swap step in T = 0.5 s (section
5.2.1), solved by 4-segment multiple shooting. Its joints are [left_foot_pivot,
left_knee_pitch, left_hip_pitch, right_hip_pitch, right_knee_pitch].
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from ballistic.errors import GaitError
from ballistic.gait import FORMAT_VERSION, Gait, list_gaits
from ballistic.linear import LinearisedModel
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from rotto_dyn.errors import RottoError
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import load_model
from walking.viz import plots

#: relative energy drift of the replay [-]
ENERGY_TOL = 1e-8
#: boundary conditions of the replay [rad] and swing-foot height at both ends [m]
BOUNDARY_TOL = 1e-9
#: independent replay (LSODA on CRBA + RNEA) against the samples (DOP853 on ABA at
#: rtol 1e-12) [rad], [rad/s]. Measured 9.5e-9 rad, 3.0e-7 rad/s at T: the samples are
#: 6.8e-9 rad off a DOP853 replay at rtol 2.3e-14 (which Radau confirms to 2e-10), LSODA
#: 2.7e-9; the step amplifies a change of v(0) about 1e3 times by T
REPLAY_TOL_Q = 3e-8
REPLAY_TOL_V = 1e-6
#: torque the 101 samples (h = 5 ms) need [N m]: the central differences' error
#: ``M h^2 q^(4) / 12 + ...``, measured 2.4e-4 N m against gravity torques up to 2 N m
REQUIRED_TORQUE_TOL = 5e-4
#: the same extrapolated to h -> 0 from 101 and 201 samples (Richardson) [N m]: measured 2.4e-8
EXTRAPOLATED_TORQUE_TOL = 1e-7
#: second order: doubling the samples divides the required torque by 4 within this (relative)
ORDER_RTOL = 0.1
#: a non-ballistic "gait": constant torque [N m] on the stance hip, over [0, T] [s]
APPLIED_TORQUE, APPLIED_T = 0.01, 0.25
#: its required torque equals the applied one within this [N m] (its differencing error,
#: measured 1.2e-3: the motion is faster than the step's)
APPLIED_TORQUE_TOL = 2e-3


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


def with_samples(gait: Gait, t: np.ndarray, q: np.ndarray, v: np.ndarray) -> Gait:
    """``gait`` with other samples of as many times, its checks measured on them (its
    ``energy``, ``com`` and ``swing_foot`` are kept)."""
    return replace(gait, T=float(t[-1]), t=t, q=q, v=v).remeasure()


def motion(
    gait: Gait, tau: np.ndarray, T: float, model: pin.Model | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``t, q, v`` of the motion from the gait's ``q(0), v(0)`` under the constant torques
    ``tau``, by the solvers' own integrator (DOP853 on ABA), on as many samples."""
    st = gait.stance_model()
    model = model or st.model
    data, n = model.createData(), st.nv
    t = np.linspace(0.0, T, gait.t.size)

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[n:], pin.aba(model, data, x[:n], x[n:], tau)])

    x0 = np.concatenate([gait.q[0], gait.v[0]])
    sol = solve_ivp(f, (0.0, T), x0, "DOP853", t_eval=t, rtol=1e-12, atol=1e-12)
    assert sol.status == 0, sol.message
    return t, sol.y[:n].T, sol.y[n:].T


def test_replay_is_ballistic(gait: Gait, solved: tuple[StepProblem, BVPResult]) -> None:
    p, res = solved
    assert gait.energy_drift() < ENERGY_TOL
    assert gait.replay_residual < BOUNDARY_TOL
    assert gait.replay_deviation_q < REPLAY_TOL_Q and gait.replay_deviation_v < REPLAY_TOL_V
    assert gait.max_torque() < REQUIRED_TORQUE_TOL and gait.fd_step == pytest.approx(0.005)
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
    assert gait.q.shape == (101, st.nv) and gait.com.shape == (101, 3)
    assert gait.required_torque.shape == (99, st.nv)
    assert not gait.q.flags.writeable
    assert gait.stance_model().joint_names == st.joint_names


def test_required_torque_is_a_second_order_difference_error(
    gait: Gait, solved: tuple[StepProblem, BVPResult]
) -> None:
    """Ballistic: the torque the samples need is the differencing error alone, O(h^2), and
    vanishes when extrapolated to h -> 0; the independent replay does not depend on h."""
    fine = Gait.from_solution(*solved, samples=2 * gait.t.size - 1)
    assert np.array_equal(fine.t[2:-1:2], gait.t[1:-1])
    ratio = gait.max_torque() / fine.max_torque()
    assert abs(ratio / 4.0 - 1.0) < ORDER_RTOL, ratio
    extrapolated = (4.0 * fine.required_torque[1::2] - gait.required_torque) / 3.0
    assert np.max(np.abs(extrapolated)) < EXTRAPOLATED_TORQUE_TOL
    assert fine.replay_deviation() == pytest.approx(gait.replay_deviation(), rel=0.1)


def test_checks_fail_on_a_motion_under_a_constant_torque(gait: Gait) -> None:
    """Samples of a motion with a torque applied: the required torque is that torque, and
    the zero-torque replay leaves the samples."""
    tau = np.zeros(len(gait.joint_names))
    tau[gait.joint_names.index("left_hip_pitch")] = APPLIED_TORQUE
    bad = with_samples(gait, *motion(gait, tau, APPLIED_T))
    np.testing.assert_allclose(
        bad.required_torque, np.broadcast_to(tau, bad.required_torque.shape),
        atol=APPLIED_TORQUE_TOL, rtol=0,
    )  # fmt: skip
    assert bad.max_torque() > 10 * REQUIRED_TORQUE_TOL
    assert bad.replay_deviation_q > 1e5 * REPLAY_TOL_Q
    # the same motion without the torque passes both
    ok = with_samples(gait, *motion(gait, 0 * tau, APPLIED_T))
    assert ok.max_torque() < REQUIRED_TORQUE_TOL and ok.replay_deviation_q < REPLAY_TOL_Q


def test_checks_fail_on_the_motion_of_another_model(gait: Gait) -> None:
    """Samples of the zero-torque motion with gravity reversed: the required torque is
    ``2 g(q)``, the replay leaves the samples."""
    model = pin.Model(gait.stance_model().model)
    model.gravity.linear = -model.gravity.linear
    bad = with_samples(gait, *motion(gait, np.zeros(len(gait.joint_names)), APPLIED_T, model))
    st = bad.stance_model()
    twice_g = np.array([2.0 * st.gravity(q) for q in bad.q[1:-1]])
    np.testing.assert_allclose(bad.required_torque, twice_g, atol=APPLIED_TORQUE_TOL, rtol=0)
    assert bad.max_torque() > 100 * REQUIRED_TORQUE_TOL
    assert bad.replay_deviation_q > 1e5 * REPLAY_TOL_Q


def test_checks_fail_on_a_wrong_time_axis(gait: Gait) -> None:
    """The samples on a time axis 1 % too long: ``H`` along them is the same, so the energy
    drift cannot see it; the motion is too slow to be ballistic, and both checks do."""
    bad = with_samples(gait, 1.01 * gait.t, gait.q, gait.v)
    assert bad.energy_drift() == gait.energy_drift() < ENERGY_TOL
    assert bad.max_torque() > 10 * REQUIRED_TORQUE_TOL
    assert bad.replay_deviation_q > 1e4 * REPLAY_TOL_Q


def test_each_check_flags_a_wrong_initial_velocity(
    gait: Gait, solved: tuple[StepProblem, BVPResult]
) -> None:
    """A stored v(0) off by 1e-3 rad/s: the independent replay flags it; the required
    torque, which reads q alone, does not. A whole step replayed from that v(0) is a
    ballistic motion (the independent replay stays on it, its required torque is the
    differencing error alone) that misses the boundary: the replay residual flags it."""
    p, res = solved
    v = gait.v.copy()
    v[0, gait.joint_names.index("left_hip_pitch")] += 1e-3
    bad = with_samples(gait, gait.t, gait.q, v)
    assert bad.replay_deviation_q > 1e5 * REPLAY_TOL_Q
    assert np.array_equal(bad.required_torque, gait.required_torque)
    off = replace(res, v0=v[0])
    step, fine = (
        Gait.from_solution(p, off, samples=k, allow_unconverged=True)
        for k in (gait.t.size, 2 * gait.t.size - 1)
    )
    assert step.replay_residual > 1e5 * BOUNDARY_TOL
    assert step.replay_deviation_q < REPLAY_TOL_Q and step.energy_drift() < ENERGY_TOL
    assert abs(step.max_torque() / fine.max_torque() / 4.0 - 1.0) < ORDER_RTOL
    with pytest.raises(GaitError, match="misses the boundary"):
        Gait.from_solution(p, off)


def test_checks_fail_on_the_linearised_guess(
    gait: Gait, solved: tuple[StepProblem, BVPResult]
) -> None:
    """The linearised motion (the solver's seed, an exact solution of the linear boundary
    problem) stored instead of the solution: both checks flag it."""
    p, _ = solved
    lin = LinearisedModel(p.body)
    v0 = lin.initial_velocity(p.q0, p.qT, p.T)
    q = lin.motion(p.q0, v0, gait.t)
    bad = with_samples(gait, gait.t, q, np.gradient(q, gait.t, axis=0))
    np.testing.assert_allclose(bad.q[-1], p.qT, atol=BOUNDARY_TOL, rtol=0)
    assert bad.max_torque() > 10 * REQUIRED_TORQUE_TOL
    assert bad.replay_deviation_q > 1e5 * REPLAY_TOL_Q


def test_save_load_round_trip(gait: Gait, tmp_path: Path) -> None:
    path = tmp_path / "gaits.h5"
    group = gait.save(path)
    loaded = Gait.load(path)
    assert loaded == gait
    for key in ("t", "q", "v", "energy", "com", "swing_foot", "required_torque"):
        a, b = getattr(loaded, key), getattr(gait, key)
        assert a.dtype == b.dtype and np.array_equal(a, b), key
    assert loaded.settings == gait.settings and loaded.extras == gait.extras
    assert loaded.created == gait.created and loaded.package_version == gait.package_version
    assert loaded.replay_deviation() == gait.replay_deviation()
    with h5py.File(path, "r") as f:  # self-describing
        assert f[group].attrs["format"] == "rotto.gait"
        assert f[group].attrs["format_version"] == FORMAT_VERSION
        assert f[group]["required_torque"].attrs["unit"] == "N m"
        assert "t[1:-1]" in f[group]["required_torque"].attrs["description"]


def as_version_1(path: Path, group: str) -> None:
    """Rewrite a saved gait group in the version-1 layout (a ``torque`` of zeros)."""
    with h5py.File(path, "r+") as f:
        g = f[group]
        g.attrs["format_version"] = 1
        for key in ("replay_deviation_q", "replay_deviation_v", "restarts", "robot_spec", "pivot"):
            del g.attrs[key]
        del g["required_torque"], g["urdf"]
        g.create_dataset("torque", data=np.zeros_like(g["q"][()])).attrs["unit"] = "N m"


def test_version_1_files_load_with_their_checks_measured(gait: Gait, tmp_path: Path) -> None:
    path = tmp_path / "old.h5"
    group = gait.save(path)
    as_version_1(path, group)
    # an old file names its bundled robot instead of embedding it
    assert Gait.load(path) == replace(gait, robot_spec={}, urdf_text="", pivot=[])
    # a tampered version-1 file: its checks, measured when read, fail
    with h5py.File(path, "r+") as f:
        f[group]["q"][50, 2] += 1e-4
    tampered = Gait.load(path)
    assert tampered.max_torque() > 10 * REQUIRED_TORQUE_TOL
    assert tampered.replay_deviation_q > REPLAY_TOL_Q
    with h5py.File(path, "r+") as f:
        f[group].attrs["parameters_hash"] = "0123456789abcdef"
    with pytest.raises(GaitError, match="version-1 gait.*Re-create"):
        Gait.load(path)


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
    """A gait's recorded hash must be its embedded robot's (else the file was altered); an
    old file's, the bundled robot's of that name (else its URDF changed since)."""
    stale = replace(gait, parameters_hash="0123456789abcdef")
    with pytest.raises(GaitError, match="altered") as exc:
        stale.stance_model()
    assert "0123456789abcdef" in str(exc.value) and gait.parameters_hash in str(exc.value)
    old = replace(stale, robot_spec={}, urdf_text="", pivot=[])
    with pytest.raises(GaitError, match="its URDF changed") as exc:
        old.stance_model()
    assert "0123456789abcdef" in str(exc.value) and gait.parameters_hash in str(exc.value)


def test_a_gait_opened_where_its_robot_files_are_not(
    gait: Gait, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The file embeds the robot: with no URDF readable at all (every read refused), the
    gait loads, rebuilds its stance model, and its checks are measured the same."""
    path = tmp_path / "step.h5"
    gait.save(path)
    import rotto_dyn.model as model_module
    from ballistic import gait as gait_module

    def no_files(*_: object, **__: object) -> None:
        raise AssertionError("a URDF was read from disk")

    monkeypatch.setattr(model_module, "read_urdf", no_files)
    gait_module._embedded_robot.cache_clear()
    loaded = Gait.load(path)
    stance = loaded.stance_model()
    assert stance.floating.path is None and stance.coordinate_names == gait.joint_names
    assert loaded.remeasure().max_torque() == pytest.approx(gait.max_torque(), rel=1e-9)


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


# ---------------------------------------------------------------------- unstable steps
#: the five-link step of 0.3 m in T = 0.7 s (section 5.2.1's family), solved by 4-segment
#: multiple shooting: one shot from v(0) misses its end by about 1.6e-8 rad (the step
#: amplifies the rounding of v(0)), which is more than BOUNDARY_TOL
UNSTABLE_STEP_LENGTH, UNSTABLE_T = 0.3, 0.7


@pytest.fixture(scope="module")
def unstable() -> tuple[StepProblem, BVPResult]:
    from ballistic.library import family
    from ballistic.solve import SolveSettings, solve_step

    p = family("five_link").problem({"step_length": UNSTABLE_STEP_LENGTH, "T": UNSTABLE_T})
    res = solve_step(p, "auto", SolveSettings(segments=4))
    assert res.converged and "nodes" in res.extras, res.message
    return p, res


def test_a_step_too_unstable_for_one_shot_is_sampled_from_its_nodes(
    unstable: tuple[StepProblem, BVPResult], tmp_path: Path
) -> None:
    p, res = unstable
    with pytest.raises(GaitError, match="from v\\(0\\) misses the boundary"):
        Gait.from_solution(p, res, samples=101)
    g = Gait.from_solution(p, res, samples=101, replay="auto")
    assert g.extras["single_shot_residual"] > BOUNDARY_TOL
    # 101 samples hold the 3 inner nodes (t = T/4, T/2, 3T/4) as samples 25, 50, 75
    assert g.restarts == [0, 25, 50, 75] and g.t.size == 101
    nodes = np.reshape(res.extras["nodes"][int(np.sum(p.free)) :], (-1, 2 * p.n))
    for i, x in zip(g.restarts[1:], nodes, strict=True):
        assert g.t[i] == pytest.approx(i / 100 * UNSTABLE_T, abs=1e-15)
        assert np.array_equal(np.concatenate([g.q[i], g.v[i]]), x)
    # the checks, restarted at the nodes, hold as for a stable step
    assert g.replay_residual <= BOUNDARY_TOL
    assert g.replay_deviation_q < REPLAY_TOL_Q and g.replay_deviation_v < REPLAY_TOL_V
    assert g.energy_drift() < ENERGY_TOL
    assert np.allclose(g.q[-1], p.qT, atol=BOUNDARY_TOL)
    # 200 samples are raised to 201, the next 4 k + 1; the required torque is the
    # differencing error alone: a quarter of it with half the spacing
    fine = Gait.from_solution(p, res, samples=200, replay="auto")
    assert fine.t.size == 201
    assert abs(g.max_torque() / fine.max_torque() / 4.0 - 1.0) < ORDER_RTOL
    path = tmp_path / "unstable.h5"
    g.save(path)
    loaded = Gait.load(path)
    assert loaded == g and loaded.restarts == g.restarts
    # the restarted independent replay still sees a jump in the samples at a node ...
    q = g.q.copy()
    q[50:, 1] += 1e-5
    assert with_samples(g, g.t, q, g.v).replay_deviation_q > 1e2 * REPLAY_TOL_Q
    # ... and a changed velocity inside a segment
    v = g.v.copy()
    v[25, 2] += 1e-4
    assert with_samples(g, g.t, g.q, v).replay_deviation_q > 1e2 * REPLAY_TOL_Q


def test_restarts_must_rise_from_zero(gait: Gait) -> None:
    for bad in ([], [1], [0, 40, 40], [0, gait.t.size - 1]):
        with pytest.raises(GaitError, match="restarts"):
            replace(gait, restarts=bad)


def test_a_stable_step_sampled_by_segments_matches_one_shot(
    solved: tuple[StepProblem, BVPResult], gait: Gait
) -> None:
    p, res = solved
    seg = Gait.from_solution(p, res, samples=101, replay="segments")
    assert seg.restarts == [0, 25, 50, 75]
    # two routes to the same motion: one shot from v(0), and four shots from the nodes
    np.testing.assert_allclose(seg.q, gait.q, atol=REPLAY_TOL_Q)
    np.testing.assert_allclose(seg.v, gait.v, atol=REPLAY_TOL_V)
    assert seg.replay_residual <= BOUNDARY_TOL and seg.replay_deviation_q < REPLAY_TOL_Q
    assert seg.extras["single_shot_residual"] == pytest.approx(gait.replay_residual)
