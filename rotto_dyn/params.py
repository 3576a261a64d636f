"""The parameter file `urdf/parameters.toml`: every number behind every bundled URDF.

Each entry is a table ``{value, unit, source}``; ``source`` cites a thesis equation or
section, or begins with ``assumed:``. :func:`parameters_hash` is the reproducibility key
that result files record.
"""

from __future__ import annotations

import hashlib
import math
import os
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from rotto_dyn.errors import ParameterError

#: Environment variable that points rotto at another folder of URDFs and parameters.
URDF_DIR_ENV = "ROTTO_URDF_DIR"


def urdf_dir() -> Path:
    """Folder holding ``parameters.toml`` and the generated URDFs: ``$ROTTO_URDF_DIR`` if
    set, else the package data ``rotto_dyn.urdf`` (the repository's ``urdf/`` folder,
    installed inside the wheel)."""
    env = os.environ.get(URDF_DIR_ENV)
    if env:
        return Path(env)
    try:
        return Path(str(resources.files("rotto_dyn.urdf")))
    except ModuleNotFoundError:  # run from a source tree that is not installed
        return Path(__file__).resolve().parent.parent / "urdf"


def parameter_file() -> Path:
    return urdf_dir() / "parameters.toml"


@dataclass(frozen=True)
class Parameter:
    """One number of the parameter file."""

    value: float | tuple[float, ...]
    """The value in `unit` (SI, or degrees where `unit` says ``deg``)."""
    unit: str
    source: str
    """Thesis equation/section, or ``assumed: ...`` with the reason."""

    @property
    def assumed(self) -> bool:
        return self.source.startswith("assumed")

    @property
    def si(self) -> float:
        """Scalar value in SI units (degrees converted to radians)."""
        if isinstance(self.value, tuple):
            raise ParameterError(f"parameter is a vector {self.value}, not a scalar")
        return math.radians(self.value) if self.unit == "deg" else float(self.value)

    @property
    def vector(self) -> tuple[float, ...]:
        if not isinstance(self.value, tuple):
            raise ParameterError(f"parameter is a scalar {self.value}, not a vector")
        return self.value


class ParameterSet:
    """The parameters of one model (one table of the parameter file)."""

    def __init__(self, name: str, table: dict[str, Any]) -> None:
        self.name = name
        self.title = str(table.get("title", name))
        self._items: dict[str, Parameter] = {}
        for key, entry in table.items():
            if key == "title":
                continue
            if not isinstance(entry, dict) or not {"value", "unit", "source"} <= entry.keys():
                raise ParameterError(
                    f"[{name}].{key} must be a table {{value, unit, source}}, got {entry!r}"
                )
            value = entry["value"]
            if isinstance(value, list):
                value = tuple(float(x) for x in value)
            else:
                value = float(value)
            self._items[key] = Parameter(value, str(entry["unit"]), str(entry["source"]))

    def __getitem__(self, key: str) -> float:
        return self.get(key).si

    def get(self, key: str) -> Parameter:
        try:
            return self._items[key]
        except KeyError:
            raise ParameterError(
                f"[{self.name}] has no parameter {key!r}; it has {sorted(self._items)}"
            ) from None

    def vector(self, key: str) -> tuple[float, ...]:
        return self.get(key).vector

    def items(self) -> list[tuple[str, Parameter]]:
        return list(self._items.items())

    def assumed(self) -> list[tuple[str, Parameter]]:
        return [(k, p) for k, p in self._items.items() if p.assumed]


@lru_cache(maxsize=4)
def _load(path: str, mtime: float) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(
            f"parameter file {path} not found; set {URDF_DIR_ENV} to the folder holding it"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"parameter file {path} is not valid TOML: {exc}") from None


def load_parameters(path: Path | None = None) -> dict[str, ParameterSet]:
    """All parameter sets of the file, by model name (``gravity`` included)."""
    p = path or parameter_file()
    mtime = p.stat().st_mtime if p.exists() else 0.0
    raw = _load(str(p), mtime)
    return {name: ParameterSet(name, table) for name, table in raw.items()}


def parameters(name: str, path: Path | None = None) -> ParameterSet:
    sets = load_parameters(path)
    try:
        return sets[name]
    except KeyError:
        raise ParameterError(
            f"no parameter set [{name}] in the parameter file; it has {sorted(sets)}"
        ) from None


def gravity() -> float:
    """|g| in m/s^2, acting along -z."""
    return parameters("gravity")["g"]


def parameters_hash(urdf_text: str) -> str:
    """SHA-256 (first 16 hex digits) of a URDF's text: it holds every parameter used."""
    return hashlib.sha256(urdf_text.encode()).hexdigest()[:16]
