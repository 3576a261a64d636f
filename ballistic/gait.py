"""A solved ballistic step, replayed on a time grid, with what proves it and where it came from.

:meth:`Gait.from_solution` integrates the zero-torque flow from a converged
:class:`~ballistic.problem.BVPResult` (section 5.2.1) with the solver's integrator
settings and samples ``q, v``, the total energy ``H``, the centre of mass and the swing
foot. Four checks prove the samples are a ballistic step, each able to fail:

* :attr:`Gait.replay_residual`: the replay from ``v(0)`` alone meets the boundary
  conditions (same integrator as the solver: it proves the solution was not lost between
  solver and file, not that the integrator is right);
* :meth:`Gait.replay_deviation`: an independent replay from the sampled ``q(0), v(0)``
  (:func:`replay_deviation`: another integrator on another dynamics algorithm) stays on the
  samples;

A step too unstable for one shot (the replay from ``v(0)`` amplifies the rounding of
``v(0)`` past the tolerance) can still be kept when it was solved by multiple shooting:
``from_solution(..., replay="auto")`` then replays each segment from its node, and
:attr:`Gait.restarts` lists the samples where a segment starts. Both checks above restart
there: the boundary residual includes the node defects, and the independent replay restarts
from the samples at the nodes.
* :meth:`Gait.max_torque`: the torque the sampled ``q(t)`` needs (:func:`required_torque`:
  finite differences of ``q`` and inverse dynamics) is zero up to the differencing error;
* :meth:`Gait.energy_drift`: ``H`` is conserved.

Format version 1 stored ``RNEA(q, v, ABA(q, v, 0))``, zero by construction whatever
``q, v`` are; version 2 stores :attr:`Gait.required_torque` and the replay deviations
instead; version 3 adds :attr:`Gait.restarts`. Version-1 files still load: both are
computed from their samples then.

Files are HDF5, one self-describing group per gait: scalars and strings as attributes,
dicts and name lists as JSON attributes, arrays as datasets carrying ``unit`` and
``columns`` attributes. Writes go to a temporary file in the same folder that replaces the
target only once complete, so an error never leaves a half-written file.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, fields, replace
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal, cast

import h5py
import numpy as np

from ballistic.budget import Budget
from ballistic.errors import GaitError, IntegrationError
from ballistic.flow import ZeroTorqueFlow
from ballistic.problem import RESIDUAL_TOL, BVPResult, StepProblem
from ballistic.replay import REPLAY_METHOD as REPLAY_METHOD
from ballistic.replay import REPLAY_TOL as REPLAY_TOL
from ballistic.replay import measure, replay_solution
from ballistic.replay import replay_deviation as replay_deviation
from ballistic.replay import required_torque as required_torque
from rotto_dyn.errors import RottoError
from rotto_dyn.files import check_output, package_version, temporary_beside
from rotto_dyn.model import SIDES, RobotModel, Side, load_model
from rotto_dyn.multibody import Array
from rotto_dyn.spec import RobotSpec
from rotto_dyn.stance import StanceModel

#: the ``format`` attribute of a gait group, and the layout version this module writes
#: (2: ``required_torque`` and the replay deviations replace version 1's ``torque``;
#: 3: ``restarts``, the samples where a segment of a multiple-shooting replay starts;
#: 4: the robot itself, its spec and URDF text, and the stance pivot's axes)
FORMAT = "rotto.gait"
FORMAT_VERSION = 4

#: array fields -> unit (the ``unit`` attribute of their datasets)
_ARRAYS: dict[str, str] = {
    "t": "s",
    "q": "rad",
    "v": "rad/s",
    "energy": "J",
    "com": "m",
    "swing_foot": "m",
    "required_torque": "N m",
}
_JOINT_COLUMNS = ("q", "v", "required_torque")
_XYZ_COLUMNS = ("com", "swing_foot")
#: ``description`` attributes of datasets whose rows are not the times ``t``
_DESCRIPTIONS = {
    "required_torque": "RNEA(q, dq/dt, d2q/dt2) at t[1:-1], derivatives by three-point "
    "finite differences of q on t (central differences on an equally spaced t)",
}
_JSON = ("locked", "joint_names", "settings", "extras", "restarts", "robot_spec", "pivot")
#: the URDF text's dataset: UTF-8 bytes, gzip-compressed (a robot's URDF is 10-200 kB)
_URDF = "urdf"
_SCALARS: dict[str, type] = {
    "name": str,
    "model": str,
    "parameters_hash": str,
    "stance_side": str,
    "T": float,
    "residual_norm": float,
    "replay_residual": float,
    "replay_deviation_q": float,
    "replay_deviation_v": float,
    "converged": bool,
    "solver": str,
    "package_version": str,
    "created": str,
}


@dataclass(frozen=True, eq=False)
class Gait:
    """One ballistic step of a stance model, sampled on ``t`` (arrays are read-only).

    Equality compares every field, arrays element by element (exactly).
    """

    name: str
    """default HDF5 group name"""
    model: str
    """bundled robot name (:func:`rotto_dyn.model.load_model`), e.g. ``"five_link"``"""
    parameters_hash: str
    """:attr:`RobotModel.parameters_hash` of the robot the gait was solved on"""
    stance_side: Side
    locked: dict[str, float]
    """joints locked in the stance model's floating variant [rad or m]"""
    joint_names: list[str]
    """stance-model joint order of the columns of ``q``, ``v``, ``required_torque``"""
    T: float
    """step time [s]"""
    t: Array
    """sample times [s], ``(N,)`` from 0 to ``T``"""
    q: Array
    """configurations [rad], ``(N, n)``"""
    v: Array
    """velocities [rad/s], ``(N, n)``"""
    energy: Array
    """total energy ``H = T + V`` [J], ``(N,)``"""
    com: Array
    """centre of mass [m] in the stance model's world frame, ``(N, 3)``"""
    swing_foot: Array
    """swing-foot frame origin [m] in the stance model's world frame, ``(N, 3)``"""
    required_torque: Array
    """torques the sampled ``q(t)`` needs [N m], ``(N - 2, n)`` at the interior samples
    ``t[1:-1]`` (:func:`required_torque`): O(h^2) in the sample spacing ``h`` for a
    ballistic gait, the applied torque for any other motion"""
    residual_norm: float
    """the solver's max |residual| [rad] (multiple shooting: node defects included)"""
    replay_residual: float
    """max |boundary residual| [rad] of this replay, integrated from ``v(0)`` alone (with
    several :attr:`restarts`: segment by segment from the multiple-shooting nodes, the node
    defects included)"""
    replay_deviation_q: float
    """max |q - q_replay| [rad] over the samples, ``q_replay`` the independent zero-torque
    replay from the sampled ``q(0), v(0)`` (:func:`replay_deviation`; restarted from the
    samples at :attr:`restarts`); inf if it failed"""
    replay_deviation_v: float
    """max |v - v_replay| [rad/s], likewise"""
    converged: bool
    solver: str
    settings: dict[str, Any]
    """the solver's settings (integrator tolerances, method, ...)"""
    package_version: str
    created: str
    """UTC time of creation, ISO 8601"""
    extras: dict[str, Any] = field(default_factory=dict)
    """anything JSON-serialisable the caller wants to keep (stage name, ...)"""
    restarts: list[int] = field(default_factory=lambda: [0])
    """sample indices where the replay starts: ``[0]`` for one shot from ``v(0)``, else
    ``[0, i_1, ...]`` with ``t[i_k]`` the start of multiple-shooting segment ``k`` (the
    samples there are the node states)"""
    robot_spec: dict[str, Any] = field(default_factory=dict)
    """the robot's spec (:meth:`rotto_dyn.spec.RobotSpec.as_dict`, its locks included):
    with :attr:`urdf_text`, the gait's robot, whatever files exist where it is read"""
    urdf_text: str = ""
    """the robot's URDF (empty in files of format 3 and older: their robot is the bundled
    one of that name)"""
    pivot: list[str] = field(default_factory=list)
    """the stance pivot's axes of a point foot (empty for a flat foot)"""

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        N = np.size(self.t) if np.ndim(self.t) == 1 else -1
        shapes = {
            "t": (N,),
            "q": (N, n),
            "v": (N, n),
            "energy": (N,),
            "com": (N, 3),
            "swing_foot": (N, 3),
            "required_torque": (N - 2, n),
        }
        for key, shape in shapes.items():
            value = np.array(getattr(self, key), dtype=float)
            if value.shape != shape or N < 3:
                raise GaitError(
                    f"gait {self.name!r}: {key} has shape {value.shape}, expected {shape} "
                    f"({n} joints, N = len(t) >= 3 samples)"
                )
            value.setflags(write=False)
            object.__setattr__(self, key, value)
        if self.stance_side not in SIDES:
            raise GaitError(f"gait {self.name!r}: stance side {self.stance_side!r} not in {SIDES}")
        r = [int(i) for i in self.restarts]
        if (
            not r
            or r[0] != 0
            or any(b <= a for a, b in zip(r, r[1:], strict=False))
            or r[-1] >= N - 1
        ):
            raise GaitError(
                f"gait {self.name!r}: restarts {self.restarts} must rise from 0 and stay below "
                f"the last sample {N - 1}"
            )
        object.__setattr__(self, "restarts", r)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_solution(
        cls,
        problem: StepProblem,
        result: BVPResult,
        samples: int = 201,
        name: str | None = None,
        allow_unconverged: bool = False,
        extras: dict[str, Any] | None = None,
        replay: Literal["single", "auto", "segments"] = "single",
        budget: Budget | None = None,
    ) -> Gait:
        """Replay a solved step problem on ``samples`` equally spaced times.

        Args:
            problem: the step problem; its body must be a :class:`StanceModel`.
            result: its solution; ``result.settings`` gives the integrator's ``rtol``,
                ``atol``, ``method`` and the tolerance ``tol`` [rad] the replay must meet.
            samples: number of time samples, ends included (>= 3); the error of
                :attr:`required_torque` falls as ``1 / samples^2``. With a segmented
                replay it is raised to the next ``k N + 1`` (``N`` segments), so that the
                nodes are samples.
            name: group name for :meth:`save` (default ``<model>_<side>_T<T>``).
            allow_unconverged: keep an unconverged result (or a replay that misses the
                boundary conditions) instead of raising.
            extras: JSON-serialisable metadata to keep (stage name, ...).
            replay: ``"single"``: one shot from ``v(0)``; ``"auto"``: that, and when it
                misses a multiple-shooting solution, segment by segment from the nodes
                (:attr:`restarts`); ``"segments"``: a multiple-shooting solution always
                segment by segment (a step that one shot barely replays can still leave the
                independent replay far off: the error of ``v(0)`` grows over all of ``T``).
            budget: the wall-clock budget of the solve the gait is part of: the replays
                stop when it is spent (:class:`~ballistic.errors.SolveTimeoutError`).

        Raises:
            GaitError: the result did not converge, or the replay misses the boundary
                conditions by more than ``tol`` (one shot: the step is too unstable to be
                replayed from ``v(0)``), unless ``allow_unconverged``.
        """
        body = _stance_of(problem)
        if samples < 3:
            raise GaitError(
                f"samples = {samples}: a gait needs at least 3 samples (its required torque "
                "is a central difference at the interior ones)"
            )
        if not result.converged and not allow_unconverged:
            raise GaitError(
                f"{result.solver} did not converge on {body.name} (residual "
                f"{result.residual_norm:.3g} rad: {result.message}); solve again from a "
                "better guess, or pass allow_unconverged=True to keep it anyway"
            )
        s = result.settings
        tol = float(s.get("tol", RESIDUAL_TOL))
        shot = replay_solution(problem, result, replay, tol, budget)
        if result.converged and shot.residual > tol and not allow_unconverged:
            how = "from v(0)" if len(shot.starts) == 1 else f"by {len(shot.starts)} segments"
            raise GaitError(
                f"the replay of {result.solver}'s solution {how} misses the boundary "
                f"conditions by {shot.residual:.3g} rad > tol = {tol:g}: the step is too "
                "unstable to replay by single shooting; tighten rtol, shorten T or solve by "
                "multiple shooting and replay='auto'"
            )
        t, x, restarts = shot.samples(samples)
        n, T = body.nv, shot.T
        return cls._of_samples(
            body,
            t,
            x[:, :n],
            x[:, n:],
            name=name or f"{body.floating.name}_{body.side}_T{T:.4g}",
            residual_norm=float(result.residual_norm),
            replay_residual=shot.residual,
            converged=bool(result.converged),
            solver=result.solver,
            settings=dict(s),
            extras=dict(extras or {})
            | ({} if len(restarts) == 1 else {"single_shot_residual": shot.single_miss}),
            restarts=restarts,
            budget=budget,
        )

    @classmethod
    def _of_samples(
        cls,
        body: StanceModel,
        t: Array,
        q: Array,
        v: Array,
        restarts: list[int],
        budget: Budget | None = None,
        **fields: Any,
    ) -> Gait:
        """The gait of samples ``t, q, v`` of ``body``: the robot's identity, the sampled
        energy, centre of mass and swing foot, and the measured checks
        (:func:`ballistic.replay.measure`) filled in; ``fields`` the rest (name, residuals,
        solver, ...)."""
        energy = np.array([body.total_energy(a, b) for a, b in zip(q, v, strict=True)])
        com = np.array([body.com(a) for a in q])
        swing = np.array([body.swing_foot_placement(a).translation for a in q])
        fl = body.floating
        return cls(
            model=fl.name,
            robot_spec=fl.spec.as_dict(),
            urdf_text=fl.urdf_text,
            pivot=list(body.pivot_axes),
            parameters_hash=fl.parameters_hash,
            stance_side=cast(Side, body.side),
            locked=dict(fl.locked),
            joint_names=list(body.coordinate_names),
            T=float(t[-1]),
            t=t,
            q=q,
            v=v,
            energy=energy,
            com=com,
            swing_foot=swing,
            **measure(body, t, q, v, restarts, budget),
            package_version=package_version(),
            created=datetime.now(UTC).isoformat(timespec="seconds"),
            restarts=list(restarts),
            **fields,
        )

    @classmethod
    def from_samples(
        cls,
        problem: StepProblem,
        t: Array,
        q: Array,
        v: Array,
        name: str,
        solver: str,
        restarts: Sequence[int] = (0,),
        extras: dict[str, Any] | None = None,
    ) -> Gait:
        """A gait of given samples of a motion between the problem's boundaries (an
        interpolated one, say), with its checks measured: :attr:`replay_residual` from
        zero-torque replays restarted at the samples ``restarts`` (the defects at the
        next restart and the boundary residual at ``T``), :attr:`required_torque` (the
        torque the motion needs) and the replay deviations. It is not a solution:
        ``converged`` is False and :attr:`residual_norm` is the replay residual.

        Raises:
            GaitError: not a stance model, or samples that do not fit.
        """
        body = _stance_of(problem)
        t, q, v = (np.asarray(x, float) for x in (t, q, v))
        n = body.nv
        flow = ZeroTorqueFlow(body)
        bounds = [*restarts, t.size - 1]
        worst = 0.0
        for first, last in zip(bounds, bounds[1:], strict=False):
            x0 = np.concatenate([q[first], v[first]])
            try:
                xT = flow.integrate(x0, float(t[last] - t[first])).xT
            except IntegrationError:
                worst = math.inf
                break
            if last < t.size - 1:
                gap = xT - np.concatenate([q[last], v[last]])
            else:
                gap = problem.residual_from(xT[:n], xT[n:], v[0])
            worst = max(worst, float(np.max(np.abs(gap))))
        return cls._of_samples(
            body,
            t,
            q,
            v,
            list(restarts),
            name=name,
            residual_norm=worst,
            replay_residual=worst,
            converged=False,
            solver=solver,
            settings={"rtol": flow.rtol, "atol": flow.atol, "method": flow.method},
            extras=dict(extras or {}),
        )

    # ------------------------------------------------------------------ checks
    def energy_drift(self) -> float:
        """``max |H - H0| / max(|H0|, 1 J)`` [-]: zero for an exact ballistic motion."""
        H0 = float(self.energy[0])
        return float(np.max(np.abs(self.energy - H0)) / max(abs(H0), 1.0))

    def max_torque(self) -> float:
        """``max |required_torque|`` [N m]: the largest torque the sampled ``q(t)`` needs,
        zero up to the differencing error O(:attr:`fd_step` ^ 2) for a ballistic gait."""
        return float(np.max(np.abs(self.required_torque)))

    @property
    def fd_step(self) -> float:
        """Largest sample spacing [s]: the step of the finite differences behind
        :attr:`required_torque`."""
        return float(np.max(np.diff(self.t)))

    def replay_deviation(self) -> tuple[float, float]:
        """``(max |q - q_replay| [rad], max |v - v_replay| [rad/s])`` of the independent
        replay (:func:`replay_deviation`), as measured when the gait was made."""
        return self.replay_deviation_q, self.replay_deviation_v

    def remeasure(self) -> Gait:
        """This gait with :attr:`required_torque` and the replay deviations computed anew
        from its samples ``t, q, v``, on the stance model rebuilt by :meth:`stance_model`:
        for a gait read from a file or made some other way.

        Raises:
            GaitError: as :meth:`stance_model`.
        """
        return replace(self, **measure(self.stance_model(), self.t, self.q, self.v, self.restarts))

    def robot(self) -> RobotModel:
        """The robot the gait was solved on (its variant with the gait's locks): rebuilt
        from the spec and URDF the file embeds; a file of format 3 or older names a bundled
        model, rebuilt if its parameters hash still matches.

        Raises:
            GaitError: an embedded robot that does not load, or an old file's bundled model
                whose URDF changed since (hash mismatch).
        """
        if self.urdf_text:
            robot = _embedded_robot(json.dumps(self.robot_spec, sort_keys=True), self.urdf_text)
            if robot.parameters_hash != self.parameters_hash:
                raise GaitError(
                    f"gait {self.name!r} records parameters hash {self.parameters_hash}, but "
                    f"the robot it embeds has {robot.parameters_hash}: the file was altered"
                )
            return robot
        robot = load_model(self.model)
        if robot.parameters_hash != self.parameters_hash:
            raise GaitError(
                f"gait {self.name!r} was solved on {self.model} with parameters hash "
                f"{self.parameters_hash}, but the current {self.model} has "
                f"{robot.parameters_hash}: its URDF changed; solve the gait again (or check out "
                "the parameters it was solved with)"
            )
        return robot.locked_variant(self.locked) if self.locked else robot

    def stance_model(self) -> StanceModel:
        """The stance model the gait was solved on (:meth:`robot` on the gait's stance foot,
        with its pivot).

        Raises:
            GaitError: as :meth:`robot`, or a rebuilt stance model without the gait's joints.
        """
        stance = self.robot().stance(self.stance_side, pivot=self.pivot or None)
        if stance.coordinate_names != self.joint_names:
            raise GaitError(
                f"gait {self.name!r} has joints {self.joint_names}, but the rebuilt stance "
                f"model {stance.name} has {stance.coordinate_names}"
            )
        return stance

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Gait):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            same = np.array_equal(a, b) if f.name in _ARRAYS else a == b
            if not same:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path, group: str | None = None, overwrite: bool = False) -> str:
        """Write the gait as the HDF5 group ``group`` (default :attr:`name`) of ``path``,
        keeping the file's other groups; returns the group name.

        Raises:
            GaitError: the group exists and not ``overwrite``, or a bad group name.
            OutputError: ``path`` cannot be written, or holds a file of another kind (a
                simulation log is never turned into a gait file).
        """
        group = group or self.name
        if not group or "/" in group or group == ".":
            raise GaitError(f"bad gait group name {group!r}: use a non-empty name without '/'")
        path = check_output(path, FORMAT)
        with _rewrite(path, drop=group) as (f, old):
            if group in old and not overwrite:
                raise GaitError(
                    f"{path} already has a group {group!r}; pass overwrite=True or another "
                    f"group name (its groups are {sorted(old)})"
                )
            self._write(f.create_group(group))
        return group

    def _write(self, g: h5py.Group) -> None:
        g.attrs["format"] = FORMAT
        g.attrs["format_version"] = FORMAT_VERSION
        for key in _SCALARS:
            g.attrs[key] = getattr(self, key)
        for key in _JSON:
            try:
                g.attrs[key] = json.dumps(getattr(self, key))
            except TypeError as exc:
                raise GaitError(
                    f"gait {self.name!r}: {key} is not JSON-serialisable: {exc}"
                ) from None
        if self.urdf_text:
            raw = np.frombuffer(self.urdf_text.encode(), dtype=np.uint8)
            u = g.create_dataset(_URDF, data=raw, compression="gzip", compression_opts=9)
            u.attrs["description"] = "the robot's URDF text, UTF-8 bytes"
        for key, unit in _ARRAYS.items():
            d = g.create_dataset(key, data=getattr(self, key))
            d.attrs["unit"] = unit
            if key in _JOINT_COLUMNS:
                d.attrs["columns"] = json.dumps(self.joint_names)
            elif key in _XYZ_COLUMNS:
                d.attrs["columns"] = json.dumps(["x", "y", "z"])
            if key in _DESCRIPTIONS:
                d.attrs["description"] = _DESCRIPTIONS[key]

    @classmethod
    def load(cls, path: str | Path, group: str | None = None) -> Gait:
        """Read a gait saved by :meth:`save`; ``group`` may be left out when the file holds
        one gait.

        A version-1 group (which stored the tautological ``torque``) loads with
        :attr:`required_torque` and the replay deviations computed from its samples, on
        the stance model rebuilt by :meth:`stance_model`.

        Raises:
            GaitError: unreadable file, no such group (the message lists the gaits there),
                a group written by a newer format version, or a version-1 group whose
                robot changed since (its checks cannot be computed: re-create it).
        """
        path = Path(path)
        if group is None:
            names = list_gaits(path)
            if len(names) != 1:
                raise GaitError(f"{path} holds {len(names)} gaits {names}; pass group= one of them")
            group = names[0]
        try:
            f = h5py.File(path, "r")
        except OSError as exc:
            raise GaitError(f"cannot read {path} as an HDF5 gait file: {exc}") from None
        with f:
            # one group looked up, not the file's every group listed (a library holds
            # hundreds): the list only for the message
            g = f.get(group) if "/" not in group else None
            if not isinstance(g, h5py.Group) or g.attrs.get("format") != FORMAT:
                raise GaitError(
                    f"{path} has no gait group {group!r}; its gaits are {list_gaits(path)}"
                )
            found = int(g.attrs["format_version"])
            if found > FORMAT_VERSION:
                raise GaitError(
                    f"{path}:{group} has gait format version {found}; this rotto reads up to "
                    f"{FORMAT_VERSION}: upgrade rotto"
                )
            # version 1 lacks the measured fields (and its "torque" is not read)
            values: dict[str, Any] = {
                k: kind(g.attrs[k]) for k, kind in _SCALARS.items() if k in g.attrs
            }
            values |= {k: json.loads(g.attrs[k]) for k in _JSON if k in g.attrs}
            values |= {k: g[k][()] for k in _ARRAYS if k in g}
            if _URDF in g:
                values["urdf_text"] = bytes(g[_URDF][()]).decode()
        return _from_version_1(values, f"{path}:{group}") if found == 1 else cls(**values)


