"""Headless Chromium for the browser tests: find it, serve files on localhost, screenshot.

Chromium is Debian's (``scripts/install_browser.sh``), driven by Playwright with
``executable_path``; Playwright never downloads a browser here. Without Chromium the
browser tests skip, except under CI (``CI`` set), where they fail.
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import io
import os
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

#: flags for a root, GPU-less, offline machine; WebGL runs on SwiftShader
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",  # containers often have a tiny /dev/shm
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 800, "height": 600}
#: a pixel differs when one of its channels differs by more than this (0-255)
PIXEL_TOL = 24


def chromium_path() -> str | None:
    for exe in (os.environ.get("ROTTO_CHROMIUM"), "chromium", "chromium-browser"):
        if exe and shutil.which(exe):
            return shutil.which(exe)
    return None


def require_chromium() -> str:
    exe = chromium_path()
    why = None
    if exe is None:
        why = "Chromium not found (run scripts/install_browser.sh)"
    else:
        try:
            import playwright.sync_api  # noqa: F401
        except ImportError:
            why = "playwright is not installed (pip install -e .[dev])"
    if why:
        if os.environ.get("CI"):
            pytest.fail(f"browser tests need Chromium under CI: {why}")
        pytest.skip(why)
    assert exe is not None
    return exe


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass


@contextlib.contextmanager
def serve(directory: Path) -> Iterator[str]:
    """A static HTTP server for ``directory`` on 127.0.0.1 (a free port); yields its URL."""
    handler = functools.partial(_Quiet, directory=str(directory))
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{srv.server_address[1]}"
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(timeout=10)


def screenshot(page: Any) -> np.ndarray:
    """The page as an ``(H, W, 3)`` uint8 array."""
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"))


def differing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mask of the pixels where two screenshots differ."""
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > PIXEL_TOL


def set_visible(page: Any, path: str, visible: bool) -> None:
    """Show or hide a Meshcat scene node in the page's global ``viewer``."""
    page.evaluate(
        "([p, v]) => viewer.handle_command("
        "{type: 'set_property', path: p, property: 'visible', value: v})",
        [path, visible],
    )
