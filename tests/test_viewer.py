"""Motions, scenes, HTML export and simulation-log files (no browser: see
test_viewer_browser.py)."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from conftest import rotto_here

from rotto_dyn.errors import LogFileError, OutputError, RottoError, ViewerError
from rotto_dyn.logfile import load_log, save_log
from rotto_dyn.mirror import MIRROR, mirror_configuration
from walking.cli.view import load_motion
from walking.oscillators.frontal import scenarios as fs
from walking.viz.motion import Motion
from walking.viz.viewer import ROBOT, build_scene, export_html, scene_html

#: placements come from one forward-kinematics pass; they agree to rounding [m]
POS_TOL = 1e-9
#: the issue's size limit for a 2 s, 14-DOF ROTTO gait at 30 fps [bytes]
HTML_LIMIT = 5_000_000


@pytest.fixture(scope="module")
def gait_motion(rotto_gait_file: Path) -> Motion:
    return load_motion(str(rotto_gait_file))


@pytest.fixture(scope="module")
def frontal_log() -> object:
    """A frontal-mechanism run with impacts (the PD-held body, 2 s)."""
    return fs._run(fs._pd_modes(), 2, 2.0)


def frames_in(motion: Motion, fps: float) -> int:
    """Frames at ``k / fps`` within ``[0, duration]`` (``k = 0, 1, ...``)."""
    return int(np.floor(motion.duration * fps + 1e-6)) + 1


def test_gait_motion_walks_step_after_step(gait_motion: Motion) -> None:
    m = gait_motion
    robot = m.robot
    period = m.info["period_s"]
    # 2 s asked: the motion ends at its last sample within them
    assert 2.0 - np.diff(m.t).max() < m.duration <= 2.0 + 1e-12
    assert m.supports == pytest.approx([period * k for k in range(1, len(m.supports) + 1)])
    assert np.all(np.diff(m.t) > 0)
    feet = m.foot_paths()
    sides = ["left", "right"]  # the ladder's gait stands on the left foot first
    bounds = [0.0, *m.supports, m.t[-1] + 1.0]
    for k in range(len(bounds) - 1):
        inside = (m.t > bounds[k] + 1e-9) & (m.t < bounds[k + 1] - 1e-9)
        stance = feet[sides[k % 2]][inside]
        assert np.ptp(stance, axis=0).max() < POS_TOL, f"step {k}: the stance foot slides"
        assert abs(stance[:, 2]).max() < POS_TOL
    # each new stance foot is where the last swing foot touched down, one step ahead
    first = feet["left"][0]
    second = feet["right"][np.searchsorted(m.t, m.supports[0]) + 1]
    third = feet["left"][np.searchsorted(m.t, m.supports[1]) + 1]
    assert second[0] > first[0] + 0.05
    assert third[0] - second[0] == pytest.approx(second[0] - first[0], abs=1e-9)
    assert third[1] == pytest.approx(first[1], abs=1e-9)
    # the second step is the mirror image of the first
    k = np.searchsorted(m.t, m.supports[0] + 0.25 * period)
    j = np.searchsorted(m.t, 0.25 * period)
    mirrored = mirror_configuration(robot, m.q[j])
    for name in robot.actuated_joint_names:
        assert m.q[k, robot.idx_q(name)] == pytest.approx(mirrored[robot.idx_q(name)], abs=1e-12)


def test_mirror_image_is_an_involution_that_swaps_the_feet(rng: np.random.Generator) -> None:
    from conftest import model

    robot = model("rotto")
    for _ in range(5):
        q = robot.random_configuration(rng)
        qm = mirror_configuration(robot, q)
        back = mirror_configuration(robot, qm)
        np.testing.assert_allclose(back[7:], q[7:], atol=1e-12)
        np.testing.assert_allclose(  # the base's quaternion may come back as its negative
            pin.XYZQUATToSE3(back[:7]).homogeneous, pin.XYZQUATToSE3(q[:7]).homogeneous, atol=1e-12
        )
        for side, other in (("left", "right"), ("right", "left")):
            a = robot.frame_placement(q, robot.foot_frame(side))
            b = robot.frame_placement(qm, robot.foot_frame(other))
            np.testing.assert_allclose(b.translation, MIRROR @ a.translation, atol=POS_TOL)
            np.testing.assert_allclose(b.rotation, MIRROR @ a.rotation @ MIRROR, atol=1e-9)


def test_log_motion_keeps_each_stance_foot_where_it_landed(frontal_log: object) -> None:
    log = frontal_log
    assert len(log.events) >= 3  # type: ignore[attr-defined]
    m = Motion.from_simlog(log)
    feet = m.foot_paths()
    modes = np.asarray(log.mode)  # type: ignore[attr-defined]
    starts = np.flatnonzero(np.r_[True, modes[1:] != modes[:-1]])
    for a, b in zip(starts, [*starts[1:], modes.size], strict=True):
        foot = feet[str(modes[a])][a:b]
        assert np.ptp(foot, axis=0).max() < 1e-9
        assert abs(foot[:, 2]).max() < 1e-6
        if a:  # the new stance foot is where the old swing foot struck
            prev = feet[str(modes[a])][a - 1]
            np.testing.assert_allclose(foot[0, :2], prev[:2], atol=1e-9)
    # the frontal mechanism rocks in place: each foot lands where it landed before (to
    # the touchdown guard's depth), a hip width from the other
    landed = {side: [feet[side][a] for a in starts if modes[a] == side] for side in feet}
    for side, points in landed.items():
        assert np.abs(np.array(points) - points[0]).max() < 1e-6, side
    assert abs(feet["left"][0, 1] - feet["right"][0, 1]) > 0.2
    # the centre of mass is the model's at every sample
    from rotto_dyn.bodies import full_configuration

    body = log.bodies[modes[-1]]  # type: ignore[attr-defined]
    q_last = full_configuration(m.robot, body, log.q[-1])  # type: ignore[attr-defined]
    com_here = np.asarray(body.com(log.q[-1]))  # type: ignore[attr-defined]
    np.testing.assert_allclose(
        np.asarray(m.robot.com(q_last)), com_here, atol=1e-9
    )  # the stance model's world is the full model's without the support offset


def test_frame_indices_sample_the_motion_at_the_frame_rate(gait_motion: Motion) -> None:
    idx = gait_motion.frame_indices(30.0)
    n = frames_in(gait_motion, 30.0)
    assert idx.size == n and n >= 60
    assert (
        np.abs(gait_motion.t[idx] - np.arange(n) / 30.0).max()
        <= 0.5 * np.diff(gait_motion.t).max() + 1e-12
    )
    assert gait_motion.frame_indices(7.0).size == frames_in(gait_motion, 7.0)
    for bad in (0.0, -5.0, float("nan"), float("inf")):
        with pytest.raises(ViewerError, match="frame rate"):
            gait_motion.frame_indices(bad)


def test_scene_has_every_visual_and_one_animation_track_pair_per_part(
    gait_motion: Motion,
) -> None:
    scene = build_scene(gait_motion, fps=30)
    robot = gait_motion.robot
    n_visuals = robot.urdf_text.count("<visual")
    parts = [c for c in scene.commands if c["type"] == "set_object" and c["path"].startswith(ROBOT)]
    assert len(parts) == n_visuals == 13
    (anim,) = [c for c in scene.commands if c["type"] == "set_animation"]
    robot_clips = [a for a in anim["animations"] if a["path"].startswith(ROBOT)]
    assert len(robot_clips) == n_visuals
    for clip in robot_clips:
        names = [t["name"] for t in clip["clip"]["tracks"]]
        assert names == [".position", ".quaternion"]
        assert all(len(t["keys"]) == frames_in(gait_motion, 30) for t in clip["clip"]["tracks"])
        quats = np.array([k["value"] for k in clip["clip"]["tracks"][1]["keys"]])
        np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-12)
    assert scene.info["view"] == "3d"
    # the scene is all MessagePack, as the page decodes it
    assert [umsgpack.unpackb(b)["type"] for b in scene.packed()] == [
        c["type"] for c in scene.commands
    ]


def test_scene_places_the_feet_where_the_kinematics_does(gait_motion: Motion) -> None:
    """The sole boxes' animated positions follow the foot frames (a fixed offset)."""
    scene = build_scene(gait_motion, fps=10)
    (anim,) = [c for c in scene.commands if c["type"] == "set_animation"]
    clip = next(a for a in anim["animations"] if a["path"] == f"{ROBOT}/left_foot_0")
    pos = np.array([k["value"] for k in clip["clip"]["tracks"][0]["keys"]])
    idx = gait_motion.frame_indices(10)
    sole = gait_motion.foot_paths()["left"][idx]
    offset = pos - sole
    # while the left foot stands (first step), box and sole move together: both still
    still = gait_motion.t[idx] < gait_motion.supports[0] - 1e-9
    assert np.ptp(offset[still], axis=0).max() < POS_TOL
    assert np.ptp(pos[still], axis=0).max() < POS_TOL


