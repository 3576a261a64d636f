"""See a model or a motion in the browser: live Meshcat, or one self-contained HTML file.

Both paths draw the same :class:`Scene`, a list of Meshcat commands:

* the robot from its URDF's visual primitives (boxes, cylinders, spheres), placed by
  Pinocchio's forward kinematics;
* a ground plane, the centre-of-mass path with its ground projection and a moving marker,
  and each foot's path;
* a camera preset (:data:`VIEWS`: ``sagittal``, ``frontal``, ``3d``);
* for a motion, one animation clip (position and orientation of every link, at the chosen
  frame rate) that the Meshcat page plays and loops, with its own play/pause/time controls.

:func:`export_html` writes the scene into one HTML file with Meshcat's viewer script
inlined and the commands embedded as base64 MessagePack: it plays offline, from a disk or
any web server, with no network. :class:`LiveViewer` starts a Meshcat server (a child
process) and sends the same commands; closing it stops the server and frees its ports.
"""

from __future__ import annotations

import base64
import html
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import umsgpack

from rotto_dyn.errors import ViewerError
from rotto_dyn.files import atomic
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array
from walking.viz.motion import Motion, full_model

#: camera presets: direction from the target to the camera (world frame), before scaling
VIEWS: dict[str, tuple[float, float, float]] = {
    "sagittal": (0.0, -1.0, 0.05),
    "frontal": (1.0, 0.0, 0.05),
    "3d": (0.75, -0.9, 0.45),
}
DEFAULT_FPS = 30.0
#: the traces (centre of mass, feet) are sampled at this rate at least [1/s]
TRACE_RATE = 120.0
#: how long the live viewer waits for the Meshcat server to take a command [s]
SEND_TIMEOUT_S = 20.0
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


def _mesh(geometry: Any, colour: int, opacity: float = 1.0) -> dict[str, Any]:
    import meshcat.geometry as mg

    mat = mg.MeshLambertMaterial(color=colour, opacity=opacity, transparent=opacity < 1.0)
    return mg.Mesh(geometry, mat).lower()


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


# ------------------------------------------------------------------ geometry
@dataclass
class _Part:
    name: str
    index: int
    shape: dict[str, Any]
    intrinsic: Array
    radius: float
    """radius of a sphere about the part's origin that holds it [m] (for framing)"""


class RobotGeometry:
    """The URDF's visual primitives of a bundled robot, posed by forward kinematics."""

    def __init__(self, robot: RobotModel) -> None:
        import meshcat.geometry as mg

        self.robot = robot
        root = pin.JointModelFreeFlyer() if robot.spec.base == "free_flyer" else None
        args = (str(robot.path),) if root is None else (str(robot.path), root)
        self.ref = pin.buildModelFromUrdf(*args)
        self.ref_data = self.ref.createData()
        self.geom = pin.buildGeomFromUrdf(self.ref, str(robot.path), pin.GeometryType.VISUAL)
        self.geom_data = pin.GeometryData(self.geom)
        self._map: list[tuple[int, int]] = []  # (ref index, robot index)
        for jid in range(1, self.ref.njoints):
            name = self.ref.names[jid]
            nq = self.ref.joints[jid].nq
            if name == "root_joint" or nq == 7:
                self._map.extend((self.ref.idx_qs[jid] + k, k) for k in range(7))
                continue
            self._map.extend((self.ref.idx_qs[jid] + k, robot.idx_q(name) + k) for k in range(nq))
        self._ref_idx = np.array([a for a, _ in self._map], dtype=np.intp)
        self._robot_idx = np.array([b for _, b in self._map], dtype=np.intp)
        self.parts: list[_Part] = []
        rx = np.eye(4)
        rx[:3, :3] = pin.utils.rotate("x", math.pi / 2)
        for k, obj in enumerate(self.geom.geometryObjects):
            g = obj.geometry
            kind = type(g).__name__
            intrinsic = np.eye(4)
            if kind == "Box":
                shape = mg.Box((2.0 * np.asarray(g.halfSide)).tolist())
                radius = float(np.linalg.norm(g.halfSide))
            elif kind == "Sphere":
                shape = mg.Sphere(float(g.radius))
                radius = float(g.radius)
            elif kind == "Cylinder":
                shape = mg.Cylinder(2.0 * float(g.halfLength), float(g.radius))
                intrinsic = rx  # Meshcat's cylinders lie along y, URDF's along z
                radius = math.hypot(float(g.halfLength), float(g.radius))
            else:
                raise ViewerError(
                    f"{robot.name}: visual {obj.name!r} is a {kind}; the viewer draws boxes, "
                    "cylinders and spheres"
                )
            rgba = np.clip(np.asarray(obj.meshColor, float), 0.0, 1.0)
            colour = int(rgba[0] * 255) << 16 | int(rgba[1] * 255) << 8 | int(rgba[2] * 255)
            self.parts.append(
                _Part(obj.name, k, _mesh(shape, colour, float(rgba[3])), intrinsic, radius)
            )

    def placements(self, q: Array) -> list[Array]:
        """World 4x4 placement of each part at a configuration of the full robot."""
        qr = pin.neutral(self.ref)
        qr[self._ref_idx] = np.asarray(q, float)[self._robot_idx]
        pin.forwardKinematics(self.ref, self.ref_data, qr)
        pin.updateGeometryPlacements(self.ref, self.ref_data, self.geom, self.geom_data)
        return [self.geom_data.oMg[p.index].homogeneous.copy() for p in self.parts]


