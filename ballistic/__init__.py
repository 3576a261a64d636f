"""ballistic: zero-torque (ballistic) steps as boundary-value problems, section 5.2.

A :class:`StepProblem` asks for the initial velocities that carry a stance model from one
configuration to another in a step time with no joint torque; :func:`solve_step` solves it
(Levenberg-Marquardt shooting with exact sensitivities, multiple shooting, continuation
from the linearised guess), :func:`continue_branch` follows a family of solutions, and
:func:`run_ladder` grows a robot's step along its DOF ladder (ROTTO's from the 5-DOF planar
model to 14 DOF, another robot's from its sagittal joints to all its legs'). Gaits are
stored as HDF5 files (:class:`Gait`). Imports :mod:`rotto_dyn`, never :mod:`walking`.
"""

from ballistic import compass
from ballistic.continuation import (
    BranchPoint,
    ContinuationResult,
    Homotopy,
    StepContinuationSettings,
    continue_branch,
)
from ballistic.dofsets import dof_set, find_stage, locks_for, stage_dofs, stage_stance, stages
from ballistic.errors import GaitError, IntegrationError, ProblemError
from ballistic.feasibility import (
    FeasibilityReport,
    FeasibilitySettings,
    feasibility,
    ground_wrench,
)
from ballistic.fivelink import THESIS_V0, FiveLinkStep, branch_feasibility, compare_with_thesis
from ballistic.flow import FlowResult, ZeroTorqueFlow
from ballistic.gait import Gait, list_gaits
from ballistic.ladder import (
    LadderGoals,
    Plan,
    Stage,
    bent_knee_posture,
    plan,
    run_ladder,
    sagittal_posture,
    stage_names,
    step_features,
    swing_ankle_lock,
)
from ballistic.library import (
    BuildSettings,
    Library,
    LibraryError,
    RunSettings,
    parse_grid,
    read_library,
)
from ballistic.library import build as build_library
from ballistic.library import export as export_library
from ballistic.library import family as library_family
from ballistic.library import family_of as robot_family
from ballistic.library import load_gait as library_gait
from ballistic.library import query as query_library
from ballistic.linear import LinearisedModel
from ballistic.posture import PostureError, boundary_posture
from ballistic.problem import RESIDUAL_TOL, BVPResult, LinearCondition, StepProblem
from ballistic.shooting import MultipleShooting, ShootingSettings, solve_lm
from ballistic.solve import STRATEGIES, SolveSettings, solve_step
from ballistic.virtual import VirtualConstraints
from ballistic.virtual import fit as fit_virtual_constraints

__all__ = [
    "BVPResult",
    "BranchPoint",
    "BuildSettings",
    "ContinuationResult",
    "StepContinuationSettings",
    "FeasibilityReport",
    "FeasibilitySettings",
    "FiveLinkStep",
    "FlowResult",
    "Gait",
    "GaitError",
    "Homotopy",
    "IntegrationError",
    "LadderGoals",
    "Library",
    "LibraryError",
    "LinearCondition",
    "LinearisedModel",
    "MultipleShooting",
    "Plan",
    "PostureError",
    "ProblemError",
    "RESIDUAL_TOL",
    "RunSettings",
    "STRATEGIES",
    "ShootingSettings",
    "SolveSettings",
    "Stage",
    "StepProblem",
    "THESIS_V0",
    "VirtualConstraints",
    "ZeroTorqueFlow",
    "bent_knee_posture",
    "boundary_posture",
    "branch_feasibility",
    "build_library",
    "compare_with_thesis",
    "compass",
    "continue_branch",
    "dof_set",
    "export_library",
    "feasibility",
    "find_stage",
    "fit_virtual_constraints",
    "ground_wrench",
    "library_family",
    "library_gait",
    "list_gaits",
    "locks_for",
    "parse_grid",
    "plan",
    "query_library",
    "read_library",
    "robot_family",
    "run_ladder",
    "sagittal_posture",
    "solve_lm",
    "solve_step",
    "stage_dofs",
    "stage_names",
    "stage_stance",
    "stages",
    "step_features",
    "swing_ankle_lock",
]
