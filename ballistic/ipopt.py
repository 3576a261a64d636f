"""Constrained trajectory optimisation of a step on casadi + IPOPT (direct collocation).

The ballistic boundary-value problem of :mod:`ballistic.problem` becomes a non-linear
programme: find a motion ``q(t), v(t)`` on ``[0, T]`` with ``q(0) = q_0``, ``q(T) = q_T``
(``v(0)`` free: the unknown of the shooting methods) driven by torques ``tau(t)`` on the
actuated joints, subject to the dynamics, that minimises

.. math::

    J = w \\int_0^T |\\tau(t)|^2 \\, dt .

When a ballistic step exists nearby the optimum is ``tau = 0`` and ``v(0)`` approximates
the shooting solution with the collocation error; when constraints (swing-foot clearance,
joint limits) exclude the nearby ballistic motions, the optimum is the least-torque step
that satisfies them.

Dynamics are collocated on ``N`` equal intervals of length ``h = T / N``:

* ``"trapezoidal"``: ``x_{k+1} - x_k = h/2 (f_k + f_{k+1})``; error ``O(h^2)``;
* ``"hermite-simpson"`` (compressed form): the midpoint state
  ``x_m = (x_k + x_{k+1})/2 + h/8 (f_k - f_{k+1})`` and
  ``x_{k+1} - x_k = h/6 (f_k + 4 f_m + f_{k+1})``, torques at knots and midpoints;
  error ``O(h^4)``;

with ``x = [q, v]`` and ``f = [v, ABA(q, v, B tau)]``. With ``tau = 0`` and ``v(0)`` free
the discretised problem has as many conditions as unknowns, like the continuous one, so
near a (regular) ballistic step the discretised problem has a zero-torque solution too:
at the optimum ``tau`` is zero to IPOPT's tolerance (``1e-11`` N m on the five-link
step), not to the collocation error, which shows in ``v(0)`` instead (``O(h^4)``:
``2.5e-4, 1.6e-5, 9.7e-7`` rad/s for ``N = 20, 40, 80``, 2 degree five-link step).
The clearance is imposed at the knots only, and the optimum is a local one: ballistic
steps are not unique (the five-link model has knee-folding ballistic steps besides the
straight-kneed one), so a clearance that excludes the nearby ballistic step may still
be met by another one that IPOPT finds from another guess.

The accelerations come from Pinocchio through :class:`AbaCallback`, whose Jacobian
``[da/dq, da/dv, M^-1]`` is ``pin.computeABADerivatives`` (analytic, no finite
differences); the swing-foot height through :class:`FootHeightCallback` and the frame
Jacobian (the callbacks: :mod:`ballistic.callbacks`).

Hessian of the Lagrangian ``L = J + lambda^T g``: the callbacks give first derivatives
only. ``"gauss-newton"`` (default) uses the exact Hessian of ``J`` and drops the
constraints' curvature ``lambda^T g''``. At a ballistic optimum ``grad J = 0`` so the
multipliers ``lambda`` vanish and this Hessian is exact there: IPOPT converges like
Newton's method. Measured on the 2 degree five-link step, Hermite-Simpson, ``N = 40``,
from the straight line: Gauss-Newton 7 iterations, 0.1 s, ``v(0)`` within ``1.6e-5``
rad/s of shooting; ``"limited-memory"`` (IPOPT's L-BFGS) 154 iterations, 1.5 s, stops at
"Solved To Acceptable Level" with ``v(0)`` off by ``1.7e-4`` rad/s and ``max |tau| =
6e-5`` N m. That is why the default is Gauss-Newton. When ``tau != 0`` (an active
clearance) the dropped curvature makes Gauss-Newton converge linearly (50-100
iterations).

After the solve the zero-torque motion is replayed with
:class:`~ballistic.flow.ZeroTorqueFlow` in two ways. The single replay from ``(q_0,
v(0))`` gives ``extras["replay_residual"] = max |q(T) - q_T|``, but it amplifies the
error in ``v(0)`` by ``dq(T)/dv(0)``, whose largest singular value is ``1.7e5`` on the
2 degree five-link step (a diverging mode with ``w = 32`` rad/s over 0.5 s). The
segment replay starts a zero-torque motion from every knot and measures where it lands
at the next knot (the multiple-shooting residual with the knots as nodes, the measure
``lm-multiple-shooting-N`` uses); it is the ``residual`` of the result and decides
whether a zero-torque optimum is a ballistic step.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from ballistic.budget import Budget
from ballistic.callbacks import WRENCH_FD_STEP as WRENCH_FD_STEP
from ballistic.callbacks import (
    AbaCallback,
    BudgetCallback,
    FootHeightCallback,
    SoleHeightCallback,
    WrenchCallback,
)
from ballistic.callbacks import AbaJacobianCallback as AbaJacobianCallback
from ballistic.callbacks import CallCount as CallCount
from ballistic.callbacks import SoleHeightJacobianCallback as SoleHeightJacobianCallback
from ballistic.callbacks import WrenchJacobianCallback as WrenchJacobianCallback
from ballistic.errors import IntegrationError, ProblemError
from ballistic.flow import ZeroTorqueFlow
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import MultipleShooting, ShootingSettings
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel

Scheme = Literal["hermite-simpson", "trapezoidal"]
Hessian = Literal["gauss-newton", "limited-memory"]
#: position limits beyond this magnitude mean "no limit" [rad]
NO_LIMIT = 1e19


@dataclass(frozen=True)
class IpoptSettings:
    """Settings of a collocation solve (recorded in results and gait files)."""

    scheme: Scheme = "hermite-simpson"
    N: int = 40
    """collocation intervals on ``[0, T]``"""
    torque_weight: float = 1.0
    """``w`` of the objective ``w int |tau|^2 dt`` [1 / (N^2 m^2 s)]"""
    actuated: tuple[str, ...] | None = None
    """joints with a torque; ``None``: all but the model's first joint (the point-foot
    pivot or the stance ankle), which a ballistic step leaves unactuated"""
    foot_clearance: bool = False
    """require swing-foot height ``>= h_min`` at the knots inside ``clearance_window``"""
    h_min: float = 0.0
    """minimum swing-foot height [m] above the ground ``z = 0``"""
    clearance_window: tuple[float, float] = (0.1, 0.9)
    """fractions of ``T``: near both ends the boundary conditions put the swing foot on
    the ground, so clearance is asked only in between"""
    sole_clearance: bool = False
    """with ``foot_clearance`` on a flat-footed stance model: the corners of the swing sole,
    not the foot frame, are held ``>= h_min`` above the ground inside the window, and not
    below it (``>= 0``) at the other inner knots"""
    joint_limits: bool = True
    """bound ``q`` at every knot by the model's ``lowerPositionLimit``/``upperPositionLimit``"""
    ground_contact: bool = False
    """constrain the stance foot's ground wrench at every knot
    (:func:`ballistic.feasibility.centroidal_wrench`): normal force ``>= min_normal_force``,
    the friction pyramid ``|f_x|, |f_y| <= mu / sqrt(2) f_z`` (inside the cone of
    ``friction_coefficient``) and, for a flat sole, the centre of pressure inside the sole
    shrunk by ``cop_margin``"""
    friction_coefficient: float = 0.8
    """``mu`` of ``ground_contact`` [-]"""
    min_normal_force: float = 1.0
    """least normal force [N] of ``ground_contact``"""
    cop_margin: float = 0.005
    """distance [m] the CoP keeps from the sole's edges under ``ground_contact``"""
    tol: float = 1e-10
    """IPOPT ``tol`` (scaled NLP error)"""
    constr_viol_tol: float = 1e-10
    """IPOPT ``constr_viol_tol``: collocation defects [rad, rad/s], clearance [m]"""
    max_iter: int = 500
    print_level: int = 0
    """IPOPT ``print_level`` (0 silent, 5 the usual log)"""
    hessian: Hessian = "gauss-newton"
    """``"gauss-newton"``: Hessian of the objective only (exact at a ballistic optimum);
    ``"limited-memory"``: IPOPT's L-BFGS (module docstring)"""
    ballistic_tau_tol: float = 1e-6
    """an optimum with ``max |tau|`` below this [N m] is a candidate ballistic step, and
    then its segment replay must be within ``defect_tol``"""
    defect_tol: float = 1e-4
    """max |residual| of the segment replay of a ballistic optimum [rad, rad/s]"""
    timeout_s: float = 600.0
    """wall-clock budget [s] of the whole solve (building the NLP, IPOPT, the replays):
    IPOPT's ``max_wall_time`` and a check after every iteration stop it, not converged"""

    def __post_init__(self) -> None:
        if self.scheme not in ("hermite-simpson", "trapezoidal"):
            raise ProblemError(
                f"unknown collocation scheme {self.scheme!r}; use 'hermite-simpson' or "
                "'trapezoidal'"
            )
        if self.hessian not in ("gauss-newton", "limited-memory"):
            raise ProblemError(
                f"unknown hessian {self.hessian!r}; use 'gauss-newton' or 'limited-memory'"
            )
        if self.N < 2:
            raise ProblemError(f"N = {self.N} collocation intervals; use at least 2")
        lo, hi = self.clearance_window
        if not 0.0 <= lo <= hi <= 1.0:
            raise ProblemError(f"clearance_window {self.clearance_window} must lie in [0, 1]")
        if not self.torque_weight > 0.0:
            raise ProblemError(f"torque_weight = {self.torque_weight} must be positive")
        if not self.timeout_s > 0.0:
            raise ProblemError(f"timeout_s = {self.timeout_s} must be positive")

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def actuated_joints(body: MultiBody, settings: IpoptSettings) -> list[str]:
    """The joints with a torque: ``settings.actuated`` or all but the first joint."""
    if settings.actuated is None:
        return body.joint_names[1:]
    for name in settings.actuated:
        body.idx_v(name)  # raises UnknownJointError listing the model's joints
    return list(settings.actuated)


