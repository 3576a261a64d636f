"""``walking.viz.plots``: the scenario figures label every axis with its unit and draw the
data they are given (angles converted to degrees), and reject mismatched inputs; every
figure keeps the readability rules of the module (distinct curves, one angle unit, no flat
panels, titles that do not overlap, a legend for the stick figures' markers)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import matplotlib.colors as mcolors
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure, FigureBase
from matplotlib.text import Text
from matplotlib.transforms import Bbox

from ballistic import Gait, stage_stance
from rotto_dyn import load_model
from rotto_dyn.errors import DimensionError, ParameterError, RottoError
from walking.cli.simulate import scenario_figure
from walking.oscillators.scenarios import ScenarioResult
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
    """A synthetic log: an angle ``phi`` and (optionally) a length ``l``, both moving."""
    t = np.linspace(0.0, 2.0, n)
    phi = 0.3 * np.sin(3.0 * t)
    q = [phi, 0.5 + 0.05 * np.sin(2.0 * t)] if length else [phi]
    v = [0.9 * np.cos(3.0 * t), 0.1 * np.cos(2.0 * t)] if length else [0.9 * np.cos(3.0 * t)]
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


# ---------------------------------------------------------------------- readability rules
N_CURVES = 14  # more than the 10 colours of the cycle, as many as the 14-DOF joints


def _looks(ax: Axes) -> list[tuple[tuple[float, ...], str]]:
    """(colour as RGBA, line style) of every drawn line of an axes."""
    return [
        (mcolors.to_rgba(line.get_color()), str(line.get_linestyle()))
        for line in ax.get_lines()
        if len(line.get_xdata())
    ]


def test_fourteen_curves_of_one_axes_all_look_different() -> None:
    t = np.linspace(0.0, 1.0, 50)
    q = np.column_stack([np.sin(t + k) for k in range(N_CURVES)])
    names = [f"joint_{k}" for k in range(N_CURVES)]
    joints = _axes(plots.joint_angles(t, q, names))[0]
    lines = [plots.Curve(t, q[:, k], names[k]) for k in range(N_CURVES)]
    generic = _axes(plots.curves(lines, "t [s]", "y [m]"))[0]
    angles = _by_ylabel(plots.coordinates(t, q, names), r"^angle")
    for ax in (joints, generic, angles):
        looks = _looks(ax)
        assert len(looks) == N_CURVES
        assert len(set(looks)) == N_CURVES, looks
    # the cycle's colours still come first: the first ten curves are solid
    assert {ls for _, ls in _looks(joints)[:10]} == {"-"}


def _synthetic_gait(dofs: int, samples: int = 61) -> Gait:
    """A moving, non-ballistic 'gait' of ROTTO's ladder stage ``dofs`` (smooth joint
    motions; energy, CoM and swing foot measured on the model): enough to draw a report."""
    st = stage_stance(load_model("rotto"), "left", dofs)  # type: ignore[arg-type]
    n, T = st.nv, 0.5
    t = np.linspace(0.0, T, samples)
    amplitude = np.radians(np.linspace(5.0, 25.0, n))
    phase = np.linspace(0.0, np.pi, n)
    q = amplitude * np.sin(np.pi * t[:, None] / T + phase)
    v = amplitude * np.pi / T * np.cos(np.pi * t[:, None] / T + phase)
    fl = st.floating
    return Gait(
        name=f"synthetic_{dofs}",
        model=fl.name,
        parameters_hash=fl.parameters_hash,
        stance_side="left",
        locked=dict(fl.locked),
        joint_names=list(st.joint_names),
        T=T,
        t=t,
        q=q,
        v=v,
        energy=np.array([st.total_energy(a, b) for a, b in zip(q, v, strict=True)]),
        com=np.array([st.com(a) for a in q]),
        swing_foot=np.array([st.swing_foot_placement(a).translation for a in q]),
        required_torque=np.zeros((samples - 2, n)),
        residual_norm=0.0,
        replay_residual=0.0,
        replay_deviation_q=0.0,
        replay_deviation_v=0.0,
        converged=True,
        solver="synthetic",
        settings={},
        package_version="test",
        created="",
    )


@pytest.fixture(scope="module")
def gait14() -> Gait:
    return _synthetic_gait(14)


def _subfigures(fig: FigureBase) -> list[FigureBase]:
    return [fig] + [s for sub in fig.subfigs for s in _subfigures(sub)]


def _titles(fig: Figure) -> list[Text]:
    """Every non-empty title: of the axes, and the (sub)figures' suptitles and footnotes."""
    texts = [t for ax in fig.get_axes() for t in (ax.title, ax._left_title, ax._right_title)]
    for sub in _subfigures(fig):
        texts += [getattr(sub, "_suptitle", None), getattr(sub, "_supxlabel", None)]
    return [t for t in texts if t is not None and t.get_visible() and t.get_text()]


