"""The exported HTML and the live viewer in a real browser (headless Chromium)."""

from __future__ import annotations

import re
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

import numpy as np
import pytest
from browser import (
    CHROMIUM_ARGS,
    VIEWPORT,
    differing,
    require_chromium,
    screenshot,
    serve,
    set_visible,
)

from rotto_dyn.errors import ViewerError
from walking.cli.view import load_motion
from walking.oscillators.frontal import scenarios as fs
from walking.viz.viewer import ROBOT, TRACES, LiveViewer, Scene, export_html

pytestmark = pytest.mark.browser

#: the robot covers at least this share of an 800 x 600 view [-]
MIN_ROBOT_SHARE = 0.01
#: between two screenshots 0.6 s apart the moving robot changes at least this share [-]
MIN_MOTION_SHARE = 0.002


@pytest.fixture(scope="module")
def chromium() -> Iterator[Any]:
    exe = require_chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, headless=True, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


def _robot_and_motion(page: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Screenshots of the robot at two times and of the scene without it (traces hidden
    throughout, so that only the robot differs)."""
    set_visible(page, TRACES, False)
    time.sleep(0.3)
    first = screenshot(page)
    time.sleep(0.6)
    second = screenshot(page)
    set_visible(page, ROBOT, False)
    time.sleep(0.3)
    background = screenshot(page)
    return first, second, background


def _assert_robot_shown_and_moving(first: np.ndarray, second: np.ndarray, bg: np.ndarray) -> None:
    robot = differing(first, bg)
    share = robot.mean()
    assert share > MIN_ROBOT_SHARE, f"the robot covers only {share:.2%} of the view"
    rows, cols = np.nonzero(robot)
    # the robot's region is a compact figure inside the view, not the whole page
    height = (rows.max() - rows.min()) / robot.shape[0]
    width = (cols.max() - cols.min()) / robot.shape[1]
    assert 0.1 < height < 0.95 and 0.02 < width < 0.9, (height, width)
    moved = differing(first, second)
    assert moved.mean() > MIN_MOTION_SHARE, f"the animation moved {moved.mean():.3%} of pixels"
    # what moved is the robot (now or then), not the background
    assert (moved & ~(robot | differing(second, bg))).mean() < 1e-3


def _open(chromium: Any, url: str) -> tuple[Any, list[str]]:
    page = chromium.new_page(viewport=VIEWPORT)
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto(url)
    return page, requests


def test_exported_rotto_gait_plays_offline_in_chromium(
    chromium: Any, rotto_gait_file: Path, tmp_path: Path
) -> None:
    """``rotto export-html`` of the 14-DOF ROTTO gait, served from localhost."""
    out = tmp_path / "gait.html"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "walking.cli",
            "export-html",
            str(rotto_gait_file),
            "-o",
            str(out),
            "--fps",
            "30",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size < 5_000_000
    with serve(tmp_path) as base:
        page, requests = _open(chromium, f"{base}/gait.html")
        page.wait_for_selector("body[data-rotto-ready]", timeout=30_000)
        shots = _robot_and_motion(page)
        page.close()
    _assert_robot_shown_and_moving(*shots)
    # one self-contained file: nothing else was fetched (the browser may ask for an icon)
    others = [u for u in requests if not u.endswith(("/gait.html", "/favicon.ico"))]
    assert others == []


def test_exported_frontal_simulation_plays_in_chromium(chromium: Any, tmp_path: Path) -> None:
    """A thesis model (rods and point masses) from a simulation log with impacts."""
    from rotto_dyn.logfile import save_log

    log = fs._run(fs._pd_modes(), 2, 1.5)
    save_log(tmp_path / "run.h5", log, name="frontal-pd")
    motion = load_motion(str(tmp_path / "run.h5"))
    export_html(motion, tmp_path / "run.html", fps=30)
    with serve(tmp_path) as base:
        page, _ = _open(chromium, f"{base}/run.html")
        page.wait_for_selector("body[data-rotto-ready]", timeout=30_000)
        first, second, bg = _robot_and_motion(page)
        page.close()
    assert differing(first, bg).mean() > MIN_ROBOT_SHARE / 4  # a thin mechanism
    assert differing(first, second).any()


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_live_viewer_shows_the_gait_and_leaves_nothing_behind(
    chromium: Any, rotto_gait_file: Path
) -> None:
    motion = load_motion(str(rotto_gait_file))
    with LiveViewer(open_browser=False) as viewer:
        pid = viewer.pid
        assert pid is not None and _alive(pid)
        web_port = urlparse(viewer.url).port
        zmq_port = urlparse(viewer.vis.window.zmq_url).port
        assert web_port and zmq_port and not _port_free(web_port)
        page, _ = _open(chromium, viewer.url)
        time.sleep(1.0)  # the page connects; the server sends it the scene
        viewer.play(motion)
        time.sleep(1.0)
        shots = _robot_and_motion(page)
        page.close()
    _assert_robot_shown_and_moving(*shots)
    deadline = time.time() + 10
    while _alive(pid) and time.time() < deadline:
        time.sleep(0.1)
    assert not _alive(pid)
    assert _port_free(web_port) and _port_free(zmq_port)
    with pytest.raises(ViewerError, match="closed"):
        viewer.show(Scene())


def _meshcat_servers() -> set[int]:
    """PIDs of running Meshcat server processes."""
    found = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes()
            except OSError:
                continue
            if b"meshcat.servers.zmqserver" in cmd and _alive(int(d.name)):
                found.add(int(d.name))
    return found


def test_rotto_view_prints_its_url_and_stops_cleanly(rotto_gait_file: Path) -> None:
    before = _meshcat_servers()
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "walking.cli",
            "view",
            str(rotto_gait_file),
            "--no-open",
            "--serve",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    m = re.search(r"Meshcat viewer at (http://127\.0\.0\.1:(\d+)/\S*)", r.stdout)
    assert m, r.stdout
    frames = load_motion(str(rotto_gait_file)).frame_indices(30.0).size
    assert f"{frames} frames at 30 fps" in r.stdout
    assert _port_free(int(m.group(2)))
    assert _meshcat_servers() <= before  # its server went with it


@pytest.fixture(scope="module")
def rotto_3d_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 3-D log: ROTTO rocking on its soles for 2 s (walking.walkers.spatial.frontal)."""
    from rotto_dyn.logfile import save_log
    from walking.walkers.spatial import Rotto3D
    from walking.walkers.spatial.frontal import swing

    run = swing(Rotto3D("wood"), 1.5, 2.0, law="intuitive")
    path = tmp_path_factory.mktemp("rotto3d") / "swing.h5"
    save_log(path, run.log, name="ROTTO frontal swinging")
    return path


def test_live_viewer_plays_rottos_3d_log(chromium: Any, rotto_3d_log: Path) -> None:
    """``rotto view`` of a 3-D run: the free-floating robot on its soles, rocking."""
    motion = load_motion(str(rotto_3d_log))
    assert motion.compliant
    with LiveViewer(open_browser=False) as viewer:
        page, _ = _open(chromium, viewer.url)
        time.sleep(1.0)
        viewer.play(motion)
        time.sleep(1.0)
        first, second, bg = _robot_and_motion(page)
        page.close()
    robot = differing(first, bg)
    assert robot.mean() > MIN_ROBOT_SHARE
    # it rocks a few degrees: what moved is on the robot
    moved = differing(first, second)
    assert moved.any()
    assert (moved & ~(robot | differing(second, bg))).mean() < 1e-3
    r = subprocess.run(
        [sys.executable, "-m", "walking.cli", "view", str(rotto_3d_log), "--no-open"]
        + ["--serve", "1"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    frames = motion.frame_indices(30.0).size
    assert f"{frames} frames at 30 fps" in r.stdout
