"""A library file read back: its metadata and index (:func:`read_library`), its gaits
(:func:`load_gait`), every checksum checked (:data:`DIGEST`, :func:`verify_library`)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ballistic.errors import LibraryError
from ballistic.gait import Gait
from ballistic.library.families import FamilyRef
from rotto_dyn.files import check_input

LIBRARY_FORMAT = "rotto.library"
LIBRARY_VERSION = 1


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
