"""Sagittal walking of the five-mass biped (thesis section 5.3): the step's virtual
constraint from a ballistic motion (:mod:`.constraint`), the position loops, knee function
and energy laws (:mod:`.controller`), the walk itself with its falls and pushes
(:mod:`.walk`) and its measures (:mod:`.measures`), its stride map and family of gaits
(:mod:`.family`), the same walk on compliant ground (:mod:`.compliant`), and the thesis's
figures beside a walk's (:mod:`.thesis`)."""

from walking.walkers.sagittal import thesis
from walking.walkers.sagittal.compliant import CompliantWalker
from walking.walkers.sagittal.constraint import (
    ConstraintError,
    StepConstraint,
    compass_constraint,
    fit_constraint,
    from_gait,
    linear,
    reduced_constraint,
    reduced_step,
    sinusoidal,
)
from walking.walkers.sagittal.controller import JointGains, SagittalController, WalkParameters
from walking.walkers.sagittal.family import walk_cycle, walk_family
from walking.walkers.sagittal.walk import Walker, WalkResult, parse_schedule
from walking.walkers.walker import Push, WalkError, parse_push

__all__ = [
    "CompliantWalker",
    "ConstraintError",
    "JointGains",
    "Push",
    "SagittalController",
    "StepConstraint",
    "WalkError",
    "WalkParameters",
    "WalkResult",
    "Walker",
    "compass_constraint",
    "fit_constraint",
    "from_gait",
    "linear",
    "parse_push",
    "parse_schedule",
    "reduced_constraint",
    "reduced_step",
    "sinusoidal",
    "thesis",
    "walk_cycle",
    "walk_family",
]
