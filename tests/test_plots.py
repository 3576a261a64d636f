"""``walking.viz.plots``: the scenario figures label every axis with its unit and draw the
data they are given (angles converted to degrees), and reject mismatched inputs."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from rotto_dyn.errors import DimensionError, ParameterError, RottoError
from walking.cli.simulate import scenario_figure
from walking.scenarios import ScenarioResult
from walking.viz import plots

UNIT = re.compile(r"\[[^\]]+\]")


def _axes(fig: Figure) -> list[Axes]:
    """Every visible axes of a figure, sub-figures included."""
    return [ax for ax in fig.get_axes() if ax.axison]


def _assert_units(fig: Figure) -> None:
    axes = _axes(fig)
    assert axes
    for ax in axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert UNIT.search(label), f"axis label {label!r} has no [unit] ({ax.get_title()!r})"


def _run(n: int = 200, length: bool = True) -> dict[str, Any]:
    """A synthetic log: an angle ``phi`` and (optionally) a length ``l``."""
    t = np.linspace(0.0, 2.0, n)
    phi = 0.3 * np.sin(3.0 * t)
    q = [phi, 0.5 + 0.05 * np.sign(np.sin(3.0 * t))] if length else [phi]
    v = [0.9 * np.cos(3.0 * t), np.zeros(n)] if length else [0.9 * np.cos(3.0 * t)]
    tau = [0.1 * np.cos(t), 2.0 * np.sin(t)] if length else [0.1 * np.cos(t)]
    return {
        "t": t,
        "q": np.column_stack(q),
        "v": np.column_stack(v),
        "tau": np.column_stack(tau),
        "energy": 1.0 + 0.01 * t,
        "names": ["phi", "l"] if length else ["phi"],
    }


def _by_ylabel(fig: Figure, pattern: str) -> Axes:
    (ax,) = [ax for ax in _axes(fig) if re.search(pattern, ax.get_ylabel())]
    return ax


def test_coordinate_units() -> None:
    assert plots.coordinate_units(["phi", "l", "base_y", "base_z", "base_roll", "alpha"]) == [
        "rad",
        "m",
        "m",
        "m",
        "rad",
        "rad",
    ]


def test_transients_labels_units_per_coordinate() -> None:
    run = _run()
    fig = plots.transients(**run, setpoint=np.full(200, 1.01), title="test")
    _assert_units(fig)
    ylabels = {ax.get_ylabel() for ax in _axes(fig)}
    assert {"angle [deg]", "length [m]", "angle rate [deg/s]", "length rate [m/s]"} <= ylabels
    assert {"torque [N m]", "force [N]", "total energy H [J]"} <= ylabels
    assert not any("57.3" in label or " or " in label for label in ylabels)


def test_transients_plots_the_data_in_plot_units() -> None:
    run = _run()
    fig = plots.transients(**run)
    q, v, tau = run["q"], run["v"], run["tau"]
    assert isinstance(q, np.ndarray) and isinstance(v, np.ndarray) and isinstance(tau, np.ndarray)
    (angle,) = _by_ylabel(fig, r"^angle \[deg\]").get_lines()
    np.testing.assert_allclose(angle.get_ydata(), q[:, 0] * 180.0 / np.pi)
    (length,) = _by_ylabel(fig, r"^length \[m\]").get_lines()
    np.testing.assert_allclose(length.get_ydata(), q[:, 1])
    (rate,) = _by_ylabel(fig, r"^angle rate").get_lines()
    np.testing.assert_allclose(rate.get_ydata(), v[:, 0] * 180.0 / np.pi)
    (torque,) = _by_ylabel(fig, r"^torque").get_lines()
    np.testing.assert_allclose(torque.get_ydata(), tau[:, 0])  # not converted
    (force,) = _by_ylabel(fig, r"^force").get_lines()
    np.testing.assert_allclose(force.get_ydata(), tau[:, 1])
    phase = _by_ylabel(fig, r"^d/dt phi \[deg/s\]")
    assert phase.get_xlabel() == "phi [deg]"
    orbit = phase.get_lines()[0]
    np.testing.assert_allclose(orbit.get_xdata(), np.degrees(q[:, 0]))
    np.testing.assert_allclose(orbit.get_ydata(), np.degrees(v[:, 0]))


def test_transients_phase_portrait_of_a_length_in_metres() -> None:
    fig = plots.transients(**_run(), angle_index=1)
    phase = _by_ylabel(fig, r"^d/dt l ")
    assert (phase.get_xlabel(), phase.get_ylabel()) == ("l [m]", "d/dt l [m/s]")


def test_transients_angles_only_has_no_length_panels() -> None:
    fig = plots.transients(**_run(length=False))
    _assert_units(fig)
    labels = " ".join(ax.get_ylabel() for ax in _axes(fig))
    assert "length" not in labels and "force" not in labels


@pytest.mark.parametrize("setpoint", [None, 1.2, "array"])
def test_setpoint_line_present_only_when_given(setpoint: object) -> None:
    run = _run()
    t = run["t"]
    assert isinstance(t, np.ndarray)
    hs = 1.0 + 0.1 * (t > 1.0) if setpoint == "array" else setpoint
    for fig in (
        plots.transients(**run, setpoint=hs),
        plots.energy_tracking(t, run["energy"], hs),
    ):
        ax = _by_ylabel(fig, r"energy")
        lines = {line.get_label(): line for line in ax.get_lines()}
        if hs is None:
            assert set(lines) == {"H"}
        else:
            assert set(lines) == {"H", "set point Hs"}
            np.testing.assert_allclose(
                lines["set point Hs"].get_ydata(), np.broadcast_to(hs, t.shape)
            )


def test_energy_tracking_reference_shifts_both_lines() -> None:
    t = np.linspace(0, 1, 11)
    fig = plots.energy_tracking(t, 3.0 + t, 4.0, reference=3.0, ylabel="energy above rest")
    _assert_units(fig)
    (ax,) = _axes(fig)
    h, hs = ax.get_lines()
    np.testing.assert_allclose(h.get_ydata(), t)
    np.testing.assert_allclose(hs.get_ydata(), np.ones(11))
    assert ax.get_ylabel() == "energy above rest [J]"


def test_coordinates_one_panel_per_unit_and_rates() -> None:
    run = _run()
    q, v = run["q"], run["v"]
    assert isinstance(q, np.ndarray) and isinstance(v, np.ndarray)
    fig = plots.coordinates(run["t"], q, ["phi", "l"])
    _assert_units(fig)
    assert [ax.get_ylabel() for ax in _axes(fig)] == ["angle [deg]", "length [m]"]
    np.testing.assert_allclose(_axes(fig)[0].get_lines()[0].get_ydata(), np.degrees(q[:, 0]))
    fig = plots.coordinates(run["t"], v, ["phi", "l"], rates=True)
    assert [ax.get_ylabel() for ax in _axes(fig)] == ["angle rate [deg/s]", "length rate [m/s]"]
    fig = plots.coordinates(run["t"], q[:, :1], ["phi"])
    assert len(_axes(fig)) == 1


def test_coordinate_phase_groups_and_units() -> None:
    x = np.linspace(-0.5, 0.5, 40)
    groups = np.repeat([1.0, 2.0], 20)
    fig = plots.coordinate_phase(x, 2 * x, "phi", groups=groups, group_format="Hs = {:g} J")
    _assert_units(fig)
    (ax,) = _axes(fig)
    first, second = ax.get_lines()[:2]
    assert (first.get_label(), second.get_label()) == ("Hs = 1 J", "Hs = 2 J")
    np.testing.assert_allclose(second.get_xdata(), np.degrees(x[20:]))
    np.testing.assert_allclose(second.get_ydata(), np.degrees(2 * x[20:]))
    fig = plots.coordinate_phase(x, x, "base_z")
    (ax,) = _axes(fig)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("base_z [m]", "d/dt base_z [m/s]")


def test_curves_and_layout() -> None:
    fig, panels = plots.layout(1, 2, title="two")
    assert panels.shape == (1, 2)
    x = np.arange(5.0)
    plots.curves(
        [plots.Curve(x, x**2, "square"), plots.Curve(x, x, style="o")],
        "x [m]",
        "y [m^2]",
        vlines=[(2.0, "mark", "--")],
        fig=panels[0, 0],
    )
    plots.curves([plots.Curve(x, x + 1)], "t [s]", "H [J]", logy=True, fig=panels[0, 1])
    _assert_units(fig)
    left, right = _axes(fig)
    np.testing.assert_allclose(left.get_lines()[0].get_ydata(), x**2)
    assert [line.get_label() for line in left.get_lines()][-1] == "mark"
    assert right.get_yscale() == "log"


def test_bad_input_raises_rotto_errors() -> None:
    run = _run()
    t = run["t"]
    assert isinstance(t, np.ndarray)
    with pytest.raises(DimensionError, match="199 samples"):
        plots.transients(**{**run, "energy": np.ones(199)})
    with pytest.raises(DimensionError, match="2 columns for 3 names"):
        plots.transients(**{**run, "names": ["a", "b", "c"]})
    with pytest.raises(DimensionError, match="samples"):
        plots.transients(**run, setpoint=np.ones(5))
    with pytest.raises(DimensionError, match="angle_index"):
        plots.transients(**run, angle_index=2)
    with pytest.raises(DimensionError, match="units"):
        plots.transients(**run, units=["rad"])
    with pytest.raises(ParameterError, match="unknown coordinate units"):
        plots.coordinates(t, run["q"], ["phi", "l"], units=["rad", "deg"])
    with pytest.raises(DimensionError, match="samples"):
        plots.energy_tracking(t, np.ones(3))
    with pytest.raises(DimensionError):
        plots.coordinate_phase(np.ones(4), np.ones(5), "phi")
    with pytest.raises(DimensionError, match="x values"):
        plots.curves([plots.Curve(np.ones(3), np.ones(4))], "x [m]", "y [m]")
    with pytest.raises(ParameterError, match="no unit"):
        plots.curves([plots.Curve(np.ones(3), np.ones(3))], "x", "y [m]")
    assert issubclass(DimensionError, RottoError) and issubclass(ParameterError, RottoError)


def test_scenario_figure_uses_transients(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from rotto_dyn.hybrid import SimLog

    run = _run()
    log = SimLog(
        t=run["t"],
        q=run["q"],
        v=run["v"],
        tau=run["tau"],
        z=np.zeros((200, 0)),
        energy=run["energy"],
        mode=["m"] * 200,
        events=[],
        status="completed",
        message="",
        wall_s=0.0,
    )
    hs = np.full(200, 1.05)
    res = ScenarioResult("test", "a synthetic run", log, hs, {"coordinates": ["phi", "l"]}, {}, 1)
    seen: list[Figure] = []

    def spy(*args: Any, **kwargs: Any) -> Figure:
        seen.append(transients(*args, **kwargs))
        return seen[-1]

    transients = plots.transients
    monkeypatch.setattr(plots, "transients", spy)
    path = tmp_path / "fig.png"
    scenario_figure(res, path)
    assert path.stat().st_size > 10_000
    (fig,) = seen
    _assert_units(fig)
    assert fig.get_suptitle() == "test: a synthetic run"
    phase = _by_ylabel(fig, r"^d/dt l ")  # angle_index 1, the length, named from the metrics
    assert phase.get_xlabel() == "l [m]"
    labels = [line.get_label() for line in _by_ylabel(fig, "energy").get_lines()]
    assert labels == ["H", "set point Hs"]
