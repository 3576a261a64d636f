"""Gait libraries: families of ballistic steps over a grid (project issue 12).

A *family* (:class:`Family`) turns a grid point (step length, step time, body bending)
into a :class:`~ballistic.problem.StepProblem`; a *library* is an HDF5 file of the family's
gaits over a grid, with an index table (:data:`INDEX_FIELDS`) readable without loading any
trajectory.

**Build** (:func:`build`): the grid is cut into chains along the step-time axis (``T``, else
the last axis), one chain per value of the other axes. Each point is one task on a Dask
``distributed`` cluster (a ``LocalCluster`` by default, any scheduler by address): the first
point of a chain is solved cold (:func:`ballistic.solve.solve_step`, strategy ``auto``),
each next one warm, by Levenberg-Marquardt from its neighbour's states at the shooting
nodes moved to the new boundaries (:func:`warm_start`), through midpoints if that fails
(:data:`WARM_HALVINGS`), then by pseudo-arclength continuation from the neighbour (which
reports a fold when the branch turns back). Each gait is sampled segment by segment from its
shooting nodes (:attr:`ballistic.gait.Gait.restarts`), not by one shot from ``v(0)``.
The client submits a chain's next point only when the previous result has come back, with
the seed as a plain value: no task depends on another's future, so a worker that dies
loses only the task it was running (Dask runs it again) and never makes finished ones run
again. A failure (not converged, a fold, a blow-up of the integration)
is recorded with its reason; the chain goes on from a cold start.

**Storage that loses nothing**: only the client writes. Each finished point is committed
at once to a journal folder beside the library (``.<name>.journal/``), one small file per
point written to a temporary name and renamed (:func:`rotto_dyn.files.atomic`): a crash
leaves either the whole point or nothing. Every :attr:`BuildSettings.checkpoint_s` seconds
and at the end the journal is merged into the library, which is rewritten as a new file and
renamed over the old one, so the library file is always complete and readable. A rerun of
the same build reads the library and the journal, skips every point already stored under
its key (:func:`gait_key`: the model's parameter hash, the family, the grid point and the
solver settings) and seeds each chain from its last stored point. A lock file
(``<name>.lock``, ``fcntl.flock``) refuses a second build into the same library while one
runs; the operating system releases it when its holder dies, even by ``kill -9``.
An interrupt (Ctrl-C, or a SIGTERM the caller turns into one) merges what was committed and
raises :class:`BuildInterrupted` with the count; the workers never take the Ctrl-C
(:func:`_stop_signals_held`). The root and every gait group carry a SHA-256 of their
content (:data:`DIGEST`), checked on reading: a damaged file is refused, never read as
other numbers. A grid is bounded (:data:`MAX_GRID_POINTS`) before any value is made, and a
scheduler given by address must answer within :data:`SCHEDULER_TIMEOUT_S`.

**Queries** (:class:`Library`): the index is read once, so a lookup is an array search; a
query solves the step at the exact point from the blended gaits of the grid cell around it
(or the nearest one), or, with ``interpolate``, returns that blend without solving.
"""

from __future__ import annotations

import asyncio
import fcntl
import hashlib
import itertools
import json
import logging
import math
import os
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import ExitStack, contextmanager
from dataclasses import asdict, dataclass, field, replace
from functools import cache
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ballistic.continuation import Homotopy, continue_branch
from ballistic.errors import IntegrationError
from ballistic.gait import Gait
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from ballistic.virtual import fit as fit_virtual
from rotto_dyn.errors import RottoError
from rotto_dyn.files import atomic, check_input, package_version, temporary_beside
from rotto_dyn.multibody import Array

LIBRARY_FORMAT = "rotto.library"
LIBRARY_VERSION = 1


class LibraryError(RottoError):
    """A library that cannot be built, read or queried as asked."""


#: the most grid points a library takes (and a grid axis holds): each is a solve of about a
#: second on a worker and some 50 kB of file, so this is a day's build on a small cluster
#: and a file of gigabytes; a larger family is several libraries
MAX_GRID_POINTS = 100_000


# ---------------------------------------------------------------------- grids
@dataclass(frozen=True)
class Axis:
    """One grid axis: a parameter of the family and its values."""

    name: str
    values: tuple[float, ...]

    @property
    def size(self) -> int:
        return len(self.values)


def parse_grid(text: str, allowed: Mapping[str, str]) -> list[Axis]:
    """Axes from ``"name=lo:hi:n, name=lo:hi:n"`` (``n`` values from ``lo`` to ``hi``,
    ends included; ``name=value`` for one value). ``allowed`` maps each parameter a family
    takes to its unit.

    Raises:
        LibraryError: an unknown or repeated name, a malformed or non-finite range, n < 1.
    """
    axes: list[Axis] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        name, sep, spec = (s.strip() for s in part.partition("="))
        if not sep or not name:
            raise LibraryError(f"grid entry {part!r}: write name=lo:hi:n or name=value")
        if name not in allowed:
            raise LibraryError(
                f"grid axis {name!r} unknown; this family takes "
                + ", ".join(f"{k} [{u}]" for k, u in allowed.items())
            )
        if any(a.name == name for a in axes):
            raise LibraryError(f"grid axis {name!r} given twice")
        fields = spec.split(":")
        try:
            values: tuple[float, ...]
            if len(fields) == 1:
                values = (float(fields[0]),)
            elif len(fields) == 3:
                lo, hi, n = float(fields[0]), float(fields[1]), int(fields[2])
                if n < 1:
                    raise LibraryError(f"grid axis {name}: n = {n}; give at least 1 value")
                if n > MAX_GRID_POINTS:
                    raise LibraryError(
                        f"grid axis {name}: n = {n} is more than a library takes "
                        f"({MAX_GRID_POINTS} grid points); split the range into several "
                        "libraries"
                    )
                if lo > hi:
                    raise LibraryError(f"grid axis {name}: lo {lo:g} > hi {hi:g}")
                values = tuple(float(x) for x in np.linspace(lo, hi, n))
            else:
                raise ValueError(spec)
        except ValueError:
            raise LibraryError(
                f"grid entry {part!r}: {spec!r} is not lo:hi:n (numbers, n an integer) or a value"
            ) from None
        if not all(math.isfinite(v) for v in values):
            raise LibraryError(f"grid axis {name}: values must be finite, not {spec!r}")
        axes.append(Axis(name, values))
        total = math.prod(a.size for a in axes)
        if total > MAX_GRID_POINTS:
            raise LibraryError(
                f"grid of {' x '.join(str(a.size) for a in axes)} = {total} points: more than "
                f"a library takes ({MAX_GRID_POINTS} grid points); split it into several "
                "libraries"
            )
    if not axes:
        raise LibraryError("empty grid: give at least one axis, e.g. 'step_length=0.1:0.4:16'")
    return axes


# ---------------------------------------------------------------------- families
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
    from ballistic.solve import solve_step

    budget = Budget.of(settings.timeout_s, budget)
    if settings.feasible:
        from ballistic.ladder import LadderGoals, seed_step

        s = ShootingSettings(
            segments=settings.segments, max_nfev=settings.max_nfev, stop_at=settings.stop_at
        )
        return seed_step(problem, LadderGoals(), s, budget)
    return solve_step(
        problem,
        "auto",
        segments=settings.segments,
        max_nfev=settings.max_nfev,
        timeout_s=settings.timeout_s,
        budget=budget,
    )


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


