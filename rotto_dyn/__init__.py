"""rotto_dyn: robots on Pinocchio, the lowest layer of rotto.

Models from URDF (:func:`load_model`), stance models rooted at a foot, locked-joint
variants, energies, the impact map, compliant ground (planar models; 3-D soles in
:mod:`rotto_dyn.contact3d`), hybrid simulation and its log files,
step maps, periodic orbits with their Floquet multipliers, orbit families and basins
(:mod:`rotto_dyn.orbit`, :mod:`rotto_dyn.bifurcation`, :mod:`rotto_dyn.basin`, passive
walkers in :mod:`rotto_dyn.walkers`), mirror images, and the analytic reference models
(:mod:`rotto_dyn.analytic`) the checks (:func:`run_checks`) compare Pinocchio with.
Nothing here imports :mod:`ballistic` or :mod:`walking`.
"""

from rotto_dyn import analytic, check
from rotto_dyn.basin import Basin, basin
from rotto_dyn.battery import run_battery
from rotto_dyn.bifurcation import (
    Bifurcation,
    Branch,
    OrbitContinuationSettings,
    continue_orbits,
    period_two_branch,
)
from rotto_dyn.bodies import full_configuration, robot_of
from rotto_dyn.check import CheckResult
from rotto_dyn.check import run_all as run_checks
from rotto_dyn.compliant import CompliantGround, Ground, PlanarFloating, planar_floating
from rotto_dyn.contact import ContactModel
from rotto_dyn.contact3d import (
    ContactError,
    FootContact,
    SoleContact,
    SpatialFloating,
    sole_points,
    spatial_floating,
)
from rotto_dyn.errors import (
    DimensionError,
    ImpactError,
    LogFileError,
    MirrorError,
    OutputError,
    ParameterError,
    RottoError,
    SpecError,
    UnknownJointError,
    UnknownModelError,
    URDFError,
    ViewerError,
)
from rotto_dyn.files import check_output
from rotto_dyn.hybrid import (
    Controller,
    Event,
    Guard,
    Mode,
    Reset,
    SimLog,
    SimulationError,
    SimulationSettings,
    simulate,
)
from rotto_dyn.impact import ImpactMap, ImpactResult, SwingImpact, impact
from rotto_dyn.logfile import SavedLog, is_log_file, load_log, save_log
from rotto_dyn.mirror import leg_swapped, mirror_configuration, mirror_matrix
from rotto_dyn.model import MODELS, SIDES, RobotModel, Side, load_model, load_robot, model_names
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.orbit import (
    Floquet,
    Orbit,
    OrbitError,
    StepError,
    StepMap,
    StepSettings,
    find_orbit,
    floquet,
)
from rotto_dyn.orbit_file import SavedOrbit, is_orbit_file, load_orbit, save_orbit
from rotto_dyn.params import gravity, parameters
from rotto_dyn.spec import Contact, LadderStage, RobotSpec
from rotto_dyn.stance import StanceModel
from rotto_dyn.walkers import PassiveWalker, reference_guess

__all__ = [
    "MODELS",
    "SIDES",
    "Array",
    "Basin",
    "Bifurcation",
    "Branch",
    "Contact",
    "CheckResult",
    "CompliantGround",
    "ContactModel",
    "ContactError",
    "OrbitContinuationSettings",
    "Controller",
    "DimensionError",
    "Event",
    "Floquet",
    "FootContact",
    "Ground",
    "Guard",
    "LadderStage",
    "ImpactError",
    "ImpactMap",
    "ImpactResult",
    "LogFileError",
    "MirrorError",
    "Mode",
    "MultiBody",
    "Orbit",
    "OrbitError",
    "OutputError",
    "ParameterError",
    "PassiveWalker",
    "PlanarFloating",
    "Reset",
    "RobotModel",
    "RobotSpec",
    "RottoError",
    "SavedLog",
    "SavedOrbit",
    "Side",
    "SimLog",
    "SimulationError",
    "SimulationSettings",
    "SoleContact",
    "SpecError",
    "SpatialFloating",
    "StanceModel",
    "StepError",
    "StepMap",
    "StepSettings",
    "SwingImpact",
    "URDFError",
    "UnknownJointError",
    "UnknownModelError",
    "ViewerError",
    "analytic",
    "basin",
    "check",
    "check_output",
    "continue_orbits",
    "find_orbit",
    "floquet",
    "full_configuration",
    "gravity",
    "impact",
    "is_log_file",
    "is_orbit_file",
    "leg_swapped",
    "load_log",
    "load_model",
    "load_robot",
    "load_orbit",
    "mirror_configuration",
    "mirror_matrix",
    "model_names",
    "parameters",
    "period_two_branch",
    "planar_floating",
    "reference_guess",
    "robot_of",
    "run_battery",
    "run_checks",
    "save_log",
    "save_orbit",
    "simulate",
    "sole_points",
    "spatial_floating",
]
