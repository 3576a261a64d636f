"""What a robot spec leaves out, inferred from the URDF and checked numerically.

:func:`complete` fills in a spec's feet, contacts, mirror map and DOF-ladder stages, and
verifies the ones given. Nothing is taken on trust:

* **Feet**: the lowest pair of end links (links below which no joint moves) that are
  mirror images of each other about the robot's sagittal plane (the root link's x-z plane at
  the neutral configuration); ``left`` is the one on the +y side. Several pairs at the same
  height: a name with ``sole``, ``foot``, ``ankle`` or ``toe`` decides, else an error asks.
* **Contacts**: the foot's collision geometry (its visual geometry if it has none), of the
  foot link and of the links fixed to it: boxes, cylinders and spheres by their shape, meshes
  by their vertices. The points within :data:`SOLE_BAND` of the lowest one, seen from above,
  have a convex hull: a sole (a flat foot) if its area is at least :data:`MIN_SOLE_AREA`, else
  a point foot. A sole must lie in its foot frame's z = 0 plane (within
  :data:`SOLE_PLANE_TOL`), the frame's z axis vertical when the robot stands at its neutral
  configuration.
* **Mirror map**: joint names paired by the first naming rule of :data:`MIRROR_RULES` that
  pairs every joint whose name carries a side; joints without one mirror to themselves. Each
  pair's sign is measured (the sign for which the mirror joint moves the mirror link to the
  mirror placement), and the whole map is verified at seeded random configurations: the
  mirrored joint values must mirror every paired link, both feet included, to
  :data:`MIRROR_TOL`. Otherwise the spec gets no map and commands that need one say why.
* **DOF ladder**: from the joint axes of the two legs (the joints between the root and each
  foot) at the neutral configuration: pitch joints first, then roll, then yaw (and joints on
  no principal axis last). The swing foot's last pitch and roll joints (its ankle) stay
  locked on a flat foot, so that its sole can be flat at both ends of a step.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from difflib import get_close_matches
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import MirrorError, SpecError
from rotto_dyn.sources import resolve_uri
from rotto_dyn.spec import SIDES, Contact, LadderStage, RobotSpec, Side

if TYPE_CHECKING:
    from rotto_dyn.model import RobotModel
    from rotto_dyn.multibody import MultiBody
    from rotto_dyn.stance import StanceModel

#: a spec's ``sources["base"]`` while the base is still to be inferred (a URDF alone): a
#: floating base when two feet are found, else the root link fixed to the world
BASE_TO_INFER = "to infer"
#: points of the foot's geometry this close [m] to its lowest point make the sole
SOLE_BAND = 2e-3
#: a hull of the sole's points smaller than this [m^2] is a point foot (1 cm^2)
MIN_SOLE_AREA = 1e-4
#: how far [m] a sole may be from its foot frame's z = 0 plane
SOLE_PLANE_TOL = 2e-3
#: how far [m] a given sole's corner may be outside the foot's geometry, seen from above
SOLE_OUTSIDE_TOL = 0.01
#: how far [m, rad] two feet may differ from mirror images and still pair
FOOT_PAIR_TOL = 1e-6
#: mirror images must agree this well [m, and rotation-matrix entries]: URDF files print five
#: or six decimals, so a symmetric robot's numbers can miss by 10 microns (Unitree's G1 does);
#: a wrong pair or sign moves a link by centimetres
MIRROR_TOL = 1e-4
#: mirrored joint axes must agree to this (|cos| of the angle between them, from 1)
AXIS_MIRROR_TOL = 1e-9
#: a joint axis within this angle [rad] of a principal axis is a pitch, roll or yaw joint
AXIS_TOL = math.radians(5.0)
#: configurations the mirror map is verified at, and their seed
MIRROR_SAMPLES = 3
MIRROR_SEED = 20261224
#: at most this many joints' signs are found from the dynamics alone (2^n trials)
MAX_AMBIGUOUS = 8
#: name hints of a foot frame, strongest first
FOOT_HINTS = ("sole", "foot", "ankle", "toe")
#: the reflection of the world in its x-z plane
REFLECT = np.diag([1.0, -1.0, 1.0])

#: naming rules of a left/right pair: (label, the left name's pattern, the right name's
#: pattern, the left token, the right token); a rule maps a name that one pattern matches to
#: the name with the other token in its place
MIRROR_RULES: tuple[tuple[str, str, str, str, str], ...] = (
    ("left/right", r"(?<![A-Za-z])left(?![a-z])", r"(?<![A-Za-z])right(?![a-z])", "left", "right"),
    ("Left/Right", r"(?<![A-Za-z])Left(?![a-z])", r"(?<![A-Za-z])Right(?![a-z])", "Left", "Right"),
    (
        "LEFT/RIGHT",
        r"(?<![A-Za-z])LEFT(?![A-Za-z])",
        r"(?<![A-Za-z])RIGHT(?![A-Za-z])",
        "LEFT",
        "RIGHT",
    ),
    ("l_/r_", r"^l_", r"^r_", "l_", "r_"),
    ("L/R prefix", r"^L(?=[A-Z_])", r"^R(?=[A-Z_])", "L", "R"),
    ("FL/FR", r"^FL(?=[_A-Z])", r"^FR(?=[_A-Z])", "FL", "FR"),
    ("_l/_r", r"_l(?=$|_)", r"_r(?=$|_)", "_l", "_r"),
    ("_L/_R", r"_L(?=$|_)", r"_R(?=$|_)", "_L", "_R"),
    ("l/r prefix", r"^l(?=[A-Z])", r"^r(?=[A-Z])", "l", "r"),
)


@dataclass(frozen=True)
class _Rule:
    label: str
    left: re.Pattern[str]
    right: re.Pattern[str]
    left_token: str
    right_token: str

    def other(self, name: str) -> str | None:
        """The name's mirror under this rule, None if the name carries no side."""
        if self.left.search(name):
            return self.left.sub(self.right_token, name, count=1)
        if self.right.search(name):
            return self.right.sub(self.left_token, name, count=1)
        return None