# ---------------------------------------------------------------------- solving
@dataclass(frozen=True)
class BuildSettings:
    """How each point is solved (part of every gait's key) and how the build runs."""

    segments: int = 4
    """multiple-shooting segments of the LM solves"""
    max_nfev: int = 200
    timeout_s: float = 120.0
    """wall-clock budget of one point's solve [s]"""
    samples: int = 201
    """gait samples"""
    stop_at: float = 1e-13
    """a warm LM solve stops once max |residual| <= this [rad]
    (:attr:`ballistic.shooting.ShootingSettings.stop_at`): MINPACK's own tolerances spend
    about half a warm solve's Jacobians below 1e-12 rad"""
    feasible: bool = False
    """cold starts on the feasible branch (:func:`cold_solve`): the joint limits and the
    swing foot's clearance held by IPOPT, as the ladder's first step is; the warm starts
    from a neighbour follow its branch"""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


#: build knobs that do not change a result, hence not in a gait's key
@dataclass(frozen=True)
class RunSettings:
    workers: int = 2
    scheduler: str | None = None
    """address of a running Dask scheduler; None starts a ``LocalCluster``"""
    checkpoint_s: float = 30.0
    """merge the journal into the library this often [s] (and at the end)"""
    progress: bool = True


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


@dataclass
class Entry:
    """One grid point's outcome, as a task returns it."""

    key: str
    point: dict[str, float]
    status: str
    """``converged``, ``not converged``, ``fold``, ``blow-up``, ``unstable`` (solved, but
    its replay misses it, even segment by segment from the shooting nodes: too unstable to
    keep), ``error``; a query's interpolated motion is ``interpolated``"""
    message: str
    warm: bool
    """seeded by its neighbour (else a cold start)"""
    iterations: int
    wall_s: float
    residual_norm: float
    gait: Gait | None = None
    row: dict[str, Any] = field(default_factory=dict)
    """the index row (:data:`INDEX_FIELDS`)"""

    def seed(self, segments: int) -> Array | None:
        """The states of its gait at the shooting nodes (:func:`node_states`), or None."""
        return None if self.gait is None else node_states(self.gait, segments)


def states_at(gait: Gait, s: Array) -> Array:
    """``[q, v]`` of a gait at the normalised times ``s`` (``t / T``), ``(len(s), 2n)``:
    linear between samples, the samples themselves (to rounding) where ``s`` hits them."""
    x = np.hstack([gait.q, gait.v])
    return np.column_stack([np.interp(s, np.asarray(gait.t) / gait.T, col) for col in x.T])


def node_states(gait: Gait, segments: int) -> Array:
    """``[q, v]`` of a gait at the shooting nodes' normalised times ``k / segments``,
    ``k = 0..segments`` (:func:`states_at`)."""
    return states_at(gait, np.linspace(0.0, 1.0, segments + 1))


def move_states(old: StepProblem, new: StepProblem, states: Array) -> Array:
    """Node states of a solution of ``old`` (:func:`node_states`) moved to its neighbour
    ``new``: time stretched by ``T_old / T_new``, then shifted by the blend
    ``(1 - s) dq0 + s dqT`` of the boundary changes (``s = t / T``), which puts the guess
    on both new boundaries."""
    n = new.n
    states = np.asarray(states, float)
    s = np.linspace(0.0, 1.0, len(states))[:, None]
    dq0, dqT = new.q0 - old.q0, new.qT - old.qT
    q = states[:, :n] + (1.0 - s) * dq0 + s * dqT
    v = states[:, n:] * (old.T / new.T) + (dqT - dq0) / new.T
    return np.hstack([q, v])


def warm_start(old: StepProblem, new: StepProblem, states: Array) -> tuple[Array, Array]:
    """The guess ``(z0, inner nodes)`` for ``new`` from the node states of a solution of
    ``old`` (:func:`move_states`). From ``v(0)`` alone, integrated, a change of step length
    starts multiple shooting with every node off: measured on a five-link library from
    0.25 m, T = 0.53 s to 0.23 m, T = 0.51 s, a first residual of 2.9 rad and 84 Jacobians,
    against 1.4 rad and 9 Jacobians from the moved nodes."""
    m = move_states(old, new, states)
    return new.pack(m[0, new.n :]), m[1:-1]


#: times a warm step that LM cannot take at once is halved (natural-parameter
#: continuation; each half again): measured on the five-link grid, the chain at 0.38 m
#: failed from T = 0.55 to 0.575 s and a cold start then found another branch
WARM_HALVINGS = 2
#: evaluation budget of each warm LM solve: a warm solve that converges takes under 10
#: Jacobians; one that fails would spend the whole ``max_nfev`` before the halving
WARM_MAX_NFEV = 40


def _solution_states(problem: StepProblem, res: BVPResult, segments: int) -> Array:
    """Node states ``(segments + 1, 2n)`` of a multiple-shooting solution (its end row a
    copy of the last node: :func:`move_states` does not use it); single shooting: its
    start twice."""
    x0 = np.concatenate([problem.q0, res.v0])
    nodes = res.extras.get("nodes")
    if segments == 1 or nodes is None:
        return np.vstack([x0] * (segments + 1))
    k = int(np.sum(problem.free))
    inner = np.reshape(np.asarray(nodes, float)[k:], (-1, 2 * problem.n))
    return np.vstack([x0, inner, inner[-1]])


def _warm_lm(
    fam: Family,
    old_point: dict[str, float],
    seed: Array,
    point: dict[str, float],
    s: ShootingSettings,
    depth: int = 0,
) -> tuple[BVPResult, int]:
    """LM at ``point`` from the node states ``seed`` of the solution at ``old_point``
    (:func:`warm_start`); if it fails, through the midpoint of the two, up to
    :data:`WARM_HALVINGS` times. Returns the result at ``point`` and the Jacobians spent."""
    old, new = fam.problem(old_point), fam.problem(point)
    z0, nodes = warm_start(old, new, seed)
    budget = replace(s, max_nfev=min(s.max_nfev, WARM_MAX_NFEV))
    res = solve_lm(new, z0, budget, nodes if s.segments > 1 else None)
    its = res.njev
    if res.converged or depth >= WARM_HALVINGS or old_point == point:
        return res, its
    mid = {k: 0.5 * (old_point[k] + point[k]) for k in point}
    at_mid, i_mid = _warm_lm(fam, old_point, seed, mid, s, depth + 1)
    its += i_mid
    if not at_mid.converged:
        return res, its
    states = _solution_states(fam.problem(mid), at_mid, s.segments)
    at_point, i_point = _warm_lm(fam, mid, states, point, s, depth + 1)
    return (at_point if at_point.converged else res), its + i_point


