"""Option builders shared by the ``rotto`` commands (one help text each), the exit codes,
and argument types that reject non-finite or out-of-range numbers before any work."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rotto_dyn.model import MODELS

#: the command succeeded
EXIT_OK = 0
#: it ran but found no solution, or a check failed
EXIT_FAILED = 1
#: the command line is wrong (argparse's own code)
EXIT_USAGE = 2
#: an input (file, model, value) is unusable: a one-line message says which and why
EXIT_INPUT = 3

EXIT_CODES = (
    "exit codes: 0 ok; 1 no solution found or a check failed; 2 usage error; "
    "3 bad input (file, model or value), with a one-line message; 130 interrupted (Ctrl-C), "
    "143 terminated (SIGTERM): every file complete or as it was"
)

Parser = argparse.ArgumentParser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised wherever the command is (``rotto``'s main installs the handler), so
    that it stops as Ctrl-C stops it."""


def same_command() -> str:
    """The command line that is running, to repeat (for a message on how to resume): the
    program's own words when run as ``rotto``, else "the same command"."""
    import shlex
    import sys

    prog = Path(sys.argv[0]).name if sys.argv else ""
    if prog in ("rotto", "__main__.py"):
        return "`" + shlex.join(["rotto", *sys.argv[1:]]) + "`"
    return "the same command"


def add_json(p: Parser) -> None:
    p.add_argument(
        "--json", action="store_true", help="print machine-readable JSON instead of tables"
    )


ROBOT_HELP = (
    "the robot: a bundled model ({models}), a robot of example-robot-data (talos_legs, bolt, "
    "...: `rotto robot list`), a URDF file or a spec file (.toml, `rotto robot init`)"
)


def add_robot(p: Parser, default: str | None = "five_link", required: bool = False) -> None:
    """``--robot`` (alias ``--model``) and the spec options that go with a URDF path."""
    tail = f" (default {default})" if default and not required else ""
    p.add_argument(
        "--robot",
        "--model",
        dest="model",
        metavar="ROBOT",
        default=None if required else default,
        required=required,
        help=ROBOT_HELP.format(models=", ".join(MODELS)) + tail,
    )
    add_spec_options(p)


def add_spec_options(p: Parser) -> None:
    """``--foot`` and ``--package-dir``: what a URDF does not say of a robot."""
    p.add_argument(
        "--foot",
        action="append",
        metavar="SIDE=FRAME",
        help="a foot's frame, e.g. --foot left=l_sole --foot right=r_sole (default: inferred, "
        "`rotto robot show` says how)",
    )
    p.add_argument(
        "--package-dir",
        action="append",
        metavar="DIR",
        help="a folder holding the packages the URDF's package:// file names name (repeatable)",
    )


def robot_from_args(args: argparse.Namespace) -> Any:
    """The :class:`rotto_dyn.model.RobotModel` that ``--robot``, ``--foot`` and
    ``--package-dir`` name."""
    from rotto_dyn.errors import SpecError
    from rotto_dyn.model import load_robot

    changes: dict[str, Any] = {}
    feet = getattr(args, "foot", None)
    if feet:
        parsed = {}
        for item in feet:
            side, sep, frame = item.partition("=")
            if not sep or side not in ("left", "right") or not frame:
                raise SpecError(f"--foot {item!r}: write --foot left=FRAME or --foot right=FRAME")
            parsed[side] = frame
        if set(parsed) != {"left", "right"}:
            raise SpecError("--foot: name both feet, --foot left=FRAME --foot right=FRAME")
        changes["feet"] = parsed
        changes["base"] = "free_flyer"
    dirs = getattr(args, "package_dir", None)
    if dirs:
        changes["package_dirs"] = tuple(dirs)
    return load_robot(args.model, **changes)


def add_side(p: Parser) -> None:
    p.add_argument(
        "--side",
        default="left",
        choices=["left", "right"],
        help="stance foot (default left)",
    )


def add_output(p: Parser, what: str, default: str | None = None, required: bool = False) -> None:
    tail = f" (default {default})" if default else ""
    p.add_argument(
        "-o", "--output", default=default, required=required, metavar="PATH", help=what + tail
    )


def add_force(p: Parser) -> None:
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an output file that exists (of the same kind: a file of another kind, "
        "or the command's input, is never replaced), or a gait of the same name in a gait file",
    )


def output(args: argparse.Namespace, path: str | None, kind: str, **rule: Any) -> Any:
    """:func:`rotto_dyn.files.claim_output` for an option's ``path`` (None: no output),
    with the command's ``--force``."""
    if path is None:
        return None
    from rotto_dyn.files import claim_output

    return claim_output(path, kind, force=bool(getattr(args, "force", False)), **rule)


def output_gait(args: argparse.Namespace, path: str | None, group: str, **rule: Any) -> Any:
    """:func:`output` for a gait file, which takes more gaits: refused only when it holds a
    gait ``group`` already and ``--force`` is not given."""
    out = output(args, path, "rotto.gait", adds_to=True, **rule)
    if out is not None and out.exists() and not getattr(args, "force", False):
        from ballistic.gait import list_gaits
        from rotto_dyn.errors import OutputError

        if group in list_gaits(out):
            raise OutputError(
                f"{out} already holds a gait {group!r}; pass --force to replace it or choose "
                "another file"
            )
    return out


def number(
    lo: float | None = None,
    hi: float | None = None,
    integer: bool = False,
    lo_open: bool = False,
) -> Callable[[str], float]:
    """An argparse type: a finite number (an integer with ``integer``) in ``[lo, hi]``
    (``(lo, hi]`` with ``lo_open``)."""

    def parse(text: str) -> float:
        try:
            value: float = int(text) if integer else float(text)
        except ValueError:
            kind = "a whole number" if integer else "a number"
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r}: need a finite number")
        low_bad = lo is not None and (value <= lo if lo_open else value < lo)
        if low_bad or (hi is not None and value > hi):
            bracket = "(" if lo_open else "["
            raise argparse.ArgumentTypeError(
                f"{text} is outside {bracket}{'-inf' if lo is None else f'{lo:g}'}, "
                f"{'inf' if hi is None else f'{hi:g}'}]"
            )
        return value

    return parse


#: figure formats the commands write, by file extension
FIGURE_EXTENSIONS = (".png", ".svg", ".pdf")


def figure_file(text: str) -> str:
    """An argparse type: a figure path ending in .png, .svg or .pdf."""
    if not text.lower().endswith(FIGURE_EXTENSIONS):
        raise argparse.ArgumentTypeError(
            f"{text!r}: a figure file ends in {', '.join(FIGURE_EXTENSIONS)}"
        )
    return text


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars as Python numbers and non-finite floats as ``None``."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item"):
        return x.item()
    return x
