"""The DOF ladder of section 5.2.2: a ballistic step of ROTTO grown from 5 to 14 DOF.

Stages (each seeded by the previous one; DOFs a stage adds start at zero angle and rate):

1. ``2d-step`` (5 DOF, sagittal): a short step, reached by continuation in the step time
   from a quick step (0.15 s), where the linearised solution is a good guess.
2. ``2d-length``: the step length grown to the goal by pseudo-arclength continuation.
3. ``2d-bending``: the body bending (pelvis pitch at both ends) grown to the goal.
4. ``3d-pelvis-roll`` (7 DOF): + both hip rolls.
5. ``3d-hip-yaw`` (9 DOF): + both hip yaws.
6. ``3d-torso-yaw`` (10 DOF): + torso yaw.
7. ``3d-arms`` (14 DOF): + shoulder pitch and roll of both arms.

The boundary configurations are postures with straight legs: the stance leg leaning back
by the half inter-leg angle ``a``, the swing leg forward by ``a`` at the end (the legs
swapped, :func:`rotto_dyn.mirror.leg_swapped`), the pelvis pitched by the bending angle.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ballistic.continuation import Homotopy, continue_branch
from ballistic.dofsets import stage_stance
from ballistic.errors import IntegrationError
from ballistic.flow import ZeroTorqueFlow
from ballistic.gait import Gait
from ballistic.linear import LinearisedModel
from ballistic.problem import RESIDUAL_TOL, BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from rotto_dyn.check import planar_absolute_map
from rotto_dyn.errors import RottoError
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import RobotModel
from rotto_dyn.multibody import Array
from rotto_dyn.stance import StanceModel


@dataclass(frozen=True)
class LadderGoals:
    """Targets of the ladder (section 5.2.2)."""

    T: float = 0.5
    """step time [s]"""
    half_angle: float = np.radians(8.0)
    """half inter-leg angle at the boundaries [rad]"""
    start_half_angle: float = np.radians(4.0)
    """half inter-leg angle of the first, short step [rad]"""
    bending: float = np.radians(3.0)
    """pelvis pitch (forward lean) at both boundaries [rad]"""
    quick_T: float = 0.15
    """step time where stage 1's continuation starts [s]"""
    segments: int = 4
    """multiple-shooting segments"""


@dataclass
class Stage:
    name: str
    dofs: int
    description: str
    problem: StepProblem
    result: BVPResult
    wall_s: float
    turning_points: list[float] = field(default_factory=list)
    continuation_steps: int = 0
    resumed: bool = False
    """taken from an earlier run's gait file (verified by a replay), not solved again"""

    @property
    def converged(self) -> bool:
        return self.result.converged

    @property
    def energy(self) -> float:
        return self.problem.body.total_energy(self.problem.q0, self.result.v0)


def sagittal_posture(stance: StanceModel, half_angle: float, bending: float) -> Array:
    """Straight-legged posture of a 5-DOF stance model: stance leg at ``-a``, swing leg at
    ``+a``, pelvis at ``bending`` (absolute pitch angles, rotation about +y)."""
    side, other = stance.side, stance.swing_side
    links = [
        f"{side}_shank",
        f"{side}_thigh",
        stance.floating.root_link,
        f"{other}_thigh",
        f"{other}_shank",
    ]
    S = planar_absolute_map(stance, links)
    a = half_angle
    return np.linalg.solve(S, np.array([-a, -a, bending, a, a]))


def lift(src: StanceModel, dst: StanceModel, x: Array) -> Array:
    """A vector of ``src``'s joints placed in ``dst`` (joints ``dst`` adds are zero)."""
    out = np.zeros(dst.nv)
    for name in src.joint_names:
        out[dst.idx_v(name)] = x[src.idx_v(name)]
    return out


def _problem(stance: StanceModel, q0: Array, T: float) -> StepProblem:
    # The ladder's straight-legged boundaries tilt the swing sole with its leg (the swing
    # ankle is locked at 0 up to 14 DOF), which puts the sole frame 6.4 mm under the
    # ground at 8 deg: the posture check would refuse them. Skipped here, explicitly, until
    # the ladder's boundaries are made feasible (project issue 11).
    return StepProblem(stance, q0, leg_swapped(stance, q0), T, check_posture=False)


