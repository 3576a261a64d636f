"""Mirror images: the reflection ``y -> -y`` of the world in the sagittal (x-z) plane.

One map for every user (the viewer's alternating steps, the ballistic step's end
configuration, the tests): the robot spec's mirror map (:attr:`RobotSpec.mirror`), each joint's
mirror joint and the sign that carries its value over, inferred from the names and the joint
axes and verified numerically by :func:`rotto_dyn.load_robot` (:mod:`rotto_dyn.symmetry`), or
given in the spec and verified the same way. A robot without a map has no mirror image here:
:class:`~rotto_dyn.errors.MirrorError` says why.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import MirrorError
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array
from rotto_dyn.stance import StanceModel
from rotto_dyn.symmetry import REFLECT as MIRROR
from rotto_dyn.symmetry import link_partner, require_mirror

#: the pivot's coordinates under the mirror: pitch kept, roll and yaw reversed
PIVOT_SIGNS = {"pitch": 1.0, "roll": -1.0, "yaw": -1.0}


def mirror_configuration(robot: RobotModel, q: Array) -> Array:
    """The mirror image of a configuration of ``robot`` (pelvis-rooted, every joint free):
    the free-flyer placement reflected, each joint's value moved to its mirror joint."""
    q = robot.check_q(q)
    pairs = require_mirror(robot)
    out = np.array(q, dtype=float)
    if robot.spec.base == "free_flyer":
        H = pin.XYZQUATToSE3(q[:7])
        out[:7] = pin.SE3ToXYZQUAT(pin.SE3(MIRROR @ H.rotation @ MIRROR, MIRROR @ H.translation))
    for name in robot.actuated_joint_names:
        other, sign = pairs[name]
        if other not in robot.actuated_joint_names:
            raise MirrorError(f"{robot.name}: the mirror joint {other!r} of {name!r} is locked")
        robot.set_joint(out, other, sign * robot.joint_value(q, name))
    return out


def mirror_matrix(a: StanceModel, b: StanceModel) -> Array:
    """P with ``v_b = P v_a`` for the mirror image between two stance models of opposite
    sides: the mirror map's signs, each model's own joint signs, the pivot's
    :data:`PIVOT_SIGNS`."""
    pairs = require_mirror(a.floating)
    sa, sb = a.joint_map(), b.joint_map()
    P = np.zeros((b.nv, a.nv))
    for name in a.joint_names:
        if name == a.pivot:
            if b.pivot is None or b.pivot_axes != a.pivot_axes:
                raise MirrorError(f"{b.name} has no pivot like {a.name}'s")
            for k, axis in enumerate(a.pivot_axes):
                P[b.idx_v(b.pivot) + k, a.idx_v(name) + k] = PIVOT_SIGNS[axis]
            continue
        other, sign = pairs[name]
        if other not in b.joint_names:
            raise MirrorError(f"{b.name} has no mirror joint {other!r} of {name!r}")
        P[b.idx_v(other), a.idx_v(name)] = sa[name][1] * sign * sb[other][1]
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
        urdf[target] = sign * stance.joint_value(q0, sj)
    pairs = require_mirror(fl)
    qT = stance.neutral()
    adjust = []
    for sj in stance.joint_names:
        if sj == stance.pivot:
            adjust.append(sj)
            continue
        target, sign = jmap[sj]
        src, mirror_sign = pairs[target]
        if src in fl.locked:
            adjust.append(sj)
            continue
        stance.set_joint(qT, sj, sign * mirror_sign * urdf[src])
    idx: list[int] = []
    for sj in adjust:
        iq = stance.idx_q(sj)
        idx += list(range(iq, iq + stance.model.joints[stance.joint_id(sj)].nq))
    if len(idx) > 3:
        raise MirrorError(f"leg swap: cannot place {adjust} from the mirror image")
    if idx:
        # the root link's world attitude at T is its partner's at 0 mirrored: pitch kept,
        # roll and yaw reversed; as many of them as there are coordinates to place. Planar
        # chains add pitches, so one Newton step is exact there.
        root = fl.root_link
        partner = link_partner(fl, root)
        n = len(idx)
        goal = (np.array([1.0, -1.0, -1.0]) * _attitude(stance, q0, partner))[:n]
        for _ in range(30):
            now = _attitude(stance, qT, root)[:n]
            err = goal - now
            if np.max(np.abs(err)) < 1e-14:
                break
            J = np.empty((n, n))
            for c, k in enumerate(idx):
                dq = qT.copy()
                dq[k] += 1e-7
                J[:, c] = (_attitude(stance, dq, root)[:n] - now) / 1e-7
            qT[idx] += np.linalg.solve(J, err)
    return qT


def _attitude(stance: StanceModel, q: Array, link: str) -> Array:
    """(pitch, roll, yaw) [rad] of a link in the world: the angles of its z axis from the
    vertical in the x-z and y-z planes, and of its x axis about the vertical."""
    R = stance.frame_placement(q, link).rotation
    return np.array(
        [np.arctan2(R[0, 2], R[2, 2]), np.arctan2(R[2, 1], R[2, 2]), np.arctan2(R[1, 0], R[0, 0])]
    )
