"""ROTTO standing on a compliant ground in 3-D (walking.walkers.spatial, thesis section 5.4)."""

from __future__ import annotations

import numpy as np
import pytest

from walking.errors import ControllerError
from walking.walkers.spatial import LegGains, Rotto3D, stand

#: the issue's bound on a standing robot's drift in 10 s [m]
STAND_DRIFT = 1e-3
#: from its equilibrium the robot does not move at all: the integrator's error [m]
#: (measured 3e-11 m)
EQUILIBRIUM_DRIFT = 1e-6
#: a push's energy left after 10 s, relative (measured 3e-4: wood's dampers and the loops'
#: take the rest)
SETTLED = 1e-2
#: energy the robot, the ground and the loops' springs may gain between samples: the
#: integrator's error [J] (all three are passive)
ENERGY_TOL = 1e-6


@pytest.fixture(scope="module")
def robot() -> Rotto3D:
    return Rotto3D("wood")


def test_standing_still_from_its_equilibrium_holds(robot: Rotto3D) -> None:
    qe = robot.equilibrium()
    log = stand(robot, 10.0)
    assert log.status == "completed" and log.t[-1] == pytest.approx(10.0)
    drift = np.max(np.abs(log.q[:, :3] - qe[:3]))
    assert drift < min(STAND_DRIFT, EQUILIBRIUM_DRIFT)
    # it stands on both soles, each carrying half the weight
    feet = robot.contact.feet(log.q[-1], log.v[-1])
    weight = robot.mass * 9.81
    for foot in feet.values():
        assert foot.force[2] == pytest.approx(weight / 2, rel=1e-6)
        assert foot.touching.all()
    H = np.array([robot.energy(q, v) for q, v in zip(log.q, log.v, strict=True)])
    assert np.max(np.abs(H)) < ENERGY_TOL


def test_a_pushed_robot_settles_back_without_gaining_energy(robot: Rotto3D) -> None:
    """Pushed at 5 cm/s forward and sideways, it rocks on its soles and comes to rest
    within a millimetre of where it stood; robot, ground and loops only lose energy on the
    way."""
    qe = robot.equilibrium()
    v0 = np.zeros(robot.body.nv)
    v0[0] = v0[1] = 0.05
    log = stand(robot, 10.0, qe, v0)
    assert log.status == "completed"
    assert np.max(np.abs(log.q[-1, :2] - qe[:2])) < STAND_DRIFT
    K_p, legs = robot.gains.K_p, robot.legs
    springs = 0.5 * K_p * np.sum(log.q[:, legs] ** 2, axis=1)  # the loops', set points 0
    stored = np.array([robot.energy(q, v) for q, v in zip(log.q, log.v, strict=True)])
    stored += springs - 0.5 * K_p * float(np.sum(qe[legs] ** 2))  # above standing still
    assert stored[0] == pytest.approx(0.5 * robot.mass * 0.05**2 * 2, rel=1e-9)
    assert np.all(np.diff(stored) <= ENERGY_TOL)
    assert stored[-1] < SETTLED * stored[0]


def test_bad_robot_settings_are_refused(robot: Rotto3D) -> None:
    with pytest.raises(ControllerError, match="unknown ground"):
        Rotto3D("ice")
    with pytest.raises(ControllerError, match="not a leg joint"):
        robot.posture({"torso_yaw": 0.1})
    with pytest.raises(ControllerError, match="leg gains"):
        LegGains(K_p=-1.0)
