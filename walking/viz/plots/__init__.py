"""Figures of motions: joint angles, phase portraits, stick figures, centre of mass, energy.

Every function builds on :class:`matplotlib.figure.Figure` directly, never on ``pyplot``:
no window and no global figure registry, so it runs under any backend (Agg included) and
figures are freed with their last reference. Each returns its figure; pass ``fig`` (a
figure or a sub-figure) to draw into an existing layout, as :func:`gait_report` does.
All functions share one style (:data:`STYLE`) and label every axis with its unit.

The families, one module each:

* :mod:`~walking.viz.plots.gait`: the gait figures (:func:`joint_angles`, :func:`energy`,
  :func:`phase_portrait`) and the summary figure of a gait (:func:`gait_report`);
* :mod:`~walking.viz.plots.robot`: the robot itself (:func:`skeleton`,
  :func:`stick_figure`, :func:`com_projection`);
* :mod:`~walking.viz.plots.scenario`: the scenario figures of the energy-control chapters
  (:func:`transients`, the figure of ``rotto simulate --plot``, and its parts
  :func:`coordinates`, :func:`energy_tracking`, :func:`coordinate_phase`), which plot angle
  coordinates in deg and deg/s and length coordinates in m and m/s
  (:func:`coordinate_units`);
* :mod:`~walking.viz.plots.generic`: :func:`curves` draws any other curves with
  unit-checked axis labels, and :func:`layout` composes figures into one;
* :mod:`~walking.viz.plots.library`: a gait library over its grid (:func:`library_map`);
* :mod:`~walking.viz.plots.style`: what they share (:data:`STYLE`, :func:`series_style`,
  :func:`is_flat`, :data:`UNITS`, :func:`save`).

Rules every figure keeps, so that a person can read it:

* no two curves of one axes look the same: curve k has colour k mod 10 and line style
  k // 10 (:func:`series_style`, 40 distinct curves);
* angles in one unit per figure, degrees (deg, deg/s), as the command line prints them;
  :func:`curves` refuses axis labels that mix deg and rad in one figure;
* no constant or pure-noise panels: data whose range is below :data:`FLAT_RANGE` (SI
  units) are not drawn; a note says what they are and their value;
* short titles that do not overlap (constrained layout), and a legend for every marker.
"""

from walking.viz.plots.gait import energy, gait_report, joint_angles, phase_portrait
from walking.viz.plots.generic import Curve, angle_units, curves, layout
from walking.viz.plots.library import library_map
from walking.viz.plots.robot import PLANES, Plane, com_projection, skeleton, stick_figure
from walking.viz.plots.scenario import coordinate_phase, coordinates, energy_tracking, transients
from walking.viz.plots.style import (
    FLAT_RANGE,
    FOOT_COLOUR,
    FORMATS,
    LINESTYLES,
    N_COLOURS,
    ROBOT_COLOUR,
    STYLE,
    UNITS,
    coordinate_units,
    is_flat,
    save,
    series_style,
)

__all__ = [
    "FLAT_RANGE",
    "FOOT_COLOUR",
    "FORMATS",
    "LINESTYLES",
    "N_COLOURS",
    "PLANES",
    "ROBOT_COLOUR",
    "STYLE",
    "UNITS",
    "Curve",
    "Plane",
    "angle_units",
    "com_projection",
    "coordinate_phase",
    "coordinate_units",
    "coordinates",
    "curves",
    "energy",
    "energy_tracking",
    "gait_report",
    "is_flat",
    "joint_angles",
    "layout",
    "library_map",
    "phase_portrait",
    "save",
    "series_style",
    "skeleton",
    "stick_figure",
    "transients",
]
