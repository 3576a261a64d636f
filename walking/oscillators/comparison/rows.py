"""The rows of the table (:data:`ROWS`), and the table itself (:func:`comparison`,
:func:`markdown`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from rotto_dyn.params import parameters
from walking.oscillators.comparison.core import E_DP, E_FRONTAL, E_VLP, Verdict, _num
from walking.oscillators.comparison.steps import (
    _first_impact_ratio,
    _impact_loss_share,
    _list,
    _relay_ratio,
    _steps_text,
    _transients_text,
)
from walking.oscillators.comparison.verdicts import (
    _cycle_text,
    _reaching_text,
    _reaching_verdict,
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
from walking.oscillators.double_pendulum.scenarios import (
    ENERGY_GAMMA,
    FRICTION,
    SG_GAMMA,
    STATIC_TORQUE,
)
from walking.oscillators.frontal.controllers import GAMMA as FRONTAL_GAMMA
from walking.oscillators.scenarios import ScenarioResult


# --------------------------------------------------------------------------- rows
@dataclass(frozen=True)
class Row:
    scenario: str
    quantity: str
    thesis: str
    ours: Callable[[ScenarioResult], str]
    verdict: Callable[[ScenarioResult], Verdict]
    convention: str
    note: str = ""
    """what the thesis leaves open or what explains a difference; no result of ours"""


def _vlp_ratio(law: str) -> float:
    """(2.13)-(2.14): (1 - cos) of successive extremes changes by (l_max/l_min)^3 under
    the swinging relay, (l_min/l_max)^3 under the damping one, with (2.41)."""
    p = parameters("vlp")
    r = (p["l_max"] / p["l_min"]) ** 3
    return r if law == "swing" else 1.0 / r


ROWS: tuple[Row, ...] = (
    Row(
        "vlp-swing",
        "(1 - cos phi) ratio of successive extremes, instantaneous switching (2.39)",
        "(l_max/l_min)^3 = 1.728 (2.13)-(2.14)",
        _relay_ratio,
        relay_verdict(_vlp_ratio("swing")),
        "angles from the downward vertical",
        "a closed form: only the integration tolerance separates the two",
    ),
    Row(
        "vlp-damp",
        "same for the damping law (2.40)",
        "(l_min/l_max)^3 = 0.5787",
        _relay_ratio,
        relay_verdict(_vlp_ratio("damp")),
        "angles from the downward vertical",
        "the same argument as (2.13)-(2.14), which the thesis makes for (2.39) only",
    ),
    Row(
        "vlp-energy-steps",
        "energy feedback (2.44)-(2.46), steps up (Figs. 2.9-2.10)",
        "three limit cycles; several oscillations per passage (no numbers printed)",
        lambda r: (
            f"transients {_list(r.metrics['transient_times_per_step_s'], 's')}; "
            f"{_cycle_text(r)}; steady error {r.metrics['steady_energy_error_J']:.1e} J"
        ),
        vlp_steps_verdict,
        E_VLP,
        "the set points are ours: the thesis prints none",
    ),
    Row(
        "vlp-energy-steps-down",
        "steps down (Figs. 2.11-2.12)",
        "three limit cycles; several oscillations per passage (no numbers printed)",
        lambda r: (
            f"transients {_list(r.metrics['transient_times_per_step_s'], 's')}; {_cycle_text(r)}"
        ),
        vlp_steps_verdict,
        E_VLP,
        "the set points are ours: the thesis prints none",
    ),
    Row(
        "vlp-friction",
        "energy with pivot friction c = 0.01 N m s (Fig. 2.13)",
        "lower than the set point, varying around a value (P-regulator)",
        lambda r: f"steady error {r.metrics['steady_energy_error_J']:.3f} J; {_cycle_text(r)}",
        vlp_friction_verdict,
        E_VLP,
        "a P-regulator leaves a steady error under friction",
    ),
    Row(
        "vlp-experimental",
        "1 J -> 3 J on the setup (2.47)-(2.49), Fig. 2.17",
        "of the order of 14 s (experiment)",
        lambda r: _num(r.metrics.get("transient_1J_to_3J_s"), "s"),
        experimental_verdict(1.0, 3.0, 14.0),
        "H from rest with the slide mid-stroke (E_0 of (2.48) is not given)",
        "the model has no friction; the thesis attributes the length of its experimental "
        "transient to the setup's dissipation, which its model omits too",
    ),
    Row(
        "vlp-experimental-down",
        "3 J -> 1 J on the setup, Fig. 2.20",
        "approximately 8 s (experiment)",
        lambda r: _num(r.metrics.get("transient_3J_to_1J_s"), "s"),
        experimental_verdict(3.0, 1.0, 8.0),
        "as vlp-experimental",
        "without dissipation only the law removes energy, and its effect shrinks with the "
        "error; the thesis credits the setup's dissipation for the speed of its decrease",
    ),
    Row(
        "vlp-gamma",
        "influence of gamma (2.44), Fig. 2.21",
        "smaller gamma, slower transient (as a P-regulator)",
        lambda r: (
            "gamma "
            + ", ".join(
                f"{g:g}/J: {_num(t, 's')}"
                for g, t in zip(
                    r.metrics["gammas_per_J"], r.metrics["transient_time_by_gamma_s"], strict=True
                )
            )
        ),
        vlp_gamma_verdict,
        E_VLP,
        "a gain whose energy ripple stays wider than the 5 % band has no transient time",
    ),
    Row(
        "dp-speed-gradient",
        "speed gradient (3.15): transients 3.8 -> 6 J and 6 -> 8 J (Fig. 3.3)",
        "0.49 s and 0.25 s; closed phase trajectories",
        lambda r: f"{_transients_text(r)}; {_cycle_text(r)}",
        dp_steps_verdict(
            [(3.8, 6.0, 0.49, None), (6.0, 8.0, 0.25, None)], periodic=True, attracting=False
        ),
        E_DP,
        f"times depend on the gain gamma, which the thesis does not give (ours {SG_GAMMA:g}). "
        "At H = H_s the law vanishes and what is left is the free double pendulum: the cycle "
        "the run ends near is closed but neutral (a pair of multipliers on the unit circle, "
        "the conservative motion on the energy level), so no cycle attracts",
    ),
    Row(
        "dp-optimal-up",
        "energy law (3.29)-(3.30), Table 3.1: 0 -> 1 J and 1 -> 2 J",
        "7.5 s / 8 oscillations and 4 s / 5 (experiment 13 s / 9, 7 s / 5)",
        _transients_text,
        dp_steps_verdict([(0.0, 1.0, 7.5, 8.0), (1.0, 2.0, 4.0, 5.0)]),
        E_DP,
        f"against the simulation column; gamma of (3.30) not given (ours {ENERGY_GAMMA:g} "
        "rad/J); the run starts at 0.05 J, a 0 J start has no turning point",
    ),
    Row(
        "dp-optimal-down",
        "Table 3.1: 2 -> 1 J",
        "4 s / 5 oscillations (experiment 7 s / 5)",
        _transients_text,
        dp_steps_verdict([(2.0, 1.0, 4.0, 5.0)]),
        E_DP,
        f"against the simulation column; gamma not given (ours {ENERGY_GAMMA:g} rad/J)",
    ),
    Row(
        "dp-friction",
        "Table 3.1 with friction: 0 -> 1 J",
        "9 s / 9 oscillations (experiment 13 s / 10)",
        _transients_text,
        dp_steps_verdict([(0.0, 1.0, 9.0, 9.0)]),
        E_DP,
        f"against the simulation column; friction coefficient not given (ours {FRICTION:g} N m s)",
    ),
    Row(
        "dp-friction-10x",
        "tenfold friction (Figs. 3.13-3.14)",
        "the law cannot compensate: a steady error below the set point, the swing persists",
        lambda r: (
            f"steady error {r.metrics['steady_energy_error_J']:.3f} J; {_cycle_text(r)}; "
            "max interlink angle "
            f"{r.metrics['max_interlink_angle_deg']:.2f} deg"
        ),
        dp_friction_10x_verdict,
        E_DP,
        "whether the interlink angle reaches its 10 deg limit the thesis says both ways "
        "(Fig. 3.14: it does; Table 3.1: it does not)",
    ),
    Row(
        "dp-static-torque",
        "constant torque at O (Fig. 3.15, Table 3.1)",
        "the oscillation centre deflects; the energy varies around the set point",
        lambda r: (
            f"centre {r.metrics['oscillation_centre_deg']:.2f} deg; steady error "
            f"{r.metrics['steady_energy_error_J']:.3f} J"
        ),
        dp_static_torque_verdict,
        E_DP,
        f"torque not given (ours {STATIC_TORQUE:g} N m)",
    ),
    Row(
        "frontal-blocked",
        "welded body, released at 3 deg (Figs. 4.5-4.6)",
        "dies out in finite time, ever faster",
        lambda r: (
            f"status {r.metrics['status']} at {_num(r.metrics.get('zeno_time_s'), 's')} after "
            f"{r.metrics['impacts']} impacts; 10 % of H0 at "
            f"{_num(r.metrics.get('decay_time_10pct_s'), 's')}; first impact E+/E- "
            f"{_first_impact_ratio(r):.6f}"
        ),
        blocked_verdict,
        E_FRONTAL,
        "the rigid-body impact: rotto_dyn.analytic.frontal.welded_impact, (3.60)-(3.71) "
        "restricted to the welded mechanism",
    ),
    Row(
        "frontal-pd",
        "body held by the PD loop, alpha_s = 0 (Fig. 4.8)",
        "damps 2.5 times slower than blocked",
        lambda r: (
            f"{_num(r.metrics['damping_slowdown_vs_blocked'])} times (10 % of H0 at "
            f"{_num(r.metrics['decay_time_10pct_s'], 's')} vs "
            f"{_num(r.metrics['blocked_decay_time_10pct_s'], 's')}); impacts take "
            f"{_impact_loss_share(r, r.metrics['decay_time_10pct_s']):.0%} of the energy lost "
            "by then"
        ),
        pd_verdict,
        E_FRONTAL,
        "the thesis explains the slower decay by the body deflecting at the impacts, which "
        "would reduce the impact loss (the ours column gives the impacts' share); "
        "tests/test_frontal_reference.py checks this run against an independent analytic "
        "simulation of (3.49)-(3.50), and `rotto reference frontal` runs other readings of "
        "the text",
    ),
    Row(
        "frontal-optimal",
        "optimal laws (3.80)-(3.81): 0.25 -> 0.35 -> 0.45 J (Fig. 4.11)",
        "0.8 s / 2 oscillations, 0.9 s / 2",
        _steps_text,
        frontal_steps_verdict([(0.25, 0.35, 0.8, 2.0), (0.35, 0.45, 0.9, 2.0)]),
        E_FRONTAL,
        "alpha* of (3.81) shrinks with the energy error: a proportional law; oscillations "
        "counted as impacts / 2",
    ),
    Row(
        "frontal-intuitive",
        f"intuitive law (3.83), gamma = {FRONTAL_GAMMA:g}: 0.25 -> 0.4 J (Fig. 4.18)",
        "reached in 1 s, 3 oscillations",
        _steps_text,
        frontal_steps_verdict([(0.25, 0.4, 1.0, 3.0)]),
        E_FRONTAL,
        "(3.83) is a proportional law; `rotto reference frontal` runs it under other "
        "readings of the text (printed impact map, alpha from OB)",
    ),
    Row(
        "frontal-reaching",
        "set points reached? (3.83) against ours, (3.83) with a per-swing integral",
        "the control system reaches the desired level of the energy (Fig. 4.18)",
        _reaching_text,
        _reaching_verdict,
        E_FRONTAL,
        "(3.83) is proportional: with the impact losses it settles below its set point; the "
        "thesis's 0.4 J, reached, tips the mechanism over, so the protocol is 0.25 and 0.35 J",
    ),
    Row(
        "frontal-friction",
        "(3.83) with friction D = 1.5 N m s at O (Fig. 4.20)",
        "0.38 J -> 0.3 J",
        lambda r: (
            f"{r.metrics['energy_without_friction_J']:.3f} J -> "
            f"{r.metrics['energy_with_friction_J']:.3f} J"
        ),
        friction_verdict,
        E_FRONTAL,
        "mean energies over the last 20 % of each run, without and with the friction",
    ),
    Row(
        "frontal-surfaces",
        "(3.83) on wood and carpet (experiment, Figs. 4.24-4.26)",
        "about 1 deg less amplitude on carpet; static energy error on carpet",
        lambda r: (
            f"wood {r.metrics['wood_amplitude_deg']:.2f} deg / "
            f"{r.metrics['wood_mean_energy_J']:.3f} J, carpet "
            f"{r.metrics['carpet_amplitude_deg']:.2f} deg / "
            f"{r.metrics['carpet_mean_energy_J']:.3f} J"
        ),
        surfaces_verdict,
        E_FRONTAL,
        "the surfaces' stiffness and damping are assumed (urdf/parameters.toml): the thesis "
        "gives neither",
    ),
    Row(
        "frontal-static-torque",
        "constant moment at the support (Figs. 4.15-4.16)",
        "the oscillation centre deviates from the vertical; energy around the set point",
        lambda r: (
            f"centre {r.metrics['oscillation_centre_deg']:.2f} deg (without "
            f"{r.metrics['oscillation_centre_without_torque_deg']:.2f}); mean energy "
            f"{r.metrics['mean_energy_J']:.3f} J (without "
            f"{r.metrics['mean_energy_without_torque_J']:.3f})"
        ),
        frontal_static_torque_verdict,
        E_FRONTAL,
        "moment not given (ours in the metrics); the deflection is measured against the "
        "same run without the moment",
    ),
)

KEYS = ("scenario", "quantity", "thesis", "ours", "verdict", "convention", "note")
#: what a row's functions may raise on a run that lacks a metric or a step
MISSING = (KeyError, IndexError, TypeError, ValueError)


def comparison(results: Mapping[str, ScenarioResult]) -> list[dict[str, str]]:
    """The rows whose scenario was run, with our value and the verdict computed."""
    out = []
    for row in ROWS:
        res = results.get(row.scenario)
        if res is None:
            continue
        res.find_cycle()
        try:
            ours = row.ours(res)
        except MISSING as exc:
            ours = f"(not in this run: {exc})"
        try:
            verdict = str(row.verdict(res))
        except MISSING as exc:
            verdict = f"not comparable: (not in this run: {exc})"
        out.append(
            {
                "scenario": row.scenario,
                "quantity": row.quantity,
                "thesis": row.thesis,
                "ours": ours,
                "verdict": verdict,
                "convention": row.convention,
                "note": row.note,
            }
        )
    return out


def markdown(rows: Sequence[Mapping[str, str]]) -> str:
    """The table as Markdown (one line per row)."""
    lines = ["| " + " | ".join(KEYS) + " |", "|" + "---|" * len(KEYS)]
    for r in rows:
        lines.append("| " + " | ".join(r[k].replace("|", "/") for k in KEYS) + " |")
    return "\n".join(lines)
