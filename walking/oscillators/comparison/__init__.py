"""The thesis's numbers beside ours: the comparison table of ``rotto simulate --compare``.

Each :class:`Row` names a scenario, the quantity, what the thesis reports (with its
source), how to read our value from the run, the convention both use, a note on what the
thesis leaves open, and how the *verdict* is computed from the run. Nothing in the verdict
column is fixed text: a number is set against the thesis's with a stated tolerance
(``agrees: within 20 % (ours 0.45 s vs thesis 0.49 s)``, ``differs: ... differs by
+0.3 s (...)``), and a property the thesis claims is evaluated on the run
(``periodic orbit: yes (...)``). The tolerances are the named constants below.

A step of a multi-step protocol is compared only when the run starts it where the thesis
does (within :data:`START_RTOL` of the step); a short run (``--short``) starts multi-step
protocols at their last step, from rest, so some of its steps are "not comparable".
"""

from __future__ import annotations

from walking.oscillators.comparison.core import (
    AMPLITUDE_ATOL_DEG,
    BAND,
    CENTRE_ATOL_DEG,
    CLOSED_FORM_RTOL,
    COUNT_ATOL,
    E_DP,
    E_FRONTAL,
    E_VLP,
    ENERGY_RTOL,
    EXPERIMENT_TIME_RTOL,
    IMPACT_RTOL,
    SEVERAL_SWINGS,
    SIM_TIME_RTOL,
    START_RTOL,
    STEADY_ATOL,
    Status,
    Verdict,
    claim,
    combine,
    compare,
    not_comparable,
)
from walking.oscillators.comparison.rows import KEYS, MISSING, ROWS, Row, comparison, markdown
from walking.oscillators.comparison.steps import SetpointStep, step_verdict, steps, swings
from walking.oscillators.comparison.verdicts import (
    blocked_verdict,
    dp_friction_10x_verdict,
    dp_static_torque_verdict,
    dp_steps_verdict,
    experimental_verdict,
    friction_verdict,
    frontal_static_torque_verdict,
    frontal_steps_verdict,
    pd_verdict,
    relay_verdict,
    surfaces_verdict,
    vlp_friction_verdict,
    vlp_gamma_verdict,
    vlp_steps_verdict,
)

__all__ = [
    "AMPLITUDE_ATOL_DEG",
    "BAND",
    "CENTRE_ATOL_DEG",
    "CLOSED_FORM_RTOL",
    "COUNT_ATOL",
    "ENERGY_RTOL",
    "EXPERIMENT_TIME_RTOL",
    "E_DP",
    "E_FRONTAL",
    "E_VLP",
    "IMPACT_RTOL",
    "KEYS",
    "MISSING",
    "ROWS",
    "Row",
    "SEVERAL_SWINGS",
    "SIM_TIME_RTOL",
    "START_RTOL",
    "STEADY_ATOL",
    "SetpointStep",
    "Status",
    "Verdict",
    "blocked_verdict",
    "claim",
    "combine",
    "compare",
    "comparison",
    "dp_friction_10x_verdict",
    "dp_static_torque_verdict",
    "dp_steps_verdict",
    "experimental_verdict",
    "friction_verdict",
    "frontal_static_torque_verdict",
    "frontal_steps_verdict",
    "markdown",
    "not_comparable",
    "pd_verdict",
    "relay_verdict",
    "step_verdict",
    "steps",
    "surfaces_verdict",
    "swings",
    "vlp_friction_verdict",
    "vlp_gamma_verdict",
    "vlp_steps_verdict",
]
