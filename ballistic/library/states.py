"""States of a stored gait moved to a neighbouring grid point: the seeds of warm starts and
the corners of a query's blend."""

from __future__ import annotations

import numpy as np

from ballistic.gait import Gait
from ballistic.problem import BVPResult, StepProblem
from rotto_dyn.multibody import Array


def states_at(gait: Gait, s: Array) -> Array:
    """``[q, v]`` of a gait at the normalised times ``s`` (``t / T``), ``(len(s), 2n)``:
    linear between samples, the samples themselves (to rounding) where ``s`` hits them."""
    x = np.hstack([gait.q, gait.v])
    return np.column_stack([np.interp(s, np.asarray(gait.t) / gait.T, col) for col in x.T])


def node_states(gait: Gait, segments: int) -> Array:
    """``[q, v]`` of a gait at the shooting nodes' normalised times ``k / segments``,
    ``k = 0..segments`` (:func:`states_at`)."""
    return states_at(gait, np.linspace(0.0, 1.0, segments + 1))


def move_states(old: StepProblem, new: StepProblem, states: Array) -> Array:
    """Node states of a solution of ``old`` (:func:`node_states`) moved to its neighbour
    ``new``: time stretched by ``T_old / T_new``, then shifted by the blend
    ``(1 - s) dq0 + s dqT`` of the boundary changes (``s = t / T``), which puts the guess
    on both new boundaries."""
    n = new.n
    states = np.asarray(states, float)
    s = np.linspace(0.0, 1.0, len(states))[:, None]
    dq0, dqT = new.q0 - old.q0, new.qT - old.qT
    q = states[:, :n] + (1.0 - s) * dq0 + s * dqT
    v = states[:, n:] * (old.T / new.T) + (dqT - dq0) / new.T
    return np.hstack([q, v])


def warm_start(old: StepProblem, new: StepProblem, states: Array) -> tuple[Array, Array]:
    """The guess ``(z0, inner nodes)`` for ``new`` from the node states of a solution of
    ``old`` (:func:`move_states`). From ``v(0)`` alone, integrated, a change of step length
    starts multiple shooting with every node off: measured on a five-link library from
    0.25 m, T = 0.53 s to 0.23 m, T = 0.51 s, a first residual of 2.9 rad and 84 Jacobians,
    against 1.4 rad and 9 Jacobians from the moved nodes."""
    m = move_states(old, new, states)
    return new.pack(m[0, new.n :]), m[1:-1]


def _solution_states(problem: StepProblem, res: BVPResult, segments: int) -> Array:
    """Node states ``(segments + 1, 2n)`` of a multiple-shooting solution (its end row a
    copy of the last node: :func:`move_states` does not use it); single shooting: its
    start twice."""
    x0 = np.concatenate([problem.q0, res.v0])
    nodes = res.extras.get("nodes")
    if segments == 1 or nodes is None:
        return np.vstack([x0] * (segments + 1))
    k = int(np.sum(problem.free))
    inner = np.reshape(np.asarray(nodes, float)[k:], (-1, 2 * problem.n))
    return np.vstack([x0, inner, inner[-1]])
