"""MuJoCo's model of ROTTO in 3-D, and the map between its coordinates and rotto's.

The model (:func:`mujoco_model`):

* the robot's URDF (``urdf/rotto.urdf``) with the joints rotto locks
  (:data:`walking.walkers.spatial.robot.UPPER_BODY`, at 0) turned into fixed joints before
  compiling: a fixed joint holds its child at the joint's origin, the placement at 0;
* masses and inertias from ``<inertial>`` only, every link its own body, the URDF's visual
  geometry dropped (the compiler options of ``tests/test_urdf_simulators.py``);
* a free joint on the root link (the pelvis);
* joint limits off: rotto's dynamics has none;
* rotto's gravity (``rotto_dyn.params.gravity()`` along ``-z``, tilted on a slope:
  :class:`walking.walkers.spatial.robot.Rotto3D`); the joints' armature rotto's model's
  (``Rotto3D(armature=...)``, 0 by default); no damping or joint friction;
* a ground plane ``z = 0`` and, on each sole frame, a box over the sole of
  :func:`rotto_dyn.contact3d.sole_points` (``foot_length`` by ``foot_width``, centred
  ``foot_forward`` ahead of the ankle), its bottom face the sole plane, reaching
  ``2 SOLE_HALF_THICKNESS`` up into the foot. Only sole-plane pairs can collide
  (``contype``/``conaffinity``): the soles pass through each other, as in rotto. MuJoCo
  puts a contact at each box corner below the plane, the points rotto's sole uses;
* Coulomb friction ``mu`` on an elliptic cone (:data:`CONE`), the one departure from
  MuJoCo's defaults: rotto's friction cap ``|F_t| <= mu F_n`` is a circle in the ground
  plane, which the elliptic cone is and MuJoCo's default pyramidal cone only
  approximates;
* everything else MuJoCo's defaults: ``solref = (0.02, 1)`` (a contact time constant of
  20 ms, critically damped), ``solimp = (0.9, 0.95, 0.001, 0.5, 2)``, ``impratio = 1``,
  the Newton solver. They are left alone on purpose: this engine cross-checks rotto's
  ground with a contact model that owes it nothing, so none of its numbers is tuned to
  rotto's.

What the pyramidal cone (``cone="pyramidal"``) does to the standing robot and its rocking,
and how deep the soles sink on each engine: BENCHMARKS.md, "The walks' constants: the
measurements behind them".
"""

from __future__ import annotations

import math
import re

import mujoco

from rotto_dyn.contact3d import sole_points
from walking.errors import ControllerError
from walking.walkers.spatial.robot import FEET, SIDES, Rotto3D

#: MuJoCo's URDF extension: every link a body of its own, masses and inertias from
#: ``<inertial>`` alone and unaltered, the visual geometry dropped
COMPILER = (
    '<mujoco><compiler discardvisual="true" fusestatic="false" inertiafromgeom="false"'
    ' balanceinertia="false"/></mujoco>'
)
#: the name of the free joint on the root link
ROOT_JOINT = "root"
#: half the thickness of the sole boxes [m] (only the bottom face meets the ground; 5 mm
#: keeps the top face above any sinking)
SOLE_HALF_THICKNESS = 5e-3
#: the sole boxes' torsional and rolling friction, MuJoCo's defaults (unused: the contacts
#: have three dimensions, normal and two tangential)
SPIN_ROLL = (0.005, 0.0001)
#: MuJoCo's step [s]. Loops whose forces are held over a step have explicit damping: on a
#: foot off the ground (0.5 kg, 9.2e-4 kg m^2 about the ankle roll axis) a step above
#: ``2 J / K_D = 9.2e-5 s`` is unstable; 5e-5 s keeps a factor 1.8 from that limit
#: (BENCHMARKS.md, "The walks' constants: the measurements behind them")
TIMESTEP = 5e-5
#: MuJoCo's integrator: Euler (MuJoCo's semi-implicit default; implicitfast and RK4 gave
#: the same states, RK4 at more wall time: BENCHMARKS.md, "The walks' constants: the measurements
#: behind them")
INTEGRATOR = "euler"
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
#: the friction cone (module docstring)
CONE = "elliptic"
CONES = {
    "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
    "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
}


class MujocoEngineError(ControllerError):
    """A MuJoCo run that cannot be set up: a bad step, friction, cone, integrator, duration
    or log interval, states of the wrong size, a controller that pushes on the base."""


