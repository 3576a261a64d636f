"""The thesis's section-5.3 figures beside a walk's, computed from the run.

Section 5.3 (Fig. 5.16) reports, for the five-mass mechanism walking forward with
``phi_2max = 20 deg``: a 0.54 s step (1.85 Hz) of 0.24 m, 0.45 m/s; after an increase of
the energy set point a 0.49 s step (2.04 Hz), 0.49 m/s; with too little energy the
mechanism slows down and steps on the spot from about 19 s; a stable regime between 12
and 15 s. It gives neither the set points (in J, nor their energy's zero), nor the loops'
gains, nor the knee's flexion: the comparison is of behaviour and of magnitude, and every
difference is reported as measured, not judged against a tolerance chosen here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from walking.walkers.walker import ThesisRow, thesis_table

#: (quantity, thesis value, unit, which segment of the walk: 0 the first set point, 1 the
#: second) from section 5.3's text
THESIS: tuple[tuple[str, float, str, int], ...] = (
    ("step_time_s", 0.54, "s", 0),
    ("step_length_m", 0.24, "m", 0),
    ("speed_m_s", 0.45, "m/s", 0),
    ("step_time_s", 0.49, "s", 1),
    ("speed_m_s", 0.49, "m/s", 1),
)


def rows(metrics: Mapping[str, Any]) -> list[ThesisRow]:
    """The thesis's figures beside the walk's: one row per figure, with the walk's value
    over the last steps of the matching set-point segment (``metrics["segments"]``), its
    verdict ``"measured"`` (the thesis gives no tolerance: the difference is reported as
    measured) or ``"not measured"`` where the walk has no such segment or no steps in it."""
    segs = metrics.get("segments") or []
    out = []
    for key, thesis, unit, k in THESIS:
        ours = segs[k].get(key) if k < len(segs) else None
        where = f"set point {k + 1}" + (f", {segs[k]['setpoint_J']:g} J" if k < len(segs) else "")
        verdict = "not measured" if ours is None else "measured"
        out.append(ThesisRow(key, thesis, ours, unit, verdict, where))
    return out


def table(metrics: Mapping[str, Any]) -> str:
    """:func:`rows` as a Markdown table."""
    return thesis_table(rows(metrics), "5.3")
