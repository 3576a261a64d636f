"""3-D motion of ROTTO (thesis section 5.4): the robot's legs on a compliant ground with
position loops (:mod:`.robot`), its frontal swinging (:mod:`.frontal`), its 3-D walk
(:mod:`.walk`) and the same controllers on MuJoCo (:mod:`.mujoco_engine`, loaded on first
use: ``pip install rotto[mujoco]``)."""

from typing import Any

from walking.spatial.frontal import FrontalLaw, SwingRun, swing
from walking.spatial.robot import LegGains, LegLoops, Rotto3D, stand
from walking.spatial.walk import WalkRun, summary, thesis_rows, walk

__all__ = [
    "FrontalLaw",
    "LegGains",
    "LegLoops",
    "MujocoRotto",
    "Rotto3D",
    "SwingRun",
    "WalkRun",
    "stand",
    "summary",
    "swing",
    "thesis_rows",
    "walk",
    "walk_mujoco",
]


def __getattr__(name: str) -> Any:
    """``MujocoRotto`` and ``walk_mujoco`` import MuJoCo, an optional dependency."""
    if name == "MujocoRotto":
        from walking.spatial.mujoco_engine import MujocoRotto

        return MujocoRotto
    if name == "walk_mujoco":
        from walking.spatial.mujoco_engine import walk as walk_mujoco

        return walk_mujoco
    raise AttributeError(f"module 'walking.spatial' has no attribute {name!r}")
