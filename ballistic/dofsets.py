"""Named DOF sets of the ballistic ladder of section 5.2.2 (ROTTO, stance-relative).

The thesis's ladder ends at 14 DOF with the stance ankle a pitch pivot; a last set frees
the stance ankle's roll as well (15 DOF), so that the ground can hold the foot with its
centre of pressure inside the sole (:mod:`ballistic.ladder`).

``{st}`` is the stance side, ``{sw}`` the swing side. Each stage adds joints to the
previous one; every joint outside a stage is locked (at 0 unless a reference is given).
"""

from __future__ import annotations

from collections.abc import Mapping

from rotto_dyn.errors import RottoError, UnknownJointError
from rotto_dyn.model import RobotModel, Side
from rotto_dyn.stance import StanceModel

_STAGES: list[tuple[int, list[str], str]] = [
    (
        5,
        [
            "{st}_ankle_pitch",
            "{st}_knee_pitch",
            "{sw}_knee_pitch",
            "{st}_hip_pitch",
            "{sw}_hip_pitch",
        ],
        "planar: stance ankle pitch pivot, both knees, both hip pitches",
    ),
    (7, ["{st}_hip_roll", "{sw}_hip_roll"], "+ both hip rolls"),
    (9, ["{st}_hip_yaw", "{sw}_hip_yaw"], "+ both hip yaws"),
    (10, ["torso_yaw"], "+ torso yaw"),
    (
        14,
        [
            "left_shoulder_pitch",
            "left_shoulder_roll",
            "right_shoulder_pitch",
            "right_shoulder_roll",
        ],
        "+ shoulder pitch and roll on both arms",
    ),
    (
        15,
        ["{st}_ankle_roll"],
        "+ the stance ankle roll, passive like its pitch (beyond the thesis's 14 DOF: with it "
        "locked the centre of pressure leaves the sole)",
    ),
]

#: DOF count -> description of the stage
LADDER: dict[int, str] = {n: text for n, _, text in _STAGES}


def dof_set(dofs: int, side: str) -> list[str]:
    """Joint names free in the ``dofs`` stage for stance ``side``."""
    if dofs not in LADDER:
        raise RottoError(f"no DOF set {dofs}; the ladder has {list(LADDER)}")
    if side not in ("left", "right"):
        raise RottoError(f"unknown side {side!r}; choose 'left' or 'right'")
    other = "right" if side == "left" else "left"
    names: list[str] = []
    for n, joints, _ in _STAGES:
        names += [j.format(st=side, sw=other) for j in joints]
        if n == dofs:
            break
    return names


def locks_for(
    robot: RobotModel, side: str, dofs: int, reference: Mapping[str, float]
) -> dict[str, float]:
    """Joint -> value for every joint of ``robot`` outside the ``dofs`` stage."""
    free = dof_set(dofs, side)
    known = set(robot.all_joint_names)
    missing = [j for j in free if j not in known]
    if missing:
        raise UnknownJointError(
            f"{robot.name} lacks the joints {missing} of DOF set {dofs}; the ladder is "
            "defined for ROTTO"
        )
    for name in reference:
        if name not in known:
            raise UnknownJointError(
                f"reference names unknown joint {name!r}; {robot.name} has {sorted(known)}"
            )
    return {
        j: float(reference.get(j, 0.0))
        for j in robot.all_joint_names
        if j not in free and j not in robot.locked
    }


def stage_stance(
    robot: RobotModel,
    side: Side,
    dofs: int,
    reference: Mapping[str, float] | None = None,
    lock: Mapping[str, float] | None = None,
) -> StanceModel:
    """``robot`` on its ``side`` foot with only the joints of ladder stage ``dofs`` free.

    Args:
        robot: ROTTO (the ladder names its joints).
        side: the stance foot.
        dofs: a stage of :data:`LADDER`.
        reference: values [rad] of the joints the stage locks (default 0).
        lock: further joints to hold fixed, on top of the stage's locks.
    """
    locks = {**locks_for(robot, side, dofs, reference or {}), **dict(lock or {})}
    return robot.stance(side, lock=locks)
