"""MuJoCo's independent rigid-body dynamics of the same URDF, against Pinocchio's: the
battery's row 6 (:mod:`rotto_dyn.battery`).

:func:`mujoco_from_urdf` exports a URDF to MuJoCo the way its compiler needs (what it changes
is said in the row's note); :func:`check_mujoco` compares ``M(q)`` and RNEA in Pinocchio's
coordinates, the full floating-base matrices, MuJoCo's free-joint velocity mapped.
"""

from __future__ import annotations

import math
import re
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from rotto_dyn.check import CheckResult, compared
from rotto_dyn.errors import URDFError
from rotto_dyn.multibody import Array, MultiBody

if TYPE_CHECKING:
    import mujoco

    from rotto_dyn.battery import State

MujocoFactory = Callable[[], "mujoco.MjModel"]

RTOL_MUJOCO = 1e-9
"""Pinocchio against MuJoCo: two independent implementations of the same rigid-body
dynamics from the same URDF agree to rounding (``tests/test_urdf_simulators.py`` measures
1e-14 on the bundled models); 1e-9 leaves room for the tiny masses of
:data:`MUJOCO_TINY_MASS`."""

# ---------------------------------------------------------------------------- MuJoCo export
#: MuJoCo's URDF extension: every link a body of its own (``fusestatic``), masses and
#: inertias from ``<inertial>`` alone and never altered (``balanceinertia``), no visual
#: geometry
MUJOCO_COMPILER: Mapping[str, str] = {
    "discardvisual": "true",
    "fusestatic": "false",
    "inertiafromgeom": "false",
    "balanceinertia": "false",
}
MUJOCO_TINY_MASS = 1e-12
"""Mass [kg] given to a link MuJoCo refuses as a massless moving body (its compiler needs a
positive mass and inertia on every body that moves, Pinocchio does not). It moves an entry
of ``M`` by at most ``MUJOCO_TINY_MASS d^2 + MUJOCO_TINY_INERTIA`` (``d`` the link's
distance from the joint axes, metres), far below :data:`RTOL_MUJOCO`; the row's note names
the links."""
MUJOCO_TINY_INERTIA = 1e-14
"""Principal moments [kg m^2] given with :data:`MUJOCO_TINY_MASS`."""


class _NotComparableError(Exception):
    """The MuJoCo row cannot be evaluated for this robot: the row is skipped, the message
    is its note."""


def mujoco_from_urdf(
    path: str | Path | None, model: pin.Model, text: str | None = None
) -> tuple[mujoco.MjModel, list[str]]:
    """MuJoCo's model of the URDF ``path`` (or its ``text``) that ``model`` was built from,
    and what the export changed (for the row's note).

    * ``<visual>`` and ``<collision>`` removed (meshes need not be found; masses and
      inertias come from ``<inertial>`` alone) and :data:`MUJOCO_COMPILER` added;
    * a free joint on the root link, named like Pinocchio's, when ``model`` has a free
      flyer;
    * a link MuJoCo's compiler refuses as a massless moving body gets
      :data:`MUJOCO_TINY_MASS` and :data:`MUJOCO_TINY_INERTIA` (the note names it).

    Raises:
        URDFError: the file cannot be read or parsed.
        ImportError: ``mujoco`` is not installed.
    """
    import mujoco

    try:
        root = ET.fromstring(text) if text is not None else ET.parse(str(path)).getroot()
    except (OSError, ET.ParseError) as exc:
        raise URDFError(f"cannot read URDF {path} for MuJoCo: {exc}") from None
    notes = []
    stripped = 0
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
                stripped += 1
    if stripped:
        notes.append(f"{stripped} visual/collision elements removed")
    for element in root.findall("mujoco"):
        root.remove(element)
        notes.append("the URDF's own <mujoco> element replaced")
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", dict(MUJOCO_COMPILER))
    spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    if model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer":
        spec.worldbody.bodies[0].add_freejoint(name=model.names[1])
    tiny: list[str] = []
    while True:
        try:
            m = spec.compile()
            break
        except ValueError as exc:
            found = re.search(r"moving bodies.*?Element name '([^']+)'", str(exc), re.S)
            if found is None or found.group(1) in tiny:
                raise URDFError(f"MuJoCo cannot compile {path}: {exc}") from None
            body = spec.body(found.group(1))
            body.mass = MUJOCO_TINY_MASS
            body.inertia = [MUJOCO_TINY_INERTIA] * 3
            tiny.append(found.group(1))
    if tiny:
        notes.append(f"massless moving links given {MUJOCO_TINY_MASS:g} kg: {', '.join(tiny)}")
    return m, notes


@dataclass(frozen=True)
class _JointMap:
    """Where a Pinocchio joint's coordinates sit in MuJoCo's vectors."""

    kind: str
    """``free``, ``angle`` (continuous joint, (cos, sin) -> angle) or ``scalar``"""
    iq: int
    iv: int
    pq: int
    pv: int


