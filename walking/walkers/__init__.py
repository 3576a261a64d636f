"""The walkers of chapter 5 and the engines that run them.

:mod:`.walker` is what every walker shares (the :class:`~.walker.Walker` and
:class:`~.walker.Engine` interfaces, one :class:`~.walker.Push`, the
:class:`~.walker.WalkSummary`, the :class:`~.walker.ThesisRow`); :mod:`.engines` runs a
walker on rotto's hybrid integrator (and names MuJoCo's engine). The five-mass biped
walking in the sagittal plane (section 5.3) is :mod:`.sagittal`; ROTTO walking in 3-D
(section 5.4) is :mod:`.spatial`, with MuJoCo's engine for it. How to add a walker or an
engine: ``docs/extending.md``.
"""

from walking.walkers.walker import (
    Engine,
    Push,
    PushOutcome,
    ThesisRow,
    Walker,
    WalkError,
    WalkStart,
    WalkSummary,
    check_walk,
    parse_push,
    thesis_table,
)

__all__ = [
    "Engine",
    "Push",
    "PushOutcome",
    "ThesisRow",
    "WalkError",
    "WalkStart",
    "WalkSummary",
    "Walker",
    "check_walk",
    "parse_push",
    "thesis_table",
]
