"""Simulation logs on disk (HDF5), so a run can be shown, exported or analysed later.

One file holds one :class:`~rotto_dyn.hybrid.SimLog` with what is needed to rebuild its
models: the robots themselves (each one's spec and URDF text, in the group ``robots``, so a
log opened where the robot's files are not still shows and plays), and for each mode which
robot, the stance side (empty for a fixed-base model) and the pivot's axes. Like a gait file
it records the parameters' hash, the package version and when it was written; it is written
atomically (a temporary file renamed into place), so a failed write leaves nothing behind.
Files of format 1 name a bundled robot instead; they still load.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from collections.abc import Callable, Collection, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from rotto_dyn.bodies import robot_of
from rotto_dyn.compliant import PlanarFloating, planar_floating
from rotto_dyn.errors import LogFileError, RottoError
from rotto_dyn.files import check_output, package_version, temporary_beside
from rotto_dyn.hybrid import Event, SimLog
from rotto_dyn.model import RobotModel, load_model
from rotto_dyn.multibody import MultiBody
from rotto_dyn.spec import RobotSpec
from rotto_dyn.stance import StanceModel

FORMAT = "rotto.simlog"
#: 1: each mode's robot by name; 2: the robots embedded
FORMAT_VERSION = 2
_ARRAYS = {
    "t": "s",
    "q": "rad or m",
    "v": "rad/s or m/s",
    "tau": "N m or N",
    "z": "",
    "energy": "J",
}


@dataclass(frozen=True)
class ModeBody:
    """How to rebuild one mode's model."""

    model: str
    side: str
    """stance side, ``""`` for a fixed-base model"""
    locked: dict[str, float]
    base: str = ""
    """``""``, or ``planar_frontal`` / ``planar_sagittal`` for a model on compliant ground
    (:func:`rotto_dyn.compliant.planar_floating`), ``spatial`` for one free in space
    (:func:`rotto_dyn.contact3d.spatial_floating`)"""
    slope: float = 0.0
    """the ground's inclination [rad] (:meth:`RobotModel.on_slope`)"""
    robot: str = ""
    """the key of the mode's robot in the file's ``robots`` group (empty in format 1)"""
    pivot: tuple[str, ...] | list[str] = ()
    """the stance pivot's axes of a point foot"""

    @classmethod
    def of(cls, body: MultiBody, key: str = "") -> ModeBody:
        robot = robot_of(body)
        if not isinstance(robot, RobotModel):
            raise LogFileError(
                f"cannot save a log of {body.name}: only models built from a URDF (a "
                "RobotModel, its stance models or its planar- or spatial-floating models) can be "
                "rebuilt "
                "from a file"
            )
        name = robot.name
        side = body.side if isinstance(body, StanceModel) else ""
        pivot = list(body.pivot_axes) if isinstance(body, StanceModel) else []
        base = f"planar_{body.plane}" if isinstance(body, PlanarFloating) else ""
        from rotto_dyn.contact3d import SpatialFloating

        if isinstance(body, SpatialFloating):
            base = "spatial"
        return cls(name, side, dict(robot.locked), base, robot.slope, key, pivot)

    def build(self, robots: Mapping[str, RobotModel] | None = None) -> MultiBody:
        if self.robot:
            if robots is None or self.robot not in robots:
                raise LogFileError(f"the log has no robot {self.robot!r} for its mode")
            robot = robots[self.robot]
        else:  # format 1: a bundled robot by name
            robot = load_model(self.model, slope=self.slope)
            if self.locked:
                robot = robot.locked_variant(self.locked)
        if self.base == "spatial":
            from rotto_dyn.contact3d import spatial_floating

            return spatial_floating(robot)
        if self.base:
            plane = self.base.removeprefix("planar_")
            if plane not in ("frontal", "sagittal"):
                raise LogFileError(f"unknown base {self.base!r} in a log file")
            return planar_floating(robot, plane)  # type: ignore[arg-type]
        if not self.side:
            return robot
        return robot.stance(self.side, pivot=tuple(self.pivot) or None)  # type: ignore[arg-type]


@dataclass
class SavedLog:
    """A log read back: the log, its modes' models and what was recorded with it."""

    log: SimLog
    bodies: dict[str, MultiBody]
    meta: dict[str, Any]

    @property
    def model(self) -> str:
        return str(self.meta["modes"][self.log.mode[0]]["model"])