def _rules() -> list[_Rule]:
    return [
        _Rule(label, re.compile(lp), re.compile(rp), lt, rt)
        for label, lp, rp, lt, rt in MIRROR_RULES
    ]


# ---------------------------------------------------------------------------- entry
def complete(robot: RobotModel) -> RobotModel:
    """``robot`` with its spec completed (module docstring) and its given parts verified.

    Raises:
        SpecError: a given part that does not match the URDF (a wrong foot frame, a mirror
            map that does not mirror, a sole not under its foot).
    """
    spec = robot.spec
    sources = dict(spec.sources)
    if not robot.is_biped:
        if spec.base == "fixed":
            return robot
        feet, why = find_feet(robot)
        if feet is None:
            sources.setdefault("feet", f"none found: {why}")
            if sources.get("base") == BASE_TO_INFER:
                sources["base"] = "inferred: no two feet found, the root link fixed to the world"
                return robot._variant(spec.with_(base="fixed", sources=sources))
            return robot._variant(spec.with_(sources=sources))
        sources["feet"] = f"inferred: {why}"
        if sources.get("base") == BASE_TO_INFER:
            sources["base"] = "inferred: two feet found, a floating base"
        spec = spec.with_(feet=feet)
    else:
        check_feet(robot)
        sources.setdefault("feet", "given")
    if spec.base != "free_flyer":
        spec = spec.with_(base="free_flyer")
    full = robot if not spec.locked and spec.feet == robot.spec.feet else None
    full = full or robot._variant(spec.with_(locked={}))
    if spec.contacts is None:
        assert spec.feet is not None
        try:
            spec, full, how = _infer_contacts(robot, spec, full)
        except SpecError as exc:  # said when a command needs the contacts
            sources["contacts"] = f"none: {exc}"
        else:
            sources["contacts"] = how
    else:
        for side in SIDES:
            assert spec.feet is not None and spec.contacts is not None
            check_contact(full, spec.feet[side], spec.contacts[side])
        sources.setdefault("contacts", "given")
    full = robot._variant(spec.with_(locked={}))
    if spec.mirror is None:
        mirror, why = find_mirror(full, spec)
        sources["mirror"] = ("inferred: " if mirror is not None else "none: ") + why
        spec = spec.with_(mirror=mirror)
    else:
        sources.setdefault("mirror", "given; " + verify_mirror(full, spec, dict(spec.mirror)))
    if spec.ladder:
        _check_ladder(full, spec)
        sources.setdefault("ladder", "given")
    elif spec.contacts is not None:
        ladder, why = derive_ladder(full, spec)
        spec = spec.with_(ladder=ladder)
        sources["ladder"] = why
    else:
        sources["ladder"] = "none: the feet's contacts are not known"
    return robot._variant(spec.with_(sources=sources))