def _overlaps(a: Bbox, b: Bbox) -> bool:
    """Overlap by more than a pixel in both directions."""
    return min(a.x1, b.x1) - max(a.x0, b.x0) > 1.0 and min(a.y1, b.y1) - max(a.y0, b.y0) > 1.0


def _title_collisions(fig: Figure) -> list[str]:
    """Titles that overlap another title, an axes or a legend, or leave the figure."""
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    page = fig.bbox
    titles = [(t.get_text(), t.get_window_extent(renderer)) for t in _titles(fig)]
    obstacles = [(f"axes {ax.get_title()!r}", ax.get_window_extent(renderer)) for ax in fig.axes]
    legends = [lg for sub in _subfigures(fig) for lg in sub.legends]
    legends += [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    obstacles += [("a legend", lg.get_window_extent(renderer)) for lg in legends]
    out = []
    for i, (text, box) in enumerate(titles):
        if not (
            page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1
        ):
            out.append(f"{text!r} leaves the figure")
        out += [f"{text!r} overlaps {other!r}" for other, b in titles[i + 1 :] if _overlaps(box, b)]
        out += [f"{text!r} overlaps {name}" for name, b in obstacles if _overlaps(box, b)]
    return out


def test_no_title_of_the_14_dof_report_overlaps(gait14: Gait, tmp_path: Path) -> None:
    fig = plots.gait_report(gait14, tmp_path / "report.png", dpi=40)
    titles = [t.get_text() for t in _titles(fig)]
    starts = ("synthetic_14: rotto", "sagittal plane", "frontal plane", "centre of mass")
    for start in (*starts, "joint angles", "energy drift"):  # the synthetic energy varies
        assert any(title.startswith(start) for title in titles), (start, titles)
    assert _title_collisions(fig) == []


def test_the_title_check_sees_an_overlap() -> None:
    fig = Figure(figsize=(4.0, 2.0), layout="constrained")
    left, right = fig.subplots(1, 2)
    left.set_title("a title far too long for its narrow panel")
    right.set_title("another one")
    assert _title_collisions(fig)


def test_stick_figure_legend_explains_every_marker() -> None:
    st = stage_stance(load_model("rotto"), "left", 5)
    q = np.radians([[0.0, 5.0, -10.0, 20.0, -30.0], [5.0, 0.0, -5.0, 10.0, -20.0]])
    fig = plots.stick_figure(st, q, times=[0.0, 0.5])
    (ax,) = _axes(fig)
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    handles = legend.legend_handles
    assert any("joints" in text for text in labels)
    assert any("link centre of mass" in text and "mass" in text for text in labels)
    assert any(text.startswith("robot centre of mass") for text in labels)
    assert any("ground" in text for text in labels)
    assert any("t = 0.00 s" in text for text in labels)
    assert any("t = 0.50 s" in text for text in labels)
    # every marker drawn has a legend entry with that marker and colour
    drawn = {
        (line.get_marker(), mcolors.to_hex(line.get_markerfacecolor()))
        for line in ax.get_lines()
        if line.get_marker() not in ("None", "", None)
    }
    drawn |= {("o", mcolors.to_hex(c.get_facecolor()[0])) for c in ax.collections}
    explained = {
        (h.get_marker(), mcolors.to_hex(h.get_markerfacecolor()))
        for h in handles
        if hasattr(h, "get_marker")
    }
    assert drawn <= explained, drawn - explained


def _texts(fig: Figure) -> list[str]:
    return [t.get_text() for t in fig.findobj(Text) if t.get_text()]


def _angle_units(fig: Figure) -> set[str]:
    return {m for text in _texts(fig) for m in re.findall(r"\b(deg|rad)\b", text)}


def test_angles_in_one_unit_per_figure(gait14: Gait, tmp_path: Path) -> None:
    report = plots.gait_report(gait14, tmp_path / "report.png", dpi=40)
    assert _angle_units(report) == {"deg"}
    assert _angle_units(plots.transients(**_run())) == {"deg"}
    assert _angle_units(plots.phase_portrait(gait14.q, gait14.v, gait14.joint_names)) == {"deg"}
    x = np.arange(3.0)
    with pytest.raises(ParameterError, match="deg and rad"):
        plots.curves([plots.Curve(x, x)], "angle [deg]", "rate [rad/s]")
    fig, panels = plots.layout(1, 2)
    plots.curves([plots.Curve(x, x)], "t [s]", "angle [deg]", fig=panels[0, 0])
    with pytest.raises(ParameterError, match="deg and rad"):
        plots.curves([plots.Curve(x, x)], "t [s]", "angle [rad]", fig=panels[0, 1])
    plots.curves([plots.Curve(x, x)], "t [s]", "rate [deg/s]", fig=panels[0, 1])


def _notes(fig: Figure) -> str:
    """The text of the note panels (axes turned off) and of the (sub)figures' footnotes."""
    texts = [t.get_text() for ax in fig.get_axes() if not ax.axison for t in ax.texts]
    texts += [sub.get_supxlabel() for sub in _subfigures(fig)]
    return "\n".join(texts)


def test_flat_data_become_notes_not_panels() -> None:
    """A zero torque panel, an energy drift of pure noise, the lateral CoM of a planar
    motion: below FLAT_RANGE each is a note with its value; just above it, a panel."""
    run = _run(length=False)
    tau = run["tau"]
    assert isinstance(tau, np.ndarray)
    fig = plots.transients(**{**run, "tau": np.zeros_like(tau)})
    assert not any("torque" in ax.get_ylabel() for ax in _axes(fig))
    assert "torque phi = 0 N m" in _notes(fig)
    drawn = plots.transients(**{**run, "tau": 10 * plots.FLAT_RANGE * tau / np.ptp(tau)})
    assert any("torque" in ax.get_ylabel() for ax in _axes(drawn))

    t = np.linspace(0.0, 1.0, 100)
    noise = 150.0 + 1e-12 * np.random.default_rng(0).standard_normal(100)
    fig = plots.energy(t, noise)
    assert _axes(fig) == [] and "numerical noise" in _notes(fig)
    assert len(_axes(plots.energy(t, 150.0 + 1e-6 * t))) == 1

    planar = np.column_stack([np.linspace(-0.1, 0.1, 50), np.full(50, -0.115), np.full(50, 0.6)])
    fig = plots.com_projection(planar, np.array([[0.15, 0.055], [-0.07, 0.055], [-0.07, -0.055]]))
    assert _axes(fig) == [] and "y = -0.115 m (constant)" in _notes(fig)
    planar[:, 1] += np.linspace(0.0, 10 * plots.FLAT_RANGE, 50)
    assert len(_axes(plots.com_projection(planar))) == 1


def test_a_constant_curve_is_named_not_drawn() -> None:
    """An unactuated joint's zero torque beside an actuated one's: named, not drawn."""
    run = _run(length=False)
    q, v, tau = (np.column_stack([run[k], 0.5 * run[k]]) for k in ("q", "v", "tau"))
    tau[:, 0] = 0.0
    fig = plots.transients(**{**run, "q": q, "v": v, "tau": tau, "names": ["phi", "alpha"]})
    torque = _by_ylabel(fig, r"^torque")
    drawn = [line for line in torque.get_lines() if len(line.get_xdata())]
    assert [line.get_label() for line in drawn] == ["alpha"]
    np.testing.assert_allclose(drawn[0].get_ydata(), tau[:, 1])
    legend = torque.get_legend()
    assert legend is not None
    assert [t.get_text() for t in legend.get_texts()] == ["alpha", "phi = 0 N m (constant)"]


def test_the_report_of_a_planar_gait_leaves_out_its_flat_panels(tmp_path: Path) -> None:
    gait = _synthetic_gait(5)
    fig = plots.gait_report(gait, tmp_path / "report.png", dpi=40)
    titles = [ax.get_title() for ax in _axes(fig)]
    assert any(title.startswith("sagittal plane") for title in titles)
    assert not any(title.startswith("frontal plane") for title in titles)
    assert "centre of mass, ground projection" not in titles
    notes = _notes(fig)
    assert "frontal plane: no point moves along y" in notes
    assert "(constant)" in notes  # the CoM's lateral position
    assert _title_collisions(fig) == []
