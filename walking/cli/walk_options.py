"""The option families of ``rotto walk five-mass`` and ``rotto walk rotto``, each built once:
where the step comes from, the energy set point, the law, pushes, duration, outputs."""

from __future__ import annotations

import argparse

from walking.cli.options import add_force, add_json, figure_file, number

#: the step constraints a walk takes without a gait file
CONSTRAINTS = ("reduced", "compass", "linear", "sinusoidal")


def step_source(p: argparse.ArgumentParser, gait_help: str, library: bool = False) -> None:
    src = p.add_mutually_exclusive_group()
    src.add_argument("--gait", metavar="FILE", help=gait_help)
    if library:
        src.add_argument(
            "--library",
            metavar="LIB",
            help="take the step from a library of ROTTO's steps (`rotto library build rotto "
            "--stage 15 --feasible`): the feasible gait nearest --step-length and "
            "--step-time whose support leg sweeps monotonically, at its own amplitude",
        )
        p.add_argument(
            "--step-length",
            type=number(0.0, 1.0, lo_open=True),
            metavar="M",
            help="with --library: the step length asked [m] (default 0.09, the thesis's)",
        )
        p.add_argument(
            "--step-time",
            type=number(0.0, 5.0, lo_open=True),
            metavar="S",
            help="with --library: the step time asked [s] (default 0.35, the ladder's)",
        )
        p.add_argument(
            "--speed",
            metavar="T:V,...",
            help="with --library: walk at forward speeds [m/s] from times [s] on, e.g. "
            "'0:0.06,15:0.1': each speed takes the library's step of that speed times the "
            "walk's 0.5 s stance, and a loop on the speed walked scales it",
        )
    src.add_argument(
        "--constraint",
        choices=CONSTRAINTS,
        default="reduced",
        help="the constraint without --gait: the ballistic step of the reduced five-mass "
        "biped (Fig. 5.14 b, default), the compass's of section 5.2.3, or a plain linear "
        "or sinusoidal one of the same amplitude",
    )
    p.add_argument("--group", help="the gait's group in --gait FILE (when it holds several)")


def energy(p: argparse.ArgumentParser, default: str) -> None:
    energy = p.add_mutually_exclusive_group()
    energy.add_argument(
        "--energy",
        type=number(0.0, lo_open=True),
        default=None,
        metavar="J",
        help=f"energy set point H_s [J], counted from standing still (default {default})",
    )
    energy.add_argument(
        "--schedule",
        metavar="T:J,...",
        help="set points from times on, e.g. '0:1,12:1.5,20:0.5' [s:J]",
    )


def duration(p: argparse.ArgumentParser, default: float) -> None:
    p.add_argument(
        "--duration",
        type=number(0.0, 3600.0, lo_open=True),
        default=default,
        metavar="S",
        help=f"how long to walk [s] (default {default:g})",
    )


def outputs(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plot", type=figure_file, metavar="FILE", help="figure (.png, .svg, .pdf)")
    p.add_argument(
        "--save-log",
        metavar="H5",
        help="write the walk (HDF5) for `rotto export-html` / `rotto view` / `rotto log show`",
    )


def common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_json(p)
    add_force(p)


def law(p: argparse.ArgumentParser, choices: list[str], default: str, help: str) -> None:
    """``--law``: the energy law, one of ``choices``."""
    p.add_argument("--law", choices=choices, default=default, help=help)


def pushes(p: argparse.ArgumentParser, metavar: str, help: str) -> None:
    """``--push``, repeatable: read by :func:`walking.walkers.walker.parse_push`."""
    p.add_argument("--push", action="append", metavar=metavar, help=help)


def compare(p: argparse.ArgumentParser, help: str) -> None:
    """``--compare``: the thesis's figures beside the walk's."""
    p.add_argument("--compare", action="store_true", help=help)