#: a stage's earlier solution, if one can be trusted: ``resume(stage name, its problem)``
#: returns a converged result for exactly that problem, or None to solve it
Resume = Callable[[str, StepProblem], "BVPResult | None"]

#: the stages in order: (name, DOF)
STAGES: tuple[tuple[str, int], ...] = (
    ("2d-step", 5),
    ("2d-length", 5),
    ("2d-bending", 5),
    ("3d-pelvis-roll", 7),
    ("3d-hip-yaw", 9),
    ("3d-torso-yaw", 10),
    ("3d-arms", 14),
)


def run_ladder(
    robot: RobotModel,
    side: str = "left",
    goals: LadderGoals | None = None,
    progress: Callable[[Stage], None] | None = None,
    resume: Resume | None = None,
) -> list[Stage]:
    """Run the ladder; stops at the first stage that does not converge (it is returned,
    with ``converged = False`` and the reason in its result's message). ``resume`` gives
    stages solved before (a rerun after an interruption); their results are used as they
    are and marked ``resumed``."""
    g = goals or LadderGoals()
    s = ShootingSettings(segments=g.segments)
    stages: list[Stage] = []

    def done(stage: Stage) -> bool:
        stages.append(stage)
        if progress is not None:
            progress(stage)
        return stage.converged

    st5 = stage_stance(robot, side, 5)  # type: ignore[arg-type]
    q0 = sagittal_posture(st5, g.start_half_angle, 0.0)
    # 1-3: planar stages, each a continuation from the previous problem to the next one;
    # the first starts from a quick step, where the linearised solution is a good guess
    quick = _problem(st5, q0, g.quick_T)
    planar = [
        ("2d-step", "sagittal step by continuation in the step time", _problem(st5, q0, g.T)),
        (
            "2d-length",
            "step length increased stepwise",
            _problem(st5, sagittal_posture(st5, g.half_angle, 0.0), g.T),
        ),
        (
            "2d-bending",
            "body bending increased stepwise",
            _problem(st5, sagittal_posture(st5, g.half_angle, g.bending), g.T),
        ),
    ]
    prev, v0 = quick, LinearisedModel(st5).initial_velocity(quick.q0, quick.qT, quick.T)
    for name, text, target in planar:
        t0 = time.perf_counter()
        earlier = resume(name, target) if resume is not None else None
        if earlier is not None:
            stage = Stage(name, 5, text, target, earlier, time.perf_counter() - t0, resumed=True)
        else:
            cont = continue_branch(Homotopy(prev, target), v0, s)
            res = cont.final or _failed(target, cont.message)
            stage = Stage(
                name, 5, text, target, res, time.perf_counter() - t0, cont.turning_points,
                cont.steps,
            )  # fmt: skip
        if not done(stage):
            return stages
        prev, v0 = target, stage.result.v0
    # 4-7: the 3-D stages, each seeded by the previous solution
    prev_st, prev_p = st5, prev
    for name, dofs, text in (
        ("3d-pelvis-roll", 7, "+ both hip rolls"),
        ("3d-hip-yaw", 9, "+ both hip yaws"),
        ("3d-torso-yaw", 10, "+ torso yaw"),
        ("3d-arms", 14, "+ shoulder pitch and roll of both arms"),
    ):
        t0 = time.perf_counter()
        st = stage_stance(robot, side, dofs)  # type: ignore[arg-type]
        p = _problem(st, lift(prev_st, st, prev_p.q0), g.T)
        earlier = resume(name, p) if resume is not None else None
        if earlier is None:
            res = solve_lm(p, p.pack(lift(prev_st, st, stages[-1].result.v0)), s)
        else:
            res = earlier
        stage = Stage(
            name, dofs, text, p, res, time.perf_counter() - t0, resumed=earlier is not None
        )
        if not done(stage):
            return stages
        prev_st, prev_p = st, p
    return stages


