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
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from rotto_dyn.bodies import robot_of
from rotto_dyn.compliant import PlanarFloating, planar_floating
from rotto_dyn.errors import LogFileError, RottoError
from rotto_dyn.files import atomic, check_output, package_version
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
    default those :func:`~rotto_dyn.hybrid.simulate` recorded in the log). An existing
    file at ``path`` is replaced only if it is a simulation log itself. ``extra(file)``
    may add groups (an orbit's data) inside the same atomic write; ``replaces`` names the
    formats of such groups that an existing file may hold and still be replaced.

    Raises:
        OutputError: ``path`` cannot be written, or holds a file of another kind.
        LogFileError: the log's models cannot be recorded.
    """
    path = check_output(path, FORMAT, replaces)
    bodies = dict(bodies if bodies is not None else log.bodies)
    missing = sorted(set(log.mode) - set(bodies))
    if missing:
        raise LogFileError(f"no model given for the log's modes {missing}")
    bodies = {m: bodies[m] for m in dict.fromkeys(log.mode)}
    robots: dict[str, RobotModel] = {}
    keys = {}
    for m, b in bodies.items():
        robot = _robot(b)
        key = next((k for k, r in robots.items() if r is robot), f"robot_{len(robots)}")
        robots[key] = robot
        keys[m] = key
    modes = {m: ModeBody.of(b, keys[m]).__dict__ for m, b in bodies.items()}
    hashes = {m: _robot(b).parameters_hash for m, b in bodies.items()}
    mode_names = sorted(set(log.mode))
    index = np.array([mode_names.index(m) for m in log.mode], dtype=np.int32)
    events = [e.__dict__ for e in log.events]
    with atomic(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["name"] = name
        f.attrs["status"] = log.status
        f.attrs["message"] = log.message
        f.attrs["wall_s"] = log.wall_s
        f.attrs["rhs_evals"] = log.rhs_evals
        f.attrs["modes"] = json.dumps(modes)
        f.attrs["mode_names"] = json.dumps(mode_names)
        f.attrs["parameters_hash"] = json.dumps(hashes)
        f.attrs["events"] = json.dumps(events)
        f.attrs["metrics"] = json.dumps(dict(metrics or {}), default=_jsonable)
        f.attrs["extras"] = json.dumps(log.extras, default=_jsonable)
        f.attrs["package_version"] = package_version()
        f.attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        for key, unit in _ARRAYS.items():
            f.create_dataset(key, data=np.asarray(getattr(log, key)), compression="gzip")
            f[key].attrs["unit"] = unit
        f.create_dataset("mode", data=index)
        group = f.create_group("robots")
        for key, robot in robots.items():
            r = group.create_group(key)
            r.attrs["spec"] = json.dumps(robot.spec.as_dict(), sort_keys=True)
            raw = np.frombuffer(robot.urdf_text.encode(), dtype=np.uint8)
            r.create_dataset("urdf", data=raw, compression="gzip", compression_opts=9)
        if extra is not None:
            extra(f)
    return path


def _robot(body: MultiBody) -> RobotModel:
    robot = robot_of(body)
    if not isinstance(robot, RobotModel):
        raise LogFileError(f"{body.name} is not built from a URDF")
    return robot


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
    if not is_log_file(path):
        raise LogFileError(f"{path} is not a rotto simulation log (format {FORMAT})")
    with h5py.File(path, "r") as f:
        found = int(f.attrs["format_version"])
        if found > FORMAT_VERSION:
            raise LogFileError(
                f"{path} has log format version {found}; this rotto reads up to "
                f"{FORMAT_VERSION}: upgrade rotto"
            )
        meta = {k: f.attrs[k] for k in f.attrs}
        arrays = {k: f[k][()] for k in _ARRAYS}
        index = f["mode"][()]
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
    if "extras" not in meta:  # files written before 0.2 call it "info"
        meta["extras"] = meta.pop("info", "{}")
    for key in ("modes", "mode_names", "parameters_hash", "events", "metrics", "extras"):
        meta[key] = json.loads(meta[key])
    names = meta["mode_names"]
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
    log = SimLog(
        t=arrays["t"],
        q=arrays["q"],
        v=arrays["v"],
        tau=arrays["tau"],
        z=arrays["z"],
        energy=arrays["energy"],
        mode=[names[i] for i in index],
        events=[Event(**e) for e in meta["events"]],
        status=str(meta["status"]),  # type: ignore[arg-type]
        message=str(meta["message"]),
        wall_s=float(meta["wall_s"]),
        rhs_evals=int(meta["rhs_evals"]),
        extras=meta["extras"],
        bodies=bodies,
    )
    return SavedLog(log, bodies, meta)
