"""ROTTO walking in 3-D, the sagittal step paced by the frontal rocking (thesis section 5.4.2),
on rotto's ground and, through the same controller, on MuJoCo's."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from rotto_dyn.params import gravity
from walking.errors import ControllerError
from walking.spatial import Rotto3D
from walking.spatial.frontal import FALL_TILT
from walking.spatial.walk import Pacing, StepShape, WalkRun, walk

if os.environ.get("CI"):
    import mujoco  # noqa: F401  (a dev dependency: under CI its absence fails the run)
else:
    pytest.importorskip("mujoco")

#: the frontal energy set point [J] and the length of the walks [s]
HS, DURATION = 1.5, 16.0
#: the issue's count of steps
STEPS = 20
#: MuJoCo's forward speed within this of rotto's, relative (the issue's 30 %)
SPEED = 0.30
#: the reaching law's mean energy over the last 4 s against its set point, relative
#: (measured: see the closing note)
ENERGY = 0.05
#: the swing sole clears the ground by at least this on most steps [m]
LIFT = 5e-3


@pytest.fixture(scope="module")
def robot() -> Rotto3D:
    return Rotto3D("wood")


@pytest.fixture(scope="module")
def ours(robot: Rotto3D) -> WalkRun:
    return walk(robot, HS, DURATION)


def walks(run: WalkRun, robot: Rotto3D) -> None:
    """No fall, 20 steps forward or more on alternating feet, the swing sole lifted, the
    robot moving forward and not turning away, every leg joint within its URDF range."""
    log = run.log
    assert not robot.outside_limits(log.q)
    assert log.status == "completed", log.message
    assert len(run.forward_steps) >= STEPS
    sides = [s.side for s in run.steps]
    assert all(a != b for a, b in zip(sides, sides[1:], strict=False))
    assert np.median([s.lift for s in run.forward_steps]) > LIFT
    assert run.com[-1, 0] - run.com[0, 0] > STEPS * 0.02
    assert run.speed(DURATION / 2) > 0
    assert np.max(np.abs(log.q[:, 4:6])) < FALL_TILT
    assert abs(log.q[-1, 3]) < math.radians(10.0)


def test_rotto_walks_forward_from_standing(robot: Rotto3D, ours: WalkRun) -> None:
    walks(ours, robot)
    late = ours.log.t > DURATION - 4.0
    assert abs(ours.H[late].mean() - HS) < ENERGY * HS
    # the support foot carries the robot: the vertical reactions' time-mean is the weight
    weight = robot.mass * gravity()
    mean = np.trapezoid(ours.normal.sum(axis=1), ours.log.t) / ours.log.t[-1]
    assert mean == pytest.approx(weight, rel=1e-2)


def test_mujoco_walks_too_at_a_speed_near_rotto_s(robot: Rotto3D, ours: WalkRun) -> None:
    from walking.spatial.mujoco_engine import MujocoRotto
    from walking.spatial.mujoco_engine import walk as walk_mujoco

    theirs = walk_mujoco(MujocoRotto(robot), HS, DURATION)
    walks(theirs, robot)
    since = DURATION / 2
    assert theirs.speed(since) == pytest.approx(ours.speed(since), rel=SPEED)


def test_bad_walk_inputs_are_refused(robot: Rotto3D) -> None:
    with pytest.raises(ControllerError, match="duration"):
        walk(robot, HS, 0.0)
    with pytest.raises(ControllerError, match="set point"):
        walk(robot, -1.0, 1.0)
    with pytest.raises(ControllerError, match="unknown frontal law"):
        walk(robot, HS, 1.0, law="bang-bang")
    with pytest.raises(ControllerError, match="step amplitude"):
        StepShape(amplitude=0.0)
    with pytest.raises(ControllerError, match="knee"):
        StepShape(knee=-0.1)
    with pytest.raises(ControllerError, match="pacing"):
        Pacing(tau_r=0.0)
    with pytest.raises(ControllerError, match="r_min"):
        Pacing(r_min=1.0)
