"""The zero-torque (ballistic) flow of a model and its variational equations.

``x = [q, v]``, ``x' = f(x) = [v, ABA(q, v, 0)]``. Sensitivities ``Phi = dx(t)/ds`` with
respect to any seed directions ``S = dx(0)/ds`` solve ``Phi' = A(x) Phi`` with
``A = [[0, I], [da/dq, da/dv]]`` from ``pin.computeABADerivatives`` (exact), integrated
together with ``x`` by an adaptive Runge-Kutta method (DOP853, 8(5,3), by default; the
thesis used RK4(5)). Configurations are plain vectors: stance models have revolute
joints only, so ``q`` and ``v`` live in the same space.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import OdeSolution, solve_ivp

from ballistic.budget import Budget
from ballistic.errors import IntegrationError
from rotto_dyn.multibody import Array, MultiBody

#: a state whose norm exceeds this has blown up (rad, rad/s)
BLOWUP = 1e6


@dataclass
class FlowResult:
    """End state of one integration, its sensitivities and costs."""

    xT: Array
    """state at the end, ``[q(T), v(T)]``"""
    Phi: Array | None
    """``dx(T)/ds`` for the seeds (2n x k), or None"""
    nfev: int
    """right-hand-side evaluations"""
    sol: OdeSolution | None = None
    """dense output of ``x`` (first 2n components), when asked for"""


class ZeroTorqueFlow:
    """Integrates a model's motion with all joint torques zero.

    Args:
        body: a model whose ``nq == nv`` (stance or fixed-base models).
        rtol, atol: integrator tolerances (tight by default: ballistic boundary-value
            problems are sensitive, section 5.2.1).
        method: a ``scipy.integrate.solve_ivp`` method.
    """

    def __init__(
        self, body: MultiBody, rtol: float = 1e-12, atol: float = 1e-12, method: str = "DOP853"
    ) -> None:
        if body.nq != body.nv:
            raise IntegrationError(
                f"{body.name}: nq = {body.nq} != nv = {body.nv}; ballistic steps need a "
                "model with only 1-DOF joints (a stance model)"
            )
        self.body = body
        self.n = body.nv
        self.rtol, self.atol, self.method = rtol, atol, method
        self._zero = np.zeros(self.n)
        self.budget: Budget | None = None
        """the solve's wall-clock budget: once it is spent, every right-hand-side
        evaluation raises :class:`~ballistic.errors.SolveTimeoutError` (None: no budget)"""

    def _check_time(self) -> None:
        # checked at every right-hand side: one evaluation past the deadline at most, even
        # when the step size collapses and a single integration would never end
        if self.budget is not None:
            self.budget.check(f"integrating {self.body.name}")

    def f(self, _t: float, x: Array) -> Array:
        self._check_time()
        n = self.n
        a = pin.aba(self.body.model, self.body.data, x[:n], x[n:], self._zero)
        return np.concatenate([x[n:], a])

    def _f_var(self, _t: float, y: Array) -> Array:
        self._check_time()
        n = self.n
        k = (y.size - 2 * n) // (2 * n)
        q, v = y[:n], y[n : 2 * n]
        dq, dv, _ = pin.computeABADerivatives(self.body.model, self.body.data, q, v, self._zero)
        a = self.body.data.ddq
        Phi = y[2 * n :].reshape(2 * n, k)
        dPhi = np.concatenate([Phi[n:], dq @ Phi[:n] + dv @ Phi[n:]])
        return np.concatenate([v, a, dPhi.ravel()])

    def integrate(
        self, x0: Array, T: float, seeds: Array | None = None, dense: bool = False
    ) -> FlowResult:
        """Integrate from ``x0`` over ``[0, T]``; with ``seeds`` (2n x k) also
        ``dx(T)/ds``. Raises :class:`IntegrationError` on blow-up or failure."""
        n = self.n
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (2 * n,):
            raise IntegrationError(f"x0 has shape {x0.shape}, expected ({2 * n},)")
        if not np.all(np.isfinite(x0)):
            raise IntegrationError(f"non-finite initial state {x0}")

        def blowup(_t: float, y: Array) -> float:
            s = float(np.abs(y[: 2 * n]).max())
            return BLOWUP - s if np.isfinite(s) else -1.0

        blowup.terminal = True  # type: ignore[attr-defined]
        fun: Callable[[float, Array], Array]
        if seeds is None:
            y0, fun = x0, self.f
        else:
            S = np.asarray(seeds, dtype=float).reshape(2 * n, -1)
            y0, fun = np.concatenate([x0, S.ravel()]), self._f_var
        sol = solve_ivp(
            fun,
            (0.0, float(T)),
            y0,
            method=self.method,
            rtol=self.rtol,
            atol=self.atol,
            events=blowup,
            dense_output=dense,
        )
        if sol.status == 1 or not np.all(np.isfinite(sol.y[:, -1])):
            t_end = float(sol.t[-1])
            raise IntegrationError(
                f"{self.body.name}: the zero-torque motion blew up at t = {t_end:.4g} s "
                f"(|x| > {BLOWUP:g}); the initial velocities are far from a solution"
            )
        if sol.status != 0:
            raise IntegrationError(f"{self.body.name}: integration failed: {sol.message}")
        yT = sol.y[:, -1]
        Phi = None if seeds is None else yT[2 * n :].reshape(2 * n, -1)
        return FlowResult(yT[: 2 * n].copy(), Phi, int(sol.nfev), sol.sol if dense else None)
