"""URDF -> ``pinocchio.graph.ModelGraph``, and the link inertias that graph models need.

The graph has one vertex per link and one edge per joint; :mod:`rotto_dyn.model` builds the
pelvis-rooted model from it and :mod:`rotto_dyn.stance` the foot-rooted ones.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin
import yourdfpy

from rotto_dyn.errors import URDFError

G = pin.graph


def _se3(matrix: np.ndarray | None) -> pin.SE3:
    if matrix is None:
        return pin.SE3.Identity()
    m = np.asarray(matrix, dtype=float)
    return pin.SE3(m[:3, :3].copy(), m[:3, 3].copy())


def link_inertia(link: yourdfpy.Link) -> pin.Inertia:
    """The link's inertia in the link frame, as Pinocchio's URDF parser makes it: zero for a
    link without ``<inertial>``; otherwise ``Inertia(m, c, R I R^T)`` whatever the mass (a
    massless link keeps its rotational inertia) and without clipping (round-off such as a
    -1e-19 moment of a thin rod turned by rpy stays, as in Pinocchio's model)."""
    inertial = link.inertial
    if inertial is None:
        return pin.Inertia.Zero()
    pose = _se3(inertial.origin)
    i_local = np.asarray(inertial.inertia, dtype=float)
    out = pin.Inertia(float(inertial.mass or 0.0), pose.translation, np.eye(3))
    # the constructor refuses a negative moment; the attribute takes the matrix as it is
    out.inertia = pose.rotation @ i_local @ pose.rotation.T
    return out


def graph_from_urdf(
    urdf: yourdfpy.URDF, source: str = "URDF", continuous_as_revolute: bool = False
) -> pin.graph.ModelGraph:
    """A ``pinocchio.graph.ModelGraph`` with one vertex per link, one edge per joint.

    The edges are added in the order of the joints' names: the graph's builder then visits
    a link's children in the order Pinocchio's URDF parser does (urdfdom keeps the joints
    sorted by name), so the model built from the graph has Pinocchio's joint and frame
    order (:func:`rotto_dyn.model.RobotModel` checks it against the parser's model).
    ``continuous_as_revolute``: a continuous joint becomes a revolute joint without limits
    (one coordinate, the angle; the same dynamics), for :meth:`RobotModel.chart`."""
    graph = G.ModelGraph()
    for link in urdf.robot.links:
        graph.addBody(link.name, link_inertia(link))
    for joint in sorted(urdf.robot.joints, key=lambda j: j.name):
        axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), float)
        if joint.type == "revolute":
            jt = G.JointRevolute(axis)
        elif joint.type == "continuous":
            jt = G.JointRevolute(axis) if continuous_as_revolute else G.JointRevoluteUnbounded(axis)
        elif joint.type == "prismatic":
            jt = G.JointPrismatic(axis)
        elif joint.type == "fixed":
            jt = G.JointFixed()
        else:
            raise URDFError(
                f"{source}: joint {joint.name!r} has type {joint.type!r}; rotto handles "
                "revolute, continuous, prismatic and fixed joints"
            )
        builder = (
            graph.edgeBuilder()
            .withName(joint.name)
            .withJointType(jt)
            .withSourceVertex(joint.parent)
            .withSourcePose(_se3(joint.origin))
            .withTargetVertex(joint.child)
            .withTargetPose(pin.SE3.Identity())
        )
        lim = joint.limit
        if joint.type in ("revolute", "prismatic") and lim is not None:
            if lim.lower is not None and lim.upper is not None:
                builder = builder.withMinConfig(np.array([lim.lower])).withMaxConfig(
                    np.array([lim.upper])
                )
            if lim.velocity is not None:
                builder = builder.withMaxVel(np.array([lim.velocity]))
            if lim.effort is not None:
                builder = builder.withMaxEffort(np.array([lim.effort]))
        builder.build()
    return graph


def rebuild_inertias(model: pin.Model, link_inertias: Mapping[str, pin.Inertia]) -> None:
    """Set each joint's inertia to the sum of its links' inertias, moved to the joint frame.

    ``pinocchio.graph`` 4.1 keeps a link's inertia in the link's own frame when it reverses
    the joint above it (so a shank rooted at the foot got its centre of mass mirrored); the
    body frames' placements are right, so the inertias are rebuilt from them. A test checks
    that this leaves the pelvis-rooted model equal to Pinocchio's URDF parser's.
    """
    sums = [pin.Inertia.Zero() for _ in range(model.njoints)]
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.name in link_inertias:
            sums[frame.parentJoint] += frame.placement.act(link_inertias[frame.name])
            frame.inertia = link_inertias[frame.name]
        else:
            frame.inertia = pin.Inertia.Zero()
    for j in range(1, model.njoints):
        model.inertias[j] = sums[j]


def copy_armature(model: pin.Model, source: pin.Model) -> None:
    """Give ``model``'s joints the armature (rotor inertia through the gearbox [kg m^2])
    of ``source``'s joints of the same name: a stance or floating model built from the
    robot's graph has the robot's motors, whichever way it traverses a joint (a rotor's
    inertia is about the joint's axis, between its two links). Joints that ``source`` lacks
    (a stance model's foot pivot, a floating model's base) keep none."""
    armature = model.armature.copy()
    for j in range(1, model.njoints):
        name = model.names[j]
        if not source.existJointName(name):
            continue
        theirs = source.joints[source.getJointId(name)]
        mine = model.joints[j]
        if theirs.nv != mine.nv:
            raise ValueError(f"joint {name!r}: {mine.nv} DOF here, {theirs.nv} in the robot")
        armature[mine.idx_v : mine.idx_v + mine.nv] = source.armature[
            theirs.idx_v : theirs.idx_v + theirs.nv
        ]
    model.armature = armature


def urdf_limits(urdf: yourdfpy.URDF) -> dict[str, tuple[float, float]]:
    """Joint -> (lower, upper) position limits [rad or m] of the URDF's limited joints."""
    out = {}
    for joint in urdf.robot.joints:
        lim = joint.limit
        if joint.type in ("revolute", "prismatic") and lim is not None:
            if lim.lower is not None and lim.upper is not None:
                out[joint.name] = (float(lim.lower), float(lim.upper))
    return out


def set_limits(model: pin.Model, limits: Mapping[str, tuple[float, float, float]]) -> None:
    """Set the position limits of ``model``'s joints: name -> (lower, upper, sign), where
    sign -1 means the model's coordinate is minus the URDF's (a joint traversed from child
    to parent). ``pinocchio.graph.lockJoints`` 4.1 drops the limits of the joints it keeps,
    so models built from a locked graph get them back here."""
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    for name, (lower, upper, sign) in limits.items():
        if not model.existJointName(name):
            continue
        i = model.joints[model.getJointId(name)].idx_q
        lo[i], hi[i] = (lower, upper) if sign > 0 else (-upper, -lower)
    model.lowerPositionLimit, model.upperPositionLimit = lo, hi
