"""The DOF ladder of section 5.2.2: a ballistic step of ROTTO grown from 5 to 14 DOF (and 15).

Stages (each seeded by the previous one; DOFs a stage adds start at zero angle and rate):

1. ``2d-step`` (5 DOF, sagittal): a short step on the knee-forward branch, found by IPOPT
   collocation with the joint limits as bounds and the swing foot held above the ground
   (:mod:`ballistic.ipopt`), whose zero-torque optimum is polished by multiple shooting.
   The thesis picks this branch by a large initial swing-knee rate (section 5.2.2, "the
   right motion of the knee"); the bounds pick it here without guessing.
2. ``2d-length``: the step length grown to the goal by pseudo-arclength continuation.
3. ``2d-bending``: the body bending (pelvis pitch at both ends) grown to the goal.
4. ``3d-pelvis-roll`` (7 DOF): + both hip rolls.
5. ``3d-hip-yaw`` (9 DOF): + both hip yaws.
6. ``3d-torso-yaw`` (10 DOF): + torso yaw.
7. ``3d-arms`` (14 DOF): + shoulder pitch and roll of both arms (the thesis's last stage);
8. ``3d-ankle-roll`` (15 DOF): + the stance ankle roll, passive (zero torque) like its
   pitch. Beyond the thesis: with the stance ankle roll locked, as in stages 4-7, the
   locked joint must carry the frontal moment of the swinging body, which puts the centre
   of pressure 6-8 cm beside the sole (the foot would roll over its outer edge); IPOPT
   with the centre of pressure constrained to the sole finds no zero-torque step near the
   7-DOF one (its least-torque step needs about 2 N m at the hip rolls). A passive ankle
   roll takes no moment, so the centre of pressure stays under the ankle, inside the sole.

Every stage's gait gets a feasibility report (:mod:`ballistic.feasibility`); the ladder
stops, with "no feasible ballistic step at this stage" and the report's evidence, at the
first stage whose motion leaves the joint limits or puts the swing foot under the ground
(:data:`~ballistic.feasibility.KINEMATIC_CHECKS`). What the ground must supply (normal
force, friction, centre of pressure) is reported, not followed.

The boundary configurations are postures in which both feet are flat on the ground
(:func:`bent_knee_posture`): both shanks lean forward by the same ``shank_tilt`` (the
ankles dorsiflexed by it), the thighs spread by the half inter-leg angle ``a`` either side
of the vertical, so both knees flex forward (by ``shank_tilt + a`` and ``shank_tilt - a``);
the pelvis pitched by the bending angle. The swing ankle, locked in every stage, is locked
at the stance ankle's angle, so that the swing sole is flat on the ground at lift-off and
at touch-down and the end configuration is the exact mirror image of the start with the
legs swapped (:func:`rotto_dyn.mirror.leg_swapped`), feet included. (Straight-legged
boundaries cannot have both: with the swing ankle locked the swing sole tilts with its
leg, and its corners are under the ground at both ends.) The step time
matters: at ``T = 0.6`` s IPOPT finds no zero-torque step within the limits from its
straight-line guess and the ladder stops at stage 1, saying so (tests/test_feasible_ladder.py);
at the default 0.35 s the swing knee folds to about 65 deg at most, and with the shanks at
26 deg the swing sole's corners stay above the ground after its flat lift-off at every
stage (the ladder table shows it).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ballistic.budget import Budget
from ballistic.continuation import Homotopy, continue_branch
from ballistic.dofsets import locks_for, stage_dofs, stage_stance, stages
from ballistic.errors import IntegrationError, SolveTimeoutError
from ballistic.feasibility import FeasibilityReport, feasibility
from ballistic.flow import ZeroTorqueFlow
from ballistic.gait import Gait
from ballistic.ipopt import IpoptSettings, solve_ipopt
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

    T: float = 0.35
    """step time [s]"""
    half_angle: float = np.radians(10.0)
    """half inter-leg angle of the thighs at the boundaries [rad]"""
    start_half_angle: float = np.radians(7.0)
    """half inter-leg angle of the first, short step [rad]"""
    shank_tilt: float = np.radians(26.0)
    """forward lean of both shanks at the boundaries [rad]: the ankles' dorsiflexion; the
    knees flex by ``shank_tilt`` plus and minus the half inter-leg angle"""
    bending: float = np.radians(3.0)
    """pelvis pitch (forward lean) at both boundaries [rad]"""
    segments: int = 4
    """multiple-shooting segments"""
    seed_intervals: int = 40
    """collocation intervals of stage 1's IPOPT seed"""
    seed_clearance: float = 0.01
    """height [m] of the swing-foot frame IPOPT keeps between 10 % and 90 % of the step"""
    step_length: float | None = None
    """another robot's goal step length [m] (:func:`ballistic.posture.boundary_posture`;
    ROTTO's follows from :attr:`half_angle`); default :data:`STEP_PER_HEIGHT` times the
    pelvis's standing height"""
    start_step_length: float | None = None
    """another robot's first, short step [m]; default :data:`START_PER_HEIGHT` times it"""
    height: float = 0.95
    """another robot's pelvis height at the first step's boundaries, as a fraction of its
    standing height (the knees bend; later steps keep the ankles' lean); nearer 1 where that
    posture leaves the joint limits (:func:`plan`)"""
    step_time: float | None = None
    """another robot's step time [s]; default :data:`TIME_PER_ROOT` ``sqrt(h / g)`` for a
    pelvis standing ``h`` high (ROTTO's :attr:`T` scaled as a pendulum)"""


