"""See a model or a motion in the browser: live Meshcat, or one self-contained HTML file.

Both paths draw the same :class:`Scene`, a list of Meshcat commands:

* the robot from its URDF's visuals (boxes, cylinders, spheres and meshes, the meshes'
  triangles inlined; :class:`RobotGeometry`), placed by Pinocchio's forward kinematics;
* a ground plane, the centre-of-mass path with its ground projection and a moving marker,
  and each foot's path;
* a camera preset (:data:`VIEWS`: ``sagittal``, ``frontal``, ``3d``);
* for a motion, one animation clip (position and orientation of every link, at the chosen
  frame rate) that the Meshcat page plays and loops, with its own play/pause/time controls.

:func:`export_html` writes the scene into one HTML file with Meshcat's viewer script
inlined and the commands embedded as base64 MessagePack: it plays offline, from a disk or
any web server, with no network. :class:`LiveViewer` starts a Meshcat server (a child
process) and sends the same commands; closing it stops the server and frees its ports.

This module holds those two paths to the browser; the scene is built in
:mod:`walking.viz.scene` and the robot's parts in :mod:`walking.viz.visuals`, whose public
names it re-exports.
"""

from __future__ import annotations

import base64
import html
import os
from functools import cache
from pathlib import Path
from typing import Any

from rotto_dyn.errors import ViewerError
from rotto_dyn.files import atomic
from walking.viz.motion import Motion
from walking.viz.scene import (
    DEFAULT_FPS,
    ROBOT,
    TRACE_RATE,
    TRACES,
    VIEWS,
    Scene,
    build_scene,
    default_view,
    pose_scene,
    set_object,
    set_property,
    set_transform,
)
from walking.viz.visuals import (
    MASSLESS_CUBE,
    MIN_BOX_SIDE,
    MeshWarning,
    RobotGeometry,
    equivalent_box,
    geometry,
)

__all__ = [
    "DEFAULT_FPS",
    "MASSLESS_CUBE",
    "MIN_BOX_SIDE",
    "ROBOT",
    "SEND_TIMEOUT_S",
    "TRACE_RATE",
    "TRACES",
    "VIEWS",
    "LiveViewer",
    "MeshWarning",
    "RobotGeometry",
    "Scene",
    "build_scene",
    "default_view",
    "equivalent_box",
    "export_html",
    "geometry",
    "pose_scene",
    "scene_html",
    "set_object",
    "set_property",
    "set_transform",
    "write_atomically",
]

#: how long the live viewer waits for the Meshcat server to take a command [s]
SEND_TIMEOUT_S = 20.0


# ------------------------------------------------------------------ HTML export
@cache
def _viewer_js() -> str:
    from meshcat.servers.zmqserver import VIEWER_ROOT

    return Path(VIEWER_ROOT, "main.min.js").read_text(encoding="utf-8")


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; font-family: sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#caption {{ position: absolute; left: 8px; bottom: 8px; padding: 4px 8px; font-size: 12px;
  color: #222; background: rgba(255, 255, 255, 0.75); border-radius: 4px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="caption">{caption}</div>
