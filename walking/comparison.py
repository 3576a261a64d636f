"""The thesis's numbers beside ours: the comparison table of ``rotto simulate --compare``.

Each :class:`Row` names a scenario, the quantity, what the thesis reports (with its
source), how to read our value from the scenario's metrics, the convention both use, and,
where the two differ much, why (what was ruled out, what remains). Rows are evaluated on
the results that were run; a short run (``--short``) starts multi-step protocols at their
last step, so its transient times are not the thesis's; the table says so.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from walking.scenarios import ScenarioResult

Metrics = Mapping[str, Any]

#: energy conventions, cited by the rows
E_VLP = "H from the pendulum hanging at rest with l = l0 (mid-stroke); g = +9.81 down"
E_DP = "H from the hanging rest q = 0 (the thesis's zero is at O, g = -9.81)"
E_FRONTAL = (
    "H from rest in double support (phi = body roll = 0); g = +9.81 (the printed g = -9.81 "
    "would make the inverted mechanism hang)"
)


def _num(x: Any, unit: str = "", digits: int = 3) -> str:
    if x is None:
        return "not reached"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int | float):
        return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"
    return str(x)


def _list(xs: Sequence[Any] | None, unit: str = "") -> str:
    if xs is None:
        return "-"
    return ", ".join(_num(x, unit) for x in xs)


def _steps(m: Metrics) -> str:
    return "; ".join(
        f"{s['to_J']:g} J: mean {s['mean_energy_last_second_J']:.3f} J, "
        + (
            "transient " + _num(s["transient_s"], "s")
            if s["transient_s"] is not None
            else "no transient into the 5 % band"
        )
        for s in m.get("steps", [])
    )


def _transients(m: Metrics) -> str:
    times, swings = m.get("transient_times_s", []), m.get("transient_swings", [])
    return "; ".join(
        f"to {h:g} J: {_num(t, 's')}" + ("" if n is None else f", {n} swings")
        for h, t, n in zip(m.get("setpoints_J", []), times, swings, strict=False)
    )


@dataclass(frozen=True)
class Row:
    scenario: str
    quantity: str
    thesis: str
    ours: Callable[[Metrics], str]
    convention: str = ""
    explanation: str = ""


ROWS: tuple[Row, ...] = (
    Row(
        "vlp-swing",
        "(1 - cos phi) ratio of successive extremes, instantaneous switching (2.39)",
        "(l_max/l_min)^3 = 1.728 (2.13)-(2.14)",
        lambda m: (
            f"{_num(m['one_minus_cos_ratio'][0], '', 10)} (max rel. error "
            f"{m['one_minus_cos_ratio_max_rel_error']:.1e})"
        ),
        "angles from the downward vertical",
        "agree (integration tolerance)",
    ),
    Row(
        "vlp-damp",
        "same for the damping law (2.40)",
        "(l_min/l_max)^3 = 0.5787",
        lambda m: (
            f"{_num(m['one_minus_cos_ratio'][0], '', 10)} (max rel. error "
            f"{m['one_minus_cos_ratio_max_rel_error']:.1e})"
        ),
        "angles from the downward vertical",
        "agree",
    ),
    Row(
        "vlp-energy-steps",
        "energy feedback (2.44)-(2.46), steps up (Figs. 2.9-2.10)",
        "three limit cycles; several oscillations per passage (no numbers printed)",
        lambda m: (
            f"transients {_list(m['transient_times_per_step_s'], 's')}; periodic "
            f"{_num(m['periodic_orbit'])}; steady error {m['steady_energy_error_J']:.1e} J"
        ),
        E_VLP,
        "qualitative agreement (set points are ours: the thesis prints none)",
    ),
    Row(
        "vlp-energy-steps-down",
        "steps down (Figs. 2.11-2.12)",
        "three limit cycles (no numbers printed)",
        lambda m: (
            f"transients {_list(m['transient_times_per_step_s'], 's')}; periodic "
            f"{_num(m['periodic_orbit'])}"
        ),
        E_VLP,
        "qualitative agreement",
    ),
    Row(
        "vlp-friction",
        "energy with pivot friction c = 0.01 N m s (Fig. 2.13)",
        "lower than the set point, varying around a value (P-regulator)",
        lambda m: (
            f"steady error {m['steady_energy_error_J']:.3f} J; periodic {_num(m['periodic_orbit'])}"
        ),
        E_VLP,
        "agree in kind",
    ),
    Row(
        "vlp-experimental",
        "1 J -> 3 J on the setup (2.47)-(2.49), Fig. 2.17",
        "about 14 s (experiment)",
        lambda m: _num(m.get("transient_1J_to_3J_s"), "s"),
        "H from rest with the slide mid-stroke (E_0 of (2.48) is not given)",
        "faster here: the model has no friction; the thesis explains its 14 s by the "
        "setup's dissipation, which the model omits",
    ),
    Row(
        "vlp-experimental-down",
        "3 J -> 1 J on the setup, Fig. 2.20",
        "about 8 s (experiment)",
        lambda m: _num(m.get("transient_3J_to_1J_s"), "s"),
        "as vlp-experimental",
        "slower here: without dissipation only the law removes energy, and its effect "
        "shrinks with the error; the thesis credits the setup's dissipation for its 8 s",
    ),
    Row(
        "vlp-gamma",
        "influence of gamma (2.44), Fig. 2.21",
        "smaller gamma, slower transient (as a P-regulator)",
        lambda m: (
            "gamma "
            + ", ".join(
                f"{g:g}/J: {_num(t, 's')}"
                for g, t in zip(m["gammas_per_J"], m["transient_time_by_gamma_s"], strict=True)
            )
        ),
        E_VLP,
        "agree in kind",
    ),
    Row(
        "dp-speed-gradient",
        "speed gradient (3.15): transients 3.8 -> 6 J and 6 -> 8 J (Fig. 3.3)",
        "0.49 s and 0.25 s; closed phase trajectories",
        lambda m: (
            f"{_transients(m)}; periodic orbit {_num(m['periodic_orbit'])} "
            f"(Poincare spread {_num(m['poincare_spread'], 'rad/s')})"
        ),
        E_DP,
        "times depend on the gain gamma, which the thesis does not give (ours 0.1). At "
        "H = H_s the law vanishes and what is left is the free double pendulum, which at "
        "these energies is not periodic; the thesis itself notes that one energy level "
        "holds many trajectories",
    ),
    Row(
        "dp-optimal-up",
        "energy law (3.29)-(3.30), Table 3.1: 0.05 -> 1 J and 1 -> 2 J",
        "7.5 s / 8 oscillations and 4 s / 5 (experiment 13 s / 9, 7 s / 5)",
        _transients,
        E_DP,
        "gamma of (3.30) not given (ours 2 rad/J)",
    ),
    Row(
        "dp-optimal-down",
        "Table 3.1: 2 -> 1 J",
        "4 s / 5 oscillations (experiment 7 s / 5)",
        _transients,
        E_DP,
        "gamma not given",
    ),
    Row(
        "dp-friction",
        "Table 3.1 with friction: 0 -> 1 J",
        "9 s / 9 oscillations (experiment 13 s / 10)",
        _transients,
        E_DP,
        "friction coefficient not given (ours 0.05 N m s)",
    ),
    Row(
        "dp-friction-10x",
        "tenfold friction (Figs. 3.13-3.14)",
        "the law cannot compensate: the amplitude drops, the swing persists",
        lambda m: (
            f"steady error {m['steady_energy_error_J']:.3f} J; periodic {_num(m['periodic_orbit'])}"
        ),
        E_DP,
        "agree in kind",
    ),
    Row(
        "dp-static-torque",
        "constant torque at O (Fig. 3.15)",
        "the oscillation centre deflects; the energy varies around the set point",
        lambda m: (
            f"centre {m['oscillation_centre_deg']:.2f} deg; steady error "
            f"{m['steady_energy_error_J']:.3f} J"
        ),
        E_DP,
        "agree in kind (torque not given; ours 2 N m)",
    ),
    Row(
        "frontal-blocked",
        "welded body, released at 3 deg (Figs. 4.5-4.6)",
        "dies out in finite time, ever faster",
        lambda m: (
            f"status {m['status']} at {_num(m.get('zeno_time_s'), 's')} after "
            f"{m['impacts']} impacts; 10 % of H0 at {_num(m.get('decay_time_10pct_s'), 's')}"
        ),
        E_FRONTAL,
        "agree; the impact loss equals the rigid-body closed form from (3.82)",
    ),
    Row(
        "frontal-pd",
        "body held by the PD loop, alpha_s = 0 (Fig. 4.8)",
        "damps 2.5 times slower than blocked",
        lambda m: (
            f"{_num(m['damping_slowdown_vs_blocked'])} times (10 % of H0 at "
            f"{_num(m['decay_time_10pct_s'], 's')} vs {_num(m['blocked_decay_time_10pct_s'], 's')})"
        ),
        E_FRONTAL,
        "not reproduced: it damps ~16 times faster. An independent analytic hybrid "
        "simulation of (3.49)-(3.50) confirms our run (rotto reference frontal); "
        "the loss is between impacts (the loop and rebound impacts), not at them. No reading "
        "tested (printed impact map (3.72)-(3.73), alpha from OB, one set of equations kept "
        "across impacts; also gains per degree, other lags) gives 2.5",
    ),
    Row(
        "frontal-optimal",
        "optimal laws (3.80)-(3.81): 0.25 -> 0.35 -> 0.45 J (Fig. 4.11)",
        "0.8 s / 2 oscillations, 0.9 s / 2",
        _steps,
        E_FRONTAL,
        "not reproduced: the energy settles about 0.13-0.15 J below each set point "
        "(alpha* shrinks with the error, a proportional law)",
    ),
    Row(
        "frontal-intuitive",
        "intuitive law (3.83), gamma = 0.14: 0.25 -> 0.4 J (Fig. 4.18)",
        "reached in 1 s, 3 oscillations",
        _steps,
        E_FRONTAL,
        "not reproduced: a proportional law; with gamma = 0.14 it holds about half the "
        "set point, gamma = 0.5 gives 0.20 J for 0.25 J, gamma >= 0.8 chatters and falls. "
        "Same with the printed impact map and the other readings "
        "(rotto reference frontal)",
    ),
    Row(
        "frontal-friction",
        "(3.83) with friction D = 1.5 N m s at O (Fig. 4.20)",
        "0.38 J -> 0.3 J",
        lambda m: f"{m['energy_without_friction_J']:.3f} J -> {m['energy_with_friction_J']:.3f} J",
        E_FRONTAL,
        "the drop is smaller, from a lower level (as frontal-intuitive)",
    ),
    Row(
        "frontal-surfaces",
        "(3.83) on wood and carpet (experiment, Figs. 4.24-4.26)",
        "about 1 deg less amplitude on carpet; static energy error on carpet",
        lambda m: (
            f"wood {m['wood_amplitude_deg']:.2f} deg / {m['wood_mean_energy_J']:.3f} J, "
            f"carpet {m['carpet_amplitude_deg']:.2f} deg / {m['carpet_mean_energy_J']:.3f} J"
        ),
        E_FRONTAL,
        "amplitude not reproduced (here the carpet swings wider: its assumed stiffness "
        "and damping, urdf/parameters.toml, let the foot sink; the thesis gives neither); "
        "the static energy error on carpet is reproduced",
    ),
    Row(
        "frontal-static-torque",
        "constant moment at the support (Figs. 4.15-4.16)",
        "the oscillation shifts in its direction; energy around the set point",
        lambda m: (
            f"centre {m['oscillation_centre_deg']:.2f} deg (without "
            f"{m['oscillation_centre_without_torque_deg']:.2f}); mean energy "
            f"{m['mean_energy_J']:.3f} J (without {m['mean_energy_without_torque_J']:.3f})"
        ),
        E_FRONTAL,
        "agree in kind",
    ),
)


def comparison(results: Mapping[str, ScenarioResult]) -> list[dict[str, str]]:
    """The rows whose scenario was run, with our value filled in."""
    out = []
    for row in ROWS:
        res = results.get(row.scenario)
        if res is None:
            continue
        try:
            ours = row.ours(res.metrics)
        except (KeyError, IndexError, TypeError) as exc:  # a metric this run lacks
            ours = f"(not in this run: {exc})"
        out.append(
            {
                "scenario": row.scenario,
                "quantity": row.quantity,
                "thesis": row.thesis,
                "ours": ours,
                "convention": row.convention,
                "explanation": row.explanation,
            }
        )
    return out


def markdown(rows: Sequence[Mapping[str, str]]) -> str:
    """The table as Markdown (one line per row)."""
    keys = ("scenario", "quantity", "thesis", "ours", "convention", "explanation")
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(r[k].replace("|", "/") for k in keys) + " |")
    return "\n".join(lines)
