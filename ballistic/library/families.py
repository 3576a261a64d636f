"""Gait families: grid point -> step problem, for one model (:class:`Family`), the bundled
ones and any robot's (:class:`RobotFamily`), found by name or reference (:func:`family`);
the content address of a grid point's gait (:func:`gait_key`)."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from ballistic.errors import LibraryError
from ballistic.library.settings import BuildSettings
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings


@dataclass(frozen=True)
class FamilyRef:
    """What names a family anywhere, a Dask worker on another machine included: a bundled
    family by its name, any other robot's by its spec and URDF text (a worker need not have
    the robot's files)."""

    name: str
    spec_json: str = ""
    """the robot's spec (:meth:`RobotSpec.as_dict`, as JSON), empty for a bundled family"""
    urdf_text: str = ""


class Family:
    """Grid point -> step problem, for one model. Subclasses set the attributes and
    :meth:`problem`."""

    name: str = ""
    model: str = ""
    ref: FamilyRef = FamilyRef("")
    parameters: dict[str, str] = {}
    """parameter -> unit"""
    defaults: dict[str, float] = {}
    """value of a parameter the grid leaves out"""

    stance: Any
    """the stance model of the family's steps"""

    def problem(self, point: Mapping[str, float]) -> StepProblem:
        raise NotImplementedError

    def cold(self, point: Mapping[str, float], settings: BuildSettings) -> BVPResult:
        """The step at ``point`` solved from nothing (:func:`cold_solve`)."""
        return cold_solve(self.problem(point), settings)

    @property
    def parameters_hash(self) -> str:
        return str(self.stance.floating.parameters_hash)

    def _half_angle(self, step_length: float, segment: float, what: str) -> float:
        """``a`` with ``step_length = 2 segment sin a``."""
        ratio = step_length / (2.0 * segment)
        if not 0.0 < ratio < 1.0:
            raise LibraryError(
                f"{self.name}: step length {step_length:g} m is not between 0 and twice the "
                f"{what} ({2 * segment:g} m)"
            )
        return math.asin(ratio)

    def full_point(self, point: Mapping[str, float]) -> dict[str, float]:
        unknown = set(point) - set(self.parameters)
        if unknown:
            raise LibraryError(
                f"{self.name} takes {sorted(self.parameters)}, not {sorted(unknown)}"
            )
        return {k: float(point.get(k, self.defaults[k])) for k in self.parameters}


class PlanarLegFamily(Family):
    """The planar five-link (section 5.2.1) and five-mass (section 5.3) bipeds: straight
    legs at the boundaries, the step length ``2 L sin a`` with ``L`` the leg length, the
    torso pitched forward by ``bending`` [rad] (absolute link angles of
    :class:`ballistic.fivelink.FiveLinkStep`)."""

    parameters = {"step_length": "m", "T": "s", "bending": "rad"}
    defaults = {"step_length": 0.2, "T": 0.5, "bending": 0.0}

    def __init__(self, model: str) -> None:
        from ballistic.fivelink import FiveLinkStep

        self.name = self.model = model
        self.step = FiveLinkStep(model)
        st = self.stance = self.step.stance
        zero = np.zeros(st.nq)
        hip = st.frame_placement(zero, st.floating.root_link).translation
        self.leg = float(hip[2])
        """leg length [m]: the hip's height with straight legs"""

    def problem(self, point: Mapping[str, float]) -> StepProblem:
        from rotto_dyn.mirror import leg_swapped

        p = self.full_point(point)
        a = self._half_angle(p["step_length"], self.leg, "leg")
        q0 = self.step.from_absolute(np.array([p["bending"], -a, a, -a, a]))
        st = self.step.stance
        return StepProblem(st, q0, leg_swapped(st, q0), p["T"])


class RottoSagittalFamily(Family):
    """ROTTO's 5-DOF sagittal stage of the ladder (:mod:`ballistic.ladder`): bent-knee,
    flat-foot boundaries with the shanks at :attr:`ballistic.ladder.LadderGoals.shank_tilt`;
    the ankles ``2 l sin a`` apart with ``l`` the thigh length (the shanks are parallel)."""

    name = "rotto"
    model = "rotto"
    parameters = {"step_length": "m", "T": "s", "bending": "rad"}
    defaults = {"step_length": 0.12, "T": 0.35, "bending": 0.0}

    def __init__(self) -> None:
        from ballistic.dofsets import stage_stance
        from ballistic.ladder import LadderGoals, swing_ankle_lock, thigh_length
        from rotto_dyn.model import load_model

        robot = load_model("rotto")
        self.tilt = LadderGoals().shank_tilt
        self.stance = stage_stance(
            robot, "left", 5, reference=swing_ankle_lock(robot, "left", self.tilt)
        )
        self.thigh = thigh_length(self.stance)

    def problem(self, point: Mapping[str, float]) -> StepProblem:
        from ballistic.ladder import bent_knee_posture
        from rotto_dyn.mirror import leg_swapped

        p = self.full_point(point)
        a = self._half_angle(p["step_length"], self.thigh, "thigh")
        q0 = bent_knee_posture(self.stance, a, self.tilt, p["bending"])
        return StepProblem(self.stance, q0, leg_swapped(self.stance, q0), p["T"])


