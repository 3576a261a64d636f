"""What the walk commands share: their progress bar, and the log an interrupted walk keeps
to resume from (``--save-log``, marked interrupted with the request that made it)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rotto_dyn.errors import OutputError
from walking.cli.options import jsonable, same_command


def _request(args: argparse.Namespace, keys: Sequence[str]) -> dict[str, Any]:
    return {k: getattr(args, k, None) for k in keys}


def walk_progress(args: argparse.Namespace) -> tuple[Any, Callable[[float], None]]:
    """A progress bar of the seconds walked (on stderr; none with --json or --quiet) and the
    ``progress(t)`` a walker calls after each piece."""
    from tqdm import tqdm

    bar = tqdm(
        total=args.duration,
        unit="s",
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s walked [{elapsed}<{remaining}]",
        disable=args.json or args.quiet,
        file=sys.stderr,
        dynamic_ncols=True,
    )

    def progress(t: float) -> None:
        bar.update(t - bar.n)

    return bar, progress


@dataclass(frozen=True)
class Resumable:
    """The log of an interrupted walk to resume: its path and the time it reached [s]."""

    path: Path
    t_s: float

    def log(self) -> Any:
        """The whole log, in memory."""
        from rotto_dyn.logfile import load_log

        return load_log(self.path).log

    def pieces(self) -> Iterator[Any]:
        """The log in consecutive parts, read one at a time
        (:func:`rotto_dyn.logfile.log_pieces`)."""
        from rotto_dyn.logfile import log_pieces

        return (part.log for part in log_pieces(self.path))


def interrupted_walk(args: argparse.Namespace, keys: Sequence[str]) -> Resumable | None:
    """The walk to resume: ``--save-log`` names the log of an interrupted walk of the same
    request (the options ``keys``; without ``--force``), else None. A log of another
    request is refused."""
    if args.save_log is None or args.force or not Path(args.save_log).is_file():
        return None
    from rotto_dyn.logfile import is_log_file, log_header

    if not is_log_file(args.save_log):
        return None  # the output rule refuses it
    meta, _ = log_header(args.save_log)
    stopped = meta["metrics"].get("interrupted")
    if not isinstance(stopped, dict):
        return None  # a finished walk's log: replaced only with --force
    asked, stored = _request(args, keys), stopped.get("request", {})
    differ = sorted(k for k in keys if jsonable(asked[k]) != stored.get(k))
    if differ:
        raise OutputError(
            f"{args.save_log} holds an interrupted walk of another request (it differs in "
            f"{', '.join('--' + k.replace('_', '-') for k in differ)}); give the same options "
            "to resume it, or --force to walk afresh"
        )
    if args.duration < stopped["t_s"]:
        raise OutputError(
            f"{args.save_log} holds {stopped['t_s']:g} s of this walk already, more than "
            f"--duration {args.duration:g}; give a longer duration or --force"
        )
    if not args.quiet and not args.json:
        print(f"resuming the walk in {args.save_log} at t = {stopped['t_s']:g} s", file=sys.stderr)
    return Resumable(Path(args.save_log), float(stopped["t_s"]))


def keep_interrupted(
    args: argparse.Namespace,
    log: Any,
    keys: Sequence[str],
    name: str = "five-mass walk",
    cannot: str | None = None,
) -> None:
    """Ctrl-C or SIGTERM in a walk: store the pieces walked (``--save-log``), a complete log
    marked interrupted with the request (the options ``keys``), and say how to go on;
    ``cannot``: why this walk does not resume, if it does not."""
    if log is None or args.save_log is None or cannot is not None:
        why = (
            cannot
            if cannot is not None
            else "not one piece of it was done"
            if log is None
            else "without --save-log"
        )
        print(f"walk stopped; nothing kept to resume from ({why})", file=sys.stderr)
        return
    from rotto_dyn.logfile import save_log

    t = float(log.t[-1])
    stopped = {"t_s": t, "request": jsonable(_request(args, keys))}
    save_log(args.save_log, log, name=f"{name} (interrupted)", metrics={"interrupted": stopped})
    print(
        f"walk stopped at t = {t:g} s of {args.duration:g} s: the walk so far is in "
        f"{args.save_log}; {same_command()} resumes it there (not walked again)",
        file=sys.stderr,
        flush=True,
    )


def keep_streamed(
    args: argparse.Namespace,
    writer: Any,
    t: float | None,
    resumed: Resumable | None,
    keys: Sequence[str],
) -> None:
    """Ctrl-C or SIGTERM in a walk whose log was being written as it went (``writer``, a
    :class:`rotto_dyn.logfile.LogWriter`; its samples end at the last piece walked, ``t``
    [s]): complete it, marked interrupted with the request (the options ``keys``), and say
    how to go on; if nothing was walked beyond the log it resumed (``resumed``), that log
    stays as it was."""
    before = resumed.t_s if resumed is not None else None
    if writer.samples == 0 or t is None or (before is not None and writer.last_t <= before):
        writer.discard()
        why = "not one piece of it was done" if before is None else f"{args.save_log} as it was"
        print(f"walk stopped; nothing new kept ({why})", file=sys.stderr)
        return
    t = writer.last_t
    stopped = {"t_s": t, "request": jsonable(_request(args, keys))}
    writer.close("completed", f"interrupted at t = {t:g} s", metrics={"interrupted": stopped})
    print(
        f"walk stopped at t = {t:g} s of {args.duration:g} s: the walk so far is in "
        f"{args.save_log}; {same_command()} resumes it there (not walked again)",
        file=sys.stderr,
        flush=True,
    )
