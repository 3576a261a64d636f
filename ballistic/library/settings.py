"""Settings of a library build: how each point is solved (part of every gait's key) and
how the build runs."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class BuildSettings:
    """How each point is solved (part of every gait's key) and how the build runs."""

    segments: int = 4
    """multiple-shooting segments of the LM solves"""
    max_nfev: int = 200
    timeout_s: float = 120.0
    """wall-clock budget of one point's solve [s]"""
    samples: int = 201
    """gait samples"""
    stop_at: float = 1e-13
    """a warm LM solve stops once max |residual| <= this [rad]
    (:attr:`ballistic.shooting.ShootingSettings.stop_at`): MINPACK's own tolerances spend
    about half a warm solve's Jacobians below 1e-12 rad"""
    feasible: bool = False
    """cold starts on the feasible branch (:func:`cold_solve`): the joint limits and the
    swing foot's clearance held by IPOPT, as the ladder's first step is; the warm starts
    from a neighbour follow its branch"""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


#: build knobs that do not change a result, hence not in a gait's key
@dataclass(frozen=True)
class RunSettings:
    workers: int = 2
    scheduler: str | None = None
    """address of a running Dask scheduler; None starts a ``LocalCluster``"""
    checkpoint_s: float = 30.0
    """merge the journal into the library this often [s] (and at the end)"""
    progress: bool = True
