"""Branch files: a family of orbits as it grows (HDF5, format ``rotto.branch``: every point
with its tangent and multipliers, the bifurcations located, the step size the next point
would take), written after each accepted point and read back to resume it."""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal, cast

import h5py
import numpy as np

from rotto_dyn.branch import Bifurcation, Branch, BranchPoint, OrbitContinuationSettings, Status
from rotto_dyn.files import atomic, package_version
from rotto_dyn.multibody import Array
from rotto_dyn.orbit import Floquet, OrbitError, StepSettings

BRANCH_FORMAT = "rotto.branch"
BRANCH_FORMAT_VERSION = 1
#: a value of a request (what the caller asked for, in its own terms)
Scalar = str | float | int | bool | None
#: ``running``: a checkpoint (the run was still going when it was written, or was killed);
#: ``interrupted``: stopped on purpose (Ctrl-C, SIGTERM); ``completed``/``failed``: the request
#: ran to its end (each branch's own status says how it ended)
FileStatus = Literal["running", "interrupted", "completed", "failed"]
RESUMABLE: tuple[FileStatus, ...] = ("running", "interrupted")


@dataclass(frozen=True)
class BranchRecord:
    """What a branch file was computed for: a rerun with an equal record resumes it."""

    model: str
    parameters_hash: str
    """:attr:`~rotto_dyn.model.RobotModel.parameters_hash` of the family's model"""
    parameter: str
    """the family's parameter with its unit, e.g. ``"slope [rad]"``"""
    request: Mapping[str, Scalar]
    """the request as its caller states it (``rotto orbit continue``: its options)"""
    settings: OrbitContinuationSettings
    step_settings: StepSettings

    def differences(self, other: BranchRecord) -> list[str]:
        """What differs from ``other`` (the file's record first), one phrase each."""
        out = []
        if self.model != other.model:
            out.append(f"model {self.model} in the file, {other.model} asked")
        if self.parameters_hash != other.parameters_hash:
            out.append(
                f"parameters hash {self.parameters_hash} in the file, {other.parameters_hash} "
                "now (the model changed since)"
            )
        if self.parameter != other.parameter:
            out.append(f"parameter {self.parameter} in the file, {other.parameter} asked")
        for key in dict.fromkeys([*self.request, *other.request]):
            a, b = self.request.get(key), other.request.get(key)
            if a != b:
                out.append(f"{key} {_shown(a)} in the file, {_shown(b)} asked")
        for what, mine, theirs in (
            ("setting", asdict(self.settings), asdict(other.settings)),
            ("step setting", asdict(self.step_settings), asdict(other.step_settings)),
        ):
            for key in mine:
                if mine[key] != theirs[key]:
                    out.append(f"{what} {key} {mine[key]!r} in the file, {theirs[key]!r} now")
        return out


def _shown(value: Scalar) -> str:
    if value is None or value is False:
        return "not given"
    return "given" if value is True else str(value)


@dataclass
class BranchFile:
    """A branch file read back (:func:`load_branches`)."""

    record: BranchRecord
    branches: list[tuple[str, Branch]]
    """each branch with its label (``"period 1"``, ``"period 2"``), in the order followed"""
    status: FileStatus
    message: str
    package_version: str
    created: str

    @property
    def resumable(self) -> bool:
        return self.status in RESUMABLE

    def branch(self, label: str) -> Branch | None:
        return next((br for name, br in self.branches if name == label), None)