class RobotFamily(Family):
    """Steps of one stage of a robot's DOF ladder (by default the first) on the ladder's
    bent-knee boundaries, both feet on the ground ``step_length`` apart
    (:func:`ballistic.ladder.plan`, :func:`ballistic.posture.boundary_posture`: the roll and
    yaw joints at zero, the swing ankle of a flat foot locked where the ladder's first step
    puts it), the pelvis pitched by ``bending`` and, but for ROTTO, at ``height`` (a
    fraction of its standing height: lower for longer steps). ROTTO's are the ladder's own
    postures (:func:`ballistic.ladder.bent_knee_posture`, the shanks at 26 deg). Its
    defaults are the ladder's goal step and step time. A bundled robot's is named
    ``robot:stage`` (apart from its bundled family)."""

    parameters = {"step_length": "m", "T": "s", "bending": "rad"}

    def __init__(self, robot: Any, stage: str | None = None, name: str = "") -> None:
        from ballistic.dofsets import stage_stance, stages
        from ballistic.ladder import LadderGoals, lift, plan, thigh_length

        self.robot = robot
        self.plan = p = plan(robot, "left", LadderGoals())
        first = stages(robot)[0].name
        self.stage = stage or first
        self.first = self.stage == first
        default = robot.name if self.first else f"{robot.name}:{self.stage}"
        self.name = self.model = name or default
        st = stage_stance(robot, "left", self.stage, reference=p.lock)
        self.stance = st
        self._lift = lambda q: lift(p.stance, st, q)
        if p.height is None:  # ROTTO's bent-knee postures: the thigh's half angle
            goal = 2 * math.sin(p.goal) * thigh_length(p.stance)
            self.defaults = {"step_length": goal, "T": p.T, "bending": 0.0}
        else:
            self.parameters = {**self.parameters, "height": "1"}
            self.defaults = {"step_length": p.goal, "T": p.T, "bending": 0.0, "height": p.height}
        self.ref = FamilyRef(
            self.name, json.dumps(robot.spec.as_dict(), sort_keys=True), robot.urdf_text
        )

    def _first_problem(self, point: Mapping[str, float]) -> StepProblem:
        """The point's step at the ladder's first stage."""
        from ballistic.posture import PostureError, boundary_posture
        from rotto_dyn.mirror import leg_swapped

        p, plan = self.full_point(point), self.plan
        try:
            if plan.height is None:
                q0 = plan.posture(plan.size_of(p["step_length"]), p["bending"])
            else:
                q0 = boundary_posture(plan.stance, p["step_length"], p["height"], p["bending"])
        except PostureError as exc:
            raise LibraryError(f"{self.name}: grid point {p}: {exc}") from None
        st = self.plan.stance
        return StepProblem(st, q0, leg_swapped(st, q0), p["T"])

    def cold(self, point: Mapping[str, float], settings: BuildSettings) -> BVPResult:
        """Solved at the ladder's first stage (:func:`cold_solve`), then, for a later
        stage, carried up the ladder stage by stage (:func:`ballistic.ladder.lift_to_stage`):
        a cold solve at 15 DOF from a linearised guess finds no step, the ladder does."""
        from ballistic.budget import Budget
        from ballistic.ladder import lift_to_stage

        budget = Budget.of(settings.timeout_s)
        first = self._first_problem(point)
        res = cold_solve(first, settings, budget)
        if self.first or not res.converged:
            return res
        s = ShootingSettings(
            segments=settings.segments, max_nfev=settings.max_nfev, stop_at=settings.stop_at
        )
        target, res = lift_to_stage(
            self.robot, "left", self.plan, first, res, self.stage, s, budget=budget
        )
        if res.converged and not np.allclose(target.q0, self.problem(point).q0, atol=1e-12):
            raise LibraryError(f"{self.name}: the lifted step is not the grid point's")
        return res

    def problem(self, point: Mapping[str, float]) -> StepProblem:
        from rotto_dyn.mirror import leg_swapped

        first = self._first_problem(point)
        q0 = self._lift(first.q0)
        return StepProblem(self.stance, q0, leg_swapped(self.stance, q0), first.T)


