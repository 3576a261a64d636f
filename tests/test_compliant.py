"""Compliant ground (section 4.6): energy bookkeeping and the two surfaces."""

from __future__ import annotations

import numpy as np
import pytest

from rotto_dyn.compliant import CompliantGround, Ground, planar_floating
from rotto_dyn.errors import RottoError
from rotto_dyn.hybrid import Mode, SimulationSettings, simulate
from rotto_dyn.model import load_model
from rotto_dyn.params import parameters

#: an elastic, frictionless ground conserves robot + spring energy to the integrator's
#: accuracy
RTOL_ELASTIC = 1e-6


def _start(phi0: float) -> np.ndarray:
    p = parameters("frontal")
    ob, g1 = p["OB"], p["gamma1"]
    # standing on the right foot at the origin, the lower part tilted by phi0
    return np.array([-ob * np.sin(phi0 - g1), ob * np.cos(phi0 - g1) + 1e-4, phi0])


@pytest.fixture(scope="module")
def body():  # type: ignore[no-untyped-def]
    return planar_floating(load_model("frontal").locked_variant({"body_roll": 0.0}), "frontal")


def test_planar_floating_model_has_the_mechanism_mass(body) -> None:  # type: ignore[no-untyped-def]
    assert body.joint_names == ["base_y", "base_z", "base_roll"]
    assert body.total_mass == pytest.approx(
        parameters("frontal")["m1"] + parameters("frontal")["m2"]
    )


def test_elastic_ground_conserves_energy(body) -> None:  # type: ignore[no-untyped-def]
    ground = CompliantGround(
        body, ["left_foot", "right_foot"], Ground(2e4, 0.0, 0.0, 0.0), "frontal"
    )
    log = simulate(
        {"c": Mode("c", body, external=ground)},
        "c",
        _start(np.radians(3.0)),
        np.zeros(3),
        1.5,
        settings=SimulationSettings(rtol=1e-11, atol=1e-11),
    )
    total = log.energy + np.array([ground.elastic_energy(q) for q in log.q])
    assert np.max(np.abs(total - total[0])) / abs(total[0]) < RTOL_ELASTIC
    assert np.min(log.q[:, 1]) < _start(0.0)[1]  # it did press into the ground


def test_damped_ground_never_gains_energy_and_carpet_damps_more(body) -> None:  # type: ignore[no-untyped-def]
    rocking = {}
    for surface in ("wood", "carpet"):
        ground = CompliantGround(
            body, ["left_foot", "right_foot"], Ground.surface(surface), "frontal"
        )
        log = simulate(
            {"c": Mode("c", body, external=ground)},
            "c",
            _start(np.radians(3.0)),
            np.zeros(3),
            2.0,
            settings=SimulationSettings(rtol=1e-9, atol=1e-9),
        )
        total = log.energy + np.array([ground.elastic_energy(q) for q in log.q])
        assert np.max(np.diff(total)) < 1e-6
        late = log.t > 1.0
        rocking[surface] = float(np.max(np.abs(log.q[late, 2])))
    assert rocking["carpet"] < rocking["wood"]


def test_bad_ground_parameters() -> None:
    with pytest.raises(RottoError):
        Ground(-1.0, 0.0, 0.0, 0.0)
    with pytest.raises(RottoError):
        Ground.surface("ice")  # type: ignore[arg-type]


def test_intuitive_law_rocks_steadily_on_both_surfaces() -> None:
    """Section 4.6: the controlled mechanism keeps rocking on wood and on carpet; the softer,
    more damped carpet holds less energy (the thesis's static error on carpet)."""
    from walking.oscillators.frontal.scenarios import surfaces

    res = surfaces(True)
    m = res.metrics
    for s in ("wood", "carpet"):
        assert 0.5 < m[f"{s}_amplitude_deg"] < 20.0
    assert m["carpet_mean_energy_J"] < m["wood_mean_energy_J"]
