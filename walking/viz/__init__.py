"""walking.viz: what a person looks at. Motions in the world frame (:class:`Motion`), the
browser viewer (Meshcat live and offline HTML) and the thesis-style figures
(:mod:`walking.viz.plots`). It draws objects of every layer below it and is imported by
none of them."""

from walking.viz import plots
from walking.viz.motion import Motion, full_model
from walking.viz.orbits import BranchCurve, basin_plot, bifurcation_diagram, branch_curve
from walking.viz.viewer import (
    DEFAULT_FPS,
    VIEWS,
    LiveViewer,
    Scene,
    build_scene,
    export_html,
    pose_scene,
    scene_html,
)
from walking.viz.walk import walk_figure
from walking.viz.walk3d import walk3d_figure

__all__ = [
    "BranchCurve",
    "basin_plot",
    "bifurcation_diagram",
    "branch_curve",
    "DEFAULT_FPS",
    "VIEWS",
    "LiveViewer",
    "Motion",
    "Scene",
    "build_scene",
    "export_html",
    "full_model",
    "plots",
    "pose_scene",
    "scene_html",
    "walk_figure",
    "walk3d_figure",
]