#: another robot's default step: its length and first length per metre of standing pelvis
#: height, and its time per ``sqrt(h / g)``; ROTTO's 0.35 s, 10.3 cm step of its 0.62 m
#: standing pelvis, so scaled, gives the ladder for robots of other sizes
STEP_PER_HEIGHT = 0.17
START_PER_HEIGHT = 0.12
TIME_PER_ROOT = 1.4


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
    gait: Gait | None = None
    """the sampled step (None when the stage did not converge)"""
    report: FeasibilityReport | None = None
    """the step's feasibility (None when the stage did not converge)"""

    @property
    def converged(self) -> bool:
        return self.result.converged

    @property
    def on_branch(self) -> bool:
        """Converged, and the motion keeps the joints within their limits and the swing
        foot above the ground: the ladder goes on from here."""
        return self.converged and self.report is not None and self.report.kinematically_feasible

    @property
    def feasible(self) -> bool:
        return self.report is not None and self.report.feasible

    @property
    def longest_iteration_s(self) -> float:
        """The longest iteration [s] of the stage's solves (0 when it solved nothing)."""
        return max(self.result.extras.get("iteration_s", []), default=0.0)

    @property
    def energy(self) -> float:
        return self.problem.body.total_energy(self.problem.q0, self.result.v0)


def bent_knee_posture(
    stance: StanceModel, half_angle: float, shank_tilt: float, bending: float
) -> Array:
    """Both feet flat, both knees flexed forward, of a 5-DOF stance model (module
    docstring): absolute pitches (rotation about +y) of the stance shank, stance thigh,
    pelvis, swing thigh and swing shank ``[t, -a, bending, a, t]``; the swing foot is flat
    on the ground when the swing ankle is locked at :func:`swing_ankle_lock`."""
    a, t = half_angle, shank_tilt
    return _from_pitches(stance, [t, -a, bending, a, t])


def sagittal_posture(stance: StanceModel, half_angle: float, bending: float) -> Array:
    """Straight-legged posture of a 5-DOF stance model: stance leg at ``-a``, swing leg at
    ``+a``, pelvis at ``bending`` (absolute pitch angles). With the swing ankle locked the
    swing sole tilts with its leg (a corner under the ground): kept for the backward-knee
    step of the first ladder, which the feasibility tests reproduce."""
    a = half_angle
    return _from_pitches(stance, [-a, -a, bending, a, a])


def _from_pitches(stance: StanceModel, pitches: list[float]) -> Array:
    """The 5-DOF configuration whose stance shank, stance thigh, pelvis, swing thigh and
    swing shank have the absolute ``pitches`` [rad]."""
    side, other = stance.side, stance.swing_side
    links = [
        f"{side}_shank",
        f"{side}_thigh",
        stance.floating.root_link,
        f"{other}_thigh",
        f"{other}_shank",
    ]
    return np.linalg.solve(planar_absolute_map(stance, links), np.array(pitches))