# ---------------------------------------------------------------------------- feet
def _placements(robot: RobotModel, q: np.ndarray) -> dict[str, pin.SE3]:
    """World placement of every frame (link and joint frames) at ``q``."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return {f.name: robot.data.oMf[i].copy() for i, f in enumerate(robot.model.frames)}


def _end_links(robot: RobotModel) -> list[str]:
    """Links below which no joint moves (the ends of the kinematic chains), root excluded."""
    children: dict[str, list[tuple[str, str]]] = {}
    for j in robot.urdf.robot.joints:
        children.setdefault(j.parent, []).append((j.child, j.type))

    def moves_below(link: str) -> bool:
        return any(t != "fixed" or moves_below(c) for c, t in children.get(link, []))

    def moved(link: str) -> bool:
        parent = {j.child: j for j in robot.urdf.robot.joints}
        while link in parent:
            if parent[link].type != "fixed":
                return True
            link = parent[link].parent
        return False

    return [
        lk.name
        for lk in robot.urdf.robot.links
        if lk.name != robot.root_link and not moves_below(lk.name) and moved(lk.name)
    ]


def _mirrored(a: pin.SE3, b: pin.SE3) -> float:
    """How far ``b`` is from the mirror image of ``a`` (position [m] and rotation entries)."""
    dp = float(np.max(np.abs(REFLECT @ a.translation - b.translation)))
    dR = float(np.max(np.abs(REFLECT @ a.rotation @ REFLECT - b.rotation)))
    return max(dp, dR)


def find_feet(robot: RobotModel) -> tuple[dict[Side, str] | None, str]:
    """The two feet of a free-flyer robot (module docstring), and how they were found or why
    not."""
    place = _placements(robot, robot.neutral())
    ends = [n for n in _end_links(robot) if n in place]
    if len(ends) < 2:
        return None, f"{len(ends)} end link(s) ({ends}); a biped has two feet"
    ends.sort(key=lambda n: place[n].translation[2])
    pairs = []
    for i, a in enumerate(ends):
        for b in ends[i + 1 :]:
            pa, pb = place[a], place[b]
            if _mirrored(pa, pb) >= FOOT_PAIR_TOL:
                continue
            if abs(pa.translation[1]) > FOOT_PAIR_TOL or _named_pair(a, b) is not None:
                pairs.append((a, b))
    if not pairs:
        return None, (
            "no two end links are mirror images about the sagittal plane at the neutral "
            f"configuration (lowest end links: {ends[:4]})"
        )
    z = {p: float(place[p[0]].translation[2]) for p in pairs}
    lowest = min(z.values())
    tied = [p for p in pairs if z[p] < lowest + FOOT_PAIR_TOL]
    if len(tied) > 1:
        for hint in FOOT_HINTS:
            named = [p for p in tied if hint in p[0].lower()]
            if len(named) == 1:
                tied = named
                break
    if len(tied) > 1:
        return None, (
            f"{len(tied)} pairs of end links are equally low ({tied}); name the feet "
            "(--foot left=FRAME --foot right=FRAME)"
        )
    a, b = tied[0]
    if abs(place[a].translation[1]) > FOOT_PAIR_TOL:
        left, right = (a, b) if place[a].translation[1] > 0 else (b, a)
    else:  # a planar robot's feet coincide at rest: their names tell the sides
        left, right = _named_pair(a, b) or (a, b)
    return (
        {"left": left, "right": right},
        f"the lowest pair of end links mirrored about the sagittal plane, {lowest:.4g} m "
        f"below the root link at the neutral configuration (left: +y)",
    )


def _named_pair(a: str, b: str) -> tuple[str, str] | None:
    """(left, right) when a naming rule makes ``a`` and ``b`` a left/right pair."""
    for rule in _rules():
        if rule.left.search(a) and rule.other(a) == b:
            return a, b
        if rule.left.search(b) and rule.other(b) == a:
            return b, a
    return None


def check_feet(robot: RobotModel) -> None:
    """The spec's feet are frames of the robot, on opposite sides, and not the root."""
    frames = sorted({f.name for f in robot.model.frames})
    assert robot.spec.feet is not None
    for side, name in robot.spec.feet.items():
        if not robot.model.existFrame(name):
            near = get_close_matches(name, frames, n=3)
            hint = f"; did you mean {', '.join(near)}?" if near else ""
            raise SpecError(
                f"{robot.name}: the {side} foot frame {name!r} is not a frame of the URDF{hint} "
                "(`rotto robot show ROBOT --frames` lists them)"
            )
        if name == robot.root_link:
            raise SpecError(f"{robot.name}: the {side} foot {name!r} is the root link")


