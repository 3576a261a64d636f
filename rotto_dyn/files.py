"""Atomic file writes: a temporary file beside the target, renamed over it when complete."""

from __future__ import annotations

import os
import secrets
from pathlib import Path


def temporary_beside(path: Path) -> Path:
    """Create an empty, hidden, uniquely named file in ``path``'s folder and return it.

    It is created with ``os.open`` and mode 0666, so it honours the umask (a file made by
    ``tempfile.mkstemp`` would stay 0600 after the rename, unreadable to a web server or a
    colleague sharing the folder).
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    return tmp