class LogWriter:
    """A simulation log written as it is made: :meth:`append` adds the samples of each piece
    of a run to a temporary file beside ``path`` (so a run of hours holds none of them in
    memory), :meth:`close` completes it -- the models of its modes, its events, status and
    metrics -- and renames it into place; :meth:`discard`, or leaving a ``with`` block on
    an exception, removes it and leaves ``path`` as it was. :func:`save_log` is one append
    and the close.

    An existing file at ``path`` is replaced only if it is a simulation log itself
    (``replaces``: the formats of extra groups it may hold and still be replaced), checked
    before anything is written.

    Raises:
        OutputError: ``path`` cannot be written, or holds a file of another kind.
    """

    def __init__(
        self,
        path: str | Path,
        name: str = "",
        bodies: Mapping[str, MultiBody] | None = None,
        replaces: Collection[str] = (),
    ) -> None:
        self.path = check_output(path, FORMAT, replaces)
        self.name = name
        self.bodies: dict[str, MultiBody] = dict(bodies or {})
        self.modes: list[str] = []
        """the modes in the order they first occur (the ``mode`` dataset indexes them)"""
        self.events: list[Event] = []
        self.samples = 0
        """the samples appended (an append interrupted half-way is not counted: the file
        ends at the piece before)"""
        self.last_t = -np.inf
        """the time of the last sample appended [s]"""
        self._tmp: Path | None = None
        self._file: h5py.File | None = None

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, kind: object, exc: object, tb: object) -> None:
        if exc is not None:
            self.discard()

    def append(self, log: SimLog) -> None:
        """Add the samples and events of ``log`` (the next piece of the run: its samples after
        those appended so far) and the models of its modes (those given to the writer
        first)."""
        if self._file is None:
            self._tmp = temporary_beside(self.path)
            self._file = h5py.File(self._tmp, "w")
            for key, unit in _ARRAYS.items():
                cols = np.asarray(getattr(log, key)).shape[1:]
                self._file.create_dataset(
                    key,
                    shape=(0, *cols),
                    maxshape=(None,) * (1 + len(cols)),
                    chunks=(4096, *(max(c, 1) for c in cols)),
                    dtype=float,
                    compression="gzip",
                )
                self._file[key].attrs["unit"] = unit
            self._file.create_dataset(
                "mode", shape=(0,), maxshape=(None,), chunks=(4096,), dtype=np.int32
            )
        f, n, k = self._file, self.samples, int(log.t.size)
        for m in dict.fromkeys(log.mode):
            if m not in self.modes:
                self.modes.append(m)
        for key in (*_ARRAYS, "mode"):
            data = (
                np.array([self.modes.index(m) for m in log.mode], dtype=np.int32)
                if key == "mode"
                else np.asarray(getattr(log, key), float)
            )
            f[key].resize(n + k, axis=0)
            f[key][n : n + k] = data
        for m, b in log.bodies.items():
            self.bodies.setdefault(m, b)
        self.events.extend(log.events)
        self.samples = n + k
        if k:
            self.last_t = float(log.t[-1])

    def close(
        self,
        status: str,
        message: str,
        wall_s: float = 0.0,
        rhs_evals: int = 0,
        metrics: Mapping[str, Any] | None = None,
        extras: Mapping[str, Any] | None = None,
        extra: Callable[[h5py.File], None] | None = None,
    ) -> Path:
        """Complete the file and rename it into place; ``extra(file)`` may add groups (an
        orbit's data) before the rename.

        Raises:
            LogFileError: no sample was appended, or the log's models cannot be recorded.
        """
        try:
            if self._file is None:
                raise LogFileError(f"no samples to write to {self.path}")
            missing = sorted(set(self.modes) - set(self.bodies))
            if missing:
                raise LogFileError(f"no model given for the log's modes {missing}")
            bodies = {m: self.bodies[m] for m in self.modes}
            robots, keys = _robot_keys(bodies)
            modes = {m: ModeBody.of(b, keys[m]).__dict__ for m, b in bodies.items()}
            f = self._file
            for key in (*_ARRAYS, "mode"):  # an append interrupted half-way is dropped
                f[key].resize(self.samples, axis=0)
            events = [e for e in self.events if e.t <= self.last_t]
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["name"] = self.name
            f.attrs["status"] = status
            f.attrs["message"] = message
            f.attrs["wall_s"] = wall_s
            f.attrs["rhs_evals"] = rhs_evals
            f.attrs["modes"] = json.dumps(modes)
            f.attrs["mode_names"] = json.dumps(self.modes)
            f.attrs["parameters_hash"] = json.dumps(
                {m: _robot(b).parameters_hash for m, b in bodies.items()}
            )
            f.attrs["events"] = json.dumps([e.__dict__ for e in events])
            f.attrs["metrics"] = json.dumps(dict(metrics or {}), default=_jsonable)
            f.attrs["extras"] = json.dumps(dict(extras or {}), default=_jsonable)
            f.attrs["package_version"] = package_version()
            f.attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
            _write_robots(f.create_group("robots"), robots)
            if extra is not None:
                extra(f)
            f.close()
            self._file = None
            assert self._tmp is not None
            os.replace(self._tmp, self.path)
            self._tmp = None
        except BaseException:
            self.discard()
            raise
        return self.path

    def discard(self) -> None:
        """Remove the temporary file (``path`` is left as it was)."""
        if self._file is not None:
            self._file.close()
            self._file = None
        if self._tmp is not None:
            self._tmp.unlink(missing_ok=True)
            self._tmp = None


