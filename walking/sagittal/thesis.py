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

from typing import Any

#: (quantity, thesis value, unit, which segment of the walk: 0 the first set point, 1 the
#: second) from section 5.3's text
THESIS: tuple[tuple[str, float, str, int], ...] = (
    ("step_time_s", 0.54, "s", 0),
    ("step_length_m", 0.24, "m", 0),
    ("speed_m_s", 0.45, "m/s", 0),
    ("step_time_s", 0.49, "s", 1),
    ("speed_m_s", 0.49, "m/s", 1),
)


def rows(metrics: dict[str, Any]) -> list[dict[str, Any]]:
    """The thesis's figures beside the walk's: one row per figure, with the walk's value
    over the last steps of the matching set-point segment (``metrics["segments"]``) and
    the relative difference (None where the walk has no such segment or no steps in it)."""
    segs = metrics.get("segments") or []
    out = []
    for key, thesis, unit, k in THESIS:
        ours = segs[k].get(key) if k < len(segs) else None
        out.append(
            {
                "quantity": key,
                "segment": k,
                "setpoint_J": segs[k]["setpoint_J"] if k < len(segs) else None,
                "thesis": thesis,
                "ours": ours,
                "unit": unit,
                "relative_difference": None if ours is None else (ours - thesis) / thesis,
            }
        )
    return out


def table(metrics: dict[str, Any]) -> str:
    """:func:`rows` as a Markdown table."""
    lines = [
        "| quantity | set point [J] | thesis | ours | difference |",
        "|---|---|---|---|---|",
    ]
    for r in rows(metrics):
        ours = "-" if r["ours"] is None else f"{r['ours']:.3f} {r['unit']}"
        diff = (
            "-" if r["relative_difference"] is None else f"{100 * r['relative_difference']:+.1f} %"
        )
        hs = "-" if r["setpoint_J"] is None else f"{r['setpoint_J']:g}"
        lines.append(
            f"| {r['quantity']} (set point {r['segment'] + 1}) | {hs} | {r['thesis']:g} "
            f"{r['unit']} | {ours} | {diff} |"
        )
    return "\n".join(lines)
