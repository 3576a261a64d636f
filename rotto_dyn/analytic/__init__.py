"""Independent references: the thesis's analytic Lagrangian models (casadi), and an analytic
re-simulation of the frontal mechanism (:mod:`rotto_dyn.analytic.frontal`). They share no
code with the Pinocchio models they check."""

from rotto_dyn.analytic.lagrangian import *  # noqa: F403
from rotto_dyn.analytic.lagrangian import __all__ as _lagrangian_all

__all__ = list(_lagrangian_all)