def _prepare(m: mujoco.MjModel, model: pin.Model) -> list[str]:
    """Set MuJoCo's options for a pure rigid-body comparison: constraints and contacts off,
    Pinocchio's gravity, no joint damping, friction, stiffness; say what changed."""
    import mujoco

    notes = []
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    m.opt.gravity[:] = model.gravity.linear
    for label, values in (
        ("damping", m.dof_damping),
        ("friction loss", m.dof_frictionloss),
        ("stiffness", m.jnt_stiffness),
        ("armature", m.dof_armature),
    ):
        count = int(np.count_nonzero(values))
        if count:
            notes.append(f"{label} of {count} MuJoCo joints zeroed")
        values[:] = 0.0
    return notes


def _joint_maps(m: mujoco.MjModel, robot: MultiBody) -> tuple[list[_JointMap], dict[int, float]]:
    """Pinocchio's joints in MuJoCo's vectors, matched by name, and the MuJoCo joints that
    ``robot`` locks (``RobotModel.locked``): qpos index -> value [rad or m].

    Raises:
        _NotComparableError: a joint present on one side only (and not locked), a joint type
            without a MuJoCo counterpart, armature on a free flyer.
    """
    import mujoco

    model = robot.model
    maps = []
    mj_names = {m.joint(i).name for i in range(m.njnt)}
    for j in range(1, model.njoints):
        name, jm = model.names[j], model.joints[j]
        if name not in mj_names:
            raise _NotComparableError(f"MuJoCo has no joint {name!r}")
        mj = m.joint(name)
        pq, pv = int(mj.qposadr[0]), int(mj.dofadr[0])
        free = int(mj.type[0]) == int(mujoco.mjtJoint.mjJNT_FREE)
        if jm.shortname() == "JointModelFreeFlyer" and free:
            if np.any(model.armature[jm.idx_v : jm.idx_v + 6]):
                raise _NotComparableError("armature on a free flyer is not mapped to MuJoCo")
            maps.append(_JointMap("free", jm.idx_q, jm.idx_v, pq, pv))
        elif jm.nv == 1 and jm.nq in (1, 2) and not free:
            m.dof_armature[pv] = model.armature[jm.idx_v]
            maps.append(_JointMap("angle" if jm.nq == 2 else "scalar", jm.idx_q, jm.idx_v, pq, pv))
        else:
            raise _NotComparableError(
                f"joint {name!r} ({jm.shortname()}) has no MuJoCo counterpart"
            )
    locked_values: Mapping[str, float] = getattr(robot, "locked", {})
    locked = {}
    for i in range(m.njnt):
        name = m.joint(i).name
        if model.existJointName(name):
            continue
        if name not in locked_values:
            raise _NotComparableError(f"MuJoCo's joint {name!r} is not in the model nor locked")
        locked[int(m.jnt_qposadr[i])] = float(locked_values[name])
    return maps, locked


def _to_mujoco(
    maps: list[_JointMap],
    locked: Mapping[int, float],
    m: mujoco.MjModel,
    model: pin.Model,
    s: State,
) -> tuple[Array, Array, Array, Array]:
    """MuJoCo's ``(qpos, qvel, qacc)`` of the state and ``T`` with ``qvel = T v``.

    Pinocchio's free-flyer velocity is ``[v_local, w_local]`` in the root's frame, MuJoCo's
    free joint ``[R v_local, w_local]`` with the quaternion ``(w, x, y, z)``; so
    ``qacc = T a + (R (w x v_local), 0)``. A continuous joint's angle is
    ``atan2(sin, cos)``. Locked joints sit at their values with zero velocity.
    """
    q, v, a = s.q, s.v, s.a
    qpos = np.zeros(m.nq)
    extra = np.zeros(m.nv)
    T = np.zeros((m.nv, model.nv))
    for pq, value in locked.items():
        qpos[pq] = value
    for jm in maps:
        iq, iv, pq, pv = jm.iq, jm.iv, jm.pq, jm.pv
        if jm.kind == "free":
            x, y, z, w = q[iq + 3 : iq + 7]
            qpos[pq : pq + 7] = [*q[iq : iq + 3], w, x, y, z]
            R = pin.Quaternion(q[iq + 3 : iq + 7]).matrix()
            T[pv : pv + 3, iv : iv + 3] = R
            T[pv + 3 : pv + 6, iv + 3 : iv + 6] = np.eye(3)
            extra[pv : pv + 3] = R @ np.cross(v[iv + 3 : iv + 6], v[iv : iv + 3])
        else:
            qpos[pq] = math.atan2(q[iq + 1], q[iq]) if jm.kind == "angle" else q[iq]
            T[pv, iv] = 1.0
    return qpos, T @ v, T @ a + extra, T


