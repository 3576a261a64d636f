"""What a robot spec leaves out, inferred from the URDF and checked numerically.

:func:`complete` fills in a spec's feet, contacts, mirror map and DOF-ladder stages, and
verifies the ones given. Nothing is taken on trust:

* **Feet**: the lowest pair of end links (links below which no joint moves) that are
  mirror images of each other about the robot's sagittal plane (the root link's x-z plane at
  the neutral configuration); ``left`` is the one on the +y side. Several pairs at the same
  height: a name with ``sole``, ``foot``, ``ankle`` or ``toe`` decides, else an error asks.
* **Contacts** (:mod:`rotto_dyn.soles`): the convex hull of the foot geometry's lowest
  points, a sole or a point foot; a sole found below a foot link's frame gets a frame of its
  own there (:attr:`~rotto_dyn.spec.RobotSpec.frames`).
* **Mirror map** (:mod:`rotto_dyn.symmetry`): joints paired by their names, signs from their
  axes, verified at seeded random configurations. Otherwise the spec gets no map and commands
  that need one say why.
* **DOF ladder**: from the joint axes of the two legs (the joints between the root and each
  foot) at the neutral configuration: pitch joints first, then roll, then yaw (and joints on
  no principal axis last). The swing foot's last pitch and roll joints (its ankle) stay
  locked on a flat foot, so that its sole can be flat at both ends of a step.
"""

from __future__ import annotations

from difflib import get_close_matches
from typing import TYPE_CHECKING

import pinocchio as pin

from rotto_dyn.errors import SpecError
from rotto_dyn.joints import joint_kind, leg_joints, placements
from rotto_dyn.soles import SoleBelowFrameError, check_contact, find_contact
from rotto_dyn.spec import SIDES, Contact, LadderStage, RobotSpec, Side
from rotto_dyn.symmetry import _mirrored, _named_pair, find_mirror, verify_mirror

if TYPE_CHECKING:
    from rotto_dyn.model import RobotModel

#: a spec's ``sources["base"]`` while the base is still to be inferred (a URDF alone): a
#: floating base when two feet are found, else the root link fixed to the world
BASE_TO_INFER = "to infer"
#: how far [m, rad] two feet may differ from mirror images and still pair
FOOT_PAIR_TOL = 1e-6
#: name hints of a foot frame, strongest first
FOOT_HINTS = ("sole", "foot", "ankle", "toe")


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
    # inference reads the robot with every joint free, as its spec stands so far
    full = robot._variant(spec.with_(locked={}))
    if spec.contacts is None:
        assert spec.feet is not None
        try:
            spec, how = _infer_contacts(spec, full)
        except SpecError as exc:  # said when a command needs the contacts
            sources["contacts"] = f"none: {exc}"
        else:
            sources["contacts"] = how
    else:
        for side in SIDES:
            assert spec.feet is not None and spec.contacts is not None
            check_contact(full, spec.feet[side], spec.contacts[side])
        sources.setdefault("contacts", "given")
    full = robot._variant(spec.with_(locked={}))  # with its contacts: the stance models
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


def find_feet(robot: RobotModel) -> tuple[dict[Side, str] | None, str]:
    """The two feet of a free-flyer robot (module docstring), and how they were found or why
    not."""
    place = placements(robot, robot.neutral())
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
        urdf_joint = robot.urdf.joint_map.get(name)
        if urdf_joint is not None and name not in robot.urdf.link_map:
            raise SpecError(
                f"{robot.name}: the {side} foot frame {name!r} is the frame of a joint; name a "
                f"link, e.g. {urdf_joint.child!r} (the link it moves), or add a frame on it"
            )
        frame = robot.model.frames[robot.model.getFrameId(name)]
        if frame.parentJoint == 0 or frame.type == pin.FrameType.JOINT:
            raise SpecError(
                f"{robot.name}: the {side} foot frame {name!r} is "
                + ("the world's" if frame.parentJoint == 0 else "the base joint's")
                + " frame, not a frame on the robot; name a link"
            )


def _infer_contacts(spec: RobotSpec, full: RobotModel) -> tuple[RobotSpec, str]:
    """Both feet's contacts (:func:`find_contact` on ``full``, the robot with every joint
    free); a sole found below a foot link's frame gets a frame of its own there
    (``<link>_sole``, :attr:`RobotSpec.frames`), which becomes the foot. Returns the spec
    and how the contacts were found."""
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
    return spec.with_(frames=frames, feet=feet, contacts=contacts), how


# ---------------------------------------------------------------------------- ladder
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