@cache
def _geometry(name: str) -> RobotGeometry:
    return RobotGeometry(full_model(name))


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
    geo = _geometry(motion.model)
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
    scene.add(set_property("/Grid", "visible", False))
    scene.add(set_property("/Axes", "visible", False))
    pts = np.array([H[:3, 3] for f in frames for H in f])
    rad = np.tile([p.radius for p in geo.parts], len(frames))[:, None]
    fine = motion.frame_indices(max(TRACE_RATE, fps))
    com = motion.com(fine)
    feet = motion.foot_paths(fine)
    com_frames = motion.com(idx)
    lo = np.minimum((pts - rad).min(axis=0), com.min(axis=0))
    hi = np.maximum((pts + rad).max(axis=0), com.max(axis=0))
    import meshcat.geometry as mg

    # ground: its top at z = 0 under a walker; under the lowest point of a pendulum
    floor = 0.0 if motion.robot.spec.base == "free_flyer" else float(lo[2]) - 0.05
    lo[2] = min(lo[2], floor)
    size = [float(hi[0] - lo[0]) + 1.0, float(hi[1] - lo[1]) + 1.0, 0.01]
    G = np.eye(4)
    G[:3, 3] = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), floor - 0.005]
    scene.add(set_object("/meshcat/ground", _mesh(mg.Box(size), 0xB9B4A8)))
    scene.add(set_transform("/meshcat/ground", G))
    for part, H in zip(geo.parts, frames[0], strict=True):
        scene.add(set_object(f"{ROBOT}/{part.name}/shape", part.shape))
        scene.add(set_transform(f"{ROBOT}/{part.name}/shape", part.intrinsic))
        scene.add(set_transform(f"{ROBOT}/{part.name}", H))
    if traces:
        if len(com) > 1:
            scene.add(set_object(f"{TRACES}/com", _line(com, _COLOURS["com"])))
            ground = com.copy()
            ground[:, 2] = floor + 0.002
            scene.add(set_object(f"{TRACES}/com_ground", _line(ground, _COLOURS["com_ground"])))
        for side, path in feet.items():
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
        marker[:3, 3] = com_frames[0]
        scene.add(set_object(f"{TRACES}/com_marker", _mesh(mg.Sphere(0.025), _COLOURS["com"])))
        scene.add(set_transform(f"{TRACES}/com_marker", marker))
    _camera(scene, view, lo, hi, motion.slope)
    scene.info["slope_rad"] = motion.slope
    if len(idx) > 1:
        scene.add(_animation(geo, frames, com_frames if traces else None, fps, loop))
    return scene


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


def pose_scene(robot_name: str, q: Array, view: str | None = None) -> Scene:
    """A still picture of a bundled robot at one configuration of its full model."""
    return build_scene(Motion(robot_name, np.zeros(1), np.atleast_2d(q)), view=view)


# ------------------------------------------------------------------ HTML export
@cache
def _viewer_js() -> str:
    from meshcat.servers.zmqserver import VIEWER_ROOT

    return Path(VIEWER_ROOT, "main.min.js").read_text(encoding="utf-8")


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; font-family: sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#caption {{ position: absolute; left: 8px; bottom: 8px; padding: 4px 8px; font-size: 12px;
  color: #222; background: rgba(255, 255, 255, 0.75); border-radius: 4px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="caption">{caption}</div>
