"""3-D motion of ROTTO (thesis section 5.4): the robot's legs on a compliant ground with
position loops (:mod:`.robot`), its frontal swinging (:mod:`.frontal`; the optimal law on
its two-link reduction, :mod:`.reduction`), its 3-D walk (:mod:`.walk`) and the same
controllers on MuJoCo (:mod:`.mujoco_engine`, loaded on first use:
``pip install rotto[mujoco]``)."""

from typing import Any

from walking.spatial.frontal import FrontalLaw, SwingRun, frontal_law, swing
from walking.spatial.reduction import EdgeReduction
from walking.spatial.robot import LegGains, LegLoops, Rotto3D, stand
from walking.spatial.walk import Push, WalkRun, summary, thesis_rows, walk

__all__ = [
    "EdgeReduction",
    "FrontalLaw",
    "LegGains",
    "LegLoops",
    "MujocoRotto",
    "Push",
    "Rotto3D",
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
    """``MujocoRotto`` and ``walk_mujoco`` import MuJoCo, an optional dependency."""
    if name == "MujocoRotto":
        from walking.spatial.mujoco_engine import MujocoRotto

        return MujocoRotto
    if name == "walk_mujoco":
        from walking.spatial.mujoco_engine import walk as walk_mujoco

        return walk_mujoco
    raise AttributeError(f"module 'walking.spatial' has no attribute {name!r}")