def check_mujoco(
    robot: MultiBody,
    states: list[State],
    urdf: str | Path | None = None,
    mujoco_model_factory: MujocoFactory | None = None,
) -> list[CheckResult]:
    """Row 6: Pinocchio's ``M(q)`` and RNEA against MuJoCo's (``mj_fullM``, ``mj_inverse``).

    MuJoCo's model comes from ``mujoco_model_factory()`` if given, else from the URDF
    (``urdf``, or the URDF text of a :class:`~rotto_dyn.model.RobotModel`)
    by :func:`mujoco_from_urdf`. Comparison in Pinocchio's coordinates, the full
    floating-base matrices: ``M = T^T M_mj T`` and ``tau = T^T tau_mj`` with ``qvel = T v``
    (:func:`_to_mujoco`), from the kinetic energy and the power of the joint forces.
    Joints match by name; MuJoCo joints the robot locks sit at their locked values.
    Rows are skipped (informational, with a note) when ``mujoco`` is not installed, no
    URDF is known, or the joints cannot be matched.

    Raises:
        URDFError: MuJoCo cannot read or compile the URDF.
    """
    t0 = time.perf_counter()
    quantities = ("M vs MuJoCo", "RNEA vs MuJoCo")

    def skipped(note: str) -> list[CheckResult]:
        return [
            CheckResult(robot.name, qty, math.nan, None, 0, f"skipped: {note}")
            for qty in quantities
        ]

    try:
        import mujoco
    except ImportError:
        return skipped("mujoco is not installed (pip install mujoco)")
    made = _mujoco_model(robot, urdf, mujoco_model_factory)
    if made is None:
        return skipped(
            "no URDF known for this model: pass urdf= (the file it was built from) "
            "or mujoco_model_factory="
        )
    m, notes = made
    notes += _prepare(m, robot.model)
    try:
        maps, locked = _joint_maps(m, robot)
    except _NotComparableError as exc:
        return skipped(str(exc))
    notes += _mapping_notes(maps, locked)
    M_got, M_want, tau_got, tau_want = _sampled(mujoco, m, maps, locked, robot, states)
    note = "; ".join(notes)
    rows = [
        compared(robot, quantities[0], M_got, M_want, RTOL_MUJOCO, note, t0),
        compared(robot, quantities[1], tau_got, tau_want, RTOL_MUJOCO, note, t0),
    ]
    return [replace(r, wall_s=r.wall_s / 2) for r in rows]


def _mujoco_model(
    robot: MultiBody, urdf: str | Path | None, factory: MujocoFactory | None
) -> tuple[mujoco.MjModel, list[str]] | None:
    """MuJoCo's model of ``robot`` from ``factory()`` or its URDF, with notes on how it was
    made; None when no URDF is known."""
    path = urdf if urdf is not None else getattr(robot, "path", None)
    text = None if urdf is not None else getattr(robot, "urdf_text", None)
    if factory is not None:
        return factory(), ["MuJoCo model from the caller's factory"]
    if path is not None or text:
        return mujoco_from_urdf(path, robot.model, text)
    return None


def _mapping_notes(maps: list[_JointMap], locked: dict[int, float]) -> list[str]:
    """What a row should say of how MuJoCo's joints were mapped to Pinocchio's."""
    notes = []
    if any(jm.kind == "free" for jm in maps):
        notes.append(
            "full floating-base M and RNEA in Pinocchio's coordinates (MuJoCo's free-joint "
            "qvel = [R v_local, w_local] mapped)"
        )
    if any(jm.kind == "angle" for jm in maps):
        notes.append("continuous joints: angle = atan2(sin, cos)")
    if locked:
        notes.append(f"{len(locked)} locked joints held in MuJoCo")
    return notes


def _sampled(
    mj: ModuleType,
    m: mujoco.MjModel,
    maps: list[_JointMap],
    locked: dict[int, float],
    robot: MultiBody,
    states: list[State],
) -> tuple[list[Array], list[Array], list[Array], list[Array]]:
    """MuJoCo's ``M`` (got) and Pinocchio's (want), then MuJoCo's RNEA and Pinocchio's, at
    each state, in Pinocchio's coordinates (``mj``: the ``mujoco`` module)."""
    d = mj.MjData(m)
    M_mj = np.zeros((m.nv, m.nv))
    M_got, M_want, tau_got, tau_want = [], [], [], []
    for s in states:
        d.qpos[:], d.qvel[:], qacc, T = _to_mujoco(maps, locked, m, robot.model, s)
        mj.mj_forward(m, d)  # its forward dynamics overwrite qacc
        mj.mj_fullM(m, d, M_mj)
        d.qacc[:] = qacc
        mj.mj_inverse(m, d)
        M_got.append(T.T @ M_mj @ T)
        M_want.append(robot.mass_matrix(s.q))
        tau_got.append(T.T @ d.qfrc_inverse)
        tau_want.append(robot.rnea(s.q, s.v, s.a))
    return M_got, M_want, tau_got, tau_want


# ============================================================================ the battery