# ---------------------------------------------------------------------------- contacts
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
    place = _placements(robot, q)
    if frame not in place:
        raise SpecError(f"{robot.name}: no frame {frame!r}")
    foot = place[frame]
    link = frame if frame in robot.urdf.link_map else None
    if frame in robot.spec.frames:  # a frame the spec adds: the link it is fixed to
        link = robot.spec.frames[frame][0]
    if link is None:  # a joint frame: the link it moves with
        fid = robot.model.getFrameId(frame)
        parent_frame = robot.model.frames[robot.model.frames[fid].parentFrame].name
        link = parent_frame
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
    R = _placements(robot, robot.neutral())[frame].rotation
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


def _infer_contacts(
    robot: RobotModel, spec: RobotSpec, full: RobotModel
) -> tuple[RobotSpec, RobotModel, str]:
    """Both feet's contacts (:func:`find_contact`); a sole found below a foot link's frame
    gets a frame of its own there (``<link>_sole``, :attr:`RobotSpec.frames`), which becomes
    the foot. Returns the spec, its all-free model and how the contacts were found."""
    assert spec.feet is not None
    contacts: dict[Side, Contact] = {}
    frames = dict(spec.frames)
    feet = dict(spec.feet)
    added = []
    for side in SIDES:
        frame = feet[side]
        try:
            contacts[side] = find_contact(full, frame)
        except SoleBelowFrameError as exc:
            if frame not in full.urdf.link_map:
                raise
            name = f"{frame}_sole"
            frames[name] = (frame, (0.0, 0.0, -exc.depth))
            feet[side] = name
            contacts[side] = exc.contact
            added.append(f"{name} {exc.depth:.4g} m below {frame}")
    how = contacts["left"].source
    if added:
        how += f"; the soles lie below the feet's frames: frames added on them ({', '.join(added)})"
        spec = spec.with_(frames=frames, feet=feet, contacts=contacts)
        full = robot._variant(spec.with_(locked={}))
    else:
        spec = spec.with_(contacts=contacts)
    return spec, full, how


# ---------------------------------------------------------------------------- mirror
def _probe(robot: MultiBody, joint: str, limits: dict[str, tuple[float, float]]) -> float:
    """A joint value [rad or m] well inside the joint's limits, for measuring signs."""
    lo, hi = limits.get(joint, (-math.inf, math.inf))
    for value in (0.3, -0.3, 0.1, -0.1):
        if lo <= value <= hi:
            return value
    return 0.5 * (lo + hi) if math.isfinite(lo + hi) else 0.3


def pair_names(
    names: Iterable[str], also: Iterable[str] = ()
) -> tuple[_Rule | None, dict[str, str], str]:
    """The first rule of :data:`MIRROR_RULES` that pairs every one of ``names`` carrying a
    side with another of them (names without one map to themselves), preferring a rule
    that pairs some: the rule, the pairs (of ``names`` and of those of ``also`` whose
    partner exists), its label."""
    names = list(names)
    known = set(names)
    extra = list(also)
    every = known | set(extra)
    fallback = None
    for rule in _rules():
        out: dict[str, str] = {}
        sided = 0
        for n in names:
            other = rule.other(n)
            if other is None:
                out[n] = n
                continue
            if other not in known or other == n:
                break
            sided += 1
            out[n] = other
        else:
            if not all(out[out[n]] == n for n in names):
                continue
            for n in extra:
                other = rule.other(n)
                if other is None:
                    if not any(r.other(n) is not None for r in _rules()):
                        out[n] = n  # a name no rule gives a side: central
                elif other in every and other != n:
                    out[n] = other
            if sided:
                return rule, out, rule.label
            fallback = fallback or (rule, out, "no joint name carries a side")
    if fallback is not None:
        return fallback
    labels = ", ".join(r[0] for r in MIRROR_RULES)
    return None, {}, f"no naming rule ({labels}) pairs the joints"