def solve_point(
    family_name: str | FamilyRef,
    point: dict[str, float],
    settings: BuildSettings,
    seed: Array | None = None,
    seed_point: dict[str, float] | None = None,
    fallback: bool = True,
) -> Entry:
    """Solve one grid point (a Dask task): warm by LM from ``seed`` (the node states of the
    neighbour ``seed_point``'s gait, :func:`node_states`, moved to this point by
    :func:`warm_start`; through midpoints if LM fails, :data:`WARM_HALVINGS`), then by
    continuation from the neighbour; cold (``solve_step(..., "auto")``) without a seed or
    when both fail. ``fallback=False``: LM from the seed only. Never raises for a point
    that cannot be solved: its entry says why (``status``, ``message``).

    (A secant predictor through the chain's last two solutions was tried and measured
    worse: on the five-link chain at 0.3 m, T = 0.38-0.5 s, LM from it took 196 Jacobians
    and 13.6 s against 86 and 5.8 s from the neighbour's own ``v(0)``.)"""
    t0 = time.perf_counter()
    try:
        return _solve_point(family_name, point, settings, seed, seed_point, fallback)
    except (RottoError, ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        fam = family(family_name)
        full = dict(fam.full_point(point))
        status = "unstable" if "replay" in str(exc) else "error"
        return Entry(
            gait_key(fam, point, settings), full, status, f"{type(exc).__name__}: {exc}",
            seed is not None, 0, time.perf_counter() - t0, math.inf,
        )  # fmt: skip


def _solve_point(
    family_name: str | FamilyRef,
    point: dict[str, float],
    settings: BuildSettings,
    seed: Array | None,
    seed_point: dict[str, float] | None,
    fallback: bool,
) -> Entry:
    from ballistic.feasibility import feasibility

    t0 = time.perf_counter()
    fam = family(family_name)
    key = gait_key(fam, point, settings)
    s = ShootingSettings(
        segments=settings.segments,
        max_nfev=settings.max_nfev,
        timeout_s=settings.timeout_s,
        stop_at=settings.stop_at,
    )
    status, message, iterations, warm = "not converged", "", 0, False
    res: BVPResult | None = None
    try:
        problem = fam.problem(point)
        if seed is not None and seed_point is not None:
            warm = True
            old = fam.problem(seed_point)
            seed = np.asarray(seed, float)
            if len(seed) != settings.segments + 1:
                raise LibraryError(
                    f"a seed of {len(seed)} node states for {settings.segments} segments"
                )
            res, its = _warm_lm(fam, fam.full_point(seed_point), seed, fam.full_point(point), s)
            iterations += its
            if not res.converged and not fallback:
                message = f"warm start failed: {res.message}"
                res = None
            elif not res.converged:
                cont = continue_branch(Homotopy(old, problem), seed[0, problem.n :], s)
                iterations += cont.steps
                if cont.final is not None and cont.final.converged:
                    res = cont.final
                else:
                    status = "fold" if cont.turning_points else "not converged"
                    message = f"warm start failed: {cont.message}"
                    res = None
        if (res is None or not res.converged) and (fallback or seed is None):
            cold = fam.cold(point, settings)
            # IPOPT's iterations and the Jacobians of its LM polish (or of the fallbacks)
            iterations += cold.njev + int(cold.extras.get("ipopt", {}).get("iterations", 0))
            if cold.converged:
                note = "solved cold"
                if seed is not None and seed_point is not None:
                    # how far the cold solution is from the neighbour's, moved here: large
                    # when it lies on another branch of the family
                    moved = move_states(fam.problem(seed_point), problem, seed)
                    got = _solution_states(problem, cold, settings.segments)
                    gap = float(np.max(np.abs(got[:-1] - moved[:-1])))
                    note += f", {gap:.2g} (rad, rad/s) from its neighbour's gait moved here"
                res, warm = cold, False
                message = (message + "; " if message else "") + note
            elif res is None:
                message = (message + "; " if message else "") + f"cold start: {cold.message}"
    except IntegrationError as exc:
        status, message, res = "blow-up", str(exc), None
    wall = time.perf_counter() - t0
    if res is None or not res.converged:
        return Entry(
            key, dict(fam.full_point(point)), status, message, warm, iterations, wall, math.inf
        )
    extras = {"point": fam.full_point(point), "family": fam.name}
    # sampled segment by segment from the multiple-shooting nodes (Gait.restarts): one shot
    # from v(0) amplifies its rounding over the whole step (measured on the 16 x 15
    # five-link grid: 69 steps missed their end by > 1e-9 rad, and 24 more that met it left
    # the independent replay up to 3.5e-6 rad off)
    gait = Gait.from_solution(
        problem, res, name=key, samples=settings.samples, extras=extras, replay="segments"
    )
    report = feasibility(gait)
    gait.extras["feasibility"] = report.as_dict()
    gait.extras["virtual_constraints"] = fit_virtual(gait).as_dict()
    entry = Entry(
        key,
        dict(fam.full_point(point)),
        "converged",
        message or res.message,
        warm,
        iterations,
        wall,
        res.residual_norm,
        gait,
    )
    entry.row = _row(entry, report)
    return entry


# ---------------------------------------------------------------------- the index
#: columns of the index table besides one per grid parameter
INDEX_FIELDS: dict[str, str] = {
    "status": "converged / not converged / fold / blow-up / unstable (its replay misses) / error",
    "residual": "max |residual| of the boundary conditions [rad]",
    "feasible": "1: every check of ballistic.feasibility holds, 0: not, -1: no gait",
    "worst_margin": "worst joint-limit margin [rad] (< 0: outside)",
    "clearance": "lowest swing-foot height between the end windows [m]",
    "energy": "total energy [J]",
    "speed": "mean forward speed: step length / T [m/s]",
    "max_rate": "largest joint rate [rad/s]",
    "wall_s": "wall time of the point's solve [s]",
    "iterations": "Jacobians (LM), continuation steps and IPOPT iterations spent on the point",
    "warm": "1: warm-started from its neighbour, 0: a cold start",
    "bezier_error": "max error of the gait's Bezier virtual constraints [rad] (nan: no fit)",
    "replay_segments": "N: sampled segment by segment from its N multiple-shooting nodes; "
    "1: by one shot from v(0) (0: no gait)",
    "single_shot_residual": "how far one shot from v(0) misses the step's end [rad]: the "
    "step's instability times the rounding of v(0) (nan: no gait)",
}


def _row(entry: Entry, report: Any | None) -> dict[str, Any]:
    g = entry.gait
    row: dict[str, Any] = {
        "status": entry.status,
        "residual": entry.residual_norm,
        "feasible": -1 if report is None else int(report.feasible),
        "worst_margin": math.nan if report is None else float(report.limit_margin),
        "clearance": math.nan if report is None else float(report.clearance),
        "energy": math.nan if g is None else float(g.energy[0]),
        "speed": entry.point.get("step_length", math.nan) / entry.point.get("T", math.nan),
        "max_rate": math.nan if g is None else float(np.max(np.abs(g.v))),
        "wall_s": entry.wall_s,
        "iterations": entry.iterations,
        "warm": int(entry.warm),
        "bezier_error": math.nan,
        "replay_segments": 0 if g is None else len(g.restarts),
        "single_shot_residual": math.nan
        if g is None
        else float(g.extras.get("single_shot_residual", g.replay_residual)),
    }
    if g is not None:
        row["bezier_error"] = float(
            g.extras.get("virtual_constraints", {}).get("max_error", math.nan)
        )
    return row


def _failure_row(entry: Entry) -> dict[str, Any]:
    return _row(entry, None)


# ---------------------------------------------------------------------- the file
def journal_dir(path: Path) -> Path:
    """The folder of points committed since the last merge."""
    return path.with_name(f".{path.name}.journal")


def lock_path(path: Path) -> Path:
    """The lock file of a library's build, beside it."""
    return path.with_name(path.name + ".lock")


@contextmanager
def build_lock(path: Path) -> Iterator[None]:
    """Hold ``<library>.lock`` for a build; refuse when another build holds it.

    The lock is ``fcntl.flock`` on that file, which the operating system releases when its
    holder ends, however it ends (``kill -9`` included): a lock file that a dead build left
    is stale, taken over by the next build and removed when that one ends. The file names
    its holder (process, host, start time) for the message of a refused build. It is removed
    while still locked, and a build that locked a file since removed (a race with the
    holder's end) locks the new one instead.

    Raises:
        LibraryError: another live process holds the lock, or it cannot be created there.
    """
    lock = lock_path(path)
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise LibraryError(
                f"cannot create the lock file {lock} of a build into {path} ({exc.strerror}); "
                "build into a folder you can write"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _lock_holder(fd)
            os.close(fd)
            raise LibraryError(
                f"{path} is being built by {holder} (it holds {lock}); wait for it to finish "
                "or build into another file"
            ) from None
        try:
            mine = os.path.samestat(os.fstat(fd), os.stat(lock))
        except FileNotFoundError:
            mine = False
        if mine:
            break
        os.close(fd)
    try:
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime())
        me = {"pid": os.getpid(), "host": socket.gethostname(), "since": since}
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(me).encode())
        yield
    finally:
        lock.unlink(missing_ok=True)
        os.close(fd)