def solve_ipopt(
    problem: StepProblem,
    settings: IpoptSettings | None = None,
    guess: Array | BVPResult | None = None,
    budget: Budget | None = None,
) -> BVPResult:
    """Least-torque step by direct collocation and IPOPT (module docstring).

    Args:
        problem: the step; its ``free`` mask, ``v0_fixed`` and ``conditions`` become
            bounds and constraints; ``free_T`` is not supported.
        settings: collocation and IPOPT settings.
        guess: ``None`` for the straight line ``q_0 -> q_T`` at constant velocity and zero
            torque; an initial velocity ``v(0)`` [rad/s] (e.g. a shooting solution), whose
            zero-torque motion seeds the knots; or a :class:`BVPResult`: its trajectory
            when it has one (``extras`` ``t, q, v, tau`` of an earlier :func:`solve_ipopt`,
            resampled in ``t / T``), else its ``v0``.
        budget: the wall-clock budget of a larger solve this one is a stage of
            (``settings.timeout_s`` still applies; the one that ends first wins).

    Returns:
        A :class:`BVPResult` with ``solver = "ipopt-<scheme>"`` and ``v0 = v(0)``.
        ``residual`` is the segment replay (module docstring): state defects at the
        ``N - 1`` inner knots, then the boundary residual, as ``lm-multiple-shooting-N``.
        ``converged``: IPOPT succeeded and, when the optimum is zero-torque (``max |tau|
        <= ballistic_tau_tol``), ``residual_norm <= defect_tol``. ``iterations`` are
        IPOPT's; ``nfev``/``njev`` count callback/Jacobian-callback evaluations (ABA and
        foot height); ``rhs_evals`` are ABA callback evaluations plus the replays' ODE
        right-hand sides. ``extras``: the trajectory (``t`` [s], ``q``, ``v``, ``tau``
        at the knots, rows in time; ``t_mid``, ``tau_mid`` at the Hermite-Simpson
        midpoints; torques as full ``n``-vectors, zero on unactuated joints),
        ``max_abs_tau`` [N m], ``int_tau2`` [N^2 m^2 s], ``replay_residual`` [rad],
        ``ballistic``, ``min_foot_height`` [m] over the knots in the clearance window,
        ``ipopt_status``, ``t_build_s``/``t_ipopt_s`` [s], ``iteration_s`` (the wall
        time [s] of each iteration), ``callback_counts``, ``actuated``, ``guess``, and
        ``budget_spent`` (True) when the budget stopped IPOPT: then the result is not
        converged and its message says so.
    """
    s = settings or IpoptSettings()
    t_start = time.perf_counter()
    budget = Budget.of(s.timeout_s, budget)
    nlp = _Collocation(problem, s, budget)
    w0 = nlp.initial_guess(guess)
    watch = BudgetCallback(budget, w0.size, nlp.lbg.size)
    options = nlp.options()
    options["iteration_callback"] = watch
    # IPOPT refuses max_wall_time <= 0: a budget spent while building stops it at once
    options["ipopt"]["max_wall_time"] = max(budget.left(), 1e-6)
    solver = ca.nlpsol("step", "ipopt", nlp.nlp, options)
    t_solve = time.perf_counter()
    sol = solver(x0=w0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
    timing = {"t_build_s": t_solve - t_start, "t_ipopt_s": time.perf_counter() - t_solve}
    traj = nlp.trajectory(np.asarray(sol["x"]).ravel())
    stats = solver.stats()
    res = nlp.result(traj, stats, float(sol["f"]))
    res.extras.update(timing, iteration_s=watch.iteration_s(t_solve))
    status = str(stats.get("return_status", ""))
    if budget.spent and not res.converged:
        res.extras["budget_spent"] = True
        # the budget says why IPOPT stopped better than its status (kept in extras):
        # User_Requested_Stop, Maximum_WallTime_Exceeded, or what an evaluation refused
        # inside an iteration made of it (Invalid_Number_Detected, Restoration_Failed)
        rest = res.message.removeprefix(status).removeprefix("; ")
        where = f"IPOPT stopped after {res.iterations} iterations"
        res.message = "; ".join([budget.message(where)] + ([rest] if rest else []))
    res.wall_s = time.perf_counter() - t_start
    return res


class _Collocation:
    """The NLP of one step: ``w = [vec X, vec U]``, ``X = [q; v]`` (``2n x N+1``) at the
    knots, ``U`` (``m x K``) the actuated torques at the knots, then the midpoints."""

    def __init__(self, problem: StepProblem, s: IpoptSettings, budget: Budget) -> None:
        if problem.free_T:
            raise ProblemError(
                "solve_ipopt needs a fixed step time; fix T (continue in it) or use "
                "ballistic.shooting.solve_lm"
            )
        body = problem.body
        if (s.foot_clearance or s.ground_contact) and not isinstance(body, StanceModel):
            raise ProblemError(
                f"{body.name} is not a stance model: it has no swing foot and no ground contact"
            )
        self.p, self.s, self.budget = problem, s, budget
        self.n, self.N, self.h = problem.n, s.N, problem.T / s.N
        self.hs = s.scheme == "hermite-simpson"
        self.joints = actuated_joints(body, s)
        self.m = len(self.joints)
        self.B = np.zeros((self.n, self.m))
        for j, name in enumerate(self.joints):
            self.B[body.idx_v(name), j] = 1.0
        self.K = 2 * s.N + 1 if self.hs else s.N + 1
        self.aba = AbaCallback(body)
        self.stance = body if isinstance(body, StanceModel) else None
        self.foot = FootHeightCallback(self.stance) if self.stance is not None else None
        self.sole: SoleHeightCallback | None = None
        if s.sole_clearance and self.stance is not None and self.stance.contact == "flat":
            from rotto_dyn.impact import ImpactMap

            # the swing sole in the swing-foot frame: the new stance model's world
            corners = ImpactMap(self.stance).new_stance.sole_polygon()
            self.sole = SoleHeightCallback(self.stance, corners)
        self.wrench = (
            WrenchCallback(self.stance) if s.ground_contact and self.stance is not None else None
        )
        for callback in (self.aba, self.foot, self.sole, self.wrench):
            if callback is not None:
                callback.budget = budget
        self.t = np.linspace(0.0, problem.T, s.N + 1)
        lo, hi = s.clearance_window
        eps = 1e-9 * problem.T
        inside = (self.t >= lo * problem.T - eps) & (self.t <= hi * problem.T + eps)
        self.window = np.flatnonzero(inside)
        self.guess_kind = ""
        self._build()

    # ---------------------------------------------------------------- the NLP
    def _f(self, F: ca.Function, X: Any, U: Any) -> Any:
        n = self.n
        return ca.vertcat(X[n:, :], F(X[:n, :], X[n:, :], ca.mtimes(ca.DM(self.B), U)))

    def _build(self) -> None:
        n, N, h, s, p = self.n, self.N, self.h, self.s, self.p
        nx = 2 * n * (N + 1)
        w = ca.MX.sym("w", nx + self.m * self.K)
        X = ca.reshape(w[:nx], 2 * n, N + 1)
        U = ca.reshape(w[nx:], self.m, self.K)
        Uk = U[:, : N + 1]
        Fk = self._f(self.aba.map(N + 1), X, Uk)
        xa, xb, fa, fb = X[:, :N], X[:, 1:], Fk[:, :N], Fk[:, 1:]
        sq = ca.sum1(Uk**2)
        knots = ca.sum2(sq[:, :N] + sq[:, 1:])
        if self.hs:
            Um = U[:, N + 1 :]
            Xm = 0.5 * (xa + xb) + (h / 8.0) * (fa - fb)
            Fm = self._f(self.aba.map(N), Xm, Um)
            defects = xb - xa - (h / 6.0) * (fa + 4.0 * Fm + fb)
            J = (h / 6.0) * (knots + 4.0 * ca.sum2(ca.sum1(Um**2)))  # Simpson
        else:
            defects = xb - xa - (h / 2.0) * (fa + fb)
            J = (h / 2.0) * knots
        g = [ca.vec(defects)]
        for c in p.conditions:
            g.append(
                ca.mtimes(ca.DM(c.Cq), X[:n, N])
                + ca.mtimes(ca.DM(c.Cv), X[n:, N])
                + ca.mtimes(ca.DM(c.C0), X[n:, 0])
                - ca.DM(c.d)
            )
        neq = 2 * n * N + sum(c.d.size for c in p.conditions)
        lbg, ubg = [np.zeros(neq)], [np.zeros(neq)]
        if s.foot_clearance and self.sole is not None:
            # every inner knot: the corners not under the ground, h_min above it in the window
            inner = list(range(1, N))
            k = self.sole.k
            g.append(ca.vec(self.sole.map(len(inner))(X[:n, inner])))
            floor = np.where(np.isin(inner, self.window), s.h_min, 0.0)
            lbg.append(np.repeat(floor, k))
            ubg.append(np.full(k * len(inner), np.inf))
        elif s.foot_clearance and self.foot is not None and self.window.size:
            nclear = self.window.size
            g.append(ca.vec(self.foot.map(nclear)(X[:n, self.window.tolist()])))
            lbg.append(np.full(nclear, s.h_min))
            ubg.append(np.full(nclear, np.inf))
        if self.wrench is not None:
            C, lower = self._contact_rows()
            W = self.wrench.map(N + 1)(X[:n, :], X[n:, :], Fk[n:, :])  # 6 x (N + 1)
            g.append(ca.vec(ca.mtimes(ca.DM(C), W)))
            lbg.append(np.tile(lower, N + 1))
            ubg.append(np.full(len(lower) * (N + 1), np.inf))
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        nclear = self.lbg.size - neq
        f = s.torque_weight * J
        self.nlp = {"x": w, "f": f, "g": ca.vertcat(*g)}
        lam_f = ca.MX.sym("lam_f")
        self.hess_gn = ca.Function(
            "hess_gauss_newton",
            [w, ca.MX.sym("p", 0), lam_f, ca.MX.sym("lam_g", neq + nclear)],
            [ca.triu(lam_f * ca.hessian(f, w)[0])],
        )
        self._bounds(w.size1() - nx)

    def _contact_rows(self) -> tuple[Array, Array]:
        """Rows ``C`` (on the wrench ``[f; n_O]``) and lower bounds of the contact
        conditions ``C w >= lower``: ``f_z >= f_min``; ``mu' f_z -+ f_x >= 0``, ``mu' f_z -+
        f_y >= 0`` with ``mu' = mu / sqrt(2)``; for a flat sole, the CoP ``(-n_y / f_z, n_x
        / f_z)`` inside the sole's bounding box shrunk by ``cop_margin`` (the ladder's soles
        are axis-aligned rectangles), as ``f_z``-weighted linear rows."""
        s = self.s
        assert self.stance is not None
        mu = s.friction_coefficient / np.sqrt(2.0)
        rows = [
            [0, 0, 1, 0, 0, 0],
            [-1, 0, mu, 0, 0, 0],
            [1, 0, mu, 0, 0, 0],
            [0, -1, mu, 0, 0, 0],
            [0, 1, mu, 0, 0, 0],
        ]
        lower = [s.min_normal_force, 0, 0, 0, 0]
        if self.stance.contact == "flat":
            P = self.stance.sole_polygon()
            (x0, y0), (x1, y1) = (
                P[:, :2].min(axis=0) + s.cop_margin,
                P[:, :2].max(axis=0) - s.cop_margin,
            )
            rows += [
                [0, 0, -x0, 0, -1, 0],  # -n_y - x0 f_z >= 0
                [0, 0, x1, 0, 1, 0],  # x1 f_z + n_y >= 0
                [0, 0, -y0, 1, 0, 0],  # n_x - y0 f_z >= 0
                [0, 0, y1, -1, 0, 0],  # y1 f_z - n_x >= 0
            ]
            lower += [0, 0, 0, 0]
        return np.array(rows, float), np.array(lower, float)

    def _bounds(self, nu: int) -> None:
        n, N, p = self.n, self.N, self.p
        lo = np.full((2 * n, N + 1), -np.inf)
        hi = np.full((2 * n, N + 1), np.inf)
        if self.s.joint_limits:
            ql, qu = p.body.model.lowerPositionLimit, p.body.model.upperPositionLimit
            lo[:n] = np.where(ql > -NO_LIMIT, ql, -np.inf)[:, None]
            hi[:n] = np.where(qu < NO_LIMIT, qu, np.inf)[:, None]
        lo[:n, 0] = hi[:n, 0] = p.q0
        lo[:n, N] = hi[:n, N] = p.qT
        fixed = np.flatnonzero(~p.free)
        lo[n + fixed, 0] = hi[n + fixed, 0] = p.v0_fixed[fixed]
        self.lbx = np.concatenate([lo.ravel(order="F"), np.full(nu, -np.inf)])
        self.ubx = np.concatenate([hi.ravel(order="F"), np.full(nu, np.inf)])

    def options(self) -> dict[str, Any]:
        s = self.s
        gn = s.hessian == "gauss-newton"
        opts: dict[str, Any] = {
            "ipopt": {
                "tol": s.tol,
                "constr_viol_tol": s.constr_viol_tol,
                "max_iter": s.max_iter,
                "print_level": s.print_level,
                "hessian_approximation": "exact" if gn else "limited-memory",
                "sb": "yes",
            },
            "print_time": False,
        }
        if gn:
            opts["hess_lag"] = self.hess_gn
        return opts

    # ---------------------------------------------------------------- initial guess
    def initial_guess(self, guess: Array | BVPResult | None) -> Array:
        n, p = self.n, self.p
        self.guess_kind = "straight-line"
        q = p.q0[:, None] + np.outer(p.qT - p.q0, self.t / p.T)
        v = np.repeat(((p.qT - p.q0) / p.T)[:, None], self.N + 1, axis=1)
        tau = np.zeros((n, self.K))
        v0: Array | None = None
        if isinstance(guess, BVPResult):
            if all(k in guess.extras for k in ("t", "q", "v", "tau")):
                q, v, tau = self._resample(guess.extras)
                self.guess_kind = "trajectory"
            else:
                v0 = p.body.check_v(guess.v0, "guess.v0")
        elif guess is not None:
            v0 = p.body.check_v(guess, "guess")
        if v0 is not None:
            try:
                run = self._flow().integrate(np.concatenate([p.q0, v0]), p.T, dense=True)
                assert run.sol is not None
                x = run.sol(self.t)
                q, v = x[:n], x[n:]
                q[:, -1] = p.qT
                self.guess_kind = "zero-torque motion from v0"
            except IntegrationError as exc:
                v[:, 0] = v0
                self.guess_kind = f"straight line with v(0) = v0 (its zero-torque motion: {exc})"
        X = np.concatenate([q, v])
        return np.concatenate([X.ravel(order="F"), (self.B.T @ tau).ravel(order="F")])

    def _resample(self, ex: dict[str, Any]) -> tuple[Array, Array, Array]:
        """Knot states and torques of this grid from an earlier trajectory, in ``t / T``."""
        T_old = float(ex["t"][-1])
        s_old = np.asarray(ex["t"]) / T_old
        s_new = self.t / self.p.T

        def interp(s_from: Array, Y: Array, s_to: Array) -> Array:
            Y = np.asarray(Y)
            return np.stack([np.interp(s_to, s_from, Y[:, i]) for i in range(Y.shape[1])])

        s_tau, Y_tau = s_old, np.asarray(ex["tau"])
        if "t_mid" in ex:
            s_tau = np.concatenate([s_old, np.asarray(ex["t_mid"]) / T_old])
            Y_tau = np.concatenate([Y_tau, np.asarray(ex["tau_mid"])])
            order = np.argsort(s_tau)
            s_tau, Y_tau = s_tau[order], Y_tau[order]
        s_k = np.concatenate([s_new, 0.5 * (s_new[:-1] + s_new[1:])]) if self.hs else s_new
        return (
            interp(s_old, ex["q"], s_new),
            interp(s_old, ex["v"], s_new),
            interp(s_tau, Y_tau, s_k),
        )

    # ---------------------------------------------------------------- results
    def trajectory(self, w: Array) -> dict[str, Array]:
        n, N = self.n, self.N
        nx = 2 * n * (N + 1)
        X = w[:nx].reshape(2 * n, N + 1, order="F")
        U = self.B @ w[nx:].reshape(self.m, self.K, order="F")
        out = {"t": self.t, "q": X[:n].T.copy(), "v": X[n:].T.copy(), "tau": U[:, : N + 1].T}
        if self.hs:
            out["t_mid"] = 0.5 * (self.t[:-1] + self.t[1:])
            out["tau_mid"] = U[:, N + 1 :].T
        return out

    def _flow(self) -> ZeroTorqueFlow:
        """The zero-torque flow of the guess and the replays, inside the solve's budget."""
        flow = ZeroTorqueFlow(self.p.body)
        flow.budget = self.budget
        return flow

    def _replay(self, v0: Array) -> tuple[float, int, str]:
        """max ``|q(T) - q_T|`` [rad] of the zero-torque motion from ``(q_0, v0)``."""
        p = self.p
        try:
            run = self._flow().integrate(np.concatenate([p.q0, v0]), p.T)
        except IntegrationError as exc:
            return float("inf"), 0, f"; replay from v(0): {exc}"
        return float(np.max(np.abs(run.xT[: self.n] - p.qT))), run.nfev, ""

    def _segment_replay(self, traj: dict[str, Array]) -> tuple[Array, int, str]:
        """The multiple-shooting residual of zero-torque motions from the knots."""
        p = self.p
        ms = MultipleShooting(p, ShootingSettings(segments=self.N), self.budget)
        X = np.concatenate([traj["q"], traj["v"]], axis=1)
        w = np.concatenate([p.pack(traj["v"][0]), X[1:-1].ravel()])
        try:
            return ms.residual(w), ms.count.rhs, ""
        except IntegrationError as exc:
            return self._unreplayed(), ms.count.rhs, f"; segment replay: {exc}"

    def _unreplayed(self) -> Array:
        """The segment replay's residual when there is none: inf everywhere."""
        return np.full(2 * self.n * (self.N - 1) + self.p.n_residuals, np.inf)

    def result(self, traj: dict[str, Array], stats: dict[str, Any], f: float) -> BVPResult:
        p, s = self.p, self.s
        v0 = traj["v"][0].copy()
        taus = [traj["tau"]] + ([traj["tau_mid"]] if self.hs else [])
        max_tau = float(max(np.abs(t).max() for t in taus))
        if self.budget.spent:  # the result is not converged whatever the replays say
            replay, replay_rhs, message_replay = math.inf, 0, ""
            r, seg_rhs, message_segments = self._unreplayed(), 0, "; not replayed"
        else:
            replay, replay_rhs, message_replay = self._replay(v0)
            r, seg_rhs, message_segments = self._segment_replay(traj)
        norm = float(np.max(np.abs(r)))
        ipopt_ok = bool(stats.get("success", False))
        zero_torque = max_tau <= s.ballistic_tau_tol
        defect_ok = bool(np.isfinite(norm) and norm <= s.defect_tol)
        status = str(stats.get("return_status", ""))
        message = status
        if ipopt_ok and zero_torque and not defect_ok:
            message += (
                f"; zero torque (max |tau| = {max_tau:.3g} N m) but the zero-torque motions "
                f"from the knots miss by {norm:.3g} > defect_tol = {s.defect_tol:g}: "
                "increase N"
            )
        message += message_replay + message_segments
        counts = {"aba": vars(self.aba.count).copy()}
        if s.foot_clearance and self.sole is not None:
            counts["sole_height"] = vars(self.sole.count).copy()
        elif s.foot_clearance and self.foot is not None:
            counts["foot_height"] = vars(self.foot.count).copy()
        if self.wrench is not None:
            counts["wrench"] = vars(self.wrench.count).copy()
        min_height = float("nan")
        if self.foot is not None and self.window.size:
            min_height = min(self.foot.height(traj["q"][k]) for k in self.window)
        extras: dict[str, Any] = dict(traj)
        extras.update(
            max_abs_tau=max_tau,
            int_tau2=f / s.torque_weight,
            replay_residual=replay,
            ballistic=bool(ipopt_ok and zero_torque and defect_ok),
            min_foot_height=min_height,
            ipopt_status=status,
            callback_counts=counts,
            actuated=list(self.joints),
            guess=self.guess_kind,
        )
        return BVPResult(
            converged=ipopt_ok and (defect_ok or not zero_torque),
            v0=v0,
            T=p.T,
            residual=r,
            residual_norm=norm,
            iterations=int(stats.get("iter_count", 0)),
            nfev=sum(c["eval"] for c in counts.values()),
            njev=sum(c["jac"] for c in counts.values()),
            rhs_evals=self.aba.count.eval + replay_rhs + seg_rhs,
            wall_s=0.0,
            message=message,
            solver=f"ipopt-{s.scheme}",
            settings=s.as_dict(),
            extras=extras,
        )
