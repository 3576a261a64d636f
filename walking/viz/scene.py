"""The viewer's scene (:class:`Scene`): the Meshcat commands that draw a motion, the robot
(:mod:`walking.viz.visuals`) with the ground, the traces of its centre of mass and feet and
the marks of what it cannot do, the camera (:data:`VIEWS`) and the animation clip."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
import umsgpack

from rotto_dyn.errors import ViewerError
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array
from walking.viz.motion import Motion
from walking.viz.visuals import RobotGeometry, geometry, mesh_object

#: camera presets: direction from the target to the camera (world frame), before scaling
VIEWS: dict[str, tuple[float, float, float]] = {
    "sagittal": (0.0, -1.0, 0.05),
    "frontal": (1.0, 0.0, 0.05),
    "3d": (0.75, -0.9, 0.45),
}
DEFAULT_FPS = 30.0
#: the traces (centre of mass, feet) are sampled at this rate at least [1/s]
TRACE_RATE = 120.0
ROBOT = "/meshcat/robot"
TRACES = "/meshcat/traces"
_COLOURS = {"com": 0xE07B00, "com_ground": 0x9A5400, "left": 0x2F6FD6, "right": 0xC0392B}
#: marks of what the robot cannot do (issue 11): joints beyond their limits, soles in the
#: ground; bright red points, larger than the traces
_VIOLATION = 0xFF0000
_VIOLATION_SIZE = 0.03  # [m]


# ------------------------------------------------------------------ commands
def _path(path: str) -> str:
    return path if path.startswith("/") else "/" + path


def set_object(path: str, obj: dict[str, Any]) -> dict[str, Any]:
    return {"type": "set_object", "path": _path(path), "object": obj}


def set_transform(path: str, matrix: Array) -> dict[str, Any]:
    m = np.asarray(matrix, float)
    return {"type": "set_transform", "path": _path(path), "matrix": m.T.flatten().tolist()}


def set_property(path: str, key: str, value: Any) -> dict[str, Any]:
    return {"type": "set_property", "path": _path(path), "property": key, "value": value}


def _points(points: Array, colour: int, size: float) -> dict[str, Any]:
    import meshcat.geometry as mg

    pts = np.ascontiguousarray(np.asarray(points, np.float32).T)
    return mg.Points(mg.PointsGeometry(pts), mg.PointsMaterial(size=size, color=colour)).lower()


def _line(points: Array, colour: int) -> dict[str, Any]:
    import meshcat.geometry as mg

    pts = np.ascontiguousarray(np.asarray(points, np.float32).T)
    return mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=colour)).lower()


@dataclass
class Scene:
    """Meshcat commands, in order; ``info`` says what they show."""

    commands: list[dict[str, Any]] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def add(self, command: dict[str, Any]) -> None:
        self.commands.append(command)

    def packed(self) -> Iterator[bytes]:
        """The commands as MessagePack, floats in single precision (what WebGL draws
        with anyway; a tenth of a micrometre at a metre): half the size of doubles."""
        for c in self.commands:
            yield umsgpack.packb(c, force_float_precision="single")


# ------------------------------------------------------------------ scene
def _quat_xyzw(H: Array) -> list[float]:
    return [float(c) for c in pin.Quaternion(H[:3, :3]).coeffs()]


def _camera(scene: Scene, view: str, lo: Array, hi: Array, slope: float = 0.0) -> None:
    target = 0.5 * (lo + hi)
    extent = float(max(np.max(hi - lo), 0.5))
    d = np.asarray(VIEWS[view], float)
    d = d / np.linalg.norm(d) * (1.1 * extent + 0.4)
    # Meshcat's orbit controls look at the world origin: move the scene, not the target.
    # On a slope the scene (in the ground's frame, gravity tilted) is also turned about
    # y by the slope, so that gravity points down the screen.
    c, s = math.cos(slope), math.sin(slope)
    T = np.eye(4)
    T[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    T[:3, 3] = -T[:3, :3] @ target
    scene.add(set_transform("/meshcat", T))
    # the camera sits in Meshcat's y-up frame "rotated": world (x, y, z) -> (x, z, -y)
    scene.add(set_property("/Cameras/default/rotated/<object>", "position", [d[0], d[2], -d[1]]))


def default_view(robot: RobotModel) -> str:
    """``frontal`` for a model whose hinges all turn about x, ``sagittal`` about y,
    ``3d`` otherwise (ROTTO)."""
    axes = set()
    for name in robot.actuated_joint_names:
        short = robot.model.joints[robot.joint_id(name)].shortname()
        if short.startswith("JointModelR"):  # hinges; a slider (the VLP's length) is not
            axes.add(short[-1])
    return {frozenset("X"): "frontal", frozenset("Y"): "sagittal"}.get(frozenset(axes), "3d")


def build_scene(
    motion: Motion,
    fps: float = DEFAULT_FPS,
    view: str | None = None,
    traces: bool = True,
    loop: bool = True,
) -> Scene:
    """The scene of ``motion``: robot, ground, traces, camera (``view``, by default
    :func:`default_view`) and (more than one frame) the animation at ``fps`` frames per
    second."""
    view = view or default_view(motion.robot)
    if view not in VIEWS:
        raise ViewerError(f"unknown view {view!r}; choose one of {sorted(VIEWS)}")
    geo = geometry(motion.robot)
    idx = motion.frame_indices(fps)
    frames = [geo.placements(motion.q[i]) for i in idx]
    scene = Scene(
        info={
            "model": motion.model,
            "label": motion.label,
            "frames": len(idx),
            "fps": float(fps),
            "duration_s": motion.duration,
            "view": view,
        }
    )
    scene.info["mesh_warnings"] = list(geo.warnings)
    scene.add(set_property("/Grid", "visible", False))
    scene.add(set_property("/Axes", "visible", False))
    fine = motion.frame_indices(max(TRACE_RATE, fps))
    com = motion.com(fine)
    com_frames = motion.com(idx)
    lo, hi = _bounds(geo, frames, com)
    # ground: its top at z = 0 under a walker; under the lowest point of a pendulum
    floor = 0.0 if motion.robot.spec.base == "free_flyer" else float(lo[2]) - 0.05
    lo[2] = min(lo[2], floor)
    _ground(scene, lo, hi, floor)
    for part, H in zip(geo.parts, frames[0], strict=True):
        scene.add(set_object(f"{ROBOT}/{part.name}/shape", part.shape))
        scene.add(set_transform(f"{ROBOT}/{part.name}/shape", part.intrinsic))
        scene.add(set_transform(f"{ROBOT}/{part.name}", H))
    if traces:
        _traces(scene, motion, fine, com, com_frames[0], floor)
    _camera(scene, view, lo, hi, motion.slope)
    scene.info["slope_rad"] = motion.slope
    if len(idx) > 1:
        scene.add(_animation(geo, frames, com_frames if traces else None, fps, loop))
    return scene


def _bounds(geo: RobotGeometry, frames: Sequence[list[Array]], com: Array) -> tuple[Array, Array]:
    """Least and largest corners [m] of a box holding the centre-of-mass path ``com`` and
    every part at every frame (the sphere about the part's origin that holds it)."""
    pts = np.array([H[:3, 3] for f in frames for H in f])
    rad = np.tile([p.radius for p in geo.parts], len(frames))[:, None]
    lo = np.minimum((pts - rad).min(axis=0), com.min(axis=0))
    hi = np.maximum((pts + rad).max(axis=0), com.max(axis=0))
    return lo, hi


def _ground(scene: Scene, lo: Array, hi: Array, floor: float) -> None:
    """A ground slab with its top at ``floor`` [m], 0.5 m wider than the box ``lo, hi`` on
    each side."""
    import meshcat.geometry as mg

    size = [float(hi[0] - lo[0]) + 1.0, float(hi[1] - lo[1]) + 1.0, 0.01]
    G = np.eye(4)
    G[:3, 3] = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), floor - 0.005]
    scene.add(set_object("/meshcat/ground", mesh_object(mg.Box(size), 0xB9B4A8)))
    scene.add(set_transform("/meshcat/ground", G))