def _stance_pair(robot: RobotModel) -> tuple[StanceModel, StanceModel]:
    """The robot on its left and right feet (welded flat if its contacts are unknown: the
    mirror map is a matter of kinematics)."""
    from rotto_dyn.stance import StanceModel

    if robot.spec.contacts is None:
        weld = Contact("flat", sole=((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)), source="mirror check")
        robot = robot._variant(robot.spec.with_(contacts={"left": weld, "right": weld}))
    return StanceModel(robot, "left"), StanceModel(robot, "right")


_PIVOT_SIGN = {"pitch": 1.0, "roll": -1.0, "yaw": -1.0}


def _stance_mirror_matrix(
    L: StanceModel, R: StanceModel, mirror: dict[str, tuple[str, float]]
) -> np.ndarray:
    """``P`` with ``v_R = P v_L``: the right-stance velocity mirroring a left-stance one
    (URDF-level signs of ``mirror``, each stance model's joint signs applied; the pivot's
    pitch kept, its roll and yaw reversed)."""
    sL, sR = L.joint_map(), R.joint_map()
    P = np.zeros((R.nv, L.nv))
    for name in L.joint_names:
        if name == L.pivot:
            for k, axis in enumerate(L.pivot_axes):
                P[R._pivot_iv + k, L._pivot_iv + k] = _PIVOT_SIGN[axis]
            continue
        other, s = mirror[name]
        P[R.idx_v(other), L.idx_v(name)] = sL[name][1] * s * sR[other][1]
    return P


def _mirror_q(L: StanceModel, R: StanceModel, P: np.ndarray, qL: np.ndarray) -> np.ndarray:
    """The right-stance configuration ``P qL`` (one-value joints, in angles)."""
    qR = R.neutral()
    if L.pivot is not None:
        qR[R._pivot_q] = P[R._pivot_v, L._pivot_v] @ qL[L._pivot_q]
    by_v = {R.idx_v(n): n for n in R.joint_names}
    for name in L.joint_names:
        if name == L.pivot:
            continue
        col = L.idx_v(name)
        row = int(np.flatnonzero(P[:, col])[0])
        R.set_joint(qR, by_v[row], P[row, col] * L.joint_value(qL, name))
    return qR


@dataclass(frozen=True)
class _Mirror:
    """What the mirror check compares: frames paired by name (their origins), the feet
    (their whole placements), and, to tell a sign apart where no origin moves, the paired
    links' whole placements."""

    L: StanceModel
    R: StanceModel
    origins: dict[str, str]
    feet: dict[str, str]
    links: dict[str, str]

    def error(self, P: np.ndarray, qL: np.ndarray, whole_links: bool = False) -> tuple[float, str]:
        """How far the right-stance ``P qL`` is from the mirror image of the left-stance
        ``qL`` [m, and rotation entries for whole placements], and where."""
        qR = _mirror_q(self.L, self.R, P, qL)
        pl = _frames(self.L, qL)
        pr = _frames(self.R, qR)
        worst, where = 0.0, ""
        for a, b in self.origins.items():
            err = float(np.max(np.abs(REFLECT @ pl[a].translation - pr[b].translation)))
            if err > worst:
                worst, where = err, f"the origins of {a!r} and {b!r}"
        for a, b in self.feet.items():
            err = _mirrored(pl[a], pr[b])
            if err > worst:
                worst, where = err, f"the placements of {a!r} and {b!r}"
        if whole_links:  # how each link turned from its neutral placement, mirrored
            l0, r0 = _frames(self.L, self.L.neutral()), _frames(self.R, self.R.neutral())
            pl, pr = _frames(self.L, qL), _frames(self.R, qR)
            for a, b in self.links.items():
                turn_a = pl[a].rotation @ l0[a].rotation.T
                turn_b = pr[b].rotation @ r0[b].rotation.T
                err = float(np.max(np.abs(REFLECT @ turn_a @ REFLECT - turn_b)))
                if err > worst:
                    worst, where = err, f"the turns of {a!r} and {b!r}"
        return worst, where


def _frames(st: StanceModel, q: np.ndarray) -> dict[str, pin.SE3]:
    pin.framesForwardKinematics(st.model, st.data, q)
    return {f.name: st.data.oMf[i] for i, f in enumerate(st.model.frames)}


