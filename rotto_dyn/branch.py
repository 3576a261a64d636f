"""A family of periodic orbits as followed: its points, the bifurcations located on it, and
the rules of the continuation that follows it (:mod:`rotto_dyn.bifurcation`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from rotto_dyn.multibody import Array
from rotto_dyn.orbit import Floquet, OrbitError, WithMultipliers

Kind = Literal["fold", "period_doubling", "neimark_sacker"]
Status = Literal["completed", "max_points", "failed", "running", "interrupted"]
#: a branch with one of these statuses is final; the others go on when resumed
FINAL: tuple[Status, ...] = ("completed", "max_points", "failed")


@dataclass(frozen=True)
class OrbitContinuationSettings:
    """Step-size and accuracy rules of :func:`continue_orbits`."""

    ds: float = 0.02
    """first arclength step (in the units of ``(x, p)``: rad, rad/s and the parameter's)"""
    ds_min: float = 1e-5
    ds_max: float = 0.1
    max_points: int = 200
    tol: float = 1e-11
    """corrector tolerance on ``|P(x) - x|`` (max norm)"""
    max_corrector: int = 8
    dp: float = 1e-6
    """difference step of ``dP/dp`` (in the parameter's unit)"""
    locate_tol: float = 1e-9
    """a bifurcation is located when its test multiplier is this close to the critical value"""

    def __post_init__(self) -> None:
        if not (0 < self.ds_min <= self.ds <= self.ds_max):
            raise OrbitError(
                f"step sizes ds_min = {self.ds_min}, ds = {self.ds}, ds_max = {self.ds_max}: "
                "need 0 < ds_min <= ds <= ds_max"
            )
        if self.max_points < 2 or self.max_corrector < 1 or not self.tol > 0 or not self.dp > 0:
            raise OrbitError("max_points >= 2, max_corrector >= 1, tol > 0 and dp > 0 needed")


@dataclass
class BranchPoint(WithMultipliers):
    """One orbit of a family."""

    p: float
    x: Array
    period: float
    floquet: Floquet
    residual: float
    tangent: Array = field(repr=False, default_factory=lambda: np.zeros(0))


@dataclass
class Bifurcation:
    """A point of a branch where the orbit changes its stability."""

    kind: Kind
    p: float
    x: Array
    period: float
    multipliers: Array
    vector: Array
    """the critical multiplier's eigenvector (full state; real for a fold or a doubling)"""
    test: float
    """distance of the critical multiplier(s) from their critical value at the located point"""

    def describe(self, parameter: str = "p", unit: str = "", scale: float = 1.0) -> str:
        names = {
            "fold": "fold (a multiplier at +1)",
            "period_doubling": "period doubling (a multiplier at -1)",
            "neimark_sacker": "Neimark-Sacker (a complex pair on the unit circle)",
        }
        return (
            f"{names[self.kind]} at {parameter} = {self.p * scale:.8g}{unit} "
            f"(|test| = {self.test:.2g})"
        )


@dataclass
class Branch:
    """A followed family of orbits (the result convention: ``status``, :attr:`converged`,
    ``message``, ``wall_s``)."""

    returns: int
    points: list[BranchPoint]
    bifurcations: list[Bifurcation]
    status: Status
    """final (:data:`FINAL`), or ``"running"`` (a checkpoint), ``"interrupted"``"""
    message: str
    wall_s: float
    steps: int = 0
    """step-map evaluations"""
    ds: float = 0.0
    """the arclength step the next point is sought with (where a resumed branch goes on)"""

    @property
    def converged(self) -> bool:
        return self.status in ("completed", "max_points")

    @property
    def finished(self) -> bool:
        return self.status in FINAL

    @property
    def p(self) -> Array:
        return np.array([pt.p for pt in self.points])

    @property
    def x(self) -> Array:
        return np.array([pt.x for pt in self.points])

    @property
    def period(self) -> Array:
        return np.array([pt.period for pt in self.points])

    @property
    def stable(self) -> Array:
        return np.array([pt.stable for pt in self.points])

    def spectral_radius(self) -> Array:
        return np.array([pt.floquet.spectral_radius for pt in self.points])
