"""The ``rotto`` command line: one module per command group.

* :mod:`walking.cli.models`: ``models``, ``check``, ``urdf``, ``reference frontal``;
* :mod:`walking.cli.robot`: ``robot list|show|init``;
* :mod:`walking.cli.ballistic`: ``ballistic solve|ladder``;
* :mod:`walking.cli.gait`: ``gait show``;
* :mod:`walking.cli.demo`: ``demo``, the main job;
* :mod:`walking.cli.simulate`: ``simulate``, ``log show``;
* :mod:`walking.cli.orbit`: ``orbit find|continue|basin``;
* :mod:`walking.cli.walk`: ``walk five-mass``, ``walk rotto``;
* :mod:`walking.cli.view`: ``view``, ``export-html``.

Exit codes (:mod:`walking.cli.options`): 0 ok, 1 no solution or a check failed, 2 usage
error, 3 bad input with a one-line message; 130 interrupted (Ctrl-C), 143 terminated
(SIGTERM). SIGTERM stops a command by the same path as Ctrl-C (:class:`Terminated` is a
:class:`KeyboardInterrupt`): every output is written atomically, so an interrupted command
leaves each file complete or as it was, and a long command says how to resume.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import NoReturn

from rotto_dyn.errors import RottoError
from walking.cli import (
    ballistic,
    demo,
    gait,
    library,
    models,
    orbit,
    robot,
    simulate,
    view,
    walk,
)
from walking.cli.options import EXIT_CODES, EXIT_INPUT, Terminated


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="rotto",
        description="rotto: biped walking as non-linear oscillation, on Pinocchio. "
        "Exact dynamics of ROTTO and the thesis's models, checked against analytic "
        "mechanics; ballistic steps and gait libraries; energy control; a browser viewer.",
        epilog=EXIT_CODES,
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in (models, robot, ballistic, gait, demo, library, simulate, orbit, walk, view):
        group.add_commands(sub)
    _finish(ap)
    return ap


def _finish(p: argparse.ArgumentParser) -> None:
    """Every help page ends with the exit codes; every command group names its commands;
    every command knows its own parser (:func:`_unknown`)."""
    p.epilog = p.epilog or EXIT_CODES
    groups = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    for action in groups:
        action.help = action.help or f"one of: {', '.join(action.choices)}"
        for child in action.choices.values():
            _finish(child)
    if not groups:
        p.set_defaults(_parser=p)


def leaves(p: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """Every command's parser under ``p`` (the ones that run something)."""
    groups = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    if not groups:
        return [p]
    return [leaf for g in groups for child in g.choices.values() for leaf in leaves(child)]


def _unknown(
    root: argparse.ArgumentParser, leaf: argparse.ArgumentParser, extra: list[str]
) -> NoReturn:
    """A usage error for options the command does not take, naming the commands that do."""
    flags = [a.split("=", 1)[0] for a in extra if a.startswith("--")]
    takers = [
        other.prog
        for other in leaves(root)
        if other is not leaf and any(f in other._option_string_actions for f in flags)
    ]
    hint = f" ({', '.join(flags)}: an option of {', '.join(takers)})" if takers and flags else ""
    leaf.error(f"unrecognized arguments: {' '.join(extra)}{hint}")  # exits 2


def _terminate(signum: int, frame: object) -> None:
    raise Terminated()


def main(argv: Sequence[str] | None = None) -> int:
    root = build_parser()
    args, extra = root.parse_known_args(argv)
    if extra:
        _unknown(root, args._parser, extra)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        code = int(args.func(args))
        sys.stdout.flush()  # inside the try: a reader that left shows here at the latest
        return code
    except RottoError as exc:
        print(f"rotto: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt as exc:
        if isinstance(exc, Terminated):
            print("rotto: terminated", file=sys.stderr)
            return 128 + signal.SIGTERM
        print("rotto: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:
        # the reader of our output left (``rotto library info lib.h5 | head``): stop quietly,
        # with stdout pointed at /dev/null so that the interpreter's final flush cannot fail
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell reports a command killed by it
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