def save_log(
    path: str | Path,
    log: SimLog,
    bodies: Mapping[str, MultiBody] | None = None,
    name: str = "",
    metrics: Mapping[str, Any] | None = None,
    extra: Callable[[h5py.File], None] | None = None,
    replaces: Collection[str] = (),
) -> Path:
    """Write ``log`` with the models of its modes (``bodies``: mode name -> model; by
    default those :func:`~rotto_dyn.hybrid.simulate` recorded in the log), atomically
    (:class:`LogWriter`). An existing file at ``path`` is replaced only if it is a
    simulation log itself. ``extra(file)`` may add groups (an orbit's data) inside the same
    atomic write; ``replaces`` names the formats of such groups that an existing file may
    hold and still be replaced.

    Raises:
        OutputError: ``path`` cannot be written, or holds a file of another kind.
        LogFileError: the log's models cannot be recorded.
    """
    writer = LogWriter(path, name, bodies if bodies is not None else log.bodies, replaces)
    with writer:
        writer.append(log)
        return writer.close(
            log.status, log.message, log.wall_s, log.rhs_evals, metrics, log.extras, extra
        )


def _robot(body: MultiBody) -> RobotModel:
    robot = robot_of(body)
    if not isinstance(robot, RobotModel):
        raise LogFileError(f"{body.name} is not built from a URDF")
    return robot


def _robot_keys(
    bodies: Mapping[str, MultiBody],
) -> tuple[dict[str, RobotModel], dict[str, str]]:
    """The robots the modes' bodies are built from, each once under a key ``robot_<k>``,
    and each mode's key."""
    robots: dict[str, RobotModel] = {}
    keys = {}
    for m, b in bodies.items():
        robot = _robot(b)
        key = next((k for k, r in robots.items() if r is robot), f"robot_{len(robots)}")
        robots[key] = robot
        keys[m] = key
    return robots, keys


def _write_robots(group: h5py.Group, robots: Mapping[str, RobotModel]) -> None:
    """Each robot as a subgroup: its spec and its URDF text (gzipped bytes)."""
    for key, robot in robots.items():
        r = group.create_group(key)
        r.attrs["spec"] = json.dumps(robot.spec.as_dict(), sort_keys=True)
        raw = np.frombuffer(robot.urdf_text.encode(), dtype=np.uint8)
        r.create_dataset("urdf", data=raw, compression="gzip", compression_opts=9)


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return str(x)


def is_log_file(path: str | Path) -> bool:
    try:
        with h5py.File(path, "r") as f:
            return bool(f.attrs.get("format") == FORMAT)
    except (OSError, ValueError):
        return False


def load_log(path: str | Path) -> SavedLog:
    """Read a file written by :func:`save_log` and rebuild its models.

    Raises:
        LogFileError: not a readable simulation-log file, a newer format, or a model whose
            parameters changed since the run.
    """
    path = Path(path)
    with h5py.File(_readable(path), "r") as f:
        meta, bodies = _header(f, path)
        arrays = {k: f[k][()] for k in (*_ARRAYS, "mode")}
    return SavedLog(_log(arrays, meta, bodies, meta["events"]), bodies, meta)


def log_header(path: str | Path) -> tuple[dict[str, Any], int]:
    """What a log file records (:attr:`SavedLog.meta`) and its number of samples, without
    reading the samples or rebuilding its models.

    Raises:
        LogFileError: not a readable simulation-log file, or a newer format.
    """
    path = Path(path)
    with h5py.File(_readable(path), "r") as f:
        return _attrs(f, path), int(f["t"].shape[0])


