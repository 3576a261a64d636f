"""3-D motion of ROTTO (thesis section 5.4): the robot's legs on a compliant ground with
position loops (:mod:`.robot`), its frontal swinging (:mod:`.frontal`; the optimal law on
its two-link reduction, :mod:`.reduction`), its 3-D walk (the walker and its run,
:mod:`.walk`; its controller, :mod:`.controller`; its measures, :mod:`.measures`; its stride
map, :mod:`.stride`) and MuJoCo's engine for the same walker (:mod:`.mujoco_engine`,
loaded on first use: ``pip install rotto[mujoco]``)."""

from typing import Any

from walking.walkers.spatial.frontal import FrontalLaw, SwingRun, frontal_law, swing
from walking.walkers.spatial.measures import WalkRun, summary, thesis_rows
from walking.walkers.spatial.reduction import EdgeReduction
from walking.walkers.spatial.robot import LegGains, LegLoops, Rotto3D, stand
from walking.walkers.spatial.walk import RottoWalker, walk
from walking.walkers.walker import Push

__all__ = [
    "EdgeReduction",
    "FrontalLaw",
    "LegGains",
    "LegLoops",
    "MujocoEngine",
    "MujocoRotto",
    "Push",
    "Rotto3D",
    "RottoWalker",
    "SwingRun",
    "WalkRun",
    "frontal_law",
    "stand",
    "summary",
    "swing",
    "thesis_rows",
    "walk",
    "walk_mujoco",
]


def __getattr__(name: str) -> Any:
    """``MujocoRotto``, ``MujocoEngine`` and ``walk_mujoco`` import MuJoCo (optional)."""
    if name == "MujocoRotto":
        from walking.walkers.spatial.mujoco_engine import MujocoRotto

        return MujocoRotto
    if name == "MujocoEngine":
        from walking.walkers.spatial.mujoco_engine import MujocoEngine

        return MujocoEngine
    if name == "walk_mujoco":
        from walking.walkers.spatial.mujoco_engine import walk as walk_mujoco

        return walk_mujoco
    raise AttributeError(f"module 'walking.walkers.spatial' has no attribute {name!r}")
