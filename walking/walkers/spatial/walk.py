"""ROTTO walking in 3-D (section 5.4.2) as a walker (:class:`RottoWalker`), and its walk on
rotto's engine (:func:`walk`).

The controller is :mod:`walking.walkers.spatial.controller`'s, the measures
:mod:`walking.walkers.spatial.measures`'. A walk can be pushed
(:class:`walking.walkers.walker.Push`): an
impulse at the torso's centre of mass changes the velocity through the robot's inertia at
the push's instant (:func:`pushed`; on MuJoCo's engine a time guard's reset gives the same
velocity change), and :func:`~walking.walkers.spatial.measures.push_outcomes` says whether the walk
went on.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from rotto_dyn.hybrid import Mode, SimLog, SimulationSettings
from rotto_dyn.multibody import Array
from walking.walkers.engines import RottoEngine
from walking.walkers.sagittal.constraint import StepConstraint
from walking.walkers.spatial.controller import (
    Pacing,
    SpeedCommand,
    StepShape,
    WalkController,
    controller,
)
from walking.walkers.spatial.frontal import (
    GAMMA,
    default_settings,
    fall_guard,
)
from walking.walkers.spatial.measures import WalkRun, measure
from walking.walkers.spatial.robot import Rotto3D
from walking.walkers.walker import (
    Push,
    WalkError,
    WalkStart,
    check_walk,
)


def pushed(robot: Rotto3D, q: Array, v: Array, impulse: Array) -> Array:
    """The velocity after an impulse ``impulse`` [N s] (world axes) at the torso's centre
    of mass, through the robot's inertia: ``v + M^-1 J^T P``, ``J`` the point's linear
    Jacobian. The ground's reaction over the push's instant is left out (a compliant
    ground's forces are bounded, so they give no impulse)."""
    body = robot.body
    fid = body.frame_id("torso")
    J = pin.computeFrameJacobian(body.model, body.data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    R = body.data.oMf[fid].rotation
    a = R @ robot.robot.link_inertias["torso"].lever
    J_point = J[:3] - np.cross(a, J[3:].T).T  # v_point = v_frame + w x a
    return np.asarray(v + np.linalg.solve(body.mass_matrix(q), J_point.T @ impulse))


class RottoWalker:
    """ROTTO walking in 3-D (section 5.4.2) as a :class:`walking.walkers.walker.Walker`: the robot
    on
    its ground under the walk's controller (:func:`controller`), one mode ``"walk"`` with
    the fall guard and the controller's guards, from standing still in the step's posture.
    :meth:`of` builds the controller from its arguments."""

    name = "rotto"

    def __init__(self, robot: Rotto3D, ctrl: WalkController) -> None:
        self.robot = robot
        self.controller = ctrl
        self.modes = {
            "walk": Mode(
                "walk",
                robot.body,
                ctrl,
                (fall_guard(robot), *ctrl.guards()),
                external=robot.contact,
            )
        }

    @classmethod
    def of(
        cls, robot: Rotto3D, Hs: float | Callable[[float], float], **options: Any
    ) -> RottoWalker:
        """The walker under ``controller(robot, Hs, **options)``."""
        return cls(robot, controller(robot, Hs, **options))

    @property
    def mass(self) -> float:
        return float(self.robot.mass)

    def posture(self) -> Array:
        """The posture the walk stands in at its start (the step's)."""
        return self.controller.shape.posture(self.robot)

    def start(self) -> WalkStart:
        q = self.robot.equilibrium(self.posture())
        return WalkStart("walk", q, np.zeros(self.robot.body.nv), self.controller.start())

    def settings(self) -> SimulationSettings:
        return default_settings()

    def before_piece(self, t0: float, mode: str, z: Array) -> None:
        pass

    def push_velocity(self, q: Array, v: Array, push: Push, mode: str) -> Array:
        """The push at the torso's centre of mass (:func:`pushed`), its direction from the
        heading ``q[3]``."""
        if push.body != "torso":
            raise WalkError(f"push on {push.body!r}: ROTTO's walk is pushed at the torso")
        return pushed(self.robot, q, v, push.vector(float(q[3])))

    def measure(self, log: SimLog, pushes: Sequence[Push] = ()) -> WalkRun:
        return measure(self.robot, log, self.controller, pushes)


def walk(
    robot: Rotto3D,
    Hs: float | Callable[[float], float],
    duration: float,
    law: str = "reaching",
    gamma: float = GAMMA,
    constraint: StepConstraint | None = None,
    pacing: Pacing | None = None,
    shape: StepShape | None = None,
    settings: SimulationSettings | None = None,
    pushes: Sequence[Push] = (),
    progress: Callable[[float], None] | None = None,
    resume: SimLog | None = None,
    plan: SpeedCommand | None = None,
) -> WalkRun:
    """ROTTO walking in 3-D on rotto's ground for ``duration`` [s] from standing still
    (:class:`RottoWalker`), pushed by ``pushes``, on rotto's engine
    (:class:`walking.walkers.engines.RottoEngine`: in pieces, ``progress(t)`` called after each).

    ``resume``: the log of an interrupted walk of the same request
    (:class:`~walking.walkers.engines.WalkInterrupted` carries it), continued from its end and not
    walked again; the result is the uninterrupted walk's, sample for sample.

    Raises:
        WalkInterrupted: Ctrl-C or SIGTERM, with the pieces walked so far.
    """
    check_walk(duration, pushes, robot.mass)
    walker = RottoWalker(robot, controller(robot, Hs, law, gamma, constraint, pacing, shape, plan))
    log = RottoEngine(settings).run(walker, duration, pushes, progress, resume)
    return walker.measure(log, pushes)
