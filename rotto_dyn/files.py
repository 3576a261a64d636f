"""Result files: atomic writes (a temporary file beside the target, renamed over it when
complete) and the package version they record."""

from __future__ import annotations

import os
import secrets
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path


def package_version() -> str:
    """The installed version of rotto, ``"unknown"`` when run from an uninstalled tree."""
    try:
        return version("rotto")
    except PackageNotFoundError:
        return "unknown"


def temporary_beside(path: Path) -> Path:
    """Create an empty, hidden, uniquely named file in ``path``'s folder and return it.

    It is created with ``os.open`` and mode 0666, so it honours the umask (a file made by
    ``tempfile.mkstemp`` would stay 0600 after the rename, unreadable to a web server or a
    colleague sharing the folder).
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    return tmp


@contextmanager
def atomic(path: Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on any failure it
    is removed and ``path`` is left as it was."""
    tmp = temporary_beside(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def hdf5_formats(path: Path) -> set[str] | None:
    """The ``format`` attributes of an HDF5 file and of its top-level groups (a gait file
    has ``rotto.gait`` groups, a simulation log is ``rotto.simlog``); None if ``path`` is
    not an HDF5 file."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            found = {str(f.attrs["format"])} if "format" in f.attrs else set()
            for obj in f.values():
                if isinstance(obj, h5py.Group) and "format" in obj.attrs:
                    found.add(str(obj.attrs["format"]))
            return found
    except (OSError, ValueError):
        return None


def check_input(path: str | Path, what: str = "file", error: type[Exception] | None = None) -> Path:
    """An input file that exists: a folder is said to be one, not a missing file.

    Args:
        what: what the file is meant to be, for the message (``"library file"``).
        error: the error type to raise (a :class:`~rotto_dyn.errors.RottoError`; default
            that one).

    Raises:
        RottoError: ``path`` is a folder, or there is nothing there.
    """
    from rotto_dyn.errors import RottoError

    p = Path(path)
    kind = error or RottoError
    if p.is_dir():
        raise kind(f"{p} is a folder, not a {what}; give the {what}'s path")
    if not p.is_file():
        raise kind(f"{p}: no such {what}")
    return p


def check_output(path: str | Path, fmt: str | None = None, also: Collection[str] = ()) -> Path:
    """Check, before any work, that ``path`` can be written: its folder exists and is
    writable, it is not a folder, and (for an HDF5 result of format ``fmt``) an existing
    file there is of the same format, never a file of another kind.

    Raises:
        OutputError: naming the path and what is wrong.
    """
    from rotto_dyn.errors import OutputError

    p = Path(path)
    if p.is_dir():
        raise OutputError(f"{p} is a folder; give a file name inside it")
    folder = p.parent
    if not folder.is_dir():
        raise OutputError(f"cannot write {p}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {p}: folder {folder} is not writable")
    if p.exists():
        if not os.access(p, os.W_OK):
            raise OutputError(f"cannot write {p}: the file is read-only")
        if fmt is not None:
            found = hdf5_formats(p)
            if found is None:
                raise OutputError(
                    f"{p} exists and is not an HDF5 file; refusing to replace it with a {fmt} file"
                )
            others = found - {fmt} - set(also)
            if others:
                raise OutputError(
                    f"{p} is a {', '.join(sorted(others))} file; refusing to replace it with a "
                    f"{fmt} file (choose another name)"
                )
    return p


# ---------------------------------------------------------------------------- the output rule
#: the kinds of file rotto writes, by what their content is: HDF5 files by their ``format``
#: attribute, the others by their first bytes (and a figure by its extension too)
HDF5_KINDS = ("rotto.gait", "rotto.simlog", "rotto.library", "rotto.branch")
TEXT_KINDS = ("html", "figure", "toml", "csv", "mat", "npz")
#: first bytes of each kind of file that is not HDF5
_MAGIC: dict[str, tuple[bytes, ...]] = {
    "html": (b"<!DOCTYPE html", b"<!doctype html", b"<html"),
    "figure": (b"\x89PNG", b"%PDF", b"<?xml", b"<svg"),
    "mat": (b"MATLAB 5.0",),
    "npz": (b"PK\x03\x04",),
}
_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"


def file_kind(path: Path) -> str:
    """What an existing file is: one of :data:`HDF5_KINDS` (an orbit file is a
    ``rotto.simlog``), ``hdf5`` for another HDF5 file, one of :data:`TEXT_KINDS`, or
    ``unknown``."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return "unknown"
    if head.startswith(_HDF5_MAGIC):
        import h5py

        try:  # the file's own format first: a library also holds rotto.gait groups
            with h5py.File(path, "r") as f:
                own = str(f.attrs.get("format", ""))
        except (OSError, ValueError):
            own = ""
        if own in HDF5_KINDS:
            return own
        found = hdf5_formats(path) or set()
        return next((k for k in HDF5_KINDS if k in found), "hdf5")
    stripped = head.lstrip()
    for kind, starts in _MAGIC.items():
        if any(stripped.startswith(s) for s in starts):
            return kind
    text = head.decode("utf-8", "replace")
    if 'format = "rotto.robot"' in text:
        return "toml"
    first = text.splitlines()[0] if text.strip() else ""
    if path.suffix.lower() == ".csv" and "," in first:
        return "csv"
    return "unknown"


def claim_output(
    path: str | Path,
    kind: str,
    *,
    inputs: Collection[str | Path] = (),
    force: bool = False,
    adds_to: bool = False,
) -> Path:
    """The one rule of every writer, checked before any work: ``path`` may receive a file of
    ``kind`` (:data:`HDF5_KINDS`, :data:`TEXT_KINDS`).

    Refused (an :class:`~rotto_dyn.errors.OutputError` naming the path and what to do): a
    folder; a folder that does not exist or cannot be written; one of the command's
    ``inputs``; an existing file of another kind (never replaced, whatever the options); an
    existing file of the same kind unless ``force`` (or ``adds_to``: the writer adds to such
    a file, as a gait file takes more groups and a library build completes a library).
    Writers then write to a temporary file beside ``path`` and rename it into place
    (:func:`atomic`), so an interrupted command leaves the old file or none.
    """
    from rotto_dyn.errors import OutputError

    p = check_output(path)
    target = p.resolve()
    for source in inputs:
        s = Path(source)
        if s.exists() and (s.resolve() == target or (p.exists() and os.path.samefile(s, p))):
            raise OutputError(f"{p} is this command's input; write the output to another file")
    if not p.exists():
        return p
    found = file_kind(p)
    if found != kind:
        what = "a file rotto does not know" if found == "unknown" else f"a {found} file"
        raise OutputError(
            f"{p} exists and is {what}; refusing to replace it with a {kind} file (choose "
            "another name)"
        )
    if not (force or adds_to):
        raise OutputError(f"{p} exists; pass --force to replace it")
    return p