def _mirror_check(robot: RobotModel, spec: RobotSpec, pairs: dict[str, str]) -> _Mirror:
    L, R = _stance_pair(robot)
    names = {f.name for f in L.model.frames} & {f.name for f in R.model.frames}
    # the joints the spec leaves free, and the feet: what a step's mirror image is made of.
    # The rest (sensors, grippers, what the spec locks) may well be asymmetric on a real
    # robot; how far its masses are from symmetric is reported (_dynamic_asymmetry)
    free = [j for j in robot.actuated_joint_names if j not in spec.locked]
    origins = {a: pairs[a] for a in free if a in names and pairs.get(a) in names}
    assert spec.feet is not None
    feet = {spec.feet["right"]: spec.feet["left"], spec.feet["left"]: spec.feet["right"]}
    child = {j.name: j.child for j in robot.urdf.robot.joints}
    links = {child[a]: pairs[child[a]] for a in free if pairs.get(child[a]) in names}
    return _Mirror(L, R, origins, feet, links)


def _dynamic_asymmetry(m: _Mirror, P: np.ndarray) -> str:
    """How far the robot's masses are from mirror-symmetric at its neutral configuration
    (real robots' files are not exactly): the centre of mass off the sagittal plane [m] and
    the mass matrix's mirror mismatch (relative)."""
    qL = m.L.neutral()
    qR = _mirror_q(m.L, m.R, P, qL)
    dc = float(np.max(np.abs(REFLECT @ np.asarray(m.L.com(qL)) - np.asarray(m.R.com(qR)))))
    ML, MR = m.L.mass_matrix(qL), m.R.mass_matrix(qR)
    dM = float(np.max(np.abs(P @ ML @ P.T - MR))) / max(float(np.max(np.abs(ML))), 1e-300)
    return f"the masses mirror to {dc:.2g} m (centre of mass) and {dM:.2g} (M, relative)"


def find_mirror(
    robot: RobotModel, spec: RobotSpec
) -> tuple[dict[str, tuple[str, float]] | None, str]:
    """The mirror map of ``robot`` (all joints free), inferred from the joint names with
    measured signs and verified (module docstring); None and the reason when there is none."""
    joints = robot.actuated_joint_names
    others = [lk.name for lk in robot.urdf.robot.links] + [
        j.name for j in robot.urdf.robot.joints if j.type == "fixed"
    ]
    rule, pairs, label = pair_names(joints, others)
    if rule is None:
        return None, label + "; give the map in the spec ([mirror] pairs)"
    m = _mirror_check(robot, spec, pairs)
    L, R = m.L, m.R
    qL0 = L.neutral()
    trial = {a: (pairs[a], 1.0) for a in joints}
    worst, where = m.error(_stance_mirror_matrix(L, R, trial), qL0)
    if worst > MIRROR_TOL:
        return None, (
            f"the robot is not mirror-symmetric at its neutral configuration ({where} are "
            f"{worst:.3g} m from mirror images); give the map in the spec if it is"
        )
    mirror: dict[str, tuple[str, float]] = {}
    for a in joints:
        b = pairs[a]
        sign, why = _axis_sign(robot, a, b)
        if sign is not None:
            sign *= _direction(robot, a, b, pairs)
        if sign is None:
            if a in spec.locked and b in spec.locked:
                continue  # held fixed: a step's mirror image does not move it
            return None, f"names paired by rule {label}, but {why}; give the map in the spec"
        mirror[a], mirror[b] = (b, sign), (a, sign)
    try:
        how = verify_mirror(robot, spec, mirror, m)
    except SpecError as exc:
        return None, f"names paired by rule {label}, but {exc}"
    return mirror, f"names paired by rule {label}, signs from the joint axes; {how}"


def _direction(robot: RobotModel, a: str, b: str, pairs: dict[str, str]) -> float:
    """-1 when the mirror joint ``b`` joins the mirror links of ``a`` the other way round
    (the compass's hip, from the left leg to the right one, is its own mirror reversed),
    else +1."""
    ends = {j.name: (j.parent, j.child) for j in robot.urdf.robot.joints}
    (pa, ca), (pb, cb) = ends[a], ends[b]
    if pairs.get(pa) == cb and pairs.get(ca) == pb and pairs.get(pa) != pb:
        return -1.0
    return 1.0


