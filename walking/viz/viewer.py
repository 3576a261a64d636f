"""See a model or a motion in the browser: live Meshcat, or one self-contained HTML file.

Both paths draw the same :class:`Scene`, a list of Meshcat commands:

* the robot from its URDF's visuals (boxes, cylinders, spheres and meshes, the meshes'
  triangles inlined; :class:`RobotGeometry`), placed by Pinocchio's forward kinematics;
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
import warnings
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
from rotto_dyn.sources import resolve_uri
from walking.viz.motion import Motion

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
#: side of the cube drawn in place of an unreadable mesh on a massless link [m]
MASSLESS_CUBE = 0.02
#: thinnest side of an equivalent box [m]: a point mass (no rotational inertia) stays visible
MIN_BOX_SIDE = 0.002


class MeshWarning(UserWarning):
    """A visual mesh the viewer cannot find or read; it draws a box in its place."""


@dataclass
class _Part:
    name: str
    index: int
    """index of the part's object in Pinocchio's geometry model"""
    shape: dict[str, Any]
    intrinsic: Array
    """placement (4x4) of the drawn shape in the part's frame (the URDF visual's)"""
    radius: float
    """radius of a sphere about the part's origin that holds it [m] (for framing)"""


@dataclass(frozen=True)
class _MeshVisual:
    """A URDF ``<visual>`` whose geometry is a ``<mesh>``: the ``k``-th visual of ``link``."""

    link: str
    k: int
    filename: str
    scale: tuple[float, ...]
    """the ``scale`` attribute (three factors; one factor for all axes)"""


def _split_meshes(text: str) -> tuple[str, dict[tuple[str, int], _MeshVisual]]:
    """The URDF text with every visual ``<mesh>`` replaced by a unit ``<box>``, and the
    meshes replaced, keyed by (link, index of the visual among the link's visuals).

    Pinocchio's geometry builder then opens no file (it refuses a mesh it cannot find or a
    ``package://`` it cannot resolve), while the parts' names, parent frames, placements
    and colours stay its own; the meshes themselves are drawn from the files that
    :func:`rotto_dyn.sources.resolve_uri` finds.
    """
    from xml.etree import ElementTree

    root = ElementTree.fromstring(text)
    meshes: dict[tuple[str, int], _MeshVisual] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        for k, visual in enumerate(link.findall("visual")):
            geometry = visual.find("geometry")
            mesh = None if geometry is None else geometry.find("mesh")
            if geometry is None or mesh is None:
                continue
            factors = tuple(float(s) for s in mesh.get("scale", "1 1 1").split())
            scale = factors * 3 if len(factors) == 1 else factors
            meshes[name, k] = _MeshVisual(name, k, mesh.get("filename", ""), scale)
            geometry.remove(mesh)
            ElementTree.SubElement(geometry, "box", size="1 1 1")
    return ElementTree.tostring(root, encoding="unicode"), meshes


def _read_mesh(path: Path) -> tuple[Array, Array]:
    """Vertices ``(n, 3)`` [the file's unit, m for a URDF] and triangles ``(m, 3)``
    (vertex indices) of a mesh file: STL, DAE, OBJ or any format ``trimesh`` reads (a file
    of several meshes is merged, each placed by the file's own scene graph).

    Raises:
        ValueError: the file holds no triangle; and whatever ``trimesh`` raises for a file
            it cannot read.
    """
    import trimesh

    mesh = trimesh.load_mesh(path)
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError("it holds no triangle")
    return np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)


def equivalent_box(inertia: pin.Inertia) -> tuple[Array, Array] | None:
    """The solid box with a link's mass and principal moments of inertia: its sides [m]
    and its placement (4x4) in the link's frame, centred at the centre of mass with its
    edges along the principal axes; None for a massless link.

    A solid box of mass :math:`m` and sides :math:`a_1, a_2, a_3` has the principal moments
    :math:`I_i = m (a_j^2 + a_k^2) / 12`, hence

    .. math:: a_i = \\sqrt{6 (I_j + I_k - I_i) / m}

    Each side is at least :data:`MIN_BOX_SIDE` (a point mass; moments that break the
    triangle inequality :math:`I_i \\le I_j + I_k` by round-off).

    Args:
        inertia: the link's inertia in its frame (mass [kg], centre of mass [m], rotational
            inertia about the centre of mass [kg m^2]).
    """
    m = float(inertia.mass)
    if m <= 0.0:
        return None
    moments, axes = np.linalg.eigh(np.asarray(inertia.inertia, float))
    if np.linalg.det(axes) < 0.0:  # a rotation, not a reflection
        axes[:, 2] = -axes[:, 2]
    sides = np.sqrt(np.maximum(6.0 * (moments.sum() - 2.0 * moments) / m, 0.0))
    H = np.eye(4)
    H[:3, :3] = axes
    H[:3, 3] = np.asarray(inertia.lever, float)
    return np.maximum(sides, MIN_BOX_SIDE), H


