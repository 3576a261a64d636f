"""The feet's contacts, from their geometry: a sole polygon, or a point foot.

The foot's collision geometry (its visual geometry if it has none), of the foot link and of
the links fixed to it: boxes, cylinders and spheres by their shape, meshes by their vertices
(found by :func:`rotto_dyn.sources.resolve_uri`). The points within :data:`SOLE_BAND` of the
lowest one, seen from above, have a convex hull: a sole (a flat foot) if its area is at
least :data:`MIN_SOLE_AREA`, else a point foot. A sole must lie in its foot frame's z = 0
plane (within :data:`SOLE_PLANE_TOL`; :class:`SoleBelowFrameError` says how far below it is
otherwise), the frame's z axis vertical when the robot stands at its neutral configuration.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rotto_dyn.errors import SpecError
from rotto_dyn.joints import joint_kind, placements
from rotto_dyn.sources import resolve_uri
from rotto_dyn.spec import Contact

if TYPE_CHECKING:
    from rotto_dyn.model import RobotModel

#: points of the foot's geometry this close [m] to its lowest point make the sole
SOLE_BAND = 2e-3
#: a hull of the sole's points smaller than this [m^2] is a point foot (1 cm^2)
MIN_SOLE_AREA = 1e-4
#: how far [m] a sole may be from its foot frame's z = 0 plane
SOLE_PLANE_TOL = 2e-3
#: how far [m] a given sole's corner may be outside the foot's geometry, seen from above
SOLE_OUTSIDE_TOL = 0.01


def _rigid_links(robot: RobotModel, link: str) -> list[str]:
    """``link`` and the links fixed to it (through fixed joints, up and down)."""
    parent = {j.child: j for j in robot.urdf.robot.joints}
    children: dict[str, list[tuple[str, str]]] = {}
    for j in robot.urdf.robot.joints:
        children.setdefault(j.parent, []).append((j.child, j.type))
    top = link
    while top in parent and parent[top].type == "fixed":
        top = parent[top].parent
    out, stack = [], [top]
    while stack:
        lk = stack.pop()
        out.append(lk)
        stack += [c for c, t in children.get(lk, []) if t == "fixed"]
    return out


def _shape_points(
    geometry: Any, scale_dirs: tuple[Path | None, tuple[str, ...]]
) -> tuple[np.ndarray | None, str]:
    """Points [m] of a URDF geometry in its own frame, and what it is."""
    g = geometry
    if getattr(g, "box", None) is not None:
        sx, sy, sz = np.asarray(g.box.size, dtype=np.float64) / 2
        corners = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
        return corners, "box"
    if getattr(g, "cylinder", None) is not None:
        r, h = float(g.cylinder.radius), float(g.cylinder.length)
        t = np.linspace(0, 2 * np.pi, 32, endpoint=False)
        ring = np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
        pts = [np.column_stack([ring, np.full(len(t), z)]) for z in (-h / 2, h / 2)]
        return np.vstack(pts), "cylinder"
    if getattr(g, "sphere", None) is not None:
        r = float(g.sphere.radius)
        return np.array([[0.0, 0.0, -r]]), "sphere"
    mesh = getattr(g, "mesh", None)
    if mesh is not None:
        urdf_path, dirs = scale_dirs
        path, how = resolve_uri(str(mesh.filename), urdf_path, dirs)
        if path is None:
            return None, f"mesh {mesh.filename} ({how})"
        try:
            import trimesh

            loaded = trimesh.load(str(path), force="mesh")
            vertices = np.asarray(loaded.vertices, dtype=np.float64)  # type: ignore[attr-defined]
        except Exception as exc:  # a file trimesh cannot read
            return None, f"mesh {path} unreadable ({exc})"
        scale = (
            np.ones(3)
            if mesh.scale is None
            else np.broadcast_to(np.asarray(mesh.scale, dtype=np.float64), 3)
        )
        return vertices * scale, f"mesh {path.name}"
    return None, "unknown geometry"


def foot_points(robot: RobotModel, frame: str) -> tuple[np.ndarray, list[str]]:
    """Points [m] of the foot's collision geometry (else its visual geometry), in the foot
    frame, and a description of each geometry used (or skipped, and why)."""
    q = robot.neutral()
    place = placements(robot, q)
    if frame not in place:
        raise SpecError(f"{robot.name}: no frame {frame!r}")
    foot = place[frame]
    link = frame if frame in robot.urdf.link_map else None
    if frame in robot.spec.frames:  # a frame the spec adds: the link it is fixed to
        link = robot.spec.frames[frame][0]
    if link is None and frame in robot.urdf.joint_map:  # a joint frame: its child link
        link = robot.urdf.joint_map[frame].child
    fid = robot.model.getFrameId(frame)
    while link is None:  # another frame: the link it is fixed to, up the frame tree
        fid = robot.model.frames[fid].parentFrame
        name = robot.model.frames[fid].name
        if name in robot.urdf.link_map:
            link = name
        elif fid == 0:
            raise SpecError(f"{robot.name}: the frame {frame!r} is on no link of the URDF")
    links = _rigid_links(robot, link)
    where = (robot.path, robot.spec.package_dirs)
    for kind in ("collisions", "visuals"):
        pts, used = [], []
        for name in links:
            for item in getattr(robot.urdf.link_map[name], kind):
                local, what = _shape_points(item.geometry, where)
                if local is None:
                    used.append(f"{kind[:-1]} of {name}: {what} skipped")
                    continue
                origin = np.eye(4) if item.origin is None else np.asarray(item.origin, float)
                world = place[name].homogeneous @ origin
                in_link = world[:3, :3] @ local.T + world[:3, 3:4]
                in_foot = foot.rotation.T @ (in_link - foot.translation[:, None])
                pts.append(in_foot.T)
                used.append(f"{kind[:-1]} {what} of {name}")
        if pts:
            return np.vstack(pts), used
    return np.zeros((0, 3)), [f"no collision or visual geometry on {', '.join(links)}"]


def _hull(points: np.ndarray) -> np.ndarray:
    """The convex hull (k, 2) of points seen from above, counter-clockwise."""
    from scipy.spatial import ConvexHull, QhullError

    xy = np.unique(np.round(points[:, :2], 12), axis=0)
    if len(xy) < 3:
        return xy
    try:
        hull = ConvexHull(xy)
    except QhullError:  # collinear
        return xy[:2]
    return xy[hull.vertices]  # counter-clockwise for 2-D hulls


def _area(P: np.ndarray) -> float:
    if len(P) < 3:
        return 0.0
    return 0.5 * float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))


def find_contact(robot: RobotModel, frame: str) -> Contact:
    """How the foot ``frame`` touches the ground (module docstring).

    Raises:
        SpecError: a flat sole that is not in the frame's z = 0 plane, or a frame whose z
            axis is not vertical at the neutral configuration; a foot with no geometry.
    """
    pts, used = foot_points(robot, frame)
    if len(pts) == 0:
        raise SpecError(
            f"{robot.name}: foot {frame!r} has no usable geometry ({'; '.join(used)}); give "
            "its contact in the spec ([feet.left] contact = 'flat' with sole = [[x, y], ...], "
            "or contact = 'point')"
        )
    z0 = float(np.min(pts[:, 2]))
    band = pts[pts[:, 2] <= z0 + SOLE_BAND]
    hull = _hull(band)
    area = _area(hull)
    what = "; ".join(u for u in used if "skipped" not in u) or "geometry"
    skipped = [u for u in used if "skipped" in u]
    note = f" ({'; '.join(skipped)})" if skipped else ""
    if area < MIN_SOLE_AREA:
        pivot, why = _point_pivot(robot)
        return Contact(
            "point",
            pivot=pivot,
            source=(
                f"inferred from {what}{note}: its lowest points span {area * 1e4:.3g} cm^2, a "
                f"point foot at {frame}'s origin; the geometry reaches {-z0:.4g} m below it "
                f"(the ground is taken at the feet frames' height); {why}"
            ),
        )
    tilt = _frame_tilt(robot, frame)
    if tilt > 1e-6:
        raise SpecError(
            f"{robot.name}: foot frame {frame!r} is tilted {math.degrees(tilt):.3g} deg at the "
            "neutral configuration; a flat foot's frame has its z axis normal to the sole. Name "
            "a frame on the sole, or give the contact in the spec"
        )
    sole = tuple((float(x), float(y)) for x, y in hull)
    contact = Contact(
        "flat",
        sole=sole,
        source=(
            f"inferred from {what}{note}: the convex hull of its points within {SOLE_BAND * 1e3:g} "
            f"mm of the lowest, {area * 1e4:.4g} cm^2"
        ),
    )
    if abs(z0) > SOLE_PLANE_TOL:
        raise SoleBelowFrameError(
            f"{robot.name}: the sole of foot {frame!r} ({what}) is {-z0:.4g} m below the "
            f"frame, not in its z = 0 plane (tolerance {SOLE_PLANE_TOL} m); name the frame on "
            "the sole (a sole link), or give the contact in the spec",
            contact,
            -z0,
        )
    return contact


class SoleBelowFrameError(SpecError):
    """A foot's sole found, but below its frame's z = 0 plane by :attr:`depth` [m]."""

    def __init__(self, message: str, contact: Contact, depth: float) -> None:
        super().__init__(message)
        self.contact = contact
        self.depth = depth


def _point_pivot(robot: RobotModel) -> tuple[tuple[str, ...], str]:
    """A point foot's pivot axes: a planar robot's (every joint about one world axis) turns
    about that axis; any other about pitch, roll and yaw."""
    kinds = {joint_kind(robot, j) for j in robot.actuated_joint_names}
    if len(kinds) == 1 and kinds <= {"pitch", "roll"}:
        (kind,) = kinds
        return (kind,), f"every joint turns about the {kind} axis: a planar model, its pivot too"
    return ("pitch", "roll", "yaw"), "a 3-D robot: its pivot turns about pitch, roll and yaw"


def _frame_tilt(robot: RobotModel, frame: str) -> float:
    R = placements(robot, robot.neutral())[frame].rotation
    return math.acos(max(-1.0, min(1.0, float(R[2, 2]))))


def check_contact(robot: RobotModel, frame: str, contact: Contact) -> None:
    """A given sole lies under its foot: every corner within :data:`SOLE_OUTSIDE_TOL` of the
    foot's geometry seen from above (when the foot has geometry), and the frame's z axis
    vertical at the neutral configuration.

    Raises:
        SpecError: naming the corner and how far outside it is.
    """
    if contact.kind != "flat":
        return
    tilt = _frame_tilt(robot, frame)
    if tilt > 1e-6:
        raise SpecError(
            f"{robot.name}: foot frame {frame!r} is tilted {math.degrees(tilt):.3g} deg at the "
            "neutral configuration; a sole lies in its foot frame's x-y plane, so the frame's z "
            "axis must be vertical"
        )
    pts, _ = foot_points(robot, frame)
    if len(pts) == 0:
        return
    hull = _hull(pts)
    if len(hull) < 3:
        return
    from rotto_dyn.geometry import polygon_margin

    for corner in contact.polygon:
        margin = polygon_margin(hull, corner)
        if margin < -SOLE_OUTSIDE_TOL:
            raise SpecError(
                f"{robot.name}: sole corner ({corner[0]:.4g}, {corner[1]:.4g}) m of foot "
                f"{frame!r} is {-margin:.3g} m outside the foot's geometry seen from above; a "
                "sole is under its foot (corners in the foot frame, metres)"
            )
