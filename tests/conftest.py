"""Shared fixtures: seeded RNG and cached models."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from rotto_dyn.model import RobotModel, load_model

SEED = 20261212


@cache
def model(name: str) -> RobotModel:
    return load_model(name)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(SEED)