def _primitive(obj: pin.GeometryObject, robot: str) -> tuple[Any, Array, float]:
    """Meshcat geometry, intrinsic placement and framing radius [m] of a URDF box,
    cylinder or sphere."""
    import meshcat.geometry as mg

    g = obj.geometry
    kind = type(g).__name__
    if kind == "Box":
        return (
            mg.Box((2.0 * np.asarray(g.halfSide)).tolist()),
            np.eye(4),
            float(np.linalg.norm(g.halfSide)),
        )
    if kind == "Sphere":
        return mg.Sphere(float(g.radius)), np.eye(4), float(g.radius)
    if kind == "Cylinder":
        rx = np.eye(4)  # Meshcat's cylinders lie along y, URDF's along z
        rx[:3, :3] = pin.utils.rotate("x", math.pi / 2)
        return (
            mg.Cylinder(2.0 * float(g.halfLength), float(g.radius)),
            rx,
            math.hypot(float(g.halfLength), float(g.radius)),
        )
    raise ViewerError(
        f"{robot}: visual {obj.name!r} is a {kind}; the viewer draws boxes, cylinders, "
        "spheres and meshes"
    )


class RobotGeometry:
    """A robot's URDF visuals, posed by Pinocchio's forward kinematics.

    Built from ``robot.urdf_text`` alone (no file needed but the meshes): Pinocchio's
    geometry builder places every ``<visual>`` (one part each, named ``<link>_<k>`` as
    Pinocchio names them); boxes, cylinders and spheres are drawn as such, meshes (STL, DAE,
    OBJ, read by ``trimesh``, the URDF's ``scale`` applied, a mirroring scale keeping the
    faces outward) as triangle meshes inlined in the scene. Mesh files are found by
    :func:`rotto_dyn.sources.resolve_uri` (``package://`` in the spec's package folders,
    example-robot-data's, the folders above ``robot.path``).

    A mesh that cannot be found or read is drawn as its link's *equivalent box*
    (:func:`equivalent_box`: the solid box of the link's mass and principal moments, at its
    centre of mass along its principal axes), or, on a massless link, as a
    :data:`MASSLESS_CUBE` cube at the visual's origin. Each such mesh issues a
    :class:`MeshWarning` naming the link, the file and why; :attr:`warnings` keeps the
    messages (for a command line to print).

    Attributes:
        parts: one per URDF visual, in Pinocchio's geometry order.
        warnings: the messages of the meshes drawn as boxes.
        missing: of those, the meshes that could not be found or read (link, file and why),
            one line each: what a command line refuses unless told to draw boxes.
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.warnings: list[str] = []
        self.missing: list[str] = []
        text, meshes = _split_meshes(robot.urdf_text)
        if "<visual" not in text:
            text = self._boxes_for(text)
        if robot.spec.base == "free_flyer":
            self.ref = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
        else:
            self.ref = pin.buildModelFromXML(text)
        self.ref_data = self.ref.createData()
        self.geom = pin.buildGeomFromUrdfString(self.ref, text, pin.GeometryType.VISUAL)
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
        files: dict[Path, tuple[Array, Array] | Exception] = {}
        seen: dict[str, int] = {}
        self.parts: list[_Part] = []
        for index, obj in enumerate(self.geom.geometryObjects):
            link = self.ref.frames[obj.parentFrame].name
            k = seen[link] = seen.get(link, -1) + 1
            mesh = meshes.get((link, k))
            if mesh is None:
                shape, intrinsic, radius = _primitive(obj, robot.name)
            else:
                shape, intrinsic, radius = self._mesh(obj, mesh, files)
            rgba = np.clip(np.asarray(obj.meshColor, float), 0.0, 1.0)
            colour = int(rgba[0] * 255) << 16 | int(rgba[1] * 255) << 8 | int(rgba[2] * 255)
            self.parts.append(
                _Part(obj.name, index, _mesh(shape, colour, float(rgba[3])), intrinsic, radius)
            )

    def _boxes_for(self, text: str) -> str:
        """A URDF without any ``<visual>``: each link with mass gets its equivalent box as
        its visual (and a warning says so), so that the robot can be seen at all."""
        from xml.etree import ElementTree

        root = ElementTree.fromstring(text)
        drawn = []
        for link in root.findall("link"):
            box = equivalent_box(
                self.robot.link_inertias.get(link.get("name", ""), pin.Inertia.Zero())
            )
            if box is None:
                continue
            sides, H = box
            rpy = pin.rpy.matrixToRpy(H[:3, :3])
            visual = ElementTree.SubElement(link, "visual")
            ElementTree.SubElement(
                visual,
                "origin",
                xyz=" ".join(repr(float(x)) for x in H[:3, 3]),
                rpy=" ".join(repr(float(x)) for x in rpy),
            )
            geometry = ElementTree.SubElement(visual, "geometry")
            ElementTree.SubElement(geometry, "box", size=" ".join(repr(float(x)) for x in sides))
            drawn.append(link.get("name", ""))
        message = (
            f"{self.robot.name}: the URDF has no visual geometry; its {len(drawn)} links with "
            "mass are drawn as their equivalent boxes (mass and inertia)"
        )
        self.warnings.append(message)
        warnings.warn(message, MeshWarning, stacklevel=3)
        return ElementTree.tostring(root, encoding="unicode")

    def _mesh(
        self,
        obj: pin.GeometryObject,
        mesh: _MeshVisual,
        files: dict[Path, tuple[Array, Array] | Exception],
    ) -> tuple[Any, Array, float]:
        """Meshcat geometry, intrinsic placement and framing radius [m] of a mesh visual
        (its box when the file cannot be found or read). ``files`` holds the files read
        so far (a mesh several links share is read once)."""
        import meshcat.geometry as mg

        robot = self.robot
        path, how = resolve_uri(mesh.filename, robot.path, robot.spec.package_dirs)
        if path is not None:
            if path not in files:
                try:
                    files[path] = _read_mesh(path)
                except Exception as exc:  # trimesh raises many kinds for a bad file
                    files[path] = exc
            read = files[path]
            if not isinstance(read, Exception):
                scale = np.asarray(mesh.scale, float)
                vertices = read[0] * scale
                # a mirroring scale turns the faces inside out: swap their winding back
                faces = read[1] if np.prod(scale) >= 0.0 else read[1][:, ::-1]
                radius = float(np.linalg.norm(vertices, axis=1).max())
                return mg.TriangularMeshGeometry(vertices, faces), np.eye(4), radius
            how = f"{path} cannot be read ({type(read).__name__}: {read})"
        box = equivalent_box(robot.link_inertias[mesh.link])
        if box is None:
            sides, intrinsic = np.full(3, MASSLESS_CUBE), np.eye(4)
            drawn = f"a {MASSLESS_CUBE * 100:g} cm cube at the visual's origin (massless link)"
        else:
            sides, in_link = box
            # the part's frame is the visual's; the box sits in the link's frame
            visual_in_link = self.ref.frames[obj.parentFrame].placement.actInv(obj.placement)
            intrinsic = np.linalg.solve(visual_in_link.homogeneous, in_link)
            drawn = "its link's equivalent box (mass and inertia)"
        problem = f"{robot.name}: link {mesh.link!r}: cannot draw the mesh {mesh.filename!r}: {how}"
        self.missing.append(problem)
        message = f"{problem}; drawn as {drawn}"
        self.warnings.append(message)
        warnings.warn(message, MeshWarning, stacklevel=3)
        radius = float(np.linalg.norm(intrinsic[:3, 3]) + 0.5 * np.linalg.norm(sides))
        return mg.Box(sides.tolist()), intrinsic, radius

    def placements(self, q: Array) -> list[Array]:
        """World 4x4 placement of each part at a configuration of the full robot."""
        qr = pin.neutral(self.ref)
        qr[self._ref_idx] = np.asarray(q, float)[self._robot_idx]
        pin.forwardKinematics(self.ref, self.ref_data, qr)
        pin.updateGeometryPlacements(self.ref, self.ref_data, self.geom, self.geom_data)
        return [self.geom_data.oMg[p.index].homogeneous.copy() for p in self.parts]


_GEOMETRY: dict[tuple[str, str, str, str], RobotGeometry] = {}


def geometry(robot: RobotModel) -> RobotGeometry:
    """The geometry of ``robot``'s full model, built once per robot (name, URDF, where it
    lives and package folders: what the mesh files are found by)."""
    full = robot.full()
    key = (full.name, full.parameters_hash, str(full.path), repr(full.spec.package_dirs))
    if key not in _GEOMETRY:
        _GEOMETRY[key] = RobotGeometry(full)
    return _GEOMETRY[key]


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


def pose_scene(robot: RobotModel | str, q: Array, view: str | None = None) -> Scene:
    """A still picture of a bundled robot at one configuration of its full model."""
    return build_scene(Motion(robot, np.zeros(1), np.atleast_2d(q)), view=view)  # type: ignore[arg-type]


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
