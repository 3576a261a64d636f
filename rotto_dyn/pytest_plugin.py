"""pytest fixtures for testing your analytic robot model against Pinocchio.

Enable them in your top-level ``conftest.py``::

    pytest_plugins = ["rotto_dyn.pytest_plugin"]

then, in a test::

    def test_my_model(rotto_robot, dynamics_match):
        robot = rotto_robot("my_robot.urdf")
        dynamics_match(robot, M=my_M, Cv=my_Cv, g=my_g, joints=["hip", "knee"])

Fixtures:

* ``rotto_robot(robot)``: a rotto model from a URDF path (or a model, returned as it is),
  :func:`rotto_dyn.testing.as_robot`; each file is parsed once per test session.
* ``dynamics_match(robot, **kwargs)``: :func:`rotto_dyn.testing.assert_dynamics_match`,
  with ``states`` and ``seed`` defaulting to the command-line options below.

Options: ``--rotto-states N`` (random states per comparison, default
:data:`rotto_dyn.testing.STATES`) and ``--rotto-seed S`` (default
:data:`rotto_dyn.check.SEED`): a CI job can compare more states than a quick local run.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from rotto_dyn.check import SEED
from rotto_dyn.multibody import MultiBody
from rotto_dyn.testing import STATES, DynamicsReport, as_robot, assert_dynamics_match

RobotFactory = Callable[[MultiBody | str | Path], MultiBody]
DynamicsMatch = Callable[..., DynamicsReport]


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("rotto", "rotto: analytic models against Pinocchio")
    group.addoption(
        "--rotto-states",
        type=int,
        default=STATES,
        help=f"random states per dynamics_match comparison (default {STATES})",
    )
    group.addoption(
        "--rotto-seed",
        type=int,
        default=SEED,
        help=f"seed of the random states of dynamics_match (default {SEED})",
    )


@pytest.fixture(scope="session")
def _rotto_robots() -> dict[str, MultiBody]:
    """Models parsed from URDF paths in this session, by resolved path."""
    return {}


@pytest.fixture
def rotto_robot(_rotto_robots: dict[str, MultiBody]) -> RobotFactory:
    """A factory: ``rotto_robot(path_or_model)`` -> a rotto model (a URDF path is parsed
    once per session, fixed base; a model is returned as it is)."""

    def make(robot: MultiBody | str | Path) -> MultiBody:
        if isinstance(robot, MultiBody):
            return robot
        key = str(Path(robot).resolve())
        if key not in _rotto_robots:
            _rotto_robots[key] = as_robot(robot)
        return _rotto_robots[key]

    return make


@pytest.fixture
def dynamics_match(request: pytest.FixtureRequest, rotto_robot: RobotFactory) -> DynamicsMatch:
    """``dynamics_match(robot, M=..., Cv=..., g=..., ...)``: assert your model matches
    Pinocchio (:func:`rotto_dyn.testing.assert_dynamics_match`); ``states`` and ``seed``
    default to ``--rotto-states`` and ``--rotto-seed``."""
    states = int(request.config.getoption("--rotto-states"))
    seed = int(request.config.getoption("--rotto-seed"))

    def check(robot: MultiBody | str | Path, **kwargs: Any) -> DynamicsReport:
        kwargs.setdefault("states", states)
        kwargs.setdefault("seed", seed)
        return assert_dynamics_match(rotto_robot(robot), **kwargs)

    return check
