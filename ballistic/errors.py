"""Errors of the ballistic layer."""

from __future__ import annotations

from rotto_dyn.errors import RottoError


class IntegrationError(RottoError):
    """The zero-torque flow blew up (non-finite or runaway state) or the integrator failed."""


class ProblemError(RottoError):
    """A step problem that is inconsistent (sizes, unknowns, conditions)."""


class GaitError(RottoError):
    """A gait that cannot be built, saved or loaded (unconverged result, missing group,
    bad file, mismatched model parameters)."""


class SolveTimeoutError(IntegrationError):
    """A solve that spent its wall-clock budget (:class:`ballistic.budget.Budget`: ``timeout_s``,
    ``--timeout``)."""


class LibraryError(RottoError):
    """A library that cannot be built, read or queried as asked."""
