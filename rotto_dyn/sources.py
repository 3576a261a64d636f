"""Where a robot's files are: URDF sources, ``package://`` URLs and example-robot-data.

A spec's ``urdf`` is a file path, a ``package://<package>/<path>`` URL, or
``example-robot-data:<robot>`` (the robots of the ``example-robot-data`` package, a
dependency). A ``package://`` URL (in a spec or in a URDF's mesh file names) is looked up in
the spec's package folders, then in example-robot-data's own folder, then in the folders
above the URDF file that carry the package's name (``.../my_robot/urdf/robot.urdf`` holds the
package ``my_robot``); :func:`resolve_uri` says which one it took.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from urllib.parse import unquote, urlparse

from rotto_dyn.errors import UnknownModelError, URDFError

#: the prefix that names a robot of example-robot-data
ERD_PREFIX = "example-robot-data:"


@cache
def erd_share() -> Path | None:
    """The folder holding example-robot-data's package folder (``<share>/example-robot-data``
    is the package ``example-robot-data`` of its URDFs' mesh URLs), or None without it."""
    try:
        from example_robot_data.utils import getModelPath
    except ImportError:
        return None
    try:  # the loaders' own search (the path recorded at build time may be stale)
        robots = Path(os.path.realpath(getModelPath("bolt_description/robots/bolt.urdf")))
    except OSError:
        return None
    share = robots.parent.parent
    return share if (share / "example-robot-data").is_dir() else None


@dataclass(frozen=True)
class ErdRobot:
    """A robot of example-robot-data, as its loader describes it."""

    name: str
    urdf: Path
    srdf: Path | None
    ref_posture: str
    free_flyer: bool
    legs_only: bool
    """example-robot-data's loader keeps only the legs' joints (``talos_legs``); rotto locks
    the others at the reference posture instead, keeping the upper body's mass"""


def erd_names() -> list[str]:
    """Names of the example-robot-data robots that come from a URDF."""
    try:
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:
        return []
    return sorted(n for n, cls in ROBOTS.items() if getattr(cls, "urdf_filename", ""))


def erd_robot(name: str) -> ErdRobot:
    """The files of example-robot-data's robot ``name``.

    Raises:
        UnknownModelError: no such robot, or one described by another format (SDF).
    """
    try:
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:
        raise UnknownModelError(
            f"{name!r}: example-robot-data is not installed (pip install example-robot-data)"
        ) from None
    cls = ROBOTS.get(name)
    if cls is None or not getattr(cls, "urdf_filename", ""):
        raise UnknownModelError(
            f"{name!r} is not a URDF robot of example-robot-data; those are "
            f"{', '.join(erd_names())}"
        )
    share = erd_share()
    if share is None:
        raise UnknownModelError(f"{name!r}: example-robot-data's robot files are not installed")
    root = share / "example-robot-data" / "robots" / cls.path
    urdf = root / cls.urdf_subpath / cls.urdf_filename
    srdf = root / cls.srdf_subpath / cls.srdf_filename if cls.srdf_filename else None
    if not urdf.is_file():
        raise UnknownModelError(f"{name!r}: example-robot-data's URDF {urdf} is missing")
    return ErdRobot(
        name=name,
        urdf=urdf,
        srdf=srdf if srdf is not None and srdf.is_file() else None,
        ref_posture=str(cls.ref_posture),
        free_flyer=bool(cls.free_flyer),
        legs_only=name == "talos_legs",
    )


def search_dirs(package_dirs: Sequence[str | Path]) -> list[Path]:
    """The folders a ``package://`` URL is looked up in, in order."""
    out = [Path(d) for d in package_dirs]
    share = erd_share()
    if share is not None:
        out.append(share)
    return out


def resolve_uri(
    uri: str, urdf_path: Path | None, package_dirs: Sequence[str | Path] = ()
) -> tuple[Path | None, str]:
    """The file a URDF's file name points at, and how it was found (or why not).

    ``package://pkg/rest`` is ``<dir>/pkg/rest`` for the first package folder that has it
    (:func:`search_dirs`), else the folder above ``urdf_path`` named ``pkg``; ``file://``
    URLs and absolute paths are taken as they are; a relative path is relative to the
    URDF's folder.
    """
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        package, _, tail = rest.partition("/")
        dirs = search_dirs(package_dirs)
        for d in dirs:
            candidate = d / package / tail
            if candidate.is_file():
                return candidate, f"package {package!r} in {d}"
        if urdf_path is not None:
            for parent in Path(urdf_path).resolve().parents:
                if parent.name == package and (parent / tail).is_file():
                    return (
                        parent / tail,
                        f"package {package!r} is the folder {parent} above the URDF",
                    )
        looked = ", ".join(str(d) for d in dirs) or "no package folder"
        return None, (
            f"package {package!r} not found (looked in {looked} and the URDF's folders); give "
            "its parent folder in the spec's package_dirs (--package-dir)"
        )
    if uri.startswith("file://"):
        p = Path(unquote(urlparse(uri).path))
        return (p, "file URL") if p.is_file() else (None, f"{p} does not exist")
    p = Path(uri)
    if not p.is_absolute():
        if urdf_path is None:
            return None, f"relative path {uri!r} and no URDF folder to resolve it against"
        p = Path(urdf_path).parent / p
    return (p, "path") if p.is_file() else (None, f"{p} does not exist")


def read_urdf(source: str, package_dirs: Sequence[str | Path] = ()) -> tuple[Path, bytes]:
    """The path and bytes of the URDF a spec names (a path or a ``package://`` URL).

    Raises:
        URDFError: the file cannot be found or read, or a package folder does not exist.
    """
    for d in package_dirs:
        if not Path(d).is_dir():
            what = "is a file, not a folder" if Path(d).exists() else "does not exist"
            raise URDFError(f"package folder {d} {what} (--package-dir, package_dirs)")
    if source.startswith(ERD_PREFIX):
        path: Path | None = erd_robot(source[len(ERD_PREFIX) :]).urdf
    elif source.startswith(("package://", "file://")):
        path, how = resolve_uri(source, None, package_dirs)
        if path is None:
            raise URDFError(f"cannot find the URDF {source}: {how}")
    else:
        path = Path(source)
    assert path is not None
    if path.is_dir():
        raise URDFError(f"{path} is a folder; give the URDF file inside it")
    try:
        return path, path.read_bytes()
    except FileNotFoundError:
        raise URDFError(f"URDF {path} does not exist") from None
    except OSError as exc:
        raise URDFError(f"cannot read URDF {path}: {exc.strerror or exc}") from None


def srdf_posture(srdf: Path, posture: str) -> dict[str, float]:
    """Joint -> value [rad or m] of the SRDF's ``group_state`` named ``posture`` (the
    one-value joints only; the root joint's placement is left out)."""
    from xml.etree import ElementTree

    try:
        root = ElementTree.parse(srdf).getroot()
    except (OSError, ElementTree.ParseError) as exc:
        raise URDFError(f"cannot read SRDF {srdf}: {exc}") from None
    out: dict[str, float] = {}
    for state in root.findall("group_state"):
        if state.get("name") != posture:
            continue
        for joint in state.findall("joint"):
            values = (joint.get("value") or "").split()
            if len(values) == 1:
                out[str(joint.get("name"))] = float(values[0])
    return out