def _axis_sign(robot: RobotModel, a: str, b: str) -> tuple[float | None, str]:
    """The sign with which joint ``b`` mirrors joint ``a``, from their axes in the world at
    the neutral configuration: a rotation's axis is a pseudo-vector (its mirror image is
    ``-M axis``), a translation's a vector (``M axis``); None unless ``b``'s axis is that of
    ``a``'s mirror image, up to its sign."""
    axes = []
    kinds = []
    pin.computeJointJacobians(robot.model, robot.data, robot.neutral())
    for name in (a, b):
        jid = robot.joint_id(name)
        jm = robot.model.joints[jid]
        col = pin.getJointJacobian(
            robot.model, robot.data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, jm.idx_v]
        rotates = np.linalg.norm(col[3:]) > 0.0
        axis = col[3:] if rotates else col[:3]
        axes.append(axis / np.linalg.norm(axis))
        kinds.append(rotates)
    if kinds[0] != kinds[1]:
        return None, f"{a!r} and {b!r} are not both revolute or both prismatic"
    image = (-1.0 if kinds[0] else 1.0) * (REFLECT @ axes[0])
    dot = float(image @ axes[1])
    if abs(abs(dot) - 1.0) > AXIS_MIRROR_TOL:
        return None, (
            f"the axis of {b!r} {np.round(axes[1], 4).tolist()} is not the mirror image of "
            f"{a!r}'s {np.round(axes[0], 4).tolist()}"
        )
    return (1.0 if dot > 0 else -1.0), ""


def verify_mirror(
    robot: RobotModel,
    spec: RobotSpec,
    mirror: dict[str, tuple[str, float]],
    check: _Mirror | None = None,
) -> str:
    """Check that ``mirror`` mirrors the robot: at :data:`MIRROR_SAMPLES` seeded random
    left-stance configurations, the right-stance configuration the map gives puts both feet
    at their mirror placements and every frame paired by name at its partner's mirror
    position, to :data:`MIRROR_TOL` m; and report how symmetric the masses are.

    Raises:
        SpecError: the map misses a joint, or what does not mirror and by how much.
    """
    joints = robot.actuated_joint_names
    missing = [j for j in joints if j not in mirror]
    if missing:
        raise SpecError(f"the mirror map does not name the joints {missing}")
    if check is None:
        others = [lk.name for lk in robot.urdf.robot.links] + [
            j.name for j in robot.urdf.robot.joints if j.type == "fixed"
        ]
        rule, pairs, _ = pair_names(joints, others)
        named = pairs if rule is not None else {}
        check = _mirror_check(robot, spec, {**named, **{a: b for a, (b, _) in mirror.items()}})
    L, R = check.L, check.R
    P = _stance_mirror_matrix(L, R, mirror)
    sL = L.joint_map()
    rng = np.random.default_rng(MIRROR_SEED)
    worst, where = 0.0, ""
    for _ in range(MIRROR_SAMPLES):
        qL = L.neutral()
        for name in L.joint_names:
            if name == L.pivot:
                qL[L._pivot_q] = rng.uniform(-0.3, 0.3, len(L.pivot_axes))
                continue
            lo, hi = robot.limits.get(name, (-1.0, 1.0))
            L.set_joint(qL, name, sL[name][1] * float(rng.uniform(max(lo, -1.0), min(hi, 1.0))))
        err, at = check.error(P, qL)
        if err > worst:
            worst, where = err, at
    if worst > MIRROR_TOL:
        raise SpecError(
            f"the mirror map does not mirror the robot: {where} are {worst:.3g} m (or rad) from "
            "mirror images at a random configuration; check the pairs and their signs "
            "([mirror] pairs = [[joint, mirror joint, sign], ...])"
        )
    return (
        f"verified: both feet and {len(check.origins)} frames paired by name mirror to "
        f"{worst:.2g} m at {MIRROR_SAMPLES} random configurations; " + _dynamic_asymmetry(check, P)
    )


def link_partner(robot: RobotModel, link: str) -> str:
    """The mirror link of ``link`` by the naming rule that pairs the robot's joints (the
    link itself when it carries no side)."""
    _, pairs, _ = pair_names(robot.actuated_joint_names, [lk.name for lk in robot.urdf.robot.links])
    return pairs.get(link, link)