def save_branches(
    path: str | Path,
    record: BranchRecord,
    branches: Sequence[tuple[str, Branch]],
    status: FileStatus,
    message: str,
) -> Path:
    """Write ``branches`` (labelled) to a branch file, atomically: a temporary file renamed
    over ``path``, so a write that is itself interrupted leaves the previous file. The
    caller claims ``path`` first (:func:`rotto_dyn.files.claim_output`)."""
    path = Path(path)
    with atomic(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = BRANCH_FORMAT
        f.attrs["format_version"] = BRANCH_FORMAT_VERSION
        f.attrs["status"] = status
        f.attrs["message"] = message
        f.attrs["model"] = record.model
        f.attrs["parameters_hash"] = record.parameters_hash
        f.attrs["parameter"] = record.parameter
        f.attrs["request"] = json.dumps(dict(record.request))
        f.attrs["settings"] = json.dumps(asdict(record.settings))
        f.attrs["step_settings"] = json.dumps(asdict(record.step_settings))
        f.attrs["package_version"] = package_version()
        f.attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        f.attrs["branches"] = len(branches)
        for k, (label, br) in enumerate(branches):
            _write_branch(f.create_group(f"branch_{k}"), label, br)
    return path


def _write_branch(g: h5py.Group, label: str, br: Branch) -> None:
    for key, value in (
        ("label", label),
        ("returns", br.returns),
        ("status", br.status),
        ("message", br.message),
        ("wall_s", br.wall_s),
        ("steps", br.steps),
        ("ds", br.ds),
        ("points", len(br.points)),
    ):
        g.attrs[key] = value
    pts = br.points
    if pts:
        for name, data, unit in (
            ("p", [pt.p for pt in pts], "the parameter's"),
            ("x", [pt.x for pt in pts], "rad, rad/s"),
            ("period", [pt.period for pt in pts], "s"),
            ("residual", [pt.residual for pt in pts], "rad, rad/s"),
            ("tangent", [pt.tangent for pt in pts], ""),
            ("multipliers", [pt.floquet.multipliers.astype(complex) for pt in pts], ""),
            ("vectors", [pt.floquet.vectors.astype(complex) for pt in pts], ""),
            ("flow_residual", [pt.floquet.flow_residual for pt in pts], ""),
        ):
            g.create_dataset(name, data=np.array(data))
            g[name].attrs["unit"] = unit
    bif = g.create_group("bifurcations")
    bif.attrs["kinds"] = json.dumps([b.kind for b in br.bifurcations])
    if br.bifurcations:
        for name, values in (
            ("p", [b.p for b in br.bifurcations]),
            ("x", [b.x for b in br.bifurcations]),
            ("period", [b.period for b in br.bifurcations]),
            ("multipliers", [b.multipliers.astype(complex) for b in br.bifurcations]),
            ("vector", [b.vector.astype(complex) for b in br.bifurcations]),
            ("test", [b.test for b in br.bifurcations]),
        ):
            bif.create_dataset(name, data=np.array(values))


def _as_computed(z: Array) -> Array:
    """A stored complex array as :func:`numpy.linalg.eig` returned it: real when every
    imaginary part is zero (eig returns a real array then, a complex one otherwise)."""
    return z.real.copy() if not np.any(z.imag) else z


def _read_branch(g: h5py.Group) -> tuple[str, Branch]:
    a = g.attrs
    n = int(a["points"])
    points = []
    if n:
        p, x, period, res, tangent = (g[k][()] for k in ("p", "x", "period", "residual", "tangent"))
        lam, vec, flow = (g[k][()] for k in ("multipliers", "vectors", "flow_residual"))
        for i in range(n):
            fq = Floquet(_as_computed(lam[i]), _as_computed(vec[i]), float(flow[i]))
            points.append(
                BranchPoint(float(p[i]), x[i], float(period[i]), fq, float(res[i]), tangent[i])
            )
    bifurcations = []
    b = g["bifurcations"]
    for i, kind in enumerate(json.loads(b.attrs["kinds"])):
        vector = b["vector"][i]
        bifurcations.append(
            Bifurcation(
                kind,
                float(b["p"][i]),
                b["x"][i],
                float(b["period"][i]),
                _as_computed(b["multipliers"][i]),
                vector if kind == "neimark_sacker" else vector.real.copy(),
                float(b["test"][i]),
            )
        )
    branch = Branch(
        returns=int(a["returns"]),
        points=points,
        bifurcations=bifurcations,
        status=cast(Status, str(a["status"])),
        message=str(a["message"]),
        wall_s=float(a["wall_s"]),
        steps=int(a["steps"]),
        ds=float(a["ds"]),
    )
    return str(a["label"]), branch


def load_branches(path: str | Path) -> BranchFile:
    """Read a file written by :func:`save_branches`: its points as they were computed (the
    same numbers, bit for bit), so that a resumed branch goes on exactly.

    Raises:
        OrbitError: not a readable branch file, or one of a newer format.
    """
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != BRANCH_FORMAT:
                raise OrbitError(f"{path} is not a rotto branch file (format {BRANCH_FORMAT})")
            found = int(f.attrs["format_version"])
            if found > BRANCH_FORMAT_VERSION:
                raise OrbitError(
                    f"{path} has branch format version {found}; this rotto reads up to "
                    f"{BRANCH_FORMAT_VERSION}: upgrade rotto"
                )
            a = f.attrs
            record = BranchRecord(
                model=str(a["model"]),
                parameters_hash=str(a["parameters_hash"]),
                parameter=str(a["parameter"]),
                request=json.loads(a["request"]),
                settings=OrbitContinuationSettings(**json.loads(a["settings"])),
                step_settings=StepSettings(**json.loads(a["step_settings"])),
            )
            branches = [_read_branch(f[f"branch_{k}"]) for k in range(int(a["branches"]))]
            return BranchFile(
                record=record,
                branches=branches,
                status=cast(FileStatus, str(a["status"])),
                message=str(a["message"]),
                package_version=str(a["package_version"]),
                created=str(a["created"]),
            )
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise OrbitError(f"{path} is not a readable rotto branch file: {exc}") from None
