"""walking: the oscillators of chapters 2-4 and the walkers of chapter 5, on rotto_dyn.

* :mod:`walking.oscillators`: energy control of oscillations (chapters 2-4): the
  variable-length pendulum, the double pendulum, the frontal plane's rocking, their
  scenarios (``rotto simulate``, :func:`run_scenario`) and the thesis's numbers beside them;
* :mod:`walking.walkers`: the walkers of chapter 5 (the five-mass biped in the sagittal
  plane, ROTTO in 3-D) and the engines that run them (rotto's, MuJoCo's);
* shared by both: the actuator chain (:mod:`walking.actuators`), set points
  (:mod:`walking.setpoints`), periodic orbits of a controlled system (:mod:`walking.orbits`);
* above them: the viewer and plots (:mod:`walking.viz`) and the command line
  (:mod:`walking.cli`).
"""

from walking.actuators import ActuatedController, PositionLoop, TorqueLoop, constant_setpoint
from walking.errors import ControllerError
from walking.orbits import Cycle, cycle_metrics
from walking.orbits import describe as describe_cycle
from walking.oscillators.double_pendulum.controllers import (
    AdjustedAngleControl,
    SpeedGradientControl,
    adjustment,
    energy_above_rest,
)
from walking.oscillators.double_pendulum.scenarios import turning_point
from walking.oscillators.frontal.controllers import IntuitiveLaw, OptimalLaw, oscillation_energy
from walking.oscillators.registry import (
    UnknownScenarioError,
    all_scenarios,
    get_scenario,
    run_scenario,
)
from walking.oscillators.scenarios import Scenario, ScenarioResult
from walking.oscillators.vlp.controllers import (
    EnergyFeedback,
    SlideHold,
    energy_gain_per_period,
    run_energy_feedback,
)
from walking.setpoints import Setpoint, StepSchedule

__all__ = [
    "Cycle",
    "cycle_metrics",
    "describe_cycle",
    "ActuatedController",
    "AdjustedAngleControl",
    "ControllerError",
    "EnergyFeedback",
    "IntuitiveLaw",
    "OptimalLaw",
    "PositionLoop",
    "Scenario",
    "ScenarioResult",
    "Setpoint",
    "SlideHold",
    "SpeedGradientControl",
    "StepSchedule",
    "TorqueLoop",
    "UnknownScenarioError",
    "adjustment",
    "all_scenarios",
    "constant_setpoint",
    "energy_above_rest",
    "energy_gain_per_period",
    "get_scenario",
    "oscillation_energy",
    "run_energy_feedback",
    "run_scenario",
    "turning_point",
]