def require_mirror(robot: RobotModel) -> dict[str, tuple[str, float]]:
    """The robot's mirror map, or a MirrorError saying why it has none."""
    if robot.spec.mirror is None:
        why = robot.spec.sources.get("mirror", "the spec gives none")
        raise MirrorError(
            f"{robot.name} has no mirror map ({why}); a step's end is the mirror image of its "
            "start, so give the map in a spec file: [mirror] pairs = [[joint, mirror joint, "
            "sign], ...] (`rotto robot init ROBOT -o spec.toml` writes one to edit)"
        )
    return dict(robot.spec.mirror)


# ---------------------------------------------------------------------------- ladder
def leg_joints(robot: RobotModel, foot: str) -> list[str]:
    """The moving joints between the root and ``foot``, root first."""
    fid = robot.frame_id(foot)
    j = robot.model.frames[fid].parentJoint
    out = []
    while j > 0:
        if robot.model.joints[j].nv == 1:
            out.append(robot.model.names[j])
        j = robot.model.parents[j]
    return out[::-1]


def joint_kind(robot: RobotModel, joint: str) -> str:
    """``pitch``, ``roll``, ``yaw`` or ``oblique``: the joint's axis in the world at the
    neutral configuration, within :data:`AXIS_TOL` of y, x or z."""
    jid = robot.joint_id(joint)
    pin.computeJointJacobians(robot.model, robot.data, robot.neutral())
    jm = robot.model.joints[jid]
    S = pin.getJointJacobian(robot.model, robot.data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    column = S[:, jm.idx_v]
    axis = column[3:] if np.linalg.norm(column[3:]) > 0 else column[:3]
    axis = axis / np.linalg.norm(axis)
    for kind, k in (("roll", 0), ("pitch", 1), ("yaw", 2)):
        if abs(axis[k]) >= math.cos(AXIS_TOL):
            return kind
    return "oblique"


def derive_ladder(robot: RobotModel, spec: RobotSpec) -> tuple[tuple[LadderStage, ...], str]:
    """The DOF-ladder stages from the legs' joint axes (module docstring), and how."""
    if spec.feet is None or spec.contacts is None:
        return (), "none: the robot has no feet"
    left, right = leg_joints(robot, spec.feet["left"]), leg_joints(robot, spec.feet["right"])
    shared = set(left) & set(right)
    left = [j for j in left if j not in shared]
    right = [j for j in right if j not in shared]
    flat = spec.contact == "flat"
    kinds = {j: joint_kind(robot, j) for j in left + right}
    stages = []
    pivot: tuple[str, ...] = ()
    for kind, axes in (
        ("pitch", ("pitch",)),
        ("roll", ("pitch", "roll")),
        ("yaw", ("pitch", "roll", "yaw")),
    ):
        stance = [j for j in left if kinds[j] == kind]
        swing = [j for j in right if kinds[j] == kind]
        if flat and swing and kind in ("pitch", "roll"):
            swing = swing[:-1]  # the swing ankle: locked, its sole flat at both ends
        if kind == "yaw":
            stance += [j for j in left if kinds[j] == "oblique"]
            swing += [j for j in right if kinds[j] == "oblique"]
        new_pivot = () if flat else tuple(a for a in axes if a in spec.foot_contact("left").pivot)
        if not (stance or swing) and new_pivot == pivot:
            continue
        pivot = new_pivot
        stages.append(
            LadderStage(
                {"pitch": "sagittal", "roll": "3d-roll", "yaw": "3d-yaw"}[kind],
                tuple(stance + swing),
                f"+ the legs' {kind} joints"
                + ("" if flat else f"; the stance point pivots about {', '.join(axes)}"),
                pivot,
            )
        )
    if not stages:
        return (), "none: the legs have no pitch, roll or yaw joints"
    locked = [j for j in left + right if not any(j in s.joints for s in stages)]
    return tuple(stages), (
        "derived from the legs' joint axes (pitch, then roll, then yaw)"
        + (f"; locked in every stage: {locked} (the swing ankle)" if locked else "")
    )


def _check_ladder(robot: RobotModel, spec: RobotSpec) -> None:
    known = set(robot.actuated_joint_names)
    for stage in spec.ladder:
        unknown = [j for j in stage.joints if j not in known]
        if unknown:
            raise SpecError(
                f"{robot.name}: ladder stage {stage.name!r} names joints {unknown} the robot "
                "does not have"
            )
