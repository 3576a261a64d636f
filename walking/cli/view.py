"""``rotto view FILE`` (live Meshcat) and ``rotto export-html FILE -o out.html``.

FILE is a gait file (``rotto ballistic solve|ladder``, ``rotto demo``), a simulation log
(``rotto simulate NAME --save-log run.h5``), or a bundled model name / URDF path (shown
standing still).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from rotto_dyn.errors import ViewerError
from rotto_dyn.model import RobotModel
from walking.cli.options import (
    EXIT_OK,
    add_force,
    add_output,
    add_spec_options,
    number,
    output,
    robot_from_args,
)
from walking.viz.motion import MAX_FRAMES, Motion
from walking.viz.viewer import DEFAULT_FPS, VIEWS, MeshWarning, geometry

#: longest motion the commands sample [s] (a gait is walked for at most this long)
MAX_DURATION_S = 600.0


def load_motion(
    source: str,
    gait: str | None = None,
    duration: float | None = None,
    args: argparse.Namespace | None = None,
) -> Motion:
    """A :class:`Motion` from a gait file, a simulation log, or a robot (still): anything
    ``--robot`` takes (``args`` holds its ``--foot``/``--package-dir``).

    ``duration`` [s]: how long a gait is walked (default 2 s) or a log is cut to (default:
    all of it).
    """
    from rotto_dyn.files import check_input, hdf5_formats
    from rotto_dyn.logfile import is_log_file, load_log

    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ViewerError(f"--duration must be positive seconds, not {duration}")
    path = Path(source)
    robot_file = path.suffix.lower() in (".urdf", ".xml", ".toml")
    if path.suffix.lower() in (".h5", ".hdf5"):
        check_input(path, "file", ViewerError)
    if robot_file or not path.exists():
        spec_args = args or argparse.Namespace()
        spec_args.model = source
        return still_motion(robot_from_args(spec_args))
    if not path.is_file():
        raise ViewerError(f"{source} is a folder; give a gait file, a log or a robot")
    if hdf5_formats(path) is None:
        raise ViewerError(f"{path} is neither a gait file nor a simulation log (not HDF5)")
    if is_log_file(path):
        saved = load_log(path)
        log = saved.log
        keep = slice(None) if duration is None else log.t <= log.t[0] + duration + 1e-9
        name = str(saved.meta.get("name") or path.stem)
        return Motion.from_log(
            log.t[keep],
            log.q[keep],
            list(np.asarray(log.mode)[keep]),
            saved.bodies,
            label=f"simulation {name}: status {log.status}",
        )
    from ballistic.gait import Gait, list_gaits

    try:
        groups = list_gaits(path)
    except Exception as exc:  # not HDF5, or not ours
        raise ViewerError(f"{path} is neither a gait file nor a simulation log ({exc})") from exc
    if not groups:
        raise ViewerError(f"{path} is neither a gait file nor a simulation log")
    if gait is None and len(groups) > 1:
        raise ViewerError(f"{path} holds {len(groups)} gaits {groups}; choose one with --gait")
    g = Gait.load(path, gait)
    return Motion.from_gait(g, duration=2.0 if duration is None else duration)


def still_motion(robot: RobotModel) -> Motion:
    """One frame: a walker standing on its left foot, joints at zero (where it has a
    contact); otherwise the robot at its neutral configuration."""
    from rotto_dyn.bodies import full_configuration

    full = robot.full()
    if robot.is_biped and robot.spec.contacts is not None:
        st = robot.stance("left")
        q = full_configuration(full, st, st.neutral())
    else:
        q = full.neutral()
    return Motion(full, np.zeros(1), q[None, :], label=f"{robot.name} at rest")


def meshes_drawable(motion: Motion, boxes: bool) -> None:
    """Refuse a robot whose meshes cannot all be found or read, unless ``boxes`` (``--boxes``)
    asks for the link's equivalent box in place of each: a picture with a part missing or
    replaced is not what the user asked to see."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        missing = geometry(motion.robot).missing
    if missing and not boxes:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        hint = "" if "--package-dir" in missing[0] else "; give its folder with --package-dir"
        raise ViewerError(
            f"{missing[0]}{more}{hint}; or --boxes to draw each such link as its equivalent box"
        )


def _frames(n: int) -> str:
    return f"{n} frame" if n == 1 else f"{n} frames"