def swing_ankle_lock(robot: RobotModel, side: str, shank_tilt: float) -> dict[str, float]:
    """URDF value [rad] of the swing ankle pitch that keeps the swing sole parallel to the
    stance sole when both shanks lean by ``shank_tilt`` (the stance ankle's angle then)."""
    st = stage_stance(robot, side, 5)  # type: ignore[arg-type]
    q = bent_knee_posture(st, 0.0, shank_tilt, 0.0)
    ankle = f"{side}_ankle_pitch"
    _, sign = st.joint_map()[ankle]
    other = "right" if side == "left" else "left"
    return {f"{other}_ankle_pitch": float(sign * q[st.idx_q(ankle)])}


def lift(src: StanceModel, dst: StanceModel, x: Array) -> Array:
    """A vector of ``src``'s joints placed in ``dst`` (joints ``dst`` adds are zero; a pivot
    with more axes keeps the first ones' values)."""
    out = np.zeros(dst.nv)
    for name in src.joint_names:
        n = src.model.joints[src.joint_id(name)].nv
        out[dst.idx_v(name) : dst.idx_v(name) + n] = x[src.idx_v(name) : src.idx_v(name) + n]
    return out


def _problem(stance: StanceModel, q0: Array, T: float) -> StepProblem:
    return StepProblem(stance, q0, leg_swapped(stance, q0), T)


#: a stage's earlier solution, if one can be trusted: ``resume(stage name, its problem)``
#: returns a converged result for exactly that problem, or None to solve it
Resume = Callable[[str, StepProblem], "BVPResult | None"]

#: the planar sub-stages of a ladder's first stage
PLANAR: tuple[str, ...] = ("2d-step", "2d-length", "2d-bending")


def stage_names(robot: RobotModel) -> list[tuple[str, int]]:
    """The ladder's stages in order: (name, DOF), the first stage's three planar steps
    first (``2d-step``, ``2d-length``, ``2d-bending``), then the robot's later stages."""
    by_dofs = list(stage_dofs(robot).items())
    first = by_dofs[0][0]
    return [(name, first) for name in PLANAR] + [(st.name, n) for n, st in by_dofs[1:]]


@dataclass(frozen=True)
class Plan:
    """How a robot's ladder sets its boundaries: the first stage's stance model (swing ankle
    locked), and its posture for a size (ROTTO: the thigh's half angle [rad]; another robot:
    the step length [m]) and a bending [rad]; the sizes of the first and goal steps; the
    step time."""

    stance: StanceModel
    lock: dict[str, float]
    posture: Callable[[float, float], Array]
    start: float
    goal: float
    T: float
    bending: float
    height: float | None = None
    """another robot's pelvis height at the boundaries, a fraction of its standing height
    (:func:`ballistic.posture.boundary_posture`; None for ROTTO's postures)"""
    size_of: Callable[[float], float] = float
    """step length [m] -> the posture's size (ROTTO's: the thigh's half angle, with the
    ankles ``2 l sin a`` apart for a thigh ``l``; another robot's: the length itself)"""


def plan(robot: RobotModel, side: str, g: LadderGoals) -> Plan:
    """ROTTO's ladder: the thesis's bent-knee postures (:func:`bent_knee_posture`); another
    robot's: :func:`ballistic.posture.boundary_posture` on its sagittal joints, the swing
    ankle locked at the value the first step's posture gives it."""
    first = stages(robot)[0]
    if robot.name == "rotto" and first.name == "sagittal":
        lock = swing_ankle_lock(robot, side, g.shank_tilt)
        st5 = stage_stance(robot, side, first.name, reference=lock)  # type: ignore[arg-type]
        thigh = thigh_length(st5)
        return Plan(
            st5,
            lock,
            lambda a, bend: bent_knee_posture(st5, a, g.shank_tilt, bend),
            g.start_half_angle,
            g.half_angle,
            g.T,
            g.bending,
            size_of=lambda L: _half_angle(L, thigh),
        )
    from ballistic.posture import boundary_posture, last_pitch_joints, standing_height

    free = stage_stance(robot, side, first.name)  # type: ignore[arg-type]
    h = standing_height(free)
    L = g.step_length or STEP_PER_HEIGHT * h
    L0 = g.start_step_length or START_PER_HEIGHT * h
    T = g.step_time or TIME_PER_ROOT * math.sqrt(h / robot.spec.gravity)
    lock = {}
    height = g.height if free.contact == "flat" else _feasible_height(free, L0, g.height)
    if free.contact == "flat":  # the swing ankle free for the first posture, then locked
        ankle = last_pitch_joints(free)[1]
        locks = locks_for(robot, side, first.name, {})
        locks.pop(ankle, None)
        posed = robot.stance(side, lock=locks)  # type: ignore[arg-type]
        height = _feasible_height(posed, L0, g.height)
        q = boundary_posture(posed, L0, height, 0.0)
        lock = {ankle: posed.joint_map()[ankle][1] * posed.joint_value(q, ankle)}
    st = stage_stance(robot, side, first.name, reference=lock)  # type: ignore[arg-type]
    return Plan(
        st,
        lock,
        lambda L_, bend: boundary_posture(st, L_, height, bend),
        L0,
        L,
        T,
        g.bending,
        height,
    )


