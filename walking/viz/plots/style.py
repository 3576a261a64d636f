"""The style every figure of :mod:`walking.viz.plots` shares: rc parameters (:data:`STYLE`),
colours and curve styles (:func:`series_style`), the flatness rule (:func:`is_flat`), the
units coordinates are plotted in (:data:`UNITS`, :func:`coordinate_units`), the helpers
that start a figure or turn an axes into a note, and :func:`save`."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from functools import wraps
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

import matplotlib as mpl
import numpy as np
from cycler import cycler
from matplotlib.figure import Figure, FigureBase

from rotto_dyn.errors import DimensionError, OutputError, ParameterError
from rotto_dyn.files import atomic
from rotto_dyn.multibody import Array

#: rc parameters of every figure of :mod:`walking.viz.plots` (and of the other figure modules)
STYLE: dict[Any, Any] = {
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.prop_cycle": cycler(color=mpl.color_sequences["tab10"]),
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 7,
    "legend.framealpha": 0.8,
    "lines.linewidth": 1.4,
    "font.size": 9,
    "savefig.dpi": 120,
}
#: colour of the robot in stick figures and of the stance foot
ROBOT_COLOUR = "#1f3a5f"
FOOT_COLOUR = "#8c564b"
#: colours of :data:`STYLE`'s cycle, and the line styles combined with them
N_COLOURS = 10
LINESTYLES = ("-", "--", ":", "-.")
#: data whose range (max - min) is below this, in SI units (rad, m, N m, N, J, or [-] for
#: a relative energy drift), are a constant or numerical noise: their panel (or curve) is
#: not drawn, and a note names them with their value instead
FLAT_RANGE = 1e-9

P = ParamSpec("P")
R = TypeVar("R")


def _styled(func: Callable[P, R]) -> Callable[P, R]:
    """Run ``func`` under :data:`STYLE` (artists read rc parameters when created)."""

    @wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with mpl.rc_context(STYLE):
            return func(*args, **kwargs)

    return wrapper


def _target(fig: FigureBase | None, size: tuple[float, float]) -> tuple[FigureBase, Figure]:
    """The figure to draw in (a new one of ``size`` inches if None) and its root figure."""
    if fig is None:
        new = Figure(figsize=size, layout="constrained")
        return new, new
    root = fig.get_figure(root=True)
    assert isinstance(root, Figure)
    return fig, root


def _grid(count: int, max_cols: int) -> tuple[int, int]:
    cols = max(min(count, max_cols), 1)
    return max(-(-count // cols), 1), cols


def series_style(k: int) -> dict[str, Any]:
    """Colour and line style of curve ``k`` of an axes: colour ``k mod 10``, line style
    ``k // 10`` of :data:`LINESTYLES`, so that 40 curves of one axes all look different."""
    return {
        "color": f"C{k % N_COLOURS}",
        "linestyle": LINESTYLES[(k // N_COLOURS) % len(LINESTYLES)],
    }


def is_flat(y: Array | float) -> bool:
    """Whether data [SI units] span less than :data:`FLAT_RANGE` (a constant or noise)."""
    a = np.asarray(y, float)
    return a.size == 0 or float(np.nanmax(a) - np.nanmin(a)) < FLAT_RANGE


def _value(x: float, scale: float = 1.0) -> str:
    """``scale * x`` for a note; 0 when ``|x|`` [SI] is below :data:`FLAT_RANGE` (noise)."""
    return "0" if abs(x) < FLAT_RANGE else f"{scale * x:.4g}"


def _note(ax: Any, text: str, size: float = 8.0) -> None:
    """Turn ``ax`` into a note: no axis, ``text`` in its middle."""
    ax.set_axis_off()
    ax.text(
        0.5, 0.5, text, ha="center", va="center", fontsize=size, wrap=True, transform=ax.transAxes
    )


def _legend(ax: Any, count: int) -> None:
    """A legend inside the axes for a few curves, beside it (outside the data) for many."""
    if count > 6:
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), ncols=1 if count <= 16 else 2)
    else:
        ax.legend(loc="best")


#: coordinate unit -> (axis unit, rate unit, generalised-force unit, quantity, factor):
#: angles are plotted in deg (``factor`` converts the rad of the data), lengths in m
UNITS: dict[str, tuple[str, str, str, str, float]] = {
    "rad": ("deg", "deg/s", "N m", "angle", float(np.degrees(1.0))),
    "m": ("m", "m/s", "N", "length", 1.0),
}
#: names of length coordinates (anything else is an angle): the variable-length
#: pendulum's ``l``, a planar floating base's ``base_y``, ``base_z`` ...
_LENGTHS = re.compile(r"^(l|x|y|z|length|l_\w+|(base|com|foot|hip)_[xyz])$")


def coordinate_units(names: Sequence[str]) -> list[str]:
    """The SI unit of each coordinate: ``"m"`` for lengths, ``"rad"`` for angles."""
    return ["m" if _LENGTHS.match(name) else "rad" for name in names]


def _check_units(names: Sequence[str], units: Sequence[str] | None) -> list[str]:
    units = coordinate_units(names) if units is None else list(units)
    if len(units) != len(names):
        raise DimensionError(f"{len(units)} units for {len(names)} coordinates {list(names)}")
    bad = [u for u in units if u not in UNITS]
    if bad:
        raise ParameterError(f"unknown coordinate units {bad}; choose among {list(UNITS)}")
    return units


def _deg(unit: str) -> tuple[str, str, float]:
    """(value unit, rate unit, factor from SI) of a coordinate of SI ``unit``."""
    plot_unit, rate_unit, _, _, factor = UNITS[unit]
    return plot_unit, rate_unit, factor


#: file extensions :func:`save` writes, and the format each means
FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def save(fig: Figure, path: str | Path, dpi: float | None = None) -> Path:
    """Write ``fig`` in the format of ``path``'s extension (PNG, SVG or PDF; no extension:
    PNG is added).

    Raises:
        ParameterError: another extension, or a folder that does not exist.
    """
    p = Path(path)
    if not p.suffix:
        p = p.with_suffix(".png")
    fmt = FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ParameterError(f"cannot write a figure as {p.name}: use one of {', '.join(FORMATS)}")
    if not p.parent.is_dir():
        raise ParameterError(f"cannot write {p}: folder {p.parent} does not exist")
    try:
        with atomic(p) as tmp:  # an interrupted write leaves the old figure or none
            fig.savefig(tmp, format=fmt, dpi=dpi or STYLE["savefig.dpi"])
    except OSError as exc:
        raise OutputError(f"cannot write {p}: {exc.strerror or exc}") from None
    return p