def cmd_export_html(args: argparse.Namespace) -> int:
    from walking.viz.viewer import export_html

    out = output(args, args.output, "html", inputs=[args.file])
    motion = load_motion(args.file, args.gait, args.duration, args)
    meshes_drawable(motion, args.boxes)
    # the meshes drawn as boxes are printed below, once each, not as Python warnings
    warnings.simplefilter("ignore", MeshWarning)
    t0 = time.perf_counter()
    info: dict[str, object] = {}
    size = export_html(motion, out, fps=args.fps, view=args.view, info=info)
    frames = motion.frame_indices(args.fps).size
    bad = info.get("violations", {})
    assert isinstance(bad, dict)
    marks = (
        f"; red marks: {bad.get('limits', 0)} joint-limit and {bad.get('ground', 0)} "
        "sole-under-ground samples"
        if any(bad.values())
        else "; no joint beyond its limits, no sole under the ground"
    )
    if motion.compliant:
        marks += " (a compliant ground: the feet's sink into it is not marked)"
    print(
        f"wrote {out}: {size / 1e6:.2f} MB, {_frames(frames)} at "
        f"{args.fps:g} fps of "
        f"{motion.duration:.2f} s ({motion.label}) in {time.perf_counter() - t0:.1f} s; "
        "it plays offline in any browser" + (marks if bad else "")
    )
    for message in info.get("mesh_warnings", []):  # type: ignore[attr-defined]
        print(f"warning: {message}", file=sys.stderr)
    return EXIT_OK


def cmd_view(args: argparse.Namespace) -> int:
    from walking.viz.viewer import LiveViewer

    motion = load_motion(args.file, args.gait, args.duration, args)
    meshes_drawable(motion, args.boxes)
    with LiveViewer(open_browser=not args.no_open) as viewer:
        scene = viewer.play(motion, fps=args.fps, view=args.view)
        print(f"Meshcat viewer at {viewer.url}", flush=True)
        if not args.no_open and not viewer.opened:
            print("(no browser opened here: point one at that address)", flush=True)
        print(
            f"showing {motion.label}: {_frames(scene.info['frames'])} at {args.fps:g} fps "
            f"({scene.info['view']} view); "
            + (
                f"serving for {args.serve:g} s"
                if args.serve is not None
                else "press Ctrl-C to stop the server"
            ),
            flush=True,
        )
        try:
            if args.serve is not None:
                time.sleep(max(args.serve, 0.0))
            else:
                while True:
                    time.sleep(3600)
        except KeyboardInterrupt:
            print("stopped", file=sys.stderr)
    return EXIT_OK


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "file",
        metavar="FILE",
        help="gait file (.h5 from `rotto ballistic`/`rotto demo`), simulation log (.h5 from "
        "`rotto simulate NAME --save-log`), or a robot (shown at rest): a bundled model, an "
        "example-robot-data robot, a URDF or a spec file (as --robot takes)",
    )
    add_spec_options(p)
    p.add_argument("--gait", help="which gait of a file holding several")
    p.add_argument(
        "--boxes",
        action="store_true",
        help="draw a mesh that cannot be found or read as its link's equivalent box (the "
        "solid box of its mass and inertia), with a warning (default: refuse such a robot)",
    )
    p.add_argument(
        "--duration",
        type=number(0.0, MAX_DURATION_S, lo_open=True),
        help="seconds to show, at most "
        f"{MAX_DURATION_S:g}: a gait is walked step after step for this long (default 2); "
        "a log is cut (default: all)",
    )
    p.add_argument(
        "--fps",
        type=number(0.0, 240.0, lo_open=True),
        default=DEFAULT_FPS,
        help=f"frames per second of the animation, at most 240 (default {DEFAULT_FPS:g}); "
        f"the motion is sampled at this rate, {MAX_FRAMES} frames at most",
    )
    p.add_argument(
        "--view",
        choices=sorted(VIEWS),
        help="camera preset (default: frontal for the frontal model, sagittal for the "
        "planar ones, 3d for ROTTO)",
    )


def add_commands(sub: argparse._SubParsersAction) -> None:
    v = sub.add_parser(
        "view",
        help="show a gait, a simulation log or a model in a live Meshcat page",
        description="Start a Meshcat server, print its URL and play FILE there (robot, "
        "ground, centre-of-mass and foot traces; the page's Open Controls -> Animations "
        "pauses and scrubs). Stops with Ctrl-C, or after --serve seconds.",
    )
    _common(v)
    v.add_argument("--no-open", action="store_true", help="do not open a browser")
    v.add_argument(
        "--serve",
        type=number(0.0, 7 * 86400.0),
        metavar="S",
        help="stop after S seconds (default: Ctrl-C)",
    )
    v.set_defaults(func=cmd_view)
    e = sub.add_parser(
        "export-html",
        help="write a gait or a simulation log as one self-contained HTML animation",
        description="Write FILE's motion as one HTML file that plays offline (Meshcat's "
        "viewer inlined, no network): robot, ground, centre-of-mass and foot traces, "
        "looping, with play/pause and a time slider under Open Controls -> Animations.",
    )
    _common(e)
    add_output(e, "HTML file to write", required=True)
    add_force(e)
    e.set_defaults(func=cmd_export_html)