def _stance_of(problem: StepProblem) -> StanceModel:
    """The problem's body, which a gait needs to be a stance model.

    Raises:
        GaitError: it is not one.
    """
    body = problem.body
    if not isinstance(body, StanceModel):
        raise GaitError(f"a gait is a step of a stance model; {body.name} is not one")
    return body


def _from_version_1(values: dict[str, Any], where: str) -> Gait:
    """The gait of a version-1 group's ``values``: its measured fields computed from its
    samples (version 1 stored ``torque = RNEA(q, v, ABA(q, v, 0))``, which proves nothing)."""
    N, n = values["q"].shape
    if N < 3:
        raise GaitError(
            f"{where} is a version-1 gait of {N} samples: too few for its required torque "
            "(central differences need 3); re-create it with this rotto"
        )
    gait = Gait(
        **values,
        required_torque=np.zeros((N - 2, n)),
        replay_deviation_q=math.nan,
        replay_deviation_v=math.nan,
    )
    try:
        return gait.remeasure()
    except GaitError as exc:
        raise GaitError(
            f"{where} is a version-1 gait, whose checks are computed when it is read, on its "
            f"robot; that failed: {exc}. Re-create the gait with this rotto"
        ) from None


@lru_cache(maxsize=16)
def _embedded_robot(spec_json: str, urdf_text: str) -> RobotModel:
    """The robot of a gait's embedded spec and URDF (built once per process)."""
    try:
        spec = RobotSpec.from_dict(json.loads(spec_json), "the gait's robot spec")
        return RobotModel(spec, text=urdf_text)
    except RottoError as exc:
        raise GaitError(f"the gait's embedded robot does not load: {exc}") from None


