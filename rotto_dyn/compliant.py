"""Compliant ground contact: an alternative to the rigid impact (section 4.6, wood and carpet).

The planar mechanisms get a floating base in their plane (two slides and a hinge at the root
link: ``base_<axis>``, ``base_z``, ``base_<roll|pitch>``), so every coordinate is a plain
number and :func:`rotto_dyn.hybrid.simulate` integrates them like any other model. Each
foot point pressing into the ground (``z < 0``) gets a normal force
``F_n = max(0, -k z - c z')`` and a tangential viscous grip ``F_t = -c_t v_t`` capped by
Coulomb friction ``|F_t| <= mu F_n``; they act through the feet's Jacobians. No guard and
no reset: touchdown and lift-off are continuous.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from rotto_dyn.contact import ContactModel
from rotto_dyn.errors import RottoError
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.params import parameters
from rotto_dyn.urdf_graph import copy_armature, graph_from_urdf, rebuild_inertias

G = pin.graph
Plane = Literal["frontal", "sagittal"]


@dataclass(frozen=True)
class Ground:
    stiffness: float
    """[N/m]"""
    damping: float
    """[N s/m]"""
    tangential_damping: float
    """[N s/m]"""
    friction: float
    """Coulomb coefficient [-]"""

    def __post_init__(self) -> None:
        for name in ("stiffness", "damping", "tangential_damping", "friction"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val >= 0.0):
                raise RottoError(f"ground {name} must be finite and >= 0, got {val}")

    @classmethod
    def surface(cls, name: Literal["wood", "carpet"]) -> Ground:
        """The assumed surfaces of ``urdf/parameters.toml`` ([ground_wood], [ground_carpet])."""
        if name not in ("wood", "carpet"):
            raise RottoError(f"unknown surface {name!r}; choose 'wood' or 'carpet'")
        p = parameters(f"ground_{name}")
        return cls(p["stiffness"], p["damping"], p["tangential_damping"], p["friction"])


class PlanarFloating(MultiBody):
    """A :func:`planar_floating` model: it keeps the ``robot`` it was built from and its
    ``plane`` (to place it in the world, or to rebuild it from a log file)."""

    def __init__(self, model: pin.Model, robot: RobotModel, plane: Plane) -> None:
        super().__init__(model, model.name)
        self.robot = robot
        self.plane = plane

    def root_placement(self, q: Array) -> pin.SE3:
        """World placement of the robot's root link at ``q``."""
        return self.frame_placement(q, self.robot.root_link)


def floating_model(robot: RobotModel, base: list[tuple[str, object]], name: str) -> pin.Model:
    """``robot`` (its locked joints locked) hung from the world by the chain of 1-DOF
    ``base`` joints (name, ``pinocchio.graph`` joint), world first, the root link last."""
    if not robot.is_biped:
        raise RottoError(f"{robot.name} has no feet")
    graph = graph_from_urdf(robot.urdf, str(robot.path))
    if robot.locked:
        names = list(robot.locked)
        graph = G.lockJoints(graph, names, [np.array([robot.locked[n]]) for n in names])
    chain = [f"{name}_world", *(f"{name}_{j}" for j, _ in base[:-1]), robot.root_link]
    for body in chain[:-1]:
        graph.addBody(body, pin.Inertia.Zero())
    for (joint, kind), parent, child in zip(base, chain[:-1], chain[1:], strict=True):
        graph.addJoint(joint, kind, parent, pin.SE3.Identity(), child, pin.SE3.Identity())
    model, _ = G.buildModelWithBuildInfo(graph, chain[0], pin.SE3.Identity())
    rebuild_inertias(model, robot.link_inertias)
    copy_armature(model, robot.model)
    model.gravity = robot.model.gravity
    model.name = f"{robot.name}/{name}"
    return model


def planar_floating(robot: RobotModel, plane: Plane) -> PlanarFloating:
    """``robot`` with its root link free in the ``plane`` (three 1-DOF joints), so that
    ``q = [horizontal, z, angle, joints...]`` with the root link's origin at
    ``(horizontal, z)`` and its attitude ``angle`` (about x for frontal, y for sagittal)."""
    h_axis, r_axis, h, r = (
        (np.array([0.0, 1, 0]), np.array([1.0, 0, 0]), "y", "roll")
        if plane == "frontal"
        else (np.array([1.0, 0, 0]), np.array([0.0, 1, 0]), "x", "pitch")
    )
    base = [
        (f"base_{h}", G.JointPrismatic(h_axis)),
        ("base_z", G.JointPrismatic(np.array([0.0, 0, 1]))),
        (f"base_{r}", G.JointRevolute(r_axis)),
    ]
    return PlanarFloating(floating_model(robot, base, f"planar_{plane}"), robot, plane)


class CompliantGround(ContactModel):
    """Generalized forces of the ground on the feet of ``body`` (a :func:`planar_floating`
    model): use as ``Mode(external=CompliantGround(...))``
    (:class:`rotto_dyn.contact.ContactModel`; its derivatives differenced)."""

    def __init__(self, body: MultiBody, feet: list[str], ground: Ground, plane: Plane) -> None:
        self.body, self.ground = body, ground
        self.fids = [body.frame_id(f) for f in feet]
        self.h = 1 if plane == "frontal" else 0
        self.data = body.model.createData()

    def forces(self, q: Array, v: Array) -> list[Array]:
        """World-frame contact force [N] on each foot."""
        m, d, g = self.body.model, self.data, self.ground
        pin.forwardKinematics(m, d, q, v)
        out = []
        for fid in self.fids:
            p = pin.updateFramePlacement(m, d, fid).translation
            vel = pin.getFrameVelocity(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
            f = np.zeros(3)
            if p[2] < 0.0:
                fn = max(0.0, -g.stiffness * p[2] - g.damping * vel[2])
                ft = -g.tangential_damping * vel[self.h]
                cap = g.friction * fn
                # np.clip, without its overhead on a number
                f[2], f[self.h] = fn, float(min(max(ft, -cap), cap))
            out.append(f)
        return out

    def elastic_energy(self, q: Array) -> float:
        """Energy stored in the ground springs [J]: ``1/2 k z^2`` per pressed foot."""
        m, d = self.body.model, self.data
        pin.framesForwardKinematics(m, d, q)
        z = np.array([d.oMf[fid].translation[2] for fid in self.fids])
        return float(0.5 * self.ground.stiffness * np.sum(np.minimum(z, 0.0) ** 2))

    def __call__(self, t: float, q: Array, v: Array) -> Array:
        m, d = self.body.model, self.data
        forces = self.forces(q, v)
        pin.computeJointJacobians(m, d, q)
        tau = np.zeros(self.body.nv)
        for fid, f in zip(self.fids, forces, strict=True):
            if f.any():
                J = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
                tau += J.T @ f
        return tau