def log_pieces(path: str | Path, samples: int = 4096) -> Iterator[SavedLog]:
    """A log file read in consecutive pieces of about ``samples`` samples each (never split
    between two samples of one instant, the two sides of an impact), each with the events
    in its span, so that a log of hours is gone through at the memory of a piece.

    Raises:
        LogFileError: as :func:`load_log`.
    """
    path = Path(path)
    with h5py.File(_readable(path), "r") as f:
        meta, bodies = _header(f, path)
        n = int(f["t"].shape[0])
        events = [Event(**e) for e in meta["events"]]
        a, before = 0, -np.inf
        while a < n:
            b = min(a + samples, n)
            while b < n and f["t"][b] == f["t"][b - 1]:
                b += 1
            arrays = {k: f[k][a:b] for k in (*_ARRAYS, "mode")}
            t1 = float(arrays["t"][-1])
            span = [e for e in events if before < e.t <= t1]
            log = _log(arrays, meta, bodies, [])
            log.events = span
            if b < n:
                log.status, log.message = "completed", "part of the log"
            yield SavedLog(log, bodies, meta)
            a, before = b, t1


def _readable(path: Path) -> Path:
    if not is_log_file(path):
        raise LogFileError(f"{path} is not a rotto simulation log (format {FORMAT})")
    return path


def _attrs(f: h5py.File, path: Path) -> dict[str, Any]:
    found = int(f.attrs["format_version"])
    if found > FORMAT_VERSION:
        raise LogFileError(
            f"{path} has log format version {found}; this rotto reads up to "
            f"{FORMAT_VERSION}: upgrade rotto"
        )
    meta = {k: f.attrs[k] for k in f.attrs}
    if "extras" not in meta:  # files written before 0.2 call it "info"
        meta["extras"] = meta.pop("info", "{}")
    for key in ("modes", "mode_names", "parameters_hash", "events", "metrics", "extras"):
        meta[key] = json.loads(meta[key])
    return meta


def _header(f: h5py.File, path: Path) -> tuple[dict[str, Any], dict[str, MultiBody]]:
    """The file's attributes and its modes' models, rebuilt and checked against their
    parameters' hashes."""
    meta = _attrs(f, path)
    embedded = {
        key: (str(g.attrs["spec"]), bytes(g["urdf"][()]).decode())
        for key, g in (f["robots"].items() if "robots" in f else [])
    }
    robots = {}
    for key, (spec_json, text) in embedded.items():
        try:
            spec = RobotSpec.from_dict(json.loads(spec_json), f"{path}: robot {key}")
            robots[key] = RobotModel(spec, text=text)
        except RottoError as exc:
            raise LogFileError(f"{path}: its robot {key!r} does not load: {exc}") from None
    bodies: dict[str, MultiBody] = {}
    for m, spec in meta["modes"].items():
        body = ModeBody(
            spec["model"],
            spec["side"],
            spec["locked"],
            spec.get("base", ""),
            float(spec.get("slope", 0.0)),
            spec.get("robot", ""),
            tuple(spec.get("pivot", ())),
        ).build(robots)
        robot = _robot(body)
        if robot.parameters_hash != meta["parameters_hash"][m]:
            why = "the file was altered" if spec.get("robot") else "its URDF changed since"
            raise LogFileError(
                f"{path}: mode {m!r} was simulated on {spec['model']} with parameters hash "
                f"{meta['parameters_hash'][m]}, but the model rebuilt has "
                f"{robot.parameters_hash}: {why}"
            )
        bodies[m] = body
    return meta, bodies


def _log(
    arrays: Mapping[str, Any],
    meta: Mapping[str, Any],
    bodies: dict[str, MultiBody],
    events: list[Any],
) -> SimLog:
    names = meta["mode_names"]
    return SimLog(
        t=arrays["t"],
        q=arrays["q"],
        v=arrays["v"],
        tau=arrays["tau"],
        z=arrays["z"],
        energy=arrays["energy"],
        mode=[names[i] for i in arrays["mode"]],
        events=[e if isinstance(e, Event) else Event(**e) for e in events],
        status=str(meta["status"]),  # type: ignore[arg-type]
        message=str(meta["message"]),
        wall_s=float(meta["wall_s"]),
        rhs_evals=int(meta["rhs_evals"]),
        extras=meta["extras"],
        bodies=bodies,
    )