def thigh_length(stance: StanceModel) -> float:
    """The length [m] of a 5-DOF stance model's swing thigh (hip to knee)."""
    zero = np.zeros(stance.nq)
    other = stance.swing_side
    hip = stance.frame_placement(zero, f"{other}_thigh").translation
    knee = stance.frame_placement(zero, f"{other}_shank").translation
    return float(np.linalg.norm(hip - knee))


def _half_angle(step_length: float, thigh: float) -> float:
    """``a`` with ``step_length = 2 thigh sin a`` (ROTTO's parallel shanks)."""
    from ballistic.posture import PostureError

    ratio = step_length / (2.0 * thigh)
    if not 0.0 < ratio < 1.0:
        raise PostureError(
            f"a step of {step_length:g} m is not between 0 and twice the thigh ({2 * thigh:g} m)"
        )
    return math.asin(ratio)


def lifted_stage(
    robot: RobotModel, side: str, p: Plan, dofs: int, prev_st: StanceModel, prev: StepProblem
) -> tuple[StanceModel, StepProblem]:
    """Ladder stage ``dofs``'s stance model and step: the stage below's ``prev`` (on
    ``prev_st``) lifted, the joints it adds at zero, in the same step time."""
    st = stage_stance(robot, side, dofs, reference=p.lock)  # type: ignore[arg-type]
    return st, _problem(st, lift(prev_st, st, prev.q0), prev.T)


def lift_to_stage(
    robot: RobotModel,
    side: str,
    p: Plan,
    first: StepProblem,
    res: BVPResult,
    stage: str,
    s: ShootingSettings,
    budget: Budget | None = None,
) -> tuple[StepProblem, BVPResult]:
    """A solution ``res`` of the first stage's ``first`` (on ``p.stance``) carried up the
    ladder to ``stage`` (a later stage's name), as :func:`run_ladder`'s later stages are:
    each stage's problem :func:`lifted_stage`, solved by LM from the lifted ``v(0)``. Stops
    at the first stage that does not converge (its problem and result are returned)."""
    prev_st, prev_p = p.stance, first
    later = stage_names(robot)[len(PLANAR) :]
    if stage not in [name for name, _ in later]:
        raise RottoError(f"{robot.name} has no later ladder stage {stage!r}")
    for name, dofs in later:
        st, target = lifted_stage(robot, side, p, dofs, prev_st, prev_p)
        res = solve_lm(target, target.pack(lift(prev_st, st, res.v0)), s, budget=budget)
        if not res.converged or name == stage:
            return target, res
        prev_st, prev_p = st, target
    raise AssertionError("unreachable: the stage is among the later ones")


#: how many times :func:`plan` halves the knees' bend when a posture leaves the joint limits
HEIGHT_HALVINGS = 3


def _feasible_height(stance: StanceModel, step_length: float, height: float) -> float:
    """``height``, or nearer 1 (the knees bent less, halving ``1 - height`` up to
    :data:`HEIGHT_HALVINGS` times) when that posture leaves the joint limits; the last
    one's error when none is within them."""
    from ballistic.posture import PostureError, boundary_posture

    for k in range(HEIGHT_HALVINGS + 1):
        h = 1.0 - (1.0 - height) / 2**k
        try:
            boundary_posture(stance, step_length, h, 0.0)
        except PostureError:
            if k == HEIGHT_HALVINGS:
                raise
            continue
        return h
    return height