def _lock_holder(fd: int) -> str:
    """Who holds a lock file, as its holder wrote it. A holder that has just taken over a
    stale lock may not have written itself yet (the file names a process of this host that
    has ended, or none): read again for a moment."""
    for _ in range(20):
        try:
            os.lseek(fd, 0, os.SEEK_SET)
            h = json.loads(os.read(fd, 4096).decode())
            pid, host, since = int(h["pid"]), str(h["host"]), str(h["since"])
        except (OSError, ValueError, KeyError, TypeError):  # just created, not yet written
            pid, host, since = 0, "", ""
        if pid and (host != socket.gethostname() or _alive(pid)):
            return f"process {pid} on {host} since {since}"
        time.sleep(0.05)
    return "another process"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's
        return True
    return True


@dataclass
class LibraryInfo:
    """What a library file says of itself, and its index."""

    family: str
    model: str
    parameters_hash: str
    parameters: dict[str, str]
    settings: dict[str, Any]
    package_version: str
    rows: list[dict[str, Any]]
    """one per stored point: ``key``, the grid parameters, then :data:`INDEX_FIELDS`"""
    ref: FamilyRef = FamilyRef("")
    """the family, with the robot the file embeds (a robot that is not bundled)"""
    failed_checks: dict[str, int] = field(default_factory=dict)
    """check of :mod:`ballistic.feasibility` -> how many converged gaits fail it (filled
    by :func:`verify_library`, which reads every gait)"""

    def grid_values(self, name: str) -> list[float]:
        return sorted({float(r[name]) for r in self.rows})


def _check_library(f: h5py.File, path: Path) -> None:
    fmt = f.attrs.get("format")
    if fmt != LIBRARY_FORMAT:
        raise LibraryError(
            f"{path} is not a rotto gait library (format {fmt!r}, expected {LIBRARY_FORMAT!r})"
        )
    found = int(f.attrs.get("format_version", 0))
    if found > LIBRARY_VERSION:
        raise LibraryError(
            f"{path} is library format version {found}; this rotto reads up to "
            f"{LIBRARY_VERSION}: upgrade rotto"
        )


#: the attribute that holds the SHA-256 of the library's root (its attributes, index and
#: URDF) and of each gait group (:func:`_digest`): HDF5 checks none of the bytes a gait's
#: numbers and JSON attributes are made of, so a damaged file would read back wrong numbers
DIGEST = "sha256"
#: what to do with a damaged library
_DAMAGED = "restore a copy, or build the library again into another file"
#: what reading a damaged HDF5 file raises (h5py's errors for damaged structures, JSON's for
#: damaged text)
_READ_ERRORS = (OSError, RuntimeError, KeyError, ValueError, TypeError)


def _as_bytes(value: Any) -> bytes:
    """An attribute's or a dataset's value as bytes, with its type and shape."""
    if isinstance(value, bytes):
        return value
    if isinstance(value, str):
        return value.encode()
    a = np.asarray(value)
    if a.dtype.kind == "O":
        return repr(a.tolist()).encode()
    return f"{a.dtype.str}{a.shape}".encode() + a.tobytes()


def _digest(group: h5py.Group, members: bool = True) -> str:
    """SHA-256 of a group's attributes (but :data:`DIGEST`), of its datasets with theirs,
    and (``members``) of its subgroups; without ``members``, the root of a library, whose
    gait groups carry digests of their own."""
    h = hashlib.sha256()

    def attrs(obj: h5py.HLObject) -> None:
        for k in sorted(obj.attrs):
            if k != DIGEST:
                h.update(k.encode() + b"=" + _as_bytes(obj.attrs[k]))

    attrs(group)
    for name in sorted(group):
        obj = group[name]
        if isinstance(obj, h5py.Dataset):
            h.update(name.encode() + b":" + _as_bytes(obj[()]))
            attrs(obj)
        elif members and isinstance(obj, h5py.Group):
            h.update(name.encode() + b"/" + _digest(obj).encode())
    return h.hexdigest()


def _check_digest(group: h5py.Group, what: str, path: Path, members: bool = True) -> None:
    """Refuse a group whose content no longer matches its digest (a library written before
    digests has none: nothing to check)."""
    if DIGEST in group.attrs and _digest(group, members) != str(group.attrs[DIGEST]):
        raise LibraryError(f"{path} is damaged: {what} does not match its checksum; {_DAMAGED}")


def read_library(path: str | Path) -> LibraryInfo:
    """The metadata and index of a library file, without its trajectories; its checksum
    (:data:`DIGEST`) checked.

    Raises:
        LibraryError: no such file, a folder, not HDF5, not a library, or damaged.
    """
    path = check_input(path, "library file", LibraryError)
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise LibraryError(f"cannot read {path} as an HDF5 library: {exc}") from None
    with f:
        try:
            _check_library(f, path)
            _check_digest(f, "its index", path, members=False)
            rows = json.loads(f["index"][()]) if "index" in f else []
            spec_json = str(f.attrs.get("robot_spec", ""))
            urdf = bytes(f["urdf"][()]).decode() if "urdf" in f else ""
            return LibraryInfo(
                family=str(f.attrs["family"]),
                model=str(f.attrs["model"]),
                parameters_hash=str(f.attrs["parameters_hash"]),
                parameters=json.loads(f.attrs["parameters"]),
                settings=json.loads(f.attrs["settings"]),
                package_version=str(f.attrs["package_version"]),
                rows=[dict(r) for r in rows],
                ref=FamilyRef(str(f.attrs["family"]), spec_json, urdf),
            )
        except _READ_ERRORS as exc:
            raise LibraryError(
                f"{path} is damaged: its index does not read back ({type(exc).__name__}: "
                f"{exc}); {_DAMAGED}"
            ) from None


def _stored_gait(path: Path, key: str) -> Gait:
    """The gait group ``gait_<key>`` of a library file, its checksum checked.

    Raises:
        LibraryError: the group is damaged; GaitError: there is no such group.
    """
    name = f"gait_{key}"
    try:
        with h5py.File(path, "r") as f:
            g = f.get(name)
            if isinstance(g, h5py.Group):
                _check_digest(g, f"its gait {key}", path)
        return Gait.load(path, name)
    except _READ_ERRORS as exc:
        raise LibraryError(
            f"{path} is damaged: its gait {key} does not read back ({type(exc).__name__}: "
            f"{exc}); {_DAMAGED}"
        ) from None


def verify_library(path: str | Path) -> LibraryInfo:
    """:func:`read_library`, and every converged gait the index lists read back in full and
    checked against its checksum.

    Raises:
        LibraryError: as :func:`read_library`, or a gait missing or damaged (the first
            found named).
    """
    path = Path(path)
    info = read_library(path)
    key = ""
    try:
        with h5py.File(path, "r") as f:
            for row in info.rows:
                if row.get("status") != "converged":
                    continue
                key = str(row["key"])
                g = f.get(f"gait_{key}")
                if not isinstance(g, h5py.Group):
                    raise LibraryError(
                        f"{path} is damaged: its index lists the gait {key}, which the file "
                        f"lacks; {_DAMAGED}"
                    )
                _check_digest(g, f"its gait {key}", path)
                extras = json.loads(_as_bytes(g.attrs.get("extras", b"{}")) or b"{}")
                for check in extras.get("feasibility", {}).get("failed_checks", []):
                    info.failed_checks[check] = info.failed_checks.get(check, 0) + 1
    except _READ_ERRORS as exc:
        raise LibraryError(
            f"{path} is damaged: its gait {key} does not read back ({type(exc).__name__}: "
            f"{exc}); {_DAMAGED}"
        ) from None
    return info