def test_html_of_a_two_second_rotto_gait_stays_small_and_self_contained(
    gait_motion: Motion, tmp_path: Path
) -> None:
    out = tmp_path / "gait.html"
    size = export_html(gait_motion, out, fps=30)
    assert size == out.stat().st_size
    assert size < HTML_LIMIT
    text = out.read_text(encoding="utf-8")
    # nothing is loaded from elsewhere: no src= or href= attributes, no stylesheet links
    for tag in ("<script src", "<link", "<img", "<iframe", "url("):
        assert tag not in text.split("<script>", 1)[0]
    assert text.count("<script") == 2  # Meshcat's viewer, then the scene
    # the frame rate decimates: 10 fps is smaller than 60 fps
    assert export_html(gait_motion, tmp_path / "a.html", fps=10) < export_html(
        gait_motion, tmp_path / "b.html", fps=60
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.html", "b.html", "gait.html"]


def test_export_refuses_bad_requests_and_writes_nothing(
    gait_motion: Motion, tmp_path: Path
) -> None:
    with pytest.raises(ViewerError, match="does not exist"):
        export_html(gait_motion, tmp_path / "missing" / "x.html")
    with pytest.raises(ViewerError, match="unknown view"):
        export_html(gait_motion, tmp_path / "x.html", view="top")
    with pytest.raises(ViewerError, match="frame rate"):
        export_html(gait_motion, tmp_path / "x.html", fps=0)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ViewerError, match="one configuration per time"):
        Motion("rotto", np.zeros(3), np.zeros((2, 31)))
    with pytest.raises(ViewerError, match="nq = 31"):
        Motion("rotto", np.zeros(2), np.zeros((2, 30)))
    with pytest.raises(ViewerError, match="finite"):
        Motion("rotto", np.array([0.0, np.nan]), np.zeros((2, 31)))
    assert issubclass(ViewerError, RottoError)


