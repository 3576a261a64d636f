"""Mirror images: the reflection ``y -> -y`` of the world in the sagittal (x-z) plane.

One set of rules for every user (the viewer's alternating steps, the ballistic step's end
configuration, the tests):

* names: ``left_x`` <-> ``right_x``; any other name is its own mirror;
* a joint's mirror joint joins the mirror images of its two links (found from the URDF's
  parent/child pairs, so a joint that runs from the left leg to the right one, such as the
  compass's hip, mirrors onto itself reversed);
* coordinates: the reflection keeps an angle about ``y`` and reverses angles about ``x``
  and ``z`` (angular velocity is an axial vector); it reverses a slide along ``y`` and keeps
  slides along ``x`` and ``z``.
"""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import MirrorError
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel

#: reflection of the world in its x-z plane (the sagittal plane through the origin)
MIRROR = np.diag([1.0, -1.0, 1.0])

_PRINCIPAL = re.compile(r"^JointModel(R|RUB|P)([XYZ])$")


def mirror_name(name: str) -> str:
    """``left_x`` <-> ``right_x``; other names are their own mirror."""
    if name.startswith("left_"):
        return "right_" + name[5:]
    if name.startswith("right_"):
        return "left_" + name[6:]
    return name


def joint_axis(body: MultiBody, name: str) -> tuple[str, str]:
    """(kind, axis) of a one-DOF joint about or along a principal axis: kind ``"R"``
    (revolute, bounded or not) or ``"P"`` (prismatic), axis ``"x"``, ``"y"`` or ``"z"``."""
    short = body.model.joints[body.joint_id(name)].shortname()
    match = _PRINCIPAL.match(short)
    if match is None:
        raise MirrorError(
            f"{body.name}: joint {name!r} ({short}) is not about or along a principal axis; "
            "its mirror image is not defined"
        )
    return ("P" if match.group(1) == "P" else "R"), match.group(2).lower()


def coordinate_sign(body: MultiBody, name: str) -> float:
    """+1 if the reflection keeps the joint's coordinate, -1 if it reverses it."""
    kind, axis = joint_axis(body, name)
    keeps = axis == "y" if kind == "R" else axis != "y"
    return 1.0 if keeps else -1.0


def mirror_joints(robot: RobotModel) -> dict[str, tuple[str, float]]:
    """URDF joint -> (its mirror joint, +1 or -1): the mirror joint joins the mirror links;
    -1 when it joins them the other way round (the compass's hip, from the left leg to the
    right one, mirrors to itself reversed)."""
    ends = {j.name: (j.parent, j.child) for j in robot.urdf.robot.joints}
    by_ends = {v: k for k, v in ends.items()}
    out = {}
    for name, (parent, child) in ends.items():
        mp, mc = mirror_name(parent), mirror_name(child)
        if (mp, mc) in by_ends:
            out[name] = (by_ends[(mp, mc)], 1.0)
        elif (mc, mp) in by_ends:
            out[name] = (by_ends[(mc, mp)], -1.0)
        else:
            raise MirrorError(f"{robot.name}: joint {name!r} has no mirror image")
    return out


def mirror_configuration(robot: RobotModel, q: Array) -> Array:
    """The mirror image of a configuration of ``robot`` (pelvis-rooted, every joint free):
    the free-flyer placement reflected, each joint's value moved to its mirror joint."""
    q = robot.check_q(q)
    out = np.array(q, dtype=float)
    if robot.spec.base == "free_flyer":
        H = pin.XYZQUATToSE3(q[:7]).homogeneous
        Hm = np.eye(4)
        Hm[:3, :3] = MIRROR @ H[:3, :3] @ MIRROR
        Hm[:3, 3] = MIRROR @ H[:3, 3]
        out[:7] = pin.SE3ToXYZQUAT(pin.SE3(Hm))
    pairs = mirror_joints(robot)
    for name in robot.actuated_joint_names:
        other, direction = pairs[name]
        if other not in robot.actuated_joint_names:
            raise MirrorError(f"{robot.name}: the mirror joint {other!r} of {name!r} is locked")
        out[robot.idx_q(other)] = coordinate_sign(robot, name) * direction * q[robot.idx_q(name)]
    return out