def load_gait(path: str | Path, key: str) -> Gait:
    """The gait stored under ``key``.

    Raises:
        LibraryError: not a library, no converged gait under that key, or that gait damaged.
    """
    info = read_library(path)
    if not any(r["key"] == key and r["status"] == "converged" for r in info.rows):
        raise LibraryError(f"{path} holds no converged gait {key!r}")
    return _stored_gait(Path(path), key)


def _journal(path: Path, clean: bool = False) -> tuple[dict[str, dict[str, Any]], list[Path]]:
    """Rows of the points in the journal, and its files. ``clean`` (only for the holder of
    the build lock): remove what a crash left, temporary files and unreadable points."""
    rows: dict[str, dict[str, Any]] = {}
    files: list[Path] = []
    folder = journal_dir(path)
    if not folder.is_dir():
        return rows, files
    for p in sorted(folder.iterdir()):
        if p.name.startswith("."):  # a temporary file: being written, or left by a crash
            if clean:
                p.unlink(missing_ok=True)
            continue
        try:
            if p.suffix == ".json":
                rows[p.stem] = json.loads(p.read_text())
            elif p.suffix == ".h5":
                rows[p.stem] = Gait.load(p).extras["library_row"]
            else:
                continue
        except (RottoError, OSError, KeyError, ValueError):
            if clean:
                p.unlink(missing_ok=True)  # unreadable: it will be solved again
            continue
        files.append(p)
    return rows, files


def stored_rows(path: Path, clean: bool = False) -> dict[str, dict[str, Any]]:
    """Every point stored for ``path``: in the library file and in its journal (read
    only, unless ``clean``: see :func:`_journal`)."""
    rows = {r["key"]: r for r in read_library(path).rows} if path.exists() else {}
    rows.update(_journal(path, clean)[0])
    return rows


def commit(path: Path, entry: Entry) -> None:
    """Write one point to the journal, atomically (a temporary file renamed)."""
    folder = journal_dir(path)
    folder.mkdir(exist_ok=True)
    row = {
        "key": entry.key,
        **entry.point,
        **(entry.row or _failure_row(entry)),
        "message": entry.message,
    }
    if entry.gait is None:
        target = folder / f"{entry.key}.json"
        with atomic(target) as tmp:
            tmp.write_text(json.dumps(row))
        return
    entry.gait.extras["library_row"] = row
    entry.gait.save(folder / f"{entry.key}.h5", group=f"gait_{entry.key}", overwrite=True)


def merge(path: Path, fam: Family, settings: BuildSettings) -> int:
    """Fold the journal into the library: a new file with the library's gaits, the
    journal's and the index, renamed over the old one; then the merged journal files go.
    Returns the number of points merged."""
    rows, files = _journal(path, clean=True)  # the caller holds the build lock
    if not files and path.exists():
        return 0
    old = read_library(path).rows if path.exists() else []
    index = {r["key"]: r for r in old}
    index.update(rows)
    tmp = temporary_beside(path)
    try:
        with h5py.File(tmp, "w") as dst:
            dst.attrs.update(
                {
                    "format": LIBRARY_FORMAT,
                    "format_version": LIBRARY_VERSION,
                    "family": fam.name,
                    "model": fam.model,
                    "parameters_hash": fam.parameters_hash,
                    "parameters": json.dumps(fam.parameters),
                    "settings": json.dumps(settings.as_dict()),
                    "package_version": package_version(),
                    "index_columns": json.dumps(INDEX_FIELDS),
                }
            )
            if fam.ref.spec_json:  # the robot itself: the library opens anywhere
                dst.attrs["robot_spec"] = fam.ref.spec_json
                raw = np.frombuffer(fam.ref.urdf_text.encode(), dtype=np.uint8)
                dst.create_dataset("urdf", data=raw, compression="gzip", compression_opts=9)
            if path.exists():
                with h5py.File(path, "r") as src:
                    for name in src:
                        if name.startswith("gait_") and name[5:] not in rows:
                            src.copy(src[name], dst, name=name)
            for p in files:
                if p.suffix == ".h5":
                    with h5py.File(p, "r") as src:
                        for name in src:
                            src.copy(src[name], dst, name=name)
            for name in dst:
                g = dst[name]
                if name.startswith("gait_") and DIGEST not in g.attrs:
                    g.attrs[DIGEST] = _digest(g)
            ordered = sorted(index.values(), key=lambda r: [r[k] for k in fam.parameters])
            dst.create_dataset("index", data=json.dumps(ordered))
            dst.attrs[DIGEST] = _digest(dst, members=False)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    for p in files:
        p.unlink(missing_ok=True)
    folder = journal_dir(path)
    if folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
    return len(files)


def _check_compatible(path: Path, fam: Family, settings: BuildSettings) -> None:
    if not path.exists():
        return
    info = read_library(path)
    if info.family != fam.name or info.parameters_hash != fam.parameters_hash:
        raise LibraryError(
            f"{path} is a library of {info.family} (parameters {info.parameters_hash[:12]}); "
            f"it cannot take gaits of {fam.name} ({fam.parameters_hash[:12]}): build into "
            "another file"
        )
    if info.settings != settings.as_dict():
        raise LibraryError(
            f"{path} was built with solver settings {info.settings}, not {settings.as_dict()}: "
            "build into another file"
        )


# ---------------------------------------------------------------------- the build
@dataclass
class BuildReport:
    """What a build did."""

    path: Path
    total: int
    """grid points"""
    already: int
    """found stored (library or journal) and not recomputed"""
    computed: int
    converged: int
    failed: int
    wall_s: float
    statuses: dict[str, int] = field(default_factory=dict)
    """status -> points, over the whole grid"""

    @property
    def stored(self) -> int:
        """grid points with a record in the library (converged or failed)"""
        return self.total - self.statuses.get("missing", 0)


class BuildInterrupted(KeyboardInterrupt):
    """A build stopped by an interrupt (Ctrl-C, or a signal its caller turns into one) once
    the points it had committed were merged into the library, which is complete and valid:
    :attr:`report` says what it holds, and the same build again computes only the rest;
    :attr:`interrupt` is the KeyboardInterrupt (or subclass) that stopped it."""

    def __init__(self, report: BuildReport, interrupt: KeyboardInterrupt) -> None:
        super().__init__(f"{report.stored} of {report.total} grid points stored")
        self.report = report
        self.interrupt = interrupt


def chains(axes: Sequence[Axis]) -> tuple[str, list[list[dict[str, float]]]]:
    """The grid cut into chains along the step-time axis (``T`` if present, else the
    last axis): the axis's name and, for each value of the others, its points in order."""
    along = "T" if any(a.name == "T" for a in axes) else axes[-1].name
    others = [a for a in axes if a.name != along]
    line = next(a for a in axes if a.name == along)
    out = []
    for combo in np.ndindex(*[a.size for a in others]) if others else [()]:
        base = {a.name: a.values[i] for a, i in zip(others, combo, strict=True)}
        out.append([{**base, along: v} for v in line.values])
    return along, out