<script>
{viewer}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var rottoCommands = [
{commands}
];
rottoCommands.forEach(function (b64) {{
  var s = atob(b64), u = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(u);
}});
document.body.setAttribute("data-rotto-ready", "1");
</script>
</body>
</html>
"""


def scene_html(scene: Scene, title: str = "rotto") -> str:
    """The whole page: Meshcat's viewer script and the scene's commands, nothing external."""
    info = scene.info
    caption = (
        f"{info.get('label') or info.get('model', '')} &middot; {info.get('frames', 1)} frames "
        f"at {info.get('fps', 0):g} fps &middot; {info.get('duration_s', 0.0):.2f} s &middot; "
        "rotto (Meshcat: Open Controls &rarr; Animations to pause or scrub)"
    )
    commands = ",\n".join(f'"{base64.b64encode(b).decode("ascii")}"' for b in scene.packed())
    return _PAGE.format(
        title=html.escape(title),
        caption=html.escape(caption, quote=False).replace("&amp;", "&"),
        viewer=_viewer_js().replace("</script", "<\\/script"),
        commands=commands,
    )


def write_atomically(path: Path, text: str) -> int:
    """Write ``text`` to ``path`` through a temporary file in the same folder; returns the
    size [bytes]. Nothing is left at ``path`` if writing fails."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ViewerError(f"cannot write {path}: folder {path.parent} does not exist")
    with atomic(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path.stat().st_size


def export_html(
    motion: Motion,
    path: str | Path,
    fps: float = DEFAULT_FPS,
    view: str | None = None,
    title: str | None = None,
    info: dict[str, Any] | None = None,
) -> int:
    """Write ``motion`` as one self-contained HTML animation; returns its size [bytes].
    ``info``, when given, receives the scene's :attr:`Scene.info` (frames, view, the
    counts of red violation marks)."""
    scene = build_scene(motion, fps=fps, view=view)
    if info is not None:
        info.update(scene.info)
    return write_atomically(Path(path), scene_html(scene, title or motion.label or motion.model))


# ------------------------------------------------------------------ live viewer
class _Raw:
    """A lowered command in the shape ``meshcat.Visualizer.window.send`` takes."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    def lower(self) -> dict[str, Any]:
        return self.data


def _has_display() -> bool:
    """Whether a graphical browser can open here (on Linux: an X or Wayland display; a
    console browser would take over the terminal)."""
    import sys

    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class LiveViewer:
    """A Meshcat server (child process) and its browser page; a context manager.

    ``open_browser=False`` (tests, remote machines) only prints where to point a browser;
    ``open_browser=True`` opens one when there is a display (``opened`` says whether).
    :meth:`close` (or leaving the ``with`` block) stops the server and frees its ports.
    """

    def __init__(self, open_browser: bool = False) -> None:
        import contextlib
        import io

        import meshcat
        import zmq

        try:
            with contextlib.redirect_stdout(io.StringIO()):  # it prints its URL; we do
                self.vis = meshcat.Visualizer()
        except Exception as exc:  # the server could not start (ports, zmq)
            raise ViewerError(f"could not start the Meshcat server: {exc}") from exc
        # a dead server must not hang a request forever
        self.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(SEND_TIMEOUT_S * 1000))
        self.vis.window.zmq_socket.setsockopt(zmq.SNDTIMEO, int(SEND_TIMEOUT_S * 1000))
        self.url: str = self.vis.url()
        self.closed = False
        self.opened = False
        if open_browser and _has_display():
            import webbrowser

            self.opened = bool(webbrowser.open(self.url))

    @property
    def pid(self) -> int | None:
        proc = self.vis.window.server_proc
        return None if proc is None else int(proc.pid)

    def show(self, scene: Scene) -> None:
        """Replace what the page shows by ``scene``."""
        if self.closed:
            raise ViewerError("this viewer is closed")
        import zmq

        try:
            for c in [{"type": "delete", "path": p} for p in (ROBOT, TRACES)] + scene.commands:
                self.vis.window.send(_Raw(c))
        except zmq.ZMQError as exc:
            raise ViewerError(f"the Meshcat server at {self.url} does not answer: {exc}") from exc

    def play(self, motion: Motion, fps: float = DEFAULT_FPS, view: str | None = None) -> Scene:
        scene = build_scene(motion, fps=fps, view=view)
        self.show(scene)
        return scene

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        win = self.vis.window
        try:
            win.zmq_socket.close(linger=0)  # the zmq context is Meshcat's, shared: kept
        finally:
            proc = win.server_proc
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
            if proc is not None:
                for stream in (proc.stdout, proc.stderr):
                    if stream is not None:
                        stream.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