def seed_step(
    problem: StepProblem, g: LadderGoals, s: ShootingSettings, budget: Budget | None
) -> BVPResult:
    """Stage 1: IPOPT with joint limits and clearance from the straight line, then the
    multiple-shooting polish of its ``v(0)``. When IPOPT finds no zero-torque step there,
    the unconstrained strategies of :func:`ballistic.solve.solve_step` (``auto``: IPOPT
    without bounds, multiple shooting, continuation); whether that step keeps the limits
    and the clearance, the feasibility report of the stage says. Neither: no ballistic step
    (the message says why). A seed that the budget stopped is the stage's result."""
    seed = solve_ipopt(
        problem,
        IpoptSettings(
            N=g.seed_intervals, joint_limits=True, foot_clearance=True, h_min=g.seed_clearance
        ),
        budget=budget,
    )
    if seed.extras.get("budget_spent"):
        return seed
    tau = float(seed.extras["max_abs_tau"])
    if seed.extras.get("ipopt_status", "").startswith("Solve") and tau <= 1e-6:
        res = solve_lm(problem, problem.pack(seed.v0), s, budget=budget)
        res.extras["seed"] = {"solver": seed.solver, "v0": seed.v0.tolist(), "max_abs_tau": tau}
        res.extras["iteration_s"] = seed.extras["iteration_s"] + res.extras["iteration_s"]
        return res
    why = (
        f"IPOPT found no zero-torque step within the joint limits and clearance "
        f"({seed.extras.get('ipopt_status')}, max |tau| = {tau:.3g} N m)"
    )
    from ballistic.solve import SolveSettings, solve_step

    settings = SolveSettings(segments=s.segments, max_nfev=s.max_nfev)
    res = solve_step(problem, "auto", settings, budget=budget)
    res.extras["seed"] = {"solver": "auto", "ipopt": why}
    res.extras["iteration_s"] = seed.extras["iteration_s"] + res.extras["iteration_s"]
    if not res.converged:
        res.message = f"{why}; without bounds: {res.message}"
    return res


def run_ladder(
    robot: RobotModel,
    side: str = "left",
    goals: LadderGoals | None = None,
    progress: Callable[[Stage], None] | None = None,
    resume: Resume | None = None,
    budget: Budget | None = None,
) -> list[Stage]:
    """Run the ladder; stops at the first stage that does not converge or whose step
    leaves the joint limits or the ground clearance (it is returned, with the reason in
    its result's message and its feasibility report). ``resume`` gives stages solved
    before (a rerun after an interruption); their results are used as they are and
    marked ``resumed``. The stages are the robot's spec's (:mod:`ballistic.dofsets`).

    ``budget``: one wall-clock budget for the whole ladder, not one per stage: every
    stage's solves, its replay and its feasibility check get what the stages before it
    left. The stage running when it is spent stops there, not converged (or, spent
    during its replay, without a gait), its message says so, and the ladder ends."""
    g = goals or LadderGoals()
    s = ShootingSettings(segments=g.segments)
    p = plan(robot, side, g)
    names = stage_names(robot)
    stages_done: list[Stage] = []

    def done(stage: Stage) -> bool:
        _replay_and_check(stage, budget)
        stages_done.append(stage)
        if progress is not None:
            progress(stage)
        return stage.on_branch

    prev: StepProblem | None = None
    v0 = np.zeros(p.stance.nv)
    for name, text, target in _planar_targets(p):
        stage = _planar_stage(name, names[0][1], text, target, prev, v0, g, s, resume, budget)
        if not done(stage):
            return stages_done
        prev, v0 = target, stage.result.v0
    # the later stages, each seeded by the previous solution
    assert prev is not None
    prev_st, prev_p = p.stance, prev
    by_dofs = stage_dofs(robot)
    for name, dofs in names[len(PLANAR) :]:
        t0 = time.perf_counter()
        st, target = lifted_stage(robot, side, p, dofs, prev_st, prev_p)
        earlier = resume(name, target) if resume is not None else None
        if earlier is None:
            guess = target.pack(lift(prev_st, st, stages_done[-1].result.v0))
            res = solve_lm(target, guess, s, budget=budget)
        else:
            res = earlier
        text = by_dofs[dofs].description
        stage = Stage(
            name, dofs, text, target, res, time.perf_counter() - t0, resumed=earlier is not None
        )
        if not done(stage):
            return stages_done
        prev_st, prev_p = st, target
    return stages_done


