"""A robot's URDF visuals as the viewer draws them (:class:`RobotGeometry`): boxes,
cylinders and spheres as such, meshes (STL, DAE, OBJ) as triangle meshes, and a link's
*equivalent box* (:func:`equivalent_box`) in place of a mesh that cannot be found or read;
each part posed by Pinocchio's forward kinematics."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import ViewerError
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array
from rotto_dyn.sources import resolve_uri


def mesh_object(geometry: Any, colour: int, opacity: float = 1.0) -> dict[str, Any]:
    """``geometry`` (a Meshcat geometry) as a lowered Meshcat mesh of ``colour``
    (``0xRRGGBB``) and ``opacity`` in a Lambert material."""
    import meshcat.geometry as mg

    mat = mg.MeshLambertMaterial(color=colour, opacity=opacity, transparent=opacity < 1.0)
    return mg.Mesh(geometry, mat).lower()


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
                _Part(
                    obj.name, index, mesh_object(shape, colour, float(rgba[3])), intrinsic, radius
                )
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
