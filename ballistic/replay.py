"""Replaying a solved step: the zero-torque motion of a solution sampled on a time grid (one
shot from ``v(0)``, or segment by segment from its multiple-shooting nodes), and the checks
that samples are a ballistic motion: the torque they need (:func:`required_torque`) and an
independent replay (:func:`replay_deviation`). :class:`ballistic.gait.Gait` is made of
these."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.integrate import solve_ivp

from ballistic.budget import Budget
from ballistic.flow import FlowResult, ZeroTorqueFlow
from ballistic.problem import BVPResult, StepProblem
from rotto_dyn.multibody import Array, MultiBody

#: integrator of :func:`replay_deviation`, and its ``rtol = atol``: a multistep method
#: (Adams / BDF), where the solvers use an explicit Runge-Kutta one (DOP853). Measured on
#: the five-link steps against DOP853 at rtol 2.3e-14: LSODA at 1e-13 agrees to 4e-9 rad
#: in 0.05 s (Radau to 2e-10 rad, but in 2-3 s)
REPLAY_METHOD = "LSODA"
REPLAY_TOL = 1e-13


@dataclass
class Replay:
    """A solution integrated again by its solver's integrator: one shot from ``v(0)``, or
    segment by segment from its multiple-shooting nodes (:func:`replay_solution`)."""

    T: float
    """step time [s]"""
    starts: list[Array]
    """the state at the start of each piece: ``[q0, v(0)]``, then the inner nodes"""
    pieces: list[FlowResult]
    """one integration per start, with dense output (but a one-shot replay of a
    multiple-shooting solution replayed by segments)"""
    residual: float
    """max |boundary residual| [rad] at ``T``, with the node defects when segmented"""
    single_miss: float
    """the boundary residual [rad] of the one shot from ``v(0)``"""

    def samples(self, samples: int) -> tuple[Array, Array, list[int]]:
        """``(t, x, restarts)``: the replay sampled on equally spaced times, ends included;
        ``samples`` raised to the next ``k N + 1`` for ``N`` pieces, so that every piece
        starts at a sample (those of :attr:`starts` exactly), listed in ``restarts``."""
        m = len(self.starts)
        samples = m * -(-(samples - 1) // m) + 1
        t = np.linspace(0.0, self.T, samples)
        per = (samples - 1) // m
        restarts = [i * per for i in range(m)]
        x = np.empty((samples, self.starts[0].size))
        for i, (first, piece) in enumerate(zip(restarts, self.pieces, strict=True)):
            last = samples if i == m - 1 else first + per
            assert piece.sol is not None
            local = np.clip(t[first:last] - t[first], 0.0, self.T / m)
            x[first:last] = piece.sol(local).T
            x[first] = self.starts[i]
        return t, x, restarts


def replay_solution(
    problem: StepProblem,
    result: BVPResult,
    replay: Literal["single", "auto", "segments"],
    tol: float,
    budget: Budget | None = None,
) -> Replay:
    """The solution ``result`` of ``problem`` integrated again with its solver's
    integrator settings (``result.settings``: ``rtol``, ``atol``, ``method``): from ``v(0)``
    (``replay="single"``); segment by segment from the multiple-shooting nodes
    (``"segments"``, or ``"auto"`` when the one shot misses the boundary conditions by more
    than ``tol`` [rad]). ``budget``: the integrations stop once it is spent."""
    s = result.settings
    body = problem.body
    flow = ZeroTorqueFlow(
        body,
        rtol=float(s.get("rtol", 1e-12)),
        atol=float(s.get("atol", 1e-12)),
        method=str(s.get("method", "DOP853")),
    )
    flow.budget = budget
    n = body.nv
    T = float(result.T)
    v0 = np.asarray(result.v0, dtype=float)
    starts = [np.concatenate([problem.q0, v0])]
    nodes = result.extras.get("nodes")
    k = int(np.sum(problem.free))
    inner = [] if nodes is None else list(np.reshape(np.asarray(nodes, float)[k:], (-1, 2 * n)))
    # (no dense output when the samples will come from the segments anyway)
    one_shot = flow.integrate(starts[0], T, dense=not (replay == "segments" and inner))
    pieces = [one_shot]
    xT = one_shot.xT
    residual = float(np.max(np.abs(problem.residual_from(xT[:n], xT[n:], v0))))
    single_miss = residual
    segmented = replay == "segments" or (replay == "auto" and residual > tol)
    if segmented and inner:
        starts += inner
        h = T / len(starts)
        pieces = [flow.integrate(x, h, dense=True) for x in starts]
        defects = [abs(p.xT - x) for p, x in zip(pieces, starts[1:], strict=False)]
        xT = pieces[-1].xT
        end = np.abs(problem.residual_from(xT[:n], xT[n:], v0))
        residual = float(np.max(np.concatenate([end, *defects])))
    return Replay(T, starts, pieces, residual, single_miss)


def required_torque(body: MultiBody, t: Array, q: Array) -> Array:
    """Joint torques [N m] that the sampled motion ``q(t)`` needs, at ``t[1:-1]``.

    ``tau_i = RNEA(q_i, v_i, a_i)``: inverse dynamics ``M(q) a + C(q, v) v + g(q)`` with
    ``v_i, a_i`` the derivatives at ``t_i`` of the parabola through the samples
    ``i - 1, i, i + 1`` (central differences ``(q_{i+1} - q_{i-1}) / 2h`` and
    ``(q_{i+1} - 2 q_i + q_{i-1}) / h^2`` on an equally spaced grid). There their errors
    are ``h^2 q^(3) / 6`` and ``h^2 q^(4) / 12``: the torque of a ballistic motion is
    O(h^2), falling 4 times when the samples double, and that of any other motion tends to
    the torque applied. It uses ``q`` alone, neither the sampled ``v`` nor the forward
    dynamics (ABA) that produced the samples.

    Args:
        body: the model of the samples (``nq == nv``).
        t: sample times [s], ``(N,)``, increasing, ``N >= 3``.
        q: configurations [rad], ``(N, n)``.

    Returns:
        ``(N - 2, n)`` torques [N m].
    """
    t, q = np.asarray(t, float), np.asarray(q, float)
    h = np.diff(t)[:, None]
    hm, hp = h[:-1], h[1:]
    qm, qi, qp = q[:-2], q[1:-1], q[2:]
    den = hm * hp * (hm + hp)
    v = (hm**2 * qp - hp**2 * qm + (hp**2 - hm**2) * qi) / den
    a = 2.0 * (hm * qp - (hm + hp) * qi + hp * qm) / den
    return np.array([body.rnea(*x) for x in zip(qi, v, a, strict=True)]).reshape(qi.shape)


def replay_deviation(
    body: MultiBody,
    t: Array,
    q: Array,
    v: Array,
    restarts: Sequence[int] = (0,),
    budget: Budget | None = None,
) -> tuple[float, float]:
    """How far an independent zero-torque replay from ``(q[0], v[0])`` leaves the samples.

    The replay shares only the model with the solvers' flow (:mod:`ballistic.flow`,
    DOP853 on ABA): it integrates ``q'' = -M(q)^-1 (C(q, q') q' + g(q))``, ``M`` from CRBA
    and ``C q' + g`` from RNEA, by the multistep method :data:`REPLAY_METHOD` at
    ``rtol = atol =`` :data:`REPLAY_TOL`, read at the times ``t``. For a ballistic gait the
    deviation is the two integrators' error, amplified by the step's instability; it
    flags samples of another motion (a torque applied, another model, another ``v(0)``).
    With ``restarts`` ``[0, i_1, ...]`` it starts again from the samples ``i_k`` and runs to
    the next restart (the last piece to the end). ``budget``: checked at every right-hand
    side; once it is spent the replay stops (:class:`~ballistic.errors.SolveTimeoutError`).

    Returns:
        ``(max |q - q_replay| [rad], max |v - v_replay| [rad/s])``; ``(inf, inf)`` when the
        replay fails (blows up).
    """
    t, q, v = (np.asarray(x, float) for x in (t, q, v))
    n = q.shape[1]

    def f(_t: float, x: Array) -> Array:
        if budget is not None:
            budget.check("replaying the gait independently")
        a = np.linalg.solve(body.mass_matrix(x[:n]), -body.nonlinear_effects(x[:n], x[n:]))
        return np.concatenate([x[n:], a])

    dq = dv = 0.0
    bounds = [*restarts, t.size - 1]
    for first, last in zip(bounds, bounds[1:], strict=False):
        tt = t[first : last + 1]
        x0 = np.concatenate([q[first], v[first]])
        sol = solve_ivp(
            f, (tt[0], tt[-1]), x0, REPLAY_METHOD, t_eval=tt, rtol=REPLAY_TOL, atol=REPLAY_TOL
        )
        if sol.status != 0 or sol.y.shape[1] != tt.size or not np.all(np.isfinite(sol.y)):
            return math.inf, math.inf
        x = sol.y.T
        # up to and including the next restart's sample: the node defects count too
        dq = max(dq, float(np.max(np.abs(x[:, :n] - q[first : last + 1]))))
        dv = max(dv, float(np.max(np.abs(x[:, n:] - v[first : last + 1]))))
    return dq, dv


def measure(
    body: MultiBody,
    t: Array,
    q: Array,
    v: Array,
    restarts: Sequence[int] = (0,),
    budget: Budget | None = None,
) -> dict[str, Any]:
    """The measured fields of a gait with samples ``t, q, v`` of ``body``."""
    dq, dv = replay_deviation(body, t, q, v, restarts, budget)
    return {
        "required_torque": required_torque(body, t, q),
        "replay_deviation_q": dq,
        "replay_deviation_v": dv,
    }
