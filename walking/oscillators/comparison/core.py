"""The comparison's tolerances, energy conventions and verdicts (:class:`Verdict`,
:func:`compare`, :func:`claim`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

CLOSED_FORM_RTOL = 1e-6
"""a closed form of the thesis against the integrated run (the scenarios integrate at
rtol 1e-10; the relay ratios hold to ~1e-9)"""
IMPACT_RTOL = 2e-4
"""the welded mechanism's first impact against the rigid-body impact of (3.60)-(3.71): the
bundled URDF's left and right halves differ by ~1e-4 in M[0, 0]
(tests/test_frontal_reference.py)"""
SIM_TIME_RTOL = 0.2
"""a transient time the thesis reports from its own simulation: read off its figures to
one or two digits, with gains it does not give"""
EXPERIMENT_TIME_RTOL = 0.3
"""a transient time from the experiment ("of the order of 14 s", "approximately 8 s")"""
COUNT_ATOL = 1.0
"""oscillation counts: one either way (a transient may end within a swing)"""
ENERGY_RTOL = 0.1
"""an energy level the thesis reads off its figures (0.38 J, 0.3 J)"""
AMPLITUDE_ATOL_DEG = 0.5
"""the experiment's "1 degree less" amplitude on carpet [deg]"""
BAND = 0.05
"""relative band of the transient times (:func:`walking.oscillators.scenarios.transient_time`):
inside it the energy is "at" its set point"""
START_RTOL = 0.1
"""a step is comparable when it starts within this fraction of the step size of the
thesis's starting level"""
STEADY_ATOL = 1e-3
"""[J] steady energy error of the frictionless VLP runs (tests/test_vlp_scenarios.py):
"below the set point" means below by more than this"""
CENTRE_ATOL_DEG = 0.1
"""[deg] a smaller shift of the oscillation centre is not called a deflection"""
SEVERAL_SWINGS = 2
""""several oscillations per passage": at least this many swings (zero crossings of the
angle, the count of Table 3.1)"""

#: energy conventions, cited by the rows
E_VLP = "H from the pendulum hanging at rest with l = l0 (mid-stroke); g = +9.81 down"
E_DP = "H from the hanging rest q = 0 (the thesis's zero is at O, g = -9.81)"
E_FRONTAL = (
    "H from rest in double support (phi = body roll = 0); g = +9.81 (the printed g = -9.81 "
    "would make the inverted mechanism hang)"
)

Status = Literal["agrees", "differs", "not comparable"]


@dataclass(frozen=True)
class Verdict:
    """A verdict computed from a run: its status and the evidence, one part per claim."""

    status: Status
    parts: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.status}: " + "; ".join(self.parts)


def combine(*verdicts: Verdict) -> Verdict:
    """All claims of a row: ``differs`` if one differs, else ``not comparable`` if one
    cannot be compared, else ``agrees``."""
    statuses = {v.status for v in verdicts}
    status: Status = (
        "differs"
        if "differs" in statuses
        else "not comparable"
        if "not comparable" in statuses
        else "agrees"
    )
    return Verdict(status, tuple(p for v in verdicts for p in v.parts))


def _num(x: Any, unit: str = "", digits: int = 3) -> str:
    if x is None:
        return "not reached"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int | float):
        return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"
    return str(x)


def _label(label: str) -> str:
    return f"{label}: " if label else ""


def compare(
    label: str,
    ours: float | None,
    thesis: float,
    unit: str = "",
    *,
    rtol: float | None = None,
    atol: float | None = None,
    digits: int = 3,
    against: str = "thesis",
) -> Verdict:
    """``ours`` against ``thesis`` within ``rtol`` (relative) or ``atol`` (absolute);
    ``against`` names where the reference value comes from."""
    if atol is not None and rtol is None:
        tol, tol_text = atol, _num(atol, unit)
    elif rtol is not None and atol is None:
        tol = rtol * abs(thesis)
        tol_text = f"{100 * rtol:g} %" if rtol >= 0.01 else f"{rtol:.0e} relative"
    else:
        raise ValueError("give exactly one of rtol and atol")
    if ours is None or not math.isfinite(ours):
        return Verdict(
            "differs",
            (f"{_label(label)}not reached in this run ({against} {_num(thesis, unit, 6)})",),
        )
    pair = f"ours {_num(ours, unit, digits)} vs {against} {_num(thesis, unit, 6)}"
    d = ours - thesis
    if abs(d) <= tol:
        return Verdict("agrees", (f"{_label(label)}within {tol_text} ({pair})",))
    by = f"{d:+.3g}" + (f" {unit}" if unit else "")
    return Verdict("differs", (f"{_label(label)}differs by {by} ({pair}; tolerance {tol_text})",))


def claim(label: str, holds: bool, evidence: str) -> Verdict:
    """A property the thesis claims, evaluated on the run: ``label: yes/no (evidence)``."""
    return Verdict("agrees" if holds else "differs", (f"{label}: {_num(holds)} ({evidence})",))


def not_comparable(label: str, why: str) -> Verdict:
    return Verdict("not comparable", (f"{_label(label)}not comparable ({why})",))