def cold_solve(
    problem: StepProblem, settings: BuildSettings, budget: Any | None = None
) -> BVPResult:
    """A step solved from nothing within ``settings.timeout_s``: with
    :attr:`BuildSettings.feasible`, the ladder's seed (:func:`ballistic.ladder.seed_step`:
    IPOPT with the joint limits as bounds and the swing foot held clear, polished by LM;
    the unconstrained strategies when IPOPT finds no zero-torque step there), else
    :func:`ballistic.solve.solve_step`'s ``auto``."""
    from ballistic.budget import Budget
    from ballistic.solve import SolveSettings, solve_step

    budget = Budget.of(settings.timeout_s, budget)
    if settings.feasible:
        from ballistic.ladder import LadderGoals, seed_step

        s = ShootingSettings(
            segments=settings.segments, max_nfev=settings.max_nfev, stop_at=settings.stop_at
        )
        return seed_step(problem, LadderGoals(), s, budget)
    solve = SolveSettings(
        segments=settings.segments, max_nfev=settings.max_nfev, timeout_s=settings.timeout_s
    )
    return solve_step(problem, "auto", solve, budget=budget)


#: the bundled families, by name (any other robot's family is :class:`RobotFamily`)
FAMILIES: tuple[str, ...] = ("five_link", "five_mass", "rotto")


def family(ref: str | FamilyRef) -> Family:
    """The family of a robot: a bundled family by name, else the robot's
    :class:`RobotFamily` (a name :func:`rotto_dyn.load_robot` knows, or a
    :class:`FamilyRef` carrying its spec and URDF). Built once per process."""
    return _family(ref if isinstance(ref, FamilyRef) else FamilyRef(str(ref)))


def family_of(robot: Any, stage: str | None = None) -> Family:
    """The family of a loaded robot: a bundled family for a bundled robot (``stage`` None),
    else its :class:`RobotFamily` of ladder stage ``stage`` (default the first), which carries
    the robot to the workers."""
    from rotto_dyn.model import bundled_spec

    bundled = robot.name in FAMILIES and robot.spec.urdf == bundled_spec(robot.name).urdf
    if stage is None and bundled and not robot.locked and robot.slope == 0.0:
        return family(robot.name)
    if stage is not None:
        from ballistic.dofsets import find_stage

        stage = find_stage(robot, stage).name
        if stage == robot.spec.ladder[0].name and not bundled:
            stage = None  # a bundled robot's ladder family is named apart from its own
    name = robot.name if stage is None else f"{robot.name}:{stage}"
    spec = json.dumps(robot.spec.as_dict(), sort_keys=True)
    return family(FamilyRef(name, spec, robot.urdf_text))


@cache
def _family(ref: FamilyRef) -> Family:
    fam: Family
    if not ref.spec_json and ref.name in ("five_link", "five_mass"):
        fam = PlanarLegFamily(ref.name)
    elif not ref.spec_json and ref.name == "rotto":
        fam = RottoSagittalFamily()
    else:
        from rotto_dyn.model import RobotModel, load_robot
        from rotto_dyn.spec import RobotSpec

        if ref.spec_json:
            spec = RobotSpec.from_dict(json.loads(ref.spec_json), f"{ref.name}'s spec")
            robot = RobotModel(spec, text=ref.urdf_text)
        else:
            robot = load_robot(ref.name)
        if not robot.is_biped or not robot.spec.ladder:
            raise LibraryError(
                f"no gait family for {ref.name!r}: a library needs a robot on two feet with a "
                f"DOF ladder (`rotto robot show {ref.name}`); the bundled families are "
                f"{list(FAMILIES)}"
            )
        _, _, stage = ref.name.partition(":")
        return RobotFamily(robot, stage or None, name=ref.name)
    fam.ref = FamilyRef(ref.name)
    return fam


def gait_key(fam: Family, point: Mapping[str, float], settings: BuildSettings) -> str:
    """Content address of a grid point's gait: 20 hex digits of the SHA-256 of the model's
    parameter hash, the family, the full grid point (``repr`` of each float) and the
    solver settings."""
    text = json.dumps(
        {
            "family": fam.name,
            "parameters_hash": fam.parameters_hash,
            "point": {k: repr(float(v)) for k, v in sorted(fam.full_point(point).items())},
            "settings": settings.as_dict(),
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:20]
