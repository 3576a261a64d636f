"""Result files: atomic writes (a temporary file beside the target, renamed over it when
complete) and the package version they record."""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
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
