"""Every scenario of chapters 2-4, by name: :func:`all_scenarios` and :func:`run_scenario`.

Importing this module imports the three families (variable-length pendulum, double
pendulum, frontal biped), whose modules register their scenarios with
:func:`walking.oscillators.scenarios.scenario`.
"""

from __future__ import annotations

import walking.oscillators.double_pendulum.scenarios
import walking.oscillators.frontal.scenarios
import walking.oscillators.vlp.scenarios  # noqa: F401  (each import registers its family)
from rotto_dyn.errors import RottoError
from walking.oscillators.scenarios import REGISTERED, Scenario, ScenarioResult


class UnknownScenarioError(RottoError, KeyError):
    """A scenario name that no family registers."""

    def __str__(self) -> str:
        return str(self.args[0])


def all_scenarios() -> dict[str, Scenario]:
    """Name -> :class:`~walking.oscillators.scenarios.Scenario`, in registration order."""
    return dict(REGISTERED)


def get_scenario(name: str) -> Scenario:
    try:
        return REGISTERED[name]
    except KeyError:
        raise UnknownScenarioError(
            f"unknown scenario {name!r}; the scenarios are {', '.join(REGISTERED)} "
            "(`rotto simulate --list` describes them)"
        ) from None


def run_scenario(name: str, short: bool = False) -> ScenarioResult:
    """Simulate the scenario ``name``; ``short`` shortens it (tests, quick looks)."""
    return get_scenario(name).run(short)