def test_still_scene_has_no_animation() -> None:
    m = load_motion("frontal")
    scene = build_scene(m)
    assert not [c for c in scene.commands if c["type"] == "set_animation"]
    assert scene.info["view"] == "frontal"
    assert "frontal at rest" in scene_html(scene)


# ---------------------------------------------------------------- log files
def test_simulation_log_round_trips_with_its_models(frontal_log: object, tmp_path: Path) -> None:
    path = save_log(tmp_path / "run.h5", frontal_log, name="pd", metrics={"x": np.float64(1.5)})
    saved = load_log(path)
    log = saved.log
    for key in ("t", "q", "v", "tau", "z", "energy"):
        np.testing.assert_array_equal(getattr(log, key), getattr(frontal_log, key))
    assert log.mode == frontal_log.mode  # type: ignore[attr-defined]
    assert [e.t for e in log.events] == [e.t for e in frontal_log.events]  # type: ignore[attr-defined]
    assert log.status == frontal_log.status  # type: ignore[attr-defined]
    assert saved.meta["metrics"] == {"x": 1.5}
    assert saved.meta["modes"]["right"] == {
        "model": "frontal",
        "side": "right",
        "locked": {},
        "base": "",
        "slope": 0.0,
        "robot": "robot_0",
        "pivot": ["roll"],
    }
    assert saved.meta["package_version"]
    # the robot itself is in the file: rebuilt from its URDF text, not from a bundled file
    right = saved.bodies["right"]
    assert right.floating.path is None  # type: ignore[attr-defined]
    assert right.floating.urdf_text == frontal_log.bodies["right"].floating.urdf_text  # type: ignore[attr-defined]
    # the rebuilt stance models are the same models: same energies
    for m, body in saved.bodies.items():
        orig = frontal_log.bodies[m]  # type: ignore[attr-defined]
        i = log.mode.index(m)
        assert body.total_energy(log.q[i], log.v[i]) == pytest.approx(
            orig.total_energy(log.q[i], log.v[i]), abs=1e-12
        )
    assert [p.name for p in tmp_path.iterdir()] == ["run.h5"]