def _replay_and_check(stage: Stage, budget: Budget | None) -> None:
    """A converged stage's gait (replayed, ``replay="auto"``) and feasibility report; its
    message says why when the step is not feasible, or when the budget ran out before the
    gait was replayed and checked (no gait and no report then: the ladder ends)."""
    if not stage.converged:
        return
    try:
        gait = Gait.from_solution(
            stage.problem,
            stage.result,
            name=stage.name,
            extras={"stage": stage.name, "dofs": stage.dofs},
            replay="auto",
            budget=budget,
        )
        report = feasibility(gait, budget=budget)
    except SolveTimeoutError as exc:  # no gait and no report: the ladder ends
        stage.result.message = f"converged, but not replayed and checked: {exc}"
    else:
        stage.gait, stage.report = gait, report
        gait.extras["feasibility"] = report.as_dict()
        if not report.kinematically_feasible:
            stage.result.message = (
                "no feasible ballistic step at this stage on the knee-forward branch: "
                + "; ".join(report.failures)
            )


def _planar_targets(p: Plan) -> list[tuple[str, str, StepProblem]]:
    """The planar stages: name, description and step problem."""
    st5 = p.stance
    return [
        ("2d-step", "short sagittal step, knee-forward branch (IPOPT with bounds + LM)",
         _problem(st5, p.posture(p.start, 0.0), p.T)),
        ("2d-length", "step length increased stepwise",
         _problem(st5, p.posture(p.goal, 0.0), p.T)),
        ("2d-bending", "body bending increased stepwise",
         _problem(st5, p.posture(p.goal, p.bending), p.T)),
    ]  # fmt: skip


def _planar_stage(
    name: str,
    dofs: int,
    text: str,
    target: StepProblem,
    prev: StepProblem | None,
    v0: Array,
    g: LadderGoals,
    s: ShootingSettings,
    resume: Resume | None,
    budget: Budget | None,
) -> Stage:
    """A planar stage: resumed, the ladder's seed (the first), or by continuation from the
    previous stage's step ``prev`` and its ``v(0)``."""
    t0 = time.perf_counter()
    earlier = resume(name, target) if resume is not None else None
    if earlier is not None:
        return Stage(name, dofs, text, target, earlier, time.perf_counter() - t0, resumed=True)
    if prev is None:
        seed = seed_step(target, g, s, budget)
        return Stage(name, dofs, text, target, seed, time.perf_counter() - t0)
    cont = continue_branch(Homotopy(prev, target), v0, s, budget=budget)
    res = cont.final or _failed(target, cont.message)
    res.extras["iteration_s"] = cont.iteration_s + res.extras.get("iteration_s", [])
    return Stage(
        name, dofs, text, target, res, time.perf_counter() - t0, cont.turning_points,
        cont.steps,
    )  # fmt: skip


def contact_evidence(stage: Stage, intervals: int = 30, max_iter: int = 300) -> BVPResult:
    """Is there a ballistic step of ``stage``'s DOF set that the ground can hold, near the
    ladder's? IPOPT from the stage's step (its ``v(0)``) with the joint limits, the swing
    sole's corners above the ground and the stance foot's ground wrench (normal force,
    friction pyramid, centre of pressure inside the sole) as constraints, minimising the
    joint torques: an optimum with ``extras["max_abs_tau"]`` above zero says that none is
    (locally), and by how much torque the nearest step misses."""
    return solve_ipopt(
        stage.problem,
        IpoptSettings(
            N=intervals,
            foot_clearance=True,
            sole_clearance=True,
            h_min=0.005,
            ground_contact=True,
            max_iter=max_iter,
        ),
        guess=stage.result.v0,
    )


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
            and list(gait.joint_names) == body.coordinate_names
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