def list_gaits(path: str | Path) -> list[str]:
    """Names of the gait groups in an HDF5 file, in the file's order.

    Raises:
        GaitError: the file is missing or not HDF5.
    """
    try:
        with h5py.File(path, "r") as f:
            return [
                key
                for key, obj in f.items()
                if isinstance(obj, h5py.Group) and obj.attrs.get("format") == FORMAT
            ]
    except OSError as exc:
        raise GaitError(f"cannot read {path} as an HDF5 gait file: {exc}") from None


@contextmanager
def _rewrite(path: Path, drop: str) -> Iterator[tuple[h5py.File, list[str]]]:
    """Yield a new HDF5 file holding the top-level objects of ``path`` but ``drop``, and
    the names ``path`` held; on success the new file replaces ``path``.

    Copying into a fresh file (rather than editing in place) reclaims the space of an
    overwritten group and keeps ``path`` intact until the new file is complete.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_beside(path)
    try:
        with h5py.File(tmp, "w") as dst:
            old: list[str] = []
            if path.exists():
                try:
                    src = h5py.File(path, "r")
                except OSError as exc:
                    raise GaitError(f"cannot add a gait to {path}: not HDF5 ({exc})") from None
                with src:
                    shutil.copymode(path, tmp)
                    old = list(src)
                    for key, value in src.attrs.items():
                        dst.attrs[key] = value
                    for key in old:
                        if key != drop:
                            src.copy(src[key], dst, name=key)
            yield dst, old
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
