"""The writing side of a library: the build lock (:func:`build_lock`), the journal of
committed points (:func:`commit`) and its merge into the library file (:func:`merge`)."""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ballistic.errors import LibraryError
from ballistic.gait import Gait
from ballistic.library.entry import INDEX_FIELDS, Entry, _failure_row
from ballistic.library.families import Family
from ballistic.library.settings import BuildSettings
from ballistic.library.store import (
    DIGEST,
    LIBRARY_FORMAT,
    LIBRARY_VERSION,
    _digest,
    read_library,
)
from rotto_dyn.errors import RottoError
from rotto_dyn.files import atomic, package_version, temporary_beside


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
            dst.attrs.update(_library_attrs(fam, settings))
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


def _library_attrs(fam: Family, settings: BuildSettings) -> dict[str, Any]:
    """The root attributes of a library of ``fam`` built with ``settings``."""
    return {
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