def build(
    family_name: str | FamilyRef,
    axes: Sequence[Axis],
    path: str | Path,
    settings: BuildSettings | None = None,
    run: RunSettings | None = None,
    on_entry: Callable[[Entry], None] | None = None,
) -> BuildReport:
    """Build (or complete) the library ``path`` of ``family_name`` over ``axes`` (module
    docstring). ``on_entry`` is called with each point as it is committed.

    Raises:
        LibraryError: a grid point without a problem, a library of another family or other
            settings at ``path``, another build holding its lock, a scheduler address that
            is malformed or does not answer (:func:`check_scheduler`).
        BuildInterrupted: a KeyboardInterrupt during the build, once what was committed is
            in the library (nothing is written when nothing was).
    """
    from rotto_dyn.files import check_output

    settings = settings or BuildSettings()
    run = run or RunSettings()
    fam = family(family_name)
    path = check_output(path)  # an existing file must be a library: _check_compatible
    if run.scheduler:
        check_scheduler(run.scheduler)
    t0 = time.perf_counter()
    grid = chains(axes)[1]
    keyed = [[(gait_key(fam, p, settings), p) for p in c] for c in grid]
    report = BuildReport(path, sum(len(c) for c in grid), 0, 0, 0, 0, 0.0)
    try:
        with build_lock(path):
            _check_compatible(path, fam, settings)
            for chain in grid:  # every point must make a problem before any work
                for point in chain:
                    fam.problem(point)
            done = stored_rows(path, clean=True)
            report.already = sum(1 for c in keyed for k, _ in c if k in done)
            try:
                if report.already < report.total:
                    _run(fam, keyed, done, path, settings, run, report, on_entry)
            except KeyboardInterrupt:  # what was committed goes into the library
                if _journal(path)[1]:
                    merge(path, fam, settings)
                raise
            merge(path, fam, settings)
    except KeyboardInterrupt as exc:
        _tally(report, keyed, t0)
        raise BuildInterrupted(report, exc) from None
    _tally(report, keyed, t0)
    return report


def _tally(report: BuildReport, keyed: list[list[tuple[str, dict[str, float]]]], t0: float) -> None:
    """The statuses of the grid's points as the library holds them, and the wall time."""
    path = report.path
    try:
        final = {r["key"]: r for r in read_library(path).rows} if path.exists() else {}
    except LibraryError:  # not a library (an interrupt before that was checked): none stored
        final = {}
    for c in keyed:
        for k, _ in c:
            st = final.get(k, {}).get("status", "missing")
            report.statuses[st] = report.statuses.get(st, 0) + 1
    report.wall_s = time.perf_counter() - t0


#: how long a build waits for a Dask scheduler given by address to accept the connection
#: and answer Dask's handshake, both together [s] (a scheduler answers in milliseconds, on
#: another continent in well under a second)
SCHEDULER_TIMEOUT_S = 2.0
#: how long the client then takes to start on a scheduler that answered [s]
CLIENT_TIMEOUT_S = 30.0
#: protocols of a scheduler address (all over TCP)
_SCHEDULER_PROTOCOLS = ("tcp", "tls", "ws", "wss")


def check_scheduler(address: str) -> None:
    """Refuse a Dask scheduler address (``tcp://host:port``, or ``host:port``) that is
    malformed, where nothing listens, or where what listens does not answer Dask's handshake
    within :data:`SCHEDULER_TIMEOUT_S` in all (Dask's own connect retries a refused
    connection for 30 s, and waits for a silent peer's answer without a limit).

    Raises:
        LibraryError: saying which.
    """
    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.security import Security

    usage = "write tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786"
    try:
        protocol, location = parse_address(address)
        if protocol not in _SCHEDULER_PROTOCOLS:
            raise ValueError(f"protocol {protocol!r} is not one of {list(_SCHEDULER_PROTOCOLS)}")
        host, port = parse_host_port(location)
        if not host or not 0 < int(port) < 65536:
            raise ValueError(f"no host, or port {port} outside 1..65535")
    except (ValueError, TypeError) as exc:
        raise LibraryError(f"scheduler address {address!r}: {exc}; {usage}") from None
    deadline = time.monotonic() + SCHEDULER_TIMEOUT_S
    try:
        socket.create_connection((host, int(port)), timeout=SCHEDULER_TIMEOUT_S).close()
    except OSError as exc:
        raise LibraryError(
            f"no Dask scheduler reachable at {address} within {SCHEDULER_TIMEOUT_S:g} s "
            f"({exc.strerror or type(exc).__name__}); start one (`dask scheduler`) or leave "
            "out --scheduler for a local cluster"
        ) from None
    left = max(deadline - time.monotonic(), 0.1)
    # the client's connection arguments: a tls:// scheduler's certificates from Dask's config
    connection_args = Security().get_connection_args("client")

    async def handshake() -> None:
        comm = await connect(address, timeout=left, **connection_args)
        await comm.close()

    async def bounded() -> None:
        await asyncio.wait_for(handshake(), left)

    # in a thread of its own: the caller may be running an event loop (a notebook)
    with ThreadPoolExecutor(1) as pool:
        try:
            pool.submit(asyncio.run, bounded()).result()
        # anything: what a peer that is not Dask makes Dask raise is not documented (an
        # OSError, a MemoryError for a garbage message length, ...)
        except Exception as exc:  # noqa: BLE001
            what = (
                f"it accepts connections but gives no answer within {SCHEDULER_TIMEOUT_S:g} s"
                if isinstance(exc, TimeoutError)
                else f"what listens there does not speak Dask's protocol ({type(exc).__name__})"
            )
            raise LibraryError(
                f"{address} is not a Dask scheduler: {what}; check the address and port"
            ) from None


def _connect(address: str) -> Any:
    """A Dask client of the scheduler at ``address``, which answered
    :func:`check_scheduler`.

    Raises:
        LibraryError: the client cannot start there.
    """
    from distributed import Client

    try:
        return Client(address, timeout=CLIENT_TIMEOUT_S)
    except Exception as exc:  # noqa: BLE001  (as in check_scheduler)
        raise LibraryError(
            f"a Dask client does not start on the scheduler at {address} within "
            f"{CLIENT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc}); check the scheduler"
        ) from None


def _local_cluster(workers: int) -> Any:
    """A ``LocalCluster`` of ``workers`` processes, one thread each (started inside
    :func:`_stop_signals_held`: its workers never take a Ctrl-C). The scheduler's
    HTTP server (health checks) listens on a free port: on its default, 8787, it warns when
    another build or cluster has it."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        silence_logs=logging.CRITICAL,  # (a closing cluster logs heartbeat errors)
    )


@contextmanager
def _stop_signals_held() -> Iterator[None]:
    """Hold off SIGINT and SIGTERM while a cluster and its client start, and start the
    workers ignoring SIGINT; a signal that came meanwhile is taken when the hold ends (a
    KeyboardInterrupt there, with the cluster whole and closed on the way out).

    A Ctrl-C at a terminal reaches the whole process group: workers that took it would die
    printing tracebacks, while the client stops them anyway. A spawned process (Dask's way
    of starting workers) keeps an ignored signal ignored, so SIGINT is ignored while the
    workers start, and blocked in this thread's mask, which the threads started meanwhile
    inherit: Linux keeps a blocked signal pending even while it is ignored, and this thread
    takes it, with its old handler, when the hold ends. (A thread that a numerical library
    started before, which does not block it, may take it instead, and then it is dropped:
    a second Ctrl-C stops the build.) A worker that a nanny starts again later is born
    taking SIGINT: :func:`_ignoring_sigint` makes it ignore it. SIGTERM's handler only notes
    it meanwhile, in whatever thread it lands, and it is raised again once the old handler
    is back. Only in the main thread (signals are handled there alone).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    old_term = signal.signal(signal.SIGTERM, lambda signum, frame: noted.append(signum))
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)  # a Ctrl-C meanwhile: here
        if noted:
            signal.raise_signal(signal.SIGTERM)


