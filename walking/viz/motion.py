"""Motions in the world frame: what the viewer shows, from gaits and simulation logs.

A :class:`Motion` is a sampled trajectory of a bundled robot's *full* pelvis-rooted model
(every URDF joint, locked ones at their locked values), placed in one world frame. Stance
models put the stance foot at the origin; a motion chains them: at each change of support
the new stance foot is put where the old swing foot touched down, so a walker walks on.

* :meth:`Motion.from_gait` repeats a ballistic step, alternating legs by the mirror image
  (left and right swap, ``y -> -y``), for as long as asked.
* :meth:`Motion.from_log` places a hybrid simulation's samples (one stance model per mode).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from rotto_dyn.bodies import full_configuration, robot_of
from rotto_dyn.compliant import PlanarFloating
from rotto_dyn.errors import ViewerError
from rotto_dyn.mirror import mirror_configuration
from rotto_dyn.model import RobotModel, load_robot
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel

#: most frames (and trace samples) a motion is sampled into: 10 min at 120 Hz
MAX_FRAMES = 72_000


class GaitLike(Protocol):
    """What :meth:`Motion.from_gait` reads of a :class:`ballistic.gait.Gait`."""

    @property
    def name(self) -> str: ...
    @property
    def t(self) -> Array: ...
    @property
    def q(self) -> Array: ...
    def stance_model(self) -> StanceModel: ...


@dataclass
class Motion:
    """Samples ``q[i]`` (the full model of ``robot``, world frame) at times ``t[i]`` [s].

    ``robot`` is a :class:`RobotModel` (its full variant, every joint free, is kept) or a
    name :func:`rotto_dyn.load_robot` knows. ``supports`` lists the times [s] at which the
    support changed (impacts, step ends).
    """

    robot: RobotModel
    t: Array
    q: Array
    label: str = ""
    supports: list[float] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    slope: float = 0.0
    """inclination [rad] of the ground the motion is on (:meth:`RobotModel.on_slope`: the
    configurations are in the ground's frame); the viewer draws the ground inclined by it,
    with gravity vertical"""
    compliant: bool = False
    """the ground is compliant (:mod:`rotto_dyn.compliant`): a foot under ``z = 0`` is its
    sink into the ground, not a violation"""

    def __post_init__(self) -> None:
        # a name is taken for the robot it names (the tests and notebooks write "rotto")
        named = isinstance(self.robot, str)
        self.robot = full_model(str(self.robot)) if named else self.robot.full()
        self.t = np.asarray(self.t, dtype=float)
        self.q = np.atleast_2d(np.asarray(self.q, dtype=float))
        if self.t.ndim != 1 or self.t.size == 0 or self.q.shape[0] != self.t.size:
            raise ViewerError(
                f"a motion needs one configuration per time; got {self.t.size} times and "
                f"{self.q.shape[0]} configurations"
            )
        if np.any(np.diff(self.t) < 0):
            raise ViewerError("a motion's times must not decrease")
        if not (math.isfinite(self.slope) and abs(self.slope) < math.pi / 2):
            raise ViewerError(f"slope = {self.slope!r} rad: not a ground's inclination")
        if not (np.all(np.isfinite(self.t)) and np.all(np.isfinite(self.q))):
            raise ViewerError("a motion's times and configurations must be finite")
        if self.q.shape[1] != self.robot.nq:
            raise ViewerError(
                f"{self.model} has nq = {self.robot.nq}; the motion's configurations have "
                f"{self.q.shape[1]} entries"
            )

    # ------------------------------------------------------------ basics
    @property
    def model(self) -> str:
        """The robot's name."""
        return self.robot.name

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def cut(self, duration: float) -> Motion:
        """The first ``duration`` seconds of the motion."""
        if not (math.isfinite(duration) and duration > 0):
            raise ViewerError(f"duration must be positive seconds, not {duration}")
        end = self.t[0] + duration + 1e-9
        keep = self.t <= end
        return Motion(
            self.robot,
            self.t[keep],
            self.q[keep],
            self.label,
            [s for s in self.supports if s <= end],
            dict(self.info),
            self.slope,
        )

    def frame_indices(self, fps: float) -> Array:
        """Indices of the samples nearest to ``t0 + k / fps``, ``k = 0 .. duration * fps``.

        Raises:
            ViewerError: ``fps`` not positive and finite, or more than :data:`MAX_FRAMES`.
        """
        if not (math.isfinite(fps) and fps > 0):
            raise ViewerError(
                f"frame rate must be a positive number of frames per second, not {fps}"
            )
        n = int(math.floor(self.duration * fps + 1e-6)) + 1
        if n > MAX_FRAMES:
            raise ViewerError(
                f"{self.duration:.4g} s at {fps:g} fps is {n} frames; at most {MAX_FRAMES} "
                "frames are sampled (lower --fps or --duration)"
            )
        times = self.t[0] + np.arange(n) / fps
        right = np.clip(np.searchsorted(self.t, times), 1, self.t.size - 1)
        left = right - 1
        pick = np.where(times - self.t[left] <= self.t[right] - times, left, right)
        return pick if self.t.size > 1 else np.zeros(n, dtype=int)

    def com(self, indices: Array | None = None) -> Array:
        """Centre-of-mass path [m], ``(N, 3)`` (or at the samples ``indices``)."""
        robot = self.robot
        qs = self.q if indices is None else self.q[indices]
        return np.array([np.asarray(robot.com(q)) for q in qs]).reshape(-1, 3)

    def foot_paths(self, indices: Array | None = None) -> dict[str, Array]:
        """Each foot's ground-contact frame position [m], ``(N, 3)`` (or at the samples
        ``indices``); empty for a model without feet."""
        robot = self.robot
        if not robot.spec.feet:
            return {}
        qs = self.q if indices is None else self.q[indices]
        return {
            side: np.array([robot.frame_placement(q, frame).translation for q in qs]).reshape(-1, 3)
            for side, frame in robot.spec.feet.items()
        }

    def violations(self, indices: Array | None = None, tol: float = 1e-6) -> dict[str, Array]:
        """Where the motion does what the robot cannot, for the eye (issue 11):
        ``"limits"``: the origins [m] of the joints beyond their URDF position limits by
        more than ``tol`` [rad, m], one point per joint and sample; ``"ground"``: the
        ground-contact frame [m] of a foot whose sole has a corner more than ``tol`` [m]
        under the ground ``z = 0`` (free-flyer walkers on a rigid ground only: on a
        :attr:`compliant` one the feet sink by design), one point per foot and sample. Both
        ``(k, 3)``, possibly empty."""
        import pinocchio as pin

        robot = self.robot
        qs = self.q if indices is None else self.q[indices]
        m, d = robot.model, robot.model.createData()
        lo, hi = m.lowerPositionLimit, m.upperPositionLimit
        hinges = [
            j for j in range(1, m.njoints) if m.joints[j].nq == 1 and np.isfinite(lo[m.idx_qs[j]])
        ]
        soles = {}
        feet = robot.spec.feet if robot.spec.contacts else None
        if robot.spec.base == "free_flyer" and feet and not self.compliant:
            for side, frame in feet.items():
                stance = robot.stance(side)
                soles[frame] = stance.sole_polygon().T  # in the foot frame
        limits, ground = [], []
        for q in qs:
            pin.framesForwardKinematics(m, d, q)
            for j in hinges:
                k = m.idx_qs[j]
                if q[k] < lo[k] - tol or q[k] > hi[k] + tol:
                    limits.append(d.oMi[j].translation.copy())
            for frame, sole in soles.items():
                place = d.oMf[m.getFrameId(frame)]
                if float(np.min(place.rotation[2] @ sole + place.translation[2])) < -tol:
                    ground.append(place.translation.copy())
        return {
            "limits": np.array(limits).reshape(-1, 3),
            "ground": np.array(ground).reshape(-1, 3),
        }

    # ------------------------------------------------------------ builders
    @classmethod
    def from_gait(
        cls, gait: GaitLike, duration: float | None = 2.0, steps: int | None = None
    ) -> Motion:
        """The step of ``gait`` repeated, legs alternating, for ``duration`` seconds (or
        ``steps`` whole steps). Each new step starts with its stance foot where the last
        step's swing foot ended."""
        stance = gait.stance_model()
        full = stance.floating.full()
        period = float(gait.t[-1] - gait.t[0])
        if period <= 0:
            raise ViewerError(f"gait {gait.name!r} has no duration")
        if steps is None:
            if duration is None or not (math.isfinite(duration) and duration > 0):
                raise ViewerError(f"duration must be positive seconds, not {duration}")
            steps = max(1, math.ceil(duration / period - 1e-9))
        elif steps < 1:
            raise ViewerError(f"steps must be at least 1, not {steps}")
        else:
            duration = None
        one = np.array([full_configuration(full, stance, q) for q in gait.q])
        mirrored = np.array([mirror_configuration(full, q) for q in one])
        swing_frame = {
            False: full.foot_frame(stance.swing_side),
            True: full.foot_frame(stance.side),
        }
        ts, qs, supports = [], [], []
        offset = np.zeros(3)
        t_rel = np.asarray(gait.t, float) - float(gait.t[0])
        for k in range(steps):
            odd = bool(k % 2)
            block = (mirrored if odd else one).copy()
            if full.spec.base == "free_flyer":
                block[:, :3] += offset
            tk = t_rel + k * period
            first = 0 if k == 0 else 1  # the step's first sample is the last one's end
            ts.append(tk[first:])
            qs.append(block[first:])
            if k:
                supports.append(float(k * period))
            end = full.frame_placement(block[-1], swing_frame[odd]).translation
            offset = np.array([end[0], end[1], 0.0])
        t = np.concatenate(ts)
        q = np.concatenate(qs)
        if duration is not None:
            keep = t <= duration + 1e-12
            t, q = t[keep], q[keep]
            supports = [s for s in supports if s <= duration]
        return cls(
            full,
            t,
            q,
            label=f"gait {gait.name}: {steps} step(s) of {period:.3f} s",
            supports=supports,
            info={"gait": gait.name, "period_s": period, "steps": steps},
        )

    @classmethod
    def from_simlog(cls, log: Any, label: str = "") -> Motion:
        """A :class:`~rotto_dyn.hybrid.SimLog` with the models it recorded."""
        if not log.bodies:
            raise ViewerError("this log records no models of its modes; pass them to from_log")
        return cls.from_log(log.t, log.q, log.mode, log.bodies, label=label)

    @classmethod
    def from_log(
        cls,
        t: Array,
        q: Array,
        modes: Sequence[str],
        bodies: Mapping[str, MultiBody],
        label: str = "",
    ) -> Motion:
        """A hybrid run's samples: ``q[i]`` in the coordinates of ``bodies[modes[i]]`` (a
        :class:`StanceModel` or a fixed-base :class:`RobotModel`)."""
        t = np.asarray(t, float)
        q = np.atleast_2d(np.asarray(q, float))
        if len(modes) != t.size or q.shape[0] != t.size:
            raise ViewerError(
                f"a log needs one mode and one configuration per sample; got {t.size} times, "
                f"{len(modes)} modes, {q.shape[0]} configurations"
            )
        unknown = sorted(set(modes) - set(bodies))
        if unknown:
            raise ViewerError(f"no model given for the log's modes {unknown}")
        robots = {_shown_robot(b) for b in bodies.values()}
        if len({(r.name, r.parameters_hash) for r in robots}) != 1:
            raise ViewerError(
                f"the log's modes use several robots {sorted(r.name for r in robots)}"
            )
        full = robots.pop().full()
        out = np.empty((t.size, full.nq))
        offset = np.zeros(3)
        supports = []
        for i in range(t.size):
            body = bodies[modes[i]]
            qi = full_configuration(full, body, q[i])
            # a support swap: the mode changes sides, or the state jumps at one instant in
            # the same stance mode (a symmetric walker's reset lands in its own mode again)
            jump = bool(i) and t[i] == t[i - 1] and not np.array_equal(q[i], q[i - 1])
            if i and (modes[i] != modes[i - 1] or jump):
                prev, cur = bodies[modes[i - 1]], body
                if (
                    isinstance(prev, StanceModel)
                    and isinstance(cur, StanceModel)
                    and (prev.side != cur.side or jump)
                ):
                    end = full.frame_placement(out[i - 1], full.foot_frame(prev.swing_side))
                    offset = np.array([end.translation[0], end.translation[1], 0.0])
                if modes[i] != modes[i - 1] or isinstance(cur, StanceModel):
                    supports.append(float(t[i]))
            if full.spec.base == "free_flyer":
                qi[:3] += offset
            out[i] = qi
        robot = robot_of(next(iter(bodies.values())))
        slope = robot.slope if isinstance(robot, RobotModel) else 0.0
        # a planar or spatial floating model is a compliant ground's (rotto_dyn.compliant,
        # rotto_dyn.contact3d)
        from rotto_dyn.contact3d import SpatialFloating

        compliant = any(isinstance(b, (PlanarFloating, SpatialFloating)) for b in bodies.values())
        return cls(full, t, out, label=label, supports=supports, slope=slope, compliant=compliant)


# ---------------------------------------------------------------- helpers
_FULL: dict[str, RobotModel] = {}


def full_model(name: str) -> RobotModel:
    """The full model of a robot by name (:func:`rotto_dyn.load_robot`), loaded once."""
    if name not in _FULL:
        _FULL[name] = load_robot(name).full()
    return _FULL[name]


def _shown_robot(body: MultiBody) -> RobotModel:
    robot = robot_of(body)
    if not isinstance(robot, RobotModel):
        raise ViewerError(f"cannot show {body.name}: it is not built from a URDF")
    return robot