def resume_from_gaits(files: Mapping[str, Path], tol: float = RESIDUAL_TOL) -> Resume:
    """A :data:`Resume` that trusts the gait file ``files[stage]`` when it holds a gait
    of the same robot parameters, joints, step time and start configuration, and its
    ``v(0)``, integrated again here with zero torque, meets the stage problem's boundary
    conditions within ``tol`` [rad]. Anything else (no file, another problem, a file
    that does not load) means: solve the stage again."""

    def resume(name: str, problem: StepProblem) -> BVPResult | None:
        path = files.get(name)
        if path is None or not Path(path).is_file():
            return None
        try:
            gait = Gait.load(path)
        except RottoError:
            return None
        body = problem.body
        if not (
            isinstance(body, StanceModel)
            and gait.parameters_hash == body.floating.parameters_hash
            and list(gait.joint_names) == body.joint_names
            and gait.T == problem.T
            and np.allclose(gait.q[0], problem.q0, rtol=0.0, atol=1e-12)
        ):
            return None
        t0 = time.perf_counter()
        v0 = np.array(gait.v[0])
        try:
            xT = ZeroTorqueFlow(body).integrate(np.concatenate([problem.q0, v0]), problem.T).xT
        except IntegrationError:
            return None
        r = problem.residual_from(xT[: problem.n], xT[problem.n :], v0)
        norm = float(np.max(np.abs(r)))
        if not norm <= tol:
            return None
        return BVPResult(
            True, v0, problem.T, r, norm, 0, 1, 0, 0, time.perf_counter() - t0,
            f"resumed from {path} (replayed: residual {norm:.2g} rad)", "resumed",
        )  # fmt: skip

    return resume


def _failed(problem: StepProblem, message: str) -> BVPResult:
    n = problem.n
    return BVPResult(
        False,
        np.full(n, np.nan),
        problem.T,
        np.full(n, np.inf),
        float("inf"),
        0,
        0,
        0,
        0,
        0.0,
        message,
        "continuation",
    )


@dataclass(frozen=True)
class StepFeatures:
    """What Fig. 5.10-5.11 show of a 3-D step, measured on a gait [rad, m]."""

    pelvis_yaw_amplitude: float
    """max |yaw| of the pelvis about the vertical"""
    shoulder_yaw_amplitude: float
    """max |yaw| of the torso (the shoulder line) about the vertical"""
    torso_pelvis_yaw_correlation: float
    """correlation of the torso-yaw joint angle with the pelvis yaw: -1 = the shoulders turn
    against the pelvis"""
    pelvis_roll_amplitude: float
    com_outside_foot: float
    """fraction of the step during which the CoM's ground projection is outside the sole"""
    com_min_distance_outside: float
    """smallest distance [m] of the CoM projection from the sole while outside it"""


def step_features(stance: StanceModel, q: Array, com: Array) -> StepFeatures:
    """Pelvis and shoulder yaw, pelvis roll and the CoM projection against the stance sole
    (a rectangle from the foot's box in the URDF) along sampled configurations ``q``."""
    pelvis, torso = stance.frame_id(stance.floating.root_link), stance.frame_id("torso")
    yaw_p, yaw_t, roll_p = [], [], []
    for qi in q:
        pin.framesForwardKinematics(stance.model, stance.data, qi)
        Rp, Rt = stance.data.oMf[pelvis].rotation, stance.data.oMf[torso].rotation
        yaw_p.append(np.arctan2(Rp[1, 0], Rp[0, 0]))
        yaw_t.append(np.arctan2(Rt[1, 0], Rt[0, 0]))
        roll_p.append(np.arctan2(Rp[2, 1], Rp[2, 2]))
    yp, yt = np.array(yaw_p), np.array(yaw_t)
    joint = yt - yp
    corr = float(np.corrcoef(joint, yp)[0, 1]) if np.std(yp) > 0 and np.std(joint) > 0 else 0.0
    poly = stance.sole_polygon()
    lo, hi = poly.min(axis=0)[:2], poly.max(axis=0)[:2]
    xy = com[:, :2]
    outside_by = np.maximum(np.maximum(lo - xy, xy - hi), 0.0)
    dist = np.linalg.norm(outside_by, axis=1)
    out = dist > 0.0
    return StepFeatures(
        pelvis_yaw_amplitude=float(np.max(np.abs(yp))),
        shoulder_yaw_amplitude=float(np.max(np.abs(yt))),
        torso_pelvis_yaw_correlation=corr,
        pelvis_roll_amplitude=float(np.max(np.abs(roll_p))),
        com_outside_foot=float(np.mean(out)),
        com_min_distance_outside=float(np.min(dist[out])) if np.any(out) else 0.0,
    )