def _ignoring_sigint() -> Any:
    """A worker plugin: the worker ignores SIGINT (:func:`_stop_signals_held`)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class IgnoreSigint(WorkerPlugin):
        name = "rotto-ignore-sigint"

        def setup(self, worker: Any) -> None:
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreSigint()


def _seed_from(path: Path, key: str, segments: int) -> Array | None:
    """The node states of a stored converged point (journal first, then the library)."""
    j = journal_dir(path) / f"{key}.h5"
    try:
        gait = Gait.load(j) if j.exists() else _stored_gait(path, key)
    except RottoError:
        return None
    return node_states(gait, segments)


def _run(
    fam: Family,
    keyed: list[list[tuple[str, dict[str, float]]]],
    done: dict[str, dict[str, Any]],
    path: Path,
    settings: BuildSettings,
    run: RunSettings,
    report: BuildReport,
    on_entry: Callable[[Entry], None] | None,
) -> None:
    from distributed import Client, as_completed
    from tqdm import tqdm

    with ExitStack() as closing:  # on the way out: the bar, the client, the cluster
        with _stop_signals_held():
            if run.scheduler:
                client = closing.enter_context(_connect(run.scheduler))
            else:
                cluster = closing.enter_context(_local_cluster(run.workers))
                client = closing.enter_context(Client(cluster))
                client.register_plugin(_ignoring_sigint())
        todo = sum(1 for c in keyed for k, _ in c if k not in done)
        bar = closing.enter_context(
            tqdm(total=todo, unit="gait", disable=not run.progress, dynamic_ncols=True)
        )
        last_merge = time.perf_counter()
        cursor = [0] * len(keyed)  # next point of each chain
        chain_of: dict[Any, int] = {}
        seeds: list[tuple[Array | None, dict[str, float] | None]] = [(None, None)] * len(keyed)

        def solved(c: int, seed: Array | None, p: dict[str, float] | None) -> None:
            seeds[c] = (seed, p if seed is not None else None)

        def advance(c: int) -> Any:
            """Skip the stored points of chain ``c`` (their node states seed the next) and submit
            its next point, or return None when the chain is done."""
            chain = keyed[c]
            while cursor[c] < len(chain) and chain[cursor[c]][0] in done:
                k, p = chain[cursor[c]]
                ok = done[k].get("status") == "converged"
                solved(c, _seed_from(path, k, settings.segments) if ok else None, p)
                cursor[c] += 1
            if cursor[c] >= len(chain):
                return None
            _, p = chain[cursor[c]]
            seed, seed_point = seeds[c]
            fut = client.submit(
                solve_point, fam.ref, p, settings, seed, seed_point, pure=False, retries=2
            )
            chain_of[fut.key] = c
            return fut

        pending = as_completed(
            [f for f in (advance(c) for c in range(len(keyed))) if f is not None]
        )
        for fut in pending:
            c = chain_of.pop(fut.key)
            entry: Entry = fut.result()
            commit(path, entry)
            done[entry.key] = {"status": entry.status}
            report.computed += 1
            if entry.status == "converged":
                report.converged += 1
            else:
                report.failed += 1
            solved(c, entry.seed(settings.segments), entry.point)
            cursor[c] += 1
            bar.update(1)
            bar.set_postfix(converged=report.converged, failed=report.failed)
            if on_entry is not None:
                on_entry(entry)
            nxt = advance(c)
            if nxt is not None:
                pending.add(nxt)
            if time.perf_counter() - last_merge > run.checkpoint_s:
                merge(path, fam, settings)
                last_merge = time.perf_counter()


# ---------------------------------------------------------------------- queries
@dataclass
class Query:
    """A gait fetched from a library at a point (:meth:`Library.query`)."""

    point: dict[str, float]
    nearest: dict[str, Any]
    """the index row of the nearest converged stored gait"""
    distance: float
    """from the point to the nearest stored one, in grid spacings [-]"""
    entry: Entry
    """the polished point (its ``gait``, ``status``, ``residual_norm``), or the
    interpolated motion (status ``interpolated``, its ``residual_norm`` the replay residual
    of that motion)"""
    corners: list[tuple[dict[str, Any], float]] = field(default_factory=list)
    """the stored gaits of the grid cell around the point and their multilinear weights
    (empty when the cell has a corner without a converged gait)"""


class Library:
    """A library file opened for queries: the index is read once, so a lookup is an
    array operation (no file access).

    Raises:
        LibraryError: as :func:`read_library`, or a library without converged gaits.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.info = info = read_library(self.path)
        self.family = fam = family(info.ref)
        self.settings = BuildSettings(**info.settings)
        self.names = list(fam.parameters)
        self.rows = [r for r in info.rows if r["status"] == "converged"]
        if not self.rows:
            raise LibraryError(f"{self.path} holds no converged gait to start from")
        self.values = {k: np.array(info.grid_values(k)) for k in self.names}
        self.scale = np.array(
            [float(np.diff(v).min()) if v.size > 1 else 1.0 for v in self.values.values()]
        )
        self._points = np.array([[float(r[k]) for k in self.names] for r in self.rows])
        self._by_point = {
            tuple(p): r for p, r in zip(self._points.tolist(), self.rows, strict=True)
        }

    def full_point(self, point: Mapping[str, float]) -> dict[str, float]:
        """``point`` with every parameter (a fixed axis fills in its value).

        Raises:
            LibraryError: a parameter the family lacks, a value outside the grid, or a
                varying axis left out.
        """
        unknown = set(point) - set(self.names)
        if unknown:
            raise LibraryError(
                f"{self.info.family} libraries take {sorted(self.names)}, not {sorted(unknown)}"
            )
        full: dict[str, float] = {}
        for name, values in self.values.items():
            lo, hi = float(values[0]), float(values[-1])
            if name in point:
                v = float(point[name])
                if not lo - 1e-12 <= v <= hi + 1e-12:
                    raise LibraryError(
                        f"{name} = {v:g} is outside the library's grid: it spans "
                        + (f"[{lo:g}, {hi:g}]" if hi > lo else f"only {lo:g}")
                    )
                full[name] = min(max(v, lo), hi)
            elif values.size == 1:
                full[name] = lo
            else:
                raise LibraryError(f"give {name}: the library's grid spans [{lo:g}, {hi:g}]")
        return full

    def distance(self, row: Mapping[str, Any], full: Mapping[str, float]) -> float:
        """From ``full`` to a row's point, in grid spacings."""
        d = [(float(row[k]) - full[k]) / s for k, s in zip(self.names, self.scale, strict=True)]
        return float(np.hypot.reduce(d)) if d else 0.0

    def lookup(self, full: Mapping[str, float]) -> dict[str, Any]:
        """The index row of the converged gait nearest to a full point (in grid spacings)."""
        x = np.array([full[k] for k in self.names])
        d2 = np.sum(((self._points - x) / self.scale) ** 2, axis=1)
        return self.rows[int(np.argmin(d2))]

    def cell(self, full: Mapping[str, float]) -> list[tuple[dict[str, Any], float]]:
        """The converged gaits at the corners of the grid cell around ``full`` and their
        multilinear weights (corners of zero weight left out); empty when a corner of
        nonzero weight has no converged gait."""
        axes: list[list[tuple[float, float]]] = []
        for name, values in self.values.items():
            x = full[name]
            i = int(np.clip(np.searchsorted(values, x) - 1, 0, max(values.size - 2, 0)))
            if values.size == 1:
                axes.append([(float(values[0]), 1.0)])
                continue
            lo, hi = float(values[i]), float(values[i + 1])
            w = (x - lo) / (hi - lo)
            axes.append([(c, wc) for c, wc in ((lo, 1.0 - w), (hi, w)) if wc > 1e-12])
        out = []
        for combo in itertools.product(*axes):
            row = self._by_point.get(tuple(c for c, _ in combo))
            if row is None:
                return []
            out.append((row, float(np.prod([w for _, w in combo]))))
        return out

    def gait(self, key: str) -> Gait:
        """The stored gait under ``key``."""
        return _stored_gait(self.path, key)

    def blend(
        self,
        full: Mapping[str, float],
        corners: Sequence[tuple[dict[str, Any], float]],
        s: Array | None = None,
    ) -> Array:
        """States at ``full`` and the normalised times ``s`` (default: the shooting nodes):
        those of each corner's gait (:func:`states_at`) moved to the point
        (:func:`move_states`), blended by the weights."""
        fam = self.family
        if s is None:
            s = np.linspace(0.0, 1.0, self.settings.segments + 1)
        problem = fam.problem(full)
        states = np.zeros((len(s), 2 * problem.n))
        for row, w in corners:
            old = fam.problem({k: float(row[k]) for k in self.names})
            states += w * move_states(old, problem, states_at(self.gait(row["key"]), s))
        return states

    def query(self, point: Mapping[str, float], interpolate: bool = False) -> Query:
        """The gait at ``point``. Polished (default): LM at the exact point from the
        gaits of the grid cell around it, blended (:meth:`blend`), or from the nearest
        gait when the cell has a gap; then continuation from the nearest, as a build's
        warm start. ``interpolate``: no solve; the zero-torque motion from the blended
        ``v(0)`` of the cell's gaits, which misses the exact step's end by its replay
        residual.

        Raises:
            LibraryError: as :meth:`full_point`; ``interpolate`` at a point whose cell has a
                corner without a converged gait.
        """
        full = self.full_point(point)
        nearest = self.lookup(full)
        corners = self.cell(full)
        near = {k: float(nearest[k]) for k in self.names}
        if interpolate:
            if not corners:
                raise LibraryError(
                    f"cannot interpolate at {full}: a corner of its grid cell has no converged "
                    "gait; fetch the polished gait instead (without --interpolate)"
                )
            return Query(
                full,
                nearest,
                self.distance(nearest, full),
                self._interpolated(full, corners),
                corners,
            )
        if corners:
            seed = self.blend(full, corners)
            entry = solve_point(self.family.ref, full, self.settings, seed, full, fallback=False)
            if entry.status != "converged":
                entry = self._polish_from(full, nearest, near)
        else:
            entry = self._polish_from(full, nearest, near)
        return Query(full, nearest, self.distance(nearest, full), entry, corners)

    def _polish_from(
        self, full: dict[str, float], row: dict[str, Any], at: dict[str, float]
    ) -> Entry:
        seed = node_states(self.gait(row["key"]), self.settings.segments)
        return solve_point(self.family.ref, full, self.settings, seed, at)

    def _interpolated(
        self, full: dict[str, float], corners: Sequence[tuple[dict[str, Any], float]]
    ) -> Entry:
        from ballistic.feasibility import feasibility

        t0 = time.perf_counter()
        fam, N = self.family, self.settings.segments
        problem = fam.problem(full)
        samples = N * -(-(self.settings.samples - 1) // N) + 1
        s = np.linspace(0.0, 1.0, samples)
        x = self.blend(full, corners, s)
        key = gait_key(fam, full, self.settings)
        per = (samples - 1) // N
        gait = Gait.from_samples(
            problem, s * problem.T, x[:, : problem.n], x[:, problem.n :], name=key,
            solver="multilinear interpolation", restarts=[i * per for i in range(N)],
            extras={
                "point": full,
                "family": fam.name,
                "interpolated_from": [{"key": c["key"], "weight": w} for c, w in corners],
            },
        )  # fmt: skip
        report = feasibility(gait)
        gait.extras["feasibility"] = report.as_dict()
        gait.extras["virtual_constraints"] = fit_virtual(gait).as_dict()
        entry = Entry(
            key, full, "interpolated", f"multilinear blend of {len(corners)} stored gaits",
            True, 0, time.perf_counter() - t0, gait.replay_residual, gait,
        )  # fmt: skip
        entry.row = _row(entry, report)
        return entry


def query(path: str | Path, point: Mapping[str, float], interpolate: bool = False) -> Query:
    """:meth:`Library.query` on a library file opened for this one query."""
    return Library(path).query(point, interpolate)


# ---------------------------------------------------------------------- export
#: export formats: CSV (the index), NumPy .npz and MATLAB .mat (the index and every gait)
EXPORT_FORMATS: tuple[str, ...] = ("csv", "npz", "mat")


def export(path: str | Path, out: str | Path, fmt: str | None = None) -> int:
    """Write a library for tools outside rotto; returns the number of gaits written.

    ``csv``: the index, one row per grid point (columns: ``key``, the grid parameters, then
    :data:`INDEX_FIELDS`). ``npz`` / ``mat``: the index columns as arrays
    (``index_<column>``) and, for every converged gait, its samples ``t`` [s], ``q``
    [rad], ``v`` [rad/s] (rows in time), ``joint_names`` and its grid point, as
    ``g_<key>_<field>`` arrays (``.npz``) or one struct ``g_<key>`` each (``.mat``). The
    format is taken from ``out``'s extension unless given. The file is written atomically.

    Raises:
        LibraryError: an unknown format, not a library, or a damaged one
            (:func:`verify_library`: nothing is exported from it).
    """
    import csv

    out = Path(out)
    fmt = (fmt or out.suffix.lstrip(".")).lower()
    if fmt not in EXPORT_FORMATS:
        raise LibraryError(f"unknown export format {fmt!r}; use one of {list(EXPORT_FORMATS)}")
    info = verify_library(path)
    columns = ["key", *info.parameters, *INDEX_FIELDS]
    rows = info.rows
    if fmt == "csv":
        with atomic(out) as tmp:
            with tmp.open("w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
                w.writeheader()
                w.writerows(rows)
        return 0
    arrays: dict[str, Any] = {
        f"index_{c}": np.array(
            [r.get(c) for r in rows], dtype=object if c in ("key", "status") else float
        )
        for c in columns
    }
    arrays["index_key"] = np.array([r["key"] for r in rows], dtype="U20")
    arrays["index_status"] = np.array([r["status"] for r in rows], dtype="U16")
    gaits = 0
    for r in rows:
        if r["status"] != "converged":
            continue
        g = _stored_gait(Path(path), r["key"])
        fields = {
            "t": np.asarray(g.t),
            "q": np.asarray(g.q),
            "v": np.asarray(g.v),
            "joint_names": np.array(g.joint_names, dtype="U64"),
            "point": np.array([float(r[k]) for k in info.parameters]),
            "point_names": np.array(list(info.parameters), dtype="U32"),
        }
        if fmt == "npz":
            arrays |= {f"g_{r['key']}_{k}": v for k, v in fields.items()}
        else:
            arrays[f"g_{r['key']}"] = fields
        gaits += 1
    with atomic(out) as tmp:
        if fmt == "npz":
            with tmp.open("wb") as f:
                np.savez_compressed(f, **arrays)
        else:
            from scipy.io import savemat

            savemat(str(tmp), arrays, do_compression=True, appendmat=False)
    return gaits