def mirror_matrix(a: StanceModel, b: StanceModel) -> Array:
    """P with ``v_b = P v_a`` for the mirror image between two stance models of opposite
    sides, joints paired by name (roll and yaw change sign, pitch does not)."""
    P = np.zeros((b.nv, a.nv))
    for name in a.joint_names:
        other = mirror_name(name)
        if other not in b.joint_names:
            raise MirrorError(f"{b.name} has no mirror joint {other!r} of {name!r}")
        P[b.idx_v(other), a.idx_v(name)] = coordinate_sign(a, name)
    return P


def leg_swapped(stance: StanceModel, q0: Array) -> Array:
    """The end configuration of a step that starts at ``q0``: the mirror image of ``q0``
    with the legs' roles swapped, in ``stance``'s own coordinates (the stance leg stays the
    stance leg; its links take the swing leg's attitudes and vice versa, as in Fig. 5.6).

    A free joint whose mirror is locked (the stance ankle pitch of ROTTO's reduced stages,
    whose mirror is the locked swing ankle) is set so that the root link's pitch matches the
    mirror image, and a point-foot pivot likewise: then every link's attitude is swapped.
    """
    q0 = stance.check_q(q0)
    fl = stance.floating
    jmap = stance.joint_map()
    urdf = dict(fl.locked)
    for sj, (target, sign) in jmap.items():
        urdf[target] = sign * q0[stance.idx_q(sj)]
    pairs = mirror_joints(fl)
    qT = np.zeros(stance.nq)
    adjust = []
    for sj in stance.joint_names:
        if sj == stance.pivot:
            adjust.append(sj)
            continue
        target, sign = jmap[sj]
        src, direction = pairs[target]
        if src in fl.locked:
            adjust.append(sj)
            continue
        qT[stance.idx_q(sj)] = sign * coordinate_sign(stance, sj) * direction * urdf[src]
    if len(adjust) > 2:
        raise MirrorError(f"leg swap: cannot place {adjust} from the mirror image")
    root = fl.root_link
    if len(adjust) == 1:
        # the root link's world pitch at T equals its mirrored pitch at 0 (pitch is kept by
        # the mirror); planar chains add pitches, so one correction is exact there, a few
        # Newton steps handle the 3-D stages.
        j = stance.idx_q(adjust[0])
        target_pitch = _pitch(stance, q0, mirror_name(root))
        for _ in range(20):
            err = target_pitch - _pitch(stance, qT, root)
            qT[j] += err
            if abs(err) < 1e-14:
                break
    elif adjust:
        # two (a passive stance ankle in pitch and roll): the root link's pitch is kept by
        # the mirror and its roll changes sign; Newton's method on both
        idx = [stance.idx_q(a) for a in adjust]
        goal = np.array(
            [_pitch(stance, q0, mirror_name(root)), -_roll(stance, q0, mirror_name(root))]
        )

        def attitude(q: Array) -> Array:
            return np.array([_pitch(stance, q, root), _roll(stance, q, root)])

        for _ in range(30):
            err = goal - attitude(qT)
            if np.max(np.abs(err)) < 1e-14:
                break
            J = np.empty((2, 2))
            for c, k in enumerate(idx):
                dq = qT.copy()
                dq[k] += 1e-7
                J[:, c] = (attitude(dq) - attitude(qT)) / 1e-7
            qT[idx] += np.linalg.solve(J, err)
    return qT


def _roll(stance: StanceModel, q: Array, link: str) -> float:
    R = stance.frame_placement(q, link).rotation
    return float(np.arctan2(R[2, 1], R[2, 2]))


def _pitch(stance: StanceModel, q: Array, link: str) -> float:
    R = stance.frame_placement(q, link).rotation
    return float(np.arctan2(R[0, 2], R[2, 2]))
