"""ROTTO swinging in the frontal plane under chapter 4's energy laws (thesis section 5.4.1)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROCKING_HS, ROCKING_S, ROTTO_ROCKING

from rotto_dyn.params import gravity
from walking.errors import ControllerError
from walking.walkers.spatial import Rotto3D
from walking.walkers.spatial.frontal import FrontalLaw, SwingRun, swing

#: the energy set point of the runs [J] (about 3.5 deg of rocking, the thesis's 3 deg)
HS = ROCKING_HS
#: the reaching law's run (:func:`conftest.rotto_rocking`) is shared with
#: tests/test_spatial_mujoco.py, in the same xdist group
pytestmark = pytest.mark.xdist_group(ROTTO_ROCKING)
#: the reaching law's mean energy over its last oscillation, relative to the set point
#: (measured 1.1 % after 6 s)
REACHED = 0.02
#: ... and over its second oscillation: the thesis reaches the set point "having made
#: approximately two oscillations" (Fig. 5.19); measured 4.7 %
SECOND = 0.05
#: the time-mean of the vertical reactions against the weight, relative: what is left of
#: the vertical momentum at the end over the run's impulse (the rocking's vertical rate
#: is a few cm/s)
MOMENTUM = 1e-2
#: a proportional law's oscillation means, second against last, relative to the set point
SETTLED = 0.02
#: a foot is off the ground when its reaction is below this [N]
OFF = 1.0
#: the share of a run each foot spends off the ground, at least (measured: 0.29 and 0.23
#: at 1 J under (3.83), 0.37 and 0.32 at 1.5 J under the reaching law)
LIFTED = 0.15


def rocks(run: SwingRun, changes: int, robot: Rotto3D) -> None:
    """It stood up to the end, the support changed side ``changes`` times or more, each
    foot was off the ground for a share :data:`LIFTED` of the run but never both at once,
    the ground carried the weight, and every leg joint stayed within its range."""
    assert run.log.status == "completed", run.log.message
    assert len(run.crossings()) >= changes
    assert np.all(run.lift_times(OFF) > LIFTED * run.t[-1])
    off = run.normal < OFF
    weight = run.log.bodies["swing"].total_mass * gravity()
    # over the run the ground carries the weight: the vertical momentum is back at ~0
    mean = np.trapezoid(run.normal.sum(axis=1), run.t) / run.t[-1]
    assert mean == pytest.approx(weight, rel=MOMENTUM)
    assert not (off.all(axis=1)).any()  # never both off: it rocks, it does not hop
    assert not robot.outside_limits(run.log.q)  # every leg joint within its URDF range


@pytest.fixture(scope="module")
def robot() -> Rotto3D:
    return Rotto3D("wood")


def test_the_reaching_law_rocks_rotto_to_its_energy_from_standing(
    robot: Rotto3D, rotto_rocking: SwingRun
) -> None:
    run = rotto_rocking
    assert run.t[-1] == pytest.approx(ROCKING_S)
    rocks(run, changes=10, robot=robot)
    _, means = run.cycle_means()
    assert abs(means[1] - HS) < SECOND * HS
    assert abs(means[-1] - HS) < REACHED * HS


def test_the_intuitive_law_settles_below_its_set_point_and_more_energy_rocks_wider(
    robot: Rotto3D,
) -> None:
    """(3.83) is proportional: it holds the rocking where its injection matches the impacts'
    loss, below the set point; a larger set point rocks with a larger amplitude and higher
    rates (the phase portraits of Fig. 5.20). Measured: mean H 0.911 J of 1 J, 2.7 deg and
    0.82 rad/s; 1.908 J of 2 J, 5.0 deg and 1.14 rad/s."""
    runs = [swing(robot, Hs, 4.0, law="intuitive") for Hs in (1.0, 2.0)]
    amplitude, rate = [], []
    for Hs, run in zip((1.0, 2.0), runs, strict=True):
        rocks(run, changes=6, robot=robot)
        _, means = run.cycle_means()
        assert 0.5 * Hs < means[-1] < Hs
        late = run.t > 2.0
        amplitude.append(np.max(np.abs(run.phi[late])))
        rate.append(np.max(np.abs(run.phi_rate[late])))
    assert amplitude[1] > amplitude[0] and rate[1] > rate[0]


def test_the_optimal_law_rocks_rotto_and_settles_below_its_set_point(robot: Rotto3D) -> None:
    """(3.80)-(3.81) on ROTTO's two-link reduction: from standing it rocks; its lean bound
    ``alpha*`` shrinks with the energy error, so, like (3.83), it is a proportional law and
    settles below its set point, reached in about two oscillations (the second's mean
    within :data:`SETTLED` of the last's). Measured at 1.5 J: means 1.552, 1.394, 1.401 J
    over the first three oscillations (the three a 3.5 s run completes, the same as in 4 s:
    the fourth would end at 4.4 s)."""
    run = swing(robot, HS, 3.5, law="optimal")
    rocks(run, changes=6, robot=robot)
    _, means = run.cycle_means()
    assert 0.8 * HS < means[-1] < HS
    assert abs(means[1] - means[-1]) < SETTLED * HS


def test_bad_frontal_inputs_are_refused(robot: Rotto3D) -> None:
    with pytest.raises(ControllerError, match="unknown frontal law"):
        swing(robot, HS, 1.0, law="bang-bang")
    with pytest.raises(ControllerError, match="set point"):
        swing(robot, -1.0, 1.0)
    with pytest.raises(ControllerError, match="duration"):
        swing(robot, HS, 0.0)
    with pytest.raises(ControllerError, match="gamma"):
        FrontalLaw(robot.energy, lambda t: HS, gamma=0.0)
    with pytest.raises(ControllerError, match="alpha_max"):
        FrontalLaw(robot.energy, lambda t: HS, alpha_max=1.0)
    with pytest.raises(ControllerError, match="lag"):
        FrontalLaw(robot.energy, lambda t: HS, tau_H=0.0)
