"""The DOF sets of the ballistic ladder (section 5.2.2), for any robot: its spec's stages.

A robot's ladder is its spec's :attr:`~rotto_dyn.spec.RobotSpec.ladder`: the stages, each
freeing joints (named for the left foot in stance) on top of the ones before it. ROTTO's
are the thesis's (below); another robot's are derived from its joint axes, pitch joints
first, then roll, then yaw (:func:`rotto_dyn.infer.derive_ladder`), or given in its spec
file. For the right foot in stance the mirror map gives the joints. A stage is named by its
name or by its DOF count: the joints free in it, plus the axes of a point foot's pivot.

ROTTO's ladder is the thesis's (5, 7, 9, 10 and 14 DOF) and a 15th stage with the stance
ankle roll passive too (:data:`rotto_dyn.model.ROTTO_LADDER`).
Every joint outside a stage is locked (at 0 unless a reference is given).
"""

from __future__ import annotations

from collections.abc import Mapping

from rotto_dyn.errors import RottoError, UnknownJointError
from rotto_dyn.model import RobotModel, Side
from rotto_dyn.spec import LadderStage
from rotto_dyn.stance import StanceModel
from rotto_dyn.symmetry import require_mirror


def stages(robot: RobotModel) -> tuple[LadderStage, ...]:
    """The robot's ladder stages.

    Raises:
        RottoError: the robot has none (no feet, or legs without pitch, roll or yaw joints).
    """
    if not robot.spec.ladder:
        why = robot.spec.sources.get("ladder", "its spec gives none")
        raise RottoError(
            f"{robot.name} has no DOF ladder ({why}); give one in its spec file: "
            "[[ladder]] name = ..., joints = [...]"
        )
    return robot.spec.ladder


def stage_dofs(robot: RobotModel) -> dict[int, LadderStage]:
    """DOF count -> stage: the joints free up to and including it, plus its pivot axes."""
    out: dict[int, LadderStage] = {}
    joints: list[str] = []
    for stage in stages(robot):
        joints += list(stage.joints)
        out[len(joints) + len(_pivot_upto(robot, stage))] = stage
    return out


def _pivot_upto(robot: RobotModel, stage: LadderStage) -> tuple[str, ...]:
    """The pivot axes free at ``stage`` (a stage with none keeps the previous stage's)."""
    pivot: tuple[str, ...] = ()
    for s in stages(robot):
        pivot = s.pivot or pivot
        if s is stage:
            break
    return pivot


def find_stage(robot: RobotModel, dofs: int | str) -> LadderStage:
    """The stage named ``dofs`` or with that DOF count.

    Raises:
        RottoError: no such stage (the message lists them).
    """
    by_dofs = stage_dofs(robot)
    for n, stage in by_dofs.items():
        if dofs == n or dofs == stage.name or str(dofs) == str(n):
            return stage
    listed = ", ".join(f"{n} ({s.name})" for n, s in by_dofs.items())
    raise RottoError(f"{robot.name} has no ladder stage {dofs!r}; its stages are {listed}")


def dof_set(robot: RobotModel, dofs: int | str, side: str) -> list[str]:
    """Joint names free in stage ``dofs`` (name or DOF count) for stance ``side``."""
    if side not in ("left", "right"):
        raise RottoError(f"unknown side {side!r}; choose 'left' or 'right'")
    stage = find_stage(robot, dofs)
    names: list[str] = []
    for s in stages(robot):
        names += list(s.joints)
        if s is stage:
            break
    if side == "right":
        pairs = require_mirror(robot)
        names = [pairs[n][0] for n in names]
    return names


def pivot_axes(robot: RobotModel, dofs: int | str) -> tuple[str, ...] | None:
    """The point-foot pivot axes free in stage ``dofs`` (None for a flat foot)."""
    axes = _pivot_upto(robot, find_stage(robot, dofs))
    return axes or None


def locks_for(
    robot: RobotModel, side: str, dofs: int | str, reference: Mapping[str, float]
) -> dict[str, float]:
    """Joint -> value for every joint of ``robot`` outside stage ``dofs``."""
    free = dof_set(robot, dofs, side)
    known = set(robot.all_joint_names)
    missing = [j for j in free if j not in known]
    if missing:
        raise UnknownJointError(
            f"{robot.name} lacks the joints {missing} of its ladder stage {dofs!r}"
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
    dofs: int | str,
    reference: Mapping[str, float] | None = None,
    lock: Mapping[str, float] | None = None,
) -> StanceModel:
    """``robot`` on its ``side`` foot with only the joints of ladder stage ``dofs`` free
    (and, for a point foot, the stage's pivot axes).

    Args:
        robot: the robot (its spec gives the ladder).
        side: the stance foot.
        dofs: a stage's name or DOF count.
        reference: values [rad] of the joints the stage locks (default 0).
        lock: further joints to hold fixed, on top of the stage's locks.
    """
    locks = {**locks_for(robot, side, dofs, reference or {}), **dict(lock or {})}
    return robot.stance(side, lock=locks, pivot=pivot_axes(robot, dofs))