def mujoco_model(
    robot: Rotto3D,
    timestep: float = TIMESTEP,
    friction: float | None = None,
    integrator: str = INTEGRATOR,
    cone: str = CONE,
) -> mujoco.MjModel:
    """MuJoCo's model of ``robot`` (module docstring), compiled.

    Raises:
        MujocoEngineError: a step or friction that is not finite and positive, an unknown
            integrator or cone, a locked joint not held at 0 or missing from the URDF.
    """
    if not (isinstance(timestep, int | float) and math.isfinite(timestep) and timestep > 0):
        raise MujocoEngineError(f"MuJoCo time step {timestep!r} s must be finite and positive")
    mu = robot.ground.friction if friction is None else friction
    if not (isinstance(mu, int | float) and math.isfinite(mu) and mu > 0):
        raise MujocoEngineError(f"contact friction {mu!r} must be finite and positive")
    if integrator not in INTEGRATORS:
        raise MujocoEngineError(
            f"unknown MuJoCo integrator {integrator!r}; choose one of {list(INTEGRATORS)}"
        )
    if cone not in CONES:
        raise MujocoEngineError(f"unknown friction cone {cone!r}; choose one of {list(CONES)}")
    text = robot.robot.urdf_text
    for name, value in robot.robot.locked.items():
        if value != 0.0:
            raise MujocoEngineError(f"{name} is locked at {value}, a fixed joint holds it at 0")
        text, n = re.subn(
            rf'(<joint\s+name="{re.escape(name)}"\s+type=")(revolute|continuous|prismatic)(")',
            r"\1fixed\3",
            text,
        )
        if n != 1:
            raise MujocoEngineError(f"the URDF has no movable joint {name!r} to fix")
    text = re.sub(r"(<robot[^>]*>)", lambda m: m.group(1) + COMPILER, text, count=1)
    spec = mujoco.MjSpec.from_string(text)
    spec.option.timestep = float(timestep)
    spec.option.integrator = INTEGRATORS[integrator]
    spec.option.cone = CONES[cone]
    spec.option.gravity = [float(x) for x in robot.body.model.gravity.linear]  # a slope's tilt
    body = robot.body.model
    for joint in spec.joints:
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        if body.existJointName(joint.name):  # the rotors of rotto's model (its armature)
            joint.armature = float(body.armature[body.joints[body.getJointId(joint.name)].idx_v])
    spec.body(robot.robot.root_link).add_freejoint(name=ROOT_JOINT)
    spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 1.0],
        friction=[mu, *SPIN_ROLL],
        contype=0,
        conaffinity=1,
    )
    _add_servos(spec, robot)
    _add_soles(spec, mu)
    return spec.compile()


def _add_servos(spec: mujoco.MjSpec, robot: Rotto3D) -> None:
    """The leg loops (3.74)-(3.75) as MuJoCo's position servos, one on each leg joint: the
    loops' gains, their torque bounded by ``M_max``."""
    g = robot.gains
    for name in robot.leg_names:  # the leg loops (3.74)-(3.75) as position servos
        spec.add_actuator(
            name=f"{name}_loop",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            gainprm=[g.K_p] + [0.0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            biasprm=[0.0, -g.K_p, -g.K_D] + [0.0] * 7,
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcerange=[-g.M_max, g.M_max],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE,
        )


def _add_soles(spec: mujoco.MjSpec, mu: float) -> None:
    """A box on each sole frame over the sole of :func:`rotto_dyn.contact3d.sole_points`, its
    bottom face the sole plane, colliding with the ground only (module docstring)."""
    corners = sole_points()
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    half, centre = 0.5 * (hi - lo), 0.5 * (hi + lo)
    for side in SIDES:
        spec.body(FEET[side]).add_geom(
            name=f"{side}_sole_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half[0], half[1], SOLE_HALF_THICKNESS],
            pos=[centre[0], centre[1], SOLE_HALF_THICKNESS],
            friction=[mu, *SPIN_ROLL],
            contype=1,
            conaffinity=0,
        )


def quat_zyx(yaw: float, pitch: float, roll: float) -> tuple[float, float, float, float]:
    """The unit quaternion ``(w, x, y, z)`` of ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    return (
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    )


def body_rates(
    pitch: float, roll: float, rates: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The root's angular velocity in its own axes from the Euler rates
    ``(yaw', pitch', roll')``: ``w = Rx^T Ry^T e_z yaw' + Rx^T e_y pitch' + e_x roll'``."""
    dyaw, dpitch, droll = rates
    sp, cp = math.sin(pitch), math.cos(pitch)
    sr, cr = math.sin(roll), math.cos(roll)
    return (droll - sp * dyaw, cr * dpitch + sr * cp * dyaw, -sr * dpitch + cr * cp * dyaw)


def euler_rates(
    pitch: float, roll: float, w: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The inverse of :func:`body_rates`: ``(yaw', pitch', roll')`` from the root's
    angular velocity ``w`` in its own axes (singular at a pitch of 90 deg)."""
    p, q, r = w
    sr, cr = math.sin(roll), math.cos(roll)
    dyaw = (q * sr + r * cr) / math.cos(pitch)
    return dyaw, q * cr - r * sr, p + math.sin(pitch) * dyaw
