"""Kinematic facts of a robot the inference reads: frame placements at rest, the legs'
joints, and what each joint's axis is (pitch, roll, yaw) in the world."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from rotto_dyn.model import RobotModel

#: a joint axis within this angle [rad] of a principal axis is a pitch, roll or yaw joint
AXIS_TOL = math.radians(5.0)


def placements(robot: RobotModel, q: np.ndarray) -> dict[str, pin.SE3]:
    """World placement of every frame (link and joint frames) at ``q``."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return {f.name: robot.data.oMf[i].copy() for i, f in enumerate(robot.model.frames)}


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
