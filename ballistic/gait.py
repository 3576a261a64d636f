"""A solved ballistic step, replayed on a time grid, with what proves it and where it came from.

:meth:`Gait.from_solution` integrates the zero-torque flow from a converged
:class:`~ballistic.problem.BVPResult` (section 5.2.1) with the solver's integrator
settings and samples ``q, v``, the total energy ``H``, the centre of mass, the swing foot and
the replay torques ``tau = RNEA(q, v, ABA(q, v, 0))``. The physics checks are
:meth:`Gait.energy_drift` (``H`` is conserved along a ballistic motion) and
:attr:`Gait.replay_residual` (the replay from ``v(0)`` alone meets the boundary conditions).

Files are HDF5, one self-describing group per gait: scalars and strings as attributes,
dicts and name lists as JSON attributes, arrays as datasets carrying ``unit`` and
``columns`` attributes. Writes go to a temporary file in the same folder that replaces the
target only once complete, so an error never leaves a half-written file.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, fields
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, cast

import h5py
import numpy as np

from ballistic.errors import GaitError
from ballistic.flow import ZeroTorqueFlow
from ballistic.problem import RESIDUAL_TOL, BVPResult, StepProblem
from rotto_dyn.files import package_version, temporary_beside
from rotto_dyn.model import SIDES, Side, load_model
from rotto_dyn.multibody import Array
from rotto_dyn.stance import StanceModel

#: the ``format`` attribute of a gait group, and the layout version this module writes
FORMAT = "rotto.gait"
FORMAT_VERSION = 1

#: array fields -> unit (the ``unit`` attribute of their datasets)
_ARRAYS: dict[str, str] = {
    "t": "s",
    "q": "rad",
    "v": "rad/s",
    "energy": "J",
    "com": "m",
    "swing_foot": "m",
    "torque": "N m",
}
_JOINT_COLUMNS = ("q", "v", "torque")
_XYZ_COLUMNS = ("com", "swing_foot")
_JSON = ("locked", "joint_names", "settings", "extras")
_SCALARS: dict[str, type] = {
    "name": str,
    "model": str,
    "parameters_hash": str,
    "stance_side": str,
    "T": float,
    "residual_norm": float,
    "replay_residual": float,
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
    """stance-model joint order of the columns of ``q``, ``v``, ``torque``"""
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
    torque: Array
    """replay torques ``RNEA(q, v, ABA(q, v, 0))`` [N m], ``(N, n)``: zero up to rounding"""
    residual_norm: float
    """the solver's max |residual| [rad] (multiple shooting: node defects included)"""
    replay_residual: float
    """max |boundary residual| [rad] of this replay, integrated from ``v(0)`` alone"""
    converged: bool
    solver: str
    settings: dict[str, Any]
    """the solver's settings (integrator tolerances, method, ...)"""
    package_version: str
    created: str
    """UTC time of creation, ISO 8601"""
    extras: dict[str, Any] = field(default_factory=dict)
    """anything JSON-serialisable the caller wants to keep (stage name, ...)"""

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
            "torque": (N, n),
        }
        for key, shape in shapes.items():
            value = np.array(getattr(self, key), dtype=float)
            if value.shape != shape or N < 2:
                raise GaitError(
                    f"gait {self.name!r}: {key} has shape {value.shape}, expected {shape} "
                    f"({n} joints, N = len(t) >= 2 samples)"
                )
            value.setflags(write=False)
            object.__setattr__(self, key, value)
        if self.stance_side not in SIDES:
            raise GaitError(f"gait {self.name!r}: stance side {self.stance_side!r} not in {SIDES}")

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
    ) -> Gait:
        """Replay a solved step problem on ``samples`` equally spaced times.

        Args:
            problem: the step problem; its body must be a :class:`StanceModel`.
            result: its solution; ``result.settings`` gives the integrator's ``rtol``,
                ``atol``, ``method`` and the tolerance ``tol`` [rad] the replay must meet.
            samples: number of time samples, ends included.
            name: group name for :meth:`save` (default ``<model>_<side>_T<T>``).
            allow_unconverged: keep an unconverged result (or a replay that misses the
                boundary conditions) instead of raising.
            extras: JSON-serialisable metadata to keep (stage name, ...).

        Raises:
            GaitError: the result did not converge, or the replay from ``v(0)`` misses the
                boundary conditions by more than ``tol`` (the step is too unstable to be
                replayed by single shooting), unless ``allow_unconverged``.
        """
        body = problem.body
        if not isinstance(body, StanceModel):
            raise GaitError(f"a gait is a step of a stance model; {body.name} is not one")
        if samples < 2:
            raise GaitError(f"samples = {samples}: a gait needs at least 2 samples")
        if not result.converged and not allow_unconverged:
            raise GaitError(
                f"{result.solver} did not converge on {body.name} (residual "
                f"{result.residual_norm:.3g} rad: {result.message}); solve again from a "
                "better guess, or pass allow_unconverged=True to keep it anyway"
            )
        s = result.settings
        flow = ZeroTorqueFlow(
            body,
            rtol=float(s.get("rtol", 1e-12)),
            atol=float(s.get("atol", 1e-12)),
            method=str(s.get("method", "DOP853")),
        )
        n = body.nv
        T = float(result.T)
        v0 = np.asarray(result.v0, dtype=float)
        replay = flow.integrate(np.concatenate([problem.q0, v0]), T, dense=True)
        xT = replay.xT
        replay_residual = float(np.max(np.abs(problem.residual_from(xT[:n], xT[n:], v0))))
        tol = float(s.get("tol", RESIDUAL_TOL))
        if result.converged and replay_residual > tol and not allow_unconverged:
            raise GaitError(
                f"the replay of {result.solver}'s solution from v(0) misses the boundary "
                f"conditions by {replay_residual:.3g} rad > tol = {tol:g}: the step is too "
                "unstable to replay by single shooting; tighten rtol or shorten T"
            )
        assert replay.sol is not None
        t = np.linspace(0.0, T, samples)
        x = replay.sol(t).T
        q, v = x[:, :n], x[:, n:]
        zero = np.zeros(n)
        torque, energy, com, swing = (np.empty((samples, k)) for k in (n, 1, 3, 3))
        for i, (qi, vi) in enumerate(zip(q, v, strict=True)):
            torque[i] = body.rnea(qi, vi, body.aba(qi, vi, zero))
            energy[i] = body.total_energy(qi, vi)
            com[i] = body.com(qi)
            swing[i] = body.swing_foot_placement(qi).translation
        fl = body.floating
        return cls(
            name=name or f"{fl.name}_{body.side}_T{T:.4g}",
            model=fl.name,
            parameters_hash=fl.parameters_hash,
            stance_side=cast(Side, body.side),
            locked=dict(fl.locked),
            joint_names=list(body.joint_names),
            T=T,
            t=t,
            q=q,
            v=v,
            energy=energy[:, 0],
            com=com,
            swing_foot=swing,
            torque=torque,
            residual_norm=float(result.residual_norm),
            replay_residual=replay_residual,
            converged=bool(result.converged),
            solver=result.solver,
            settings=dict(s),
            package_version=package_version(),
            created=datetime.now(UTC).isoformat(timespec="seconds"),
            extras=dict(extras or {}),
        )

    # ------------------------------------------------------------------ checks
    def energy_drift(self) -> float:
        """``max |H - H0| / max(|H0|, 1 J)`` [-]: zero for an exact ballistic motion."""
        H0 = float(self.energy[0])
        return float(np.max(np.abs(self.energy - H0)) / max(abs(H0), 1.0))

    def max_torque(self) -> float:
        """Largest replay torque magnitude [N m]."""
        return float(np.max(np.abs(self.torque)))

    def stance_model(self) -> StanceModel:
        """The stance model the gait was solved on, rebuilt from the bundled robot.

        Raises:
            GaitError: the robot's parameters changed since (hash mismatch), or its stance
                model no longer has the gait's joints.
        """
        robot = load_model(self.model)
        if robot.parameters_hash != self.parameters_hash:
            raise GaitError(
                f"gait {self.name!r} was solved on {self.model} with parameters hash "
                f"{self.parameters_hash}, but the current {self.model} has "
                f"{robot.parameters_hash}: its URDF changed; solve the gait again (or check out "
                "the parameters it was solved with)"
            )
        stance = robot.stance(self.stance_side, lock=self.locked)
        if stance.joint_names != self.joint_names:
            raise GaitError(
                f"gait {self.name!r} has joints {self.joint_names}, but the rebuilt stance "
                f"model {stance.name} has {stance.joint_names}"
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
        """
        group = group or self.name
        if not group or "/" in group or group == ".":
            raise GaitError(f"bad gait group name {group!r}: use a non-empty name without '/'")
        path = Path(path)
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
        for key, unit in _ARRAYS.items():
            d = g.create_dataset(key, data=getattr(self, key))
            d.attrs["unit"] = unit
            if key in _JOINT_COLUMNS:
                d.attrs["columns"] = json.dumps(self.joint_names)
            elif key in _XYZ_COLUMNS:
                d.attrs["columns"] = json.dumps(["x", "y", "z"])

    @classmethod
    def load(cls, path: str | Path, group: str | None = None) -> Gait:
        """Read a gait saved by :meth:`save`; ``group`` may be left out when the file holds
        one gait.

        Raises:
            GaitError: unreadable file, no such group (the message lists the gaits there),
                or a group written by a newer format version.
        """
        path = Path(path)
        names = list_gaits(path)
        if group is None:
            if len(names) != 1:
                raise GaitError(f"{path} holds {len(names)} gaits {names}; pass group= one of them")
            group = names[0]
        if group not in names:
            raise GaitError(f"{path} has no gait group {group!r}; its gaits are {names}")
        with h5py.File(path, "r") as f:
            g = f[group]
            found = int(g.attrs["format_version"])
            if found > FORMAT_VERSION:
                raise GaitError(
                    f"{path}:{group} has gait format version {found}; this rotto reads up to "
                    f"{FORMAT_VERSION}: upgrade rotto"
                )
            values: dict[str, Any] = {k: kind(g.attrs[k]) for k, kind in _SCALARS.items()}
            values |= {k: json.loads(g.attrs[k]) for k in _JSON}
            values |= {k: g[k][()] for k in _ARRAYS}
        return cls(**values)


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
