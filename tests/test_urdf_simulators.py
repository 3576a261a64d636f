"""Every bundled URDF in yourdfpy, Pinocchio's URDF parser and MuJoCo; the models' joint-space
mass matrix and inverse dynamics against MuJoCo's, an implementation that shares no code with
Pinocchio (for ROTTO the only independent reference: ``rotto check`` has no analytic model of
it).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from rotto_dyn import battery, mujoco_check, urdfgen
from rotto_dyn.errors import URDFError
from rotto_dyn.model import load_model
from rotto_dyn.params import urdf_dir

if os.environ.get("CI"):
    import mujoco  # a dev dependency: under CI its absence fails the run
else:
    mujoco = pytest.importorskip("mujoco")

#: two implementations of the same rigid-body dynamics from the same URDF: equal up to
#: rounding (the battery's tolerance)
RTOL_MUJOCO = mujoco_check.RTOL_MUJOCO
#: total masses add the same few numbers
RTOL_MASS = 1e-12
#: random states per model
N_STATES = 20
#: fraction of each joint's range sampled (so that no state sits on a limit)
RANGE_FRACTION = 0.95

#: MuJoCo's URDF extension: keep every link a body of its own (``fusestatic``), take masses
#: and inertias from ``<inertial>`` alone, never from the visual geometry, and never alter
#: them (``balanceinertia``)
MUJOCO_COMPILER = (
    '<mujoco><compiler discardvisual="true" fusestatic="false" inertiafromgeom="false"'
    ' balanceinertia="false"/></mujoco>'
)
FREE_JOINT = "root_joint"

URDFS = sorted(urdf_dir().glob("*.urdf"))
ROTTO = urdf_dir() / "rotto.urdf"


def mujoco_model(path: Path, free_joint: bool = False) -> mujoco.MjModel:
    """MuJoCo's model of a URDF: the root link welded to the world, or on a free joint;
    contacts and joint limits (constraints) off."""
    text = re.sub(
        r"(<robot[^>]*>)", lambda m: m.group(1) + MUJOCO_COMPILER, path.read_text(), count=1
    )
    spec = mujoco.MjSpec.from_string(text)
    if free_joint:
        root = load_model(path).root_link
        spec.body(root).add_freejoint(name=FREE_JOINT)
    m = spec.compile()
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return m


def sample_state(
    model: pin.Model, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q inside the joint limits (a free-flyer anywhere near the origin), v and a normal."""
    q = np.zeros(model.nq)
    for j in range(1, model.njoints):
        iq, nq = model.idx_qs[j], model.nqs[j]
        if model.names[j] == FREE_JOINT:
            q[iq : iq + 3] = rng.normal(size=3)
            quat = rng.normal(size=4)
            q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
        else:
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            mid, half = (lo + hi) / 2, RANGE_FRACTION * (hi - lo) / 2
            q[iq : iq + nq] = rng.uniform(mid - half, mid + half)
    return q, rng.normal(size=model.nv), rng.normal(size=model.nv)


# ------------------------------------------------------------------ every bundled URDF
@pytest.mark.parametrize("path", URDFS, ids=[p.stem for p in URDFS])
def test_urdf_loads_in_yourdfpy_pinocchio_and_mujoco(path: Path) -> None:
    u = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=False)
    mass = sum(lk.inertial.mass for lk in u.robot.links if lk.inertial is not None)
    parsed = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    ours = load_model(path, base="free_flyer")
    m = mujoco_model(path)
    joints = set(u.actuated_joint_names)
    assert {m.joint(i).name for i in range(m.njnt)} == joints
    assert set(parsed.names[2:]) == joints and set(ours.model.names[2:]) == joints
    assert m.nv == parsed.nv - 6 == ours.nv - 6 == len(joints)
    for total in (
        pin.computeTotalMass(parsed),
        pin.computeTotalMass(ours.model),
        float(m.body_mass.sum()),
    ):
        assert total == pytest.approx(mass, rel=RTOL_MASS)
    # nothing MuJoCo adds on import may enter M or the joint forces
    for extra in (m.dof_armature, m.dof_damping, m.dof_frictionloss, m.jnt_stiffness):
        assert not extra.any()


def test_generator_refuses_a_link_mujoco_cannot_move() -> None:
    r = urdfgen.Robot("bad", "a massless link on a revolute joint")
    r.link("base")
    r.link("housing")
    r.joint("hinge", "revolute", "base", "housing")
    with pytest.raises(URDFError, match="housing"):
        r.xml()
    r.links[1].mass, r.links[1].inertia = 1.0, (1.0, 1.0, 2.5)  # no rigid body has these
    with pytest.raises(URDFError, match="none exceeds"):
        r.xml()
    r.links[1].inertia = urdfgen.TINY_MOMENTS
    assert "housing" in r.xml()


# ------------------------------------------------------------------ dynamics vs MuJoCo
#: models without a joint (a single rigid body) compare on their free flyer, not bolted down
JOINTLESS = {"rimless_wheel"}


@pytest.mark.parametrize(
    ("path", "base"),
    [
        *((p, "free_flyer" if p.stem in JOINTLESS else "fixed") for p in URDFS),
        (ROTTO, "free_flyer"),
    ],
    ids=[
        *(f"{p.stem}-{'free_flyer' if p.stem in JOINTLESS else 'fixed'}" for p in URDFS),
        "rotto-free_flyer",
    ],
)
def test_mass_matrix_and_inverse_dynamics_equal_mujoco(
    path: Path, base: Literal["fixed", "free_flyer"], rng: np.random.Generator
) -> None:
    """The battery's MuJoCo rows (:func:`rotto_dyn.mujoco_check.check_mujoco`): the full
    floating-base M and RNEA in Pinocchio's coordinates, MuJoCo's free-joint velocity
    mapped, at seeded random states."""
    robot = load_model(path, base=base)
    states = [battery.random_state(robot, rng) for _ in range(N_STATES)]
    rows = mujoco_check.check_mujoco(robot, states, path)
    assert [r.quantity for r in rows] == ["M vs MuJoCo", "RNEA vs MuJoCo"]
    assert all(r.tolerance == RTOL_MUJOCO and r.passed for r in rows), [r.message for r in rows]


def test_tiny_links_change_rotto_as_documented(rng: np.random.Generator) -> None:
    """The housings' TINY_MASS and TINY_INERTIA move each entry of ROTTO's mass matrix by at
    most ``TINY_MASS d^2 + TINY_INERTIA`` per housing, d < 2 m (see urdfgen.TINY_INERTIA)."""
    robot = load_model("rotto")
    u = yourdfpy.URDF.load(str(ROTTO), load_meshes=False, build_scene_graph=False)
    housings = [j.name for j in u.robot.joints if j.child.endswith("_link")]
    assert len(housings) == 12
    massless = pin.Model(robot.model)
    for name in housings:
        massless.inertias[massless.getJointId(name)] = pin.Inertia.Zero()
    bound = len(housings) * (urdfgen.TINY_MASS * 2.0**2 + urdfgen.TINY_INERTIA)
    data, data0 = robot.model.createData(), massless.createData()
    for _ in range(N_STATES):
        q, _, _ = sample_state(robot.model, rng)
        dM = pin.crba(robot.model, data, q) - pin.crba(massless, data0, q)
        assert 0.0 < np.abs(np.triu(dM)).max() < bound
