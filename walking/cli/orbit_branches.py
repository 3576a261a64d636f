"""The branch file of ``rotto orbit continue``: the outputs claimed, what the command asked
for and the record it is computed for (a rerun with the same request resumes it), the file
kept as the branches grow, and the command line that resumes an interrupted run."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from walking.cli.options import output

if TYPE_CHECKING:
    from rotto_dyn.bifurcation import FileStatus


class BranchKeeper:
    """The branch file of ``orbit continue -o``: rewritten (atomically) after each accepted
    point, with the branches followed so far; without ``-o`` it keeps them in memory only."""

    def __init__(self, path: Path | None, record: Any, saved: Any) -> None:
        self.path = path
        self.record = record
        self.branches: dict[str, Any] = dict(saved.branches) if saved is not None else {}
        #: points each branch had in the file it resumes
        self.resumed = {label: len(br.points) for label, br in self.branches.items()}
        #: points each branch found in this run
        self.computed: dict[str, int] = {}

    def progress(self, label: str, bar: Any) -> Any:
        """The progress callback of the branch ``label``: its bar, and the count of the
        points this run found."""

        def found(pt: Any) -> None:
            bar.update(1)
            self.computed[label] = self.computed.get(label, 0) + 1

        return found

    def keep(self, label: str, branch: Any) -> None:
        """``branch`` so far (or finished) as the branch ``label``, written at once."""
        self.branches[label] = branch
        self.write("running", f"{label}: {branch.message}")

    def checkpoint(self, label: str) -> Any:
        return (lambda branch: self.keep(label, branch)) if self.path is not None else None

    def write(self, status: FileStatus, message: str) -> None:
        if self.path is not None:
            from rotto_dyn.bifurcation import save_branches

            save_branches(self.path, self.record, list(self.branches.items()), status, message)

    @property
    def points(self) -> int:
        return sum(len(br.points) for br in self.branches.values())

    def interrupted(self) -> None:
        """Mark the branch being followed interrupted and write the file so."""
        from dataclasses import replace

        message = f"interrupted after {self.points} points"
        for label, br in self.branches.items():
            if not br.finished:
                self.branches[label] = replace(br, status="interrupted", message=message)
        self.write("interrupted", message)


def continue_request(args: argparse.Namespace, guess: np.ndarray) -> dict[str, Any]:
    """What ``orbit continue`` was asked, by its options: a rerun with the same request
    resumes its branch file."""
    return {
        "target": args.target,
        "--slope": float(args.slope),
        "--to": float(args.to),
        "--ds": float(args.ds),
        "--max-points": int(args.max_points),
        "--period-two": bool(args.period_two),
        "--guess": None if args.guess is None else ",".join(repr(float(g)) for g in guess),
    }


def continue_outputs(args: argparse.Namespace) -> Path | None:
    """The branch file ``orbit continue`` writes (None: none), once its outputs are claimed
    and its target is known to be a bundled walker."""
    from rotto_dyn.bifurcation import BRANCH_FORMAT
    from rotto_dyn.errors import OutputError, ParameterError
    from rotto_dyn.model import MODELS

    output(args, args.plot, "figure")
    path: Path | None = output(args, args.output, BRANCH_FORMAT, adds_to=True)
    if path is not None and args.plot and Path(args.plot).resolve() == path.resolve():
        raise OutputError(f"{path}: the branch file and the --plot figure need two files")
    if args.target not in MODELS:
        raise ParameterError(
            f"{args.target}: continuation in slope is for a bundled walker ({', '.join(MODELS)})"
        )
    return path


def branch_record(target: str, request: dict[str, Any], settings: Any, step_settings: Any) -> Any:
    """What the branch file is computed for (a rerun with the same record resumes it)."""
    from rotto_dyn.bifurcation import BranchRecord
    from rotto_dyn.model import load_model

    return BranchRecord(
        model=target,
        parameters_hash=load_model(target).parameters_hash,
        parameter="slope [rad]",
        request=request,
        settings=settings,
        step_settings=step_settings,
    )


def resume_command(args: argparse.Namespace, request: dict[str, Any]) -> str:
    """The command line that resumes the branch file (without ``--force``, which would start
    it afresh); ``--option=value``, so that a value such as ``-0.3,1.2`` stays a value."""
    import shlex

    words = ["rotto", "orbit", "continue", str(request["target"])]
    for key, value in request.items():
        if key != "target" and value is not None and value is not False:
            words.append(key if value is True else f"{key}={value}")
    words += ["-o", str(args.output)]
    if args.plot:
        words += ["--plot", args.plot]
    words += [flag for flag, on in (("--quiet", args.quiet), ("--json", args.json)) if on]
    return shlex.join(words)


def resumable(args: argparse.Namespace, path: Path | None, record: Any) -> Any:
    """The branch file at ``path`` to resume (None: start afresh), refused when it holds
    a finished run or another request's, unless ``--force``."""
    if path is None or args.force or not path.exists():
        return None
    from rotto_dyn.bifurcation import load_branches
    from rotto_dyn.errors import OutputError
    from rotto_dyn.orbit import OrbitError

    try:
        saved = load_branches(path)
    except OrbitError as exc:
        raise OutputError(f"{exc}; pass --force to replace it") from None
    if not saved.resumable:
        raise OutputError(
            f"{path} exists and holds a {saved.status} run; pass --force to replace it"
        )
    differs = saved.record.differences(record)
    if differs:
        raise OutputError(
            f"{path} holds an interrupted run of another request ({'; '.join(differs)}): rerun "
            "that request to resume it, or pass --force to start afresh"
        )
    return saved
