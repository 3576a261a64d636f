"""The robot behind a model, and configurations of any model on the full robot.

Stance models, planar-floating (compliant-ground) models and locked-joint variants are all
built from one :class:`~rotto_dyn.model.RobotModel`; log files and the viewer need that
robot and the full configuration (every URDF joint, locked ones at their values).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rotto_dyn.compliant import PlanarFloating
from rotto_dyn.errors import RottoError
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel


def robot_of(body: MultiBody) -> MultiBody:
    """The robot (a :class:`RobotModel`, if built from a URDF) behind a model."""
    if isinstance(body, StanceModel):
        return body.floating
    if isinstance(body, PlanarFloating):
        return body.robot
    from rotto_dyn.contact3d import SpatialFloating

    if isinstance(body, SpatialFloating):
        return body.robot
    return body


def full_configuration(full: RobotModel, body: MultiBody, q: Array) -> Array:
    """A configuration of ``body`` (stance model, planar- or spatial-floating model, locked
    variant)
    -> the configuration of ``full``, the same robot with no joint locked."""
    from rotto_dyn.contact3d import SpatialFloating

    if isinstance(body, StanceModel):
        variant = body.floating
        qv, _ = body.to_floating(q)
    elif isinstance(body, (PlanarFloating, SpatialFloating)):
        variant = body.robot
        qv = variant.neutral()
        qv[:7] = pin.SE3ToXYZQUAT(body.root_placement(q))
        for name in variant.actuated_joint_names:
            variant.set_joint(qv, name, body.joint_value(q, name))
    elif isinstance(body, RobotModel):
        variant, qv = body, np.asarray(q, float)
    else:
        raise RottoError(f"cannot place {body.name}: it is not built from a URDF")
    out = full.neutral()
    if full.spec.base == "free_flyer":
        out[:7] = qv[:7]
    for name in full.actuated_joint_names:
        if name in variant.locked:
            full.set_joint(out, name, variant.locked[name])
        else:
            full.set_joint(out, name, variant.joint_value(qv, name))
    return out