def test_log_files_refuse_what_they_cannot_rebuild(frontal_log: object, tmp_path: Path) -> None:
    path = save_log(tmp_path / "run.h5", frontal_log)
    with h5py.File(path, "r+") as f:
        hashes = json.loads(f.attrs["parameters_hash"])
        hashes["left"] = "0" * len(hashes["left"])
        f.attrs["parameters_hash"] = json.dumps(hashes)
    with pytest.raises(LogFileError, match="the file was altered"):
        load_log(path)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["format"] = "something else"
    with pytest.raises(LogFileError, match="not a rotto simulation log"):
        load_log(other)
    with pytest.raises(OutputError, match="does not exist"):
        save_log(tmp_path / "no" / "run.h5", frontal_log)


# ---------------------------------------------------------------- command line
def test_cli_exports_a_gait_and_a_simulation_log(rotto_gait_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "gait.html"
    r = rotto_here("export-html", str(rotto_gait_file), "-o", str(out), "--fps", "24")
    assert r.returncode == 0, r.stderr
    frames = frames_in(load_motion(str(rotto_gait_file)), 24)
    assert f"{frames} frames at 24 fps" in r.stdout and out.stat().st_size < HTML_LIMIT
    assert "no joint beyond its limits, no sole under the ground" in r.stdout
    log = tmp_path / "run.h5"
    r = rotto_here("simulate", "vlp-swing", "--short", "--save-log", str(log))
    assert r.returncode == 0, r.stderr
    r = rotto_here("export-html", str(log), "-o", str(tmp_path / "run.html"), "--duration", "1")
    assert r.returncode == 0, r.stderr
    assert "frames at 30 fps of 1.00 s" in r.stdout  # 30 or 31: the log's own samples


def test_cli_reports_bad_files_and_options(tmp_path: Path) -> None:
    r = rotto_here("export-html", str(tmp_path / "none.h5"), "-o", str(tmp_path / "x.html"))
    assert r.returncode == 3 and "no such file" in r.stderr
    r = rotto_here("export-html", "no_such_robot", "-o", str(tmp_path / "x.html"))
    assert r.returncode == 3 and "unknown model" in r.stderr and "bundled model" in r.stderr
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    r = rotto_here("export-html", str(junk), "-o", str(tmp_path / "x.html"))
    assert r.returncode == 3 and "neither a gait file nor a simulation log" in r.stderr
    r = rotto_here("export-html", "rotto", "-o", str(tmp_path / "x.html"), "--duration", "-1")
    assert r.returncode == 2 and "--duration" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.h5"]
    r = rotto_here("export-html", "--help")
    assert r.returncode == 0 and "offline" in r.stdout and "--fps" in r.stdout


def test_compliant_ground_runs_are_saved_and_placed(tmp_path: Path) -> None:
    """A planar-floating model (compliant ground, section 4.6) round-trips through a log
    file, and the motion puts its root link where the planar base says."""
    log, _ = fs.surface_run("wood", 0.25, 0.5)
    saved = load_log(save_log(tmp_path / "wood.h5", log))
    body = saved.bodies[log.mode[0]]
    assert saved.meta["modes"][log.mode[0]]["base"] == "planar_frontal"
    i = log.t.size // 2
    assert body.total_energy(log.q[i], log.v[i]) == pytest.approx(
        log.bodies[log.mode[0]].total_energy(log.q[i], log.v[i]), abs=1e-12
    )
    m = Motion.from_simlog(saved.log)
    root = pin.XYZQUATToSE3(m.q[i, :7])
    y, z, roll = (log.q[i, body.idx_q(n)] for n in ("base_y", "base_z", "base_roll"))
    np.testing.assert_allclose(root.translation, [0.0, y, z], atol=1e-12)
    np.testing.assert_allclose(root.rotation, pin.utils.rotate("x", roll), atol=1e-12)
    # the feet of the full model are where the planar model has them
    for frame in m.robot.spec.feet.values():
        np.testing.assert_allclose(
            m.robot.frame_placement(m.q[i], frame).translation,
            body.frame_placement(log.q[i], frame).translation,
            atol=1e-12,
        )


def test_written_files_honour_the_umask(
    gait_motion: Motion, frontal_log: object, tmp_path: Path
) -> None:
    """Shared or served files must be readable by others (not mkstemp's 0600)."""
    import os

    old = os.umask(0o022)
    try:
        html = tmp_path / "gait.html"
        export_html(gait_motion, html, fps=5)
        log = save_log(tmp_path / "run.h5", frontal_log)
    finally:
        os.umask(old)
    assert html.stat().st_mode & 0o777 == 0o644
    assert log.stat().st_mode & 0o777 == 0o644
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gait.html", "run.h5"]


def test_scene_marks_what_the_robot_cannot_do(
    backward_knee_gait: object, gait_motion: Motion
) -> None:
    """Red marks (issue 11): the backward-knee step folds the swing knee past its URDF
    limit and starts with a sole corner under the ground; the ladder's step does neither."""
    bad = Motion.from_gait(backward_knee_gait, steps=1)  # type: ignore[arg-type]
    v = bad.violations()
    knee = bad.robot.model.getJointId("right_knee_pitch")
    k = bad.robot.model.idx_qs[knee]
    beyond = bad.q[:, k] < bad.robot.model.lowerPositionLimit[k] - 1e-6
    assert beyond.any() and len(v["limits"]) >= int(beyond.sum())
    assert len(v["ground"]) > 0
    scene = build_scene(bad, fps=10)
    assert scene.info["violations"]["limits"] > 0 and scene.info["violations"]["ground"] > 0
    paths = {c.get("path") for c in scene.commands}
    assert any(str(p).endswith("violations/limits") for p in paths)
    good = gait_motion.violations()
    assert len(good["limits"]) == 0 and len(good["ground"]) == 0


def test_a_motion_on_a_slope_is_drawn_with_gravity_down() -> None:
    """The scene is in the ground's frame; the viewer turns it so that the robot model's
    own (tilted) gravity, read from ``RobotModel.on_slope``, points straight down."""
    from rotto_dyn.model import load_model

    slope = np.radians(5.0)
    q = load_model("five_link").neutral()[None, :].repeat(3, axis=0)

    def root(scene: object) -> np.ndarray:
        (cmd,) = [c for c in scene.commands if c.get("path") == "/meshcat"]  # type: ignore[attr-defined]
        return np.array(cmd["matrix"]).reshape(4, 4).T  # meshcat's column-major order

    level = root(build_scene(Motion("five_link", np.array([0.0, 0.1, 0.2]), q)))
    tilted_scene = build_scene(Motion("five_link", np.array([0.0, 0.1, 0.2]), q, slope=slope))
    tilted = root(tilted_scene)
    np.testing.assert_allclose(level[:3, :3], np.eye(3), atol=1e-15)
    g = load_model("five_link", slope=slope).model.gravity.linear
    np.testing.assert_allclose(tilted[:3, :3] @ g, [0.0, 0.0, -np.linalg.norm(g)], atol=1e-12)
    # both scenes put the same point (the scene's centre) at the origin the camera looks at
    centre = -level[:3, 3]
    np.testing.assert_allclose(tilted[:3, :3] @ centre + tilted[:3, 3], 0.0, atol=1e-12)
    assert tilted_scene.info["slope_rad"] == slope
    # a cut keeps the slope; a wall is no ground
    assert Motion("five_link", np.array([0.0, 0.1]), q[:2], slope=slope).cut(0.05).slope == slope
    with pytest.raises(ViewerError, match="slope"):
        Motion("five_link", np.zeros(1), q[:1], slope=np.pi / 2)