def _traces(
    scene: Scene, motion: Motion, fine: Array, com: Array, com_start: Array, floor: float
) -> None:
    """The centre-of-mass path ``com`` (at the samples ``fine``) with its projection on the
    ground at ``floor`` [m], each foot's path, the red marks of what the robot cannot do
    (counted in ``scene.info["violations"]``) and the centre-of-mass marker at
    ``com_start``."""
    import meshcat.geometry as mg

    if len(com) > 1:
        scene.add(set_object(f"{TRACES}/com", _line(com, _COLOURS["com"])))
        ground = com.copy()
        ground[:, 2] = floor + 0.002
        scene.add(set_object(f"{TRACES}/com_ground", _line(ground, _COLOURS["com_ground"])))
    for side, path in motion.foot_paths(fine).items():
        if len(path) > 1 and np.ptp(path, axis=0).max() > 1e-6:
            scene.add(set_object(f"{TRACES}/{side}_foot", _line(path, _COLOURS[side])))
    bad = motion.violations(fine)
    for kind, where in bad.items():
        if len(where):
            scene.add(
                set_object(
                    f"{TRACES}/violations/{kind}", _points(where, _VIOLATION, _VIOLATION_SIZE)
                )
            )
    scene.info["violations"] = {kind: int(len(where)) for kind, where in bad.items()}
    marker = np.eye(4)
    marker[:3, 3] = com_start
    scene.add(set_object(f"{TRACES}/com_marker", mesh_object(mg.Sphere(0.025), _COLOURS["com"])))
    scene.add(set_transform(f"{TRACES}/com_marker", marker))


def _animation(
    geo: RobotGeometry,
    frames: Sequence[list[Array]],
    com: Array | None,
    fps: float,
    loop: bool,
) -> dict[str, Any]:
    def clip(path: str, tracks: list[dict[str, Any]]) -> dict[str, Any]:
        return {"path": path, "clip": {"fps": fps, "name": "default", "tracks": tracks}}

    def track(name: str, kind: str, values: Sequence[list[float]]) -> dict[str, Any]:
        keys = [{"time": n, "value": v} for n, v in enumerate(values)]
        return {"name": name, "type": kind, "keys": keys}

    clips = [
        clip(
            f"{ROBOT}/{part.name}",
            [
                track(".position", "vector3", [f[k][:3, 3].tolist() for f in frames]),
                track(".quaternion", "quaternion", [_quat_xyzw(f[k]) for f in frames]),
            ],
        )
        for k, part in enumerate(geo.parts)
    ]
    if com is not None:
        clips.append(clip(f"{TRACES}/com_marker", [track(".position", "vector3", com.tolist())]))
    return {
        "type": "set_animation",
        "path": "",
        "animations": clips,
        "options": {"play": True, "repetitions": 1_000_000 if loop else 1},
    }


def pose_scene(robot: RobotModel | str, q: Array, view: str | None = None) -> Scene:
    """A still picture of a bundled robot at one configuration of its full model."""
    return build_scene(Motion(robot, np.zeros(1), np.atleast_2d(q)), view=view)  # type: ignore[arg-type]