<script>
{viewer}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var rottoCommands = [
{commands}
];
rottoCommands.forEach(function (b64) {{
  var s = atob(b64), u = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(u);
}});
document.body.setAttribute("data-rotto-ready", "1");
</script>
</body>
</html>
"""


def scene_html(scene: Scene, title: str = "rotto") -> str:
    """The whole page: Meshcat's viewer script and the scene's commands, nothing external."""
    info = scene.info
    caption = (
        f"{info.get('label') or info.get('model', '')} &middot; {info.get('frames', 1)} frames "
        f"at {info.get('fps', 0):g} fps &middot; {info.get('duration_s', 0.0):.2f} s &middot; "
        "rotto (Meshcat: Open Controls &rarr; Animations to pause or scrub)"
    )
    commands = ",\n".join(f'"{base64.b64encode(b).decode("ascii")}"' for b in scene.packed())
    return _PAGE.format(
        title=html.escape(title),
        caption=html.escape(caption, quote=False).replace("&amp;", "&"),
        viewer=_viewer_js().replace("</script", "<\\/script"),
        commands=commands,
    )


def write_atomically(path: Path, text: str) -> int:
    """Write ``text`` to ``path`` through a temporary file in the same folder; returns the
    size [bytes]. Nothing is left at ``path`` if writing fails."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ViewerError(f"cannot write {path}: folder {path.parent} does not exist")
    with atomic(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path.stat().st_size


def export_html(
    motion: Motion,
    path: str | Path,
    fps: float = DEFAULT_FPS,
    view: str | None = None,
    title: str | None = None,
    info: dict[str, Any] | None = None,
) -> int:
    """Write ``motion`` as one self-contained HTML animation; returns its size [bytes].
    ``info``, when given, receives the scene's :attr:`Scene.info` (frames, view, the
    counts of red violation marks)."""
    scene = build_scene(motion, fps=fps, view=view)
    if info is not None:
        info.update(scene.info)
    return write_atomically(Path(path), scene_html(scene, title or motion.label or motion.model))


# ------------------------------------------------------------------ live viewer
class _Raw:
    """A lowered command in the shape ``meshcat.Visualizer.window.send`` takes."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    def lower(self) -> dict[str, Any]:
        return self.data


def _has_display() -> bool:
    """Whether a graphical browser can open here (on Linux: an X or Wayland display; a
    console browser would take over the terminal)."""
    import sys

    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class LiveViewer:
    """A Meshcat server (child process) and its browser page; a context manager.

    ``open_browser=False`` (tests, remote machines) only prints where to point a browser;
    ``open_browser=True`` opens one when there is a display (``opened`` says whether).
    :meth:`close` (or leaving the ``with`` block) stops the server and frees its ports.
    """

    def __init__(self, open_browser: bool = False) -> None:
        import contextlib
        import io

        import meshcat
        import zmq

        try:
            with contextlib.redirect_stdout(io.StringIO()):  # it prints its URL; we do
                self.vis = meshcat.Visualizer()
        except Exception as exc:  # the server could not start (ports, zmq)
            raise ViewerError(f"could not start the Meshcat server: {exc}") from exc
        # a dead server must not hang a request forever
        self.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(SEND_TIMEOUT_S * 1000))
        self.vis.window.zmq_socket.setsockopt(zmq.SNDTIMEO, int(SEND_TIMEOUT_S * 1000))
        self.url: str = self.vis.url()
        self.closed = False
        self.opened = False
        if open_browser and _has_display():
            import webbrowser

            self.opened = bool(webbrowser.open(self.url))

    @property
    def pid(self) -> int | None:
        proc = self.vis.window.server_proc
        return None if proc is None else int(proc.pid)

    def show(self, scene: Scene) -> None:
        """Replace what the page shows by ``scene``."""
        if self.closed:
            raise ViewerError("this viewer is closed")
        import zmq

        try:
            for c in [{"type": "delete", "path": p} for p in (ROBOT, TRACES)] + scene.commands:
                self.vis.window.send(_Raw(c))
        except zmq.ZMQError as exc:
            raise ViewerError(f"the Meshcat server at {self.url} does not answer: {exc}") from exc

    def play(self, motion: Motion, fps: float = DEFAULT_FPS, view: str | None = None) -> Scene:
        scene = build_scene(motion, fps=fps, view=view)
        self.show(scene)
        return scene

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        win = self.vis.window
        try:
            win.zmq_socket.close(linger=0)  # the zmq context is Meshcat's, shared: kept
        finally:
            proc = win.server_proc
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
            if proc is not None:
                for stream in (proc.stdout, proc.stderr):
                    if stream is not None:
                        stream.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
