"""casadi callbacks evaluated by Pinocchio on raw buffers, for the collocation of
:mod:`ballistic.ipopt`: the forward dynamics (:class:`AbaCallback`, its Jacobian from
``pin.computeABADerivatives``), the swing sole's and foot's heights (frame Jacobians), the
stance foot's ground wrench, and the solve's budget checked at every iteration
(:class:`BudgetCallback`)."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from ballistic.budget import Budget
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.stance import StanceModel


class CallCount:
    """Evaluations of one callback and of its Jacobian."""

    def __init__(self) -> None:
        self.eval = 0
        self.jac = 0


def _vec(buffer: memoryview) -> Array:
    """A casadi buffer (the nonzeros, column-major) as a float array sharing its memory."""
    return np.frombuffer(buffer, dtype=np.float64)


class _PinocchioCallback(ca.Callback):
    """A casadi function evaluated by Pinocchio on raw buffers, with a Jacobian callback
    (made by :meth:`make_jacobian`) kept alive as long as this object."""

    _jacobians: list[ca.Callback]
    n: int
    """size of each input"""
    n_inputs = 1
    out_size = 1
    """size of the one output (subclasses with other shapes override the getters)"""
    budget: Budget | None = None
    """the solve's budget: once it is spent, every evaluation (of the function and of its
    Jacobian) fails, which ends IPOPT inside an iteration"""

    def refuses(self) -> bool:
        """The budget is spent: casadi is told the evaluation failed (a non-zero return)."""
        return self.budget is not None and self.budget.spent

    def _start(self, stance: StanceModel, name: str) -> None:
        """Common construction of the stance-model callbacks."""
        ca.Callback.__init__(self)
        self.stance = stance
        self.n = stance.nv
        self.count = CallCount()
        self._jacobians = []
        self.construct(name, {})

    def get_n_in(self) -> int:
        return self.n_inputs

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.out_size, 1)

    def has_eval_buffer(self) -> bool:
        return True

    def has_jacobian(self) -> bool:
        return True

    def make_jacobian(self, name: str, opts: Mapping[str, Any]) -> ca.Callback:
        raise NotImplementedError

    def get_jacobian(
        self, name: str, inames: Sequence[str], onames: Sequence[str], opts: Mapping[str, Any]
    ) -> ca.Function:
        jac = self.make_jacobian(name, opts)
        self._jacobians.append(jac)
        return jac


class AbaCallback(_PinocchioCallback):
    """``a = ABA(q, v, tau)`` [rad/s^2] as a casadi function of three ``n``-vectors.

    Its Jacobian is :class:`AbaJacobianCallback`. casadi holds a raw pointer to the
    object: keep it alive while any expression or solver built from it exists.
    """

    def __init__(self, body: MultiBody, name: str = "aba") -> None:
        ca.Callback.__init__(self)
        self.body = body
        self.n = body.nv
        self.data = body.model.createData()
        self.count = CallCount()
        self._jacobians = []
        self.construct(name, {})

    def get_n_in(self) -> int:
        return 3

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ("q", "v", "tau")[i]

    def get_name_out(self, i: int) -> str:
        return "a"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n, 1)

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        if self.refuses():
            return 1
        self.count.eval += 1
        q, v, tau = (_vec(x) for x in arg)
        _vec(res[0])[:] = pin.aba(self.body.model, self.data, q, v, tau)
        return 0

    def make_jacobian(self, name: str, opts: Mapping[str, Any]) -> ca.Callback:
        return AbaJacobianCallback(self, name, opts)


class AbaJacobianCallback(ca.Callback):
    """``(q, v, tau, a) -> (da/dq, da/dv, da/dtau = M^-1)``, dense ``n x n`` blocks from
    ``pin.computeABADerivatives``. ``a`` is casadi's placeholder for the nominal output
    (empty: not used)."""

    def __init__(self, parent: AbaCallback, name: str, opts: Mapping[str, Any]) -> None:
        ca.Callback.__init__(self)
        self.parent = parent
        self.n = parent.n
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 4

    def get_n_out(self) -> int:
        return 3

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n, 1) if i < 3 else ca.Sparsity(self.n, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n, self.n)

    def has_eval_buffer(self) -> bool:
        return True

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        if self.parent.refuses():
            return 1
        p = self.parent
        p.count.jac += 1
        q, v, tau = (_vec(x) for x in arg[:3])
        blocks = pin.computeABADerivatives(p.body.model, p.data, q, v, tau)
        for out, block in zip(res, blocks, strict=True):
            if out is not None:  # casadi passes None for an output it does not need
                _vec(out)[:] = block.ravel(order="F")
        return 0


class SoleHeightCallback(_PinocchioCallback):
    """Heights ``z`` [m] of the swing sole's corners (``k`` of them) as a casadi function
    of ``q``. Corner ``p`` (in the swing-foot frame) is at ``R p + t``; its height's
    Jacobian is ``J_v[2] + r_y J_w[0] - r_x J_w[1]`` with ``r = R p`` and the frame
    Jacobian ``J = [J_v; J_w]`` in ``LOCAL_WORLD_ALIGNED`` axes."""

    def __init__(self, stance: StanceModel, corners: Array, name: str = "sole_height") -> None:
        self.corners = np.asarray(corners, float).reshape(-1, 3)
        self.k = self.out_size = len(self.corners)
        self.data = stance.model.createData()
        self.fid = stance.frame_id(stance.swing_foot)
        self._start(stance, name)

    def heights(self, q: Array) -> Array:
        pin.framesForwardKinematics(self.stance.model, self.data, q)
        M = self.data.oMf[self.fid]
        return np.asarray(M.rotation[2] @ self.corners.T + M.translation[2])

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        if self.refuses():
            return 1
        self.count.eval += 1
        _vec(res[0])[:] = self.heights(_vec(arg[0]))
        return 0

    def make_jacobian(self, name: str, opts: Mapping[str, Any]) -> ca.Callback:
        return SoleHeightJacobianCallback(self, name, opts)


class SoleHeightJacobianCallback(ca.Callback):
    """``(q, z) -> dz/dq`` (``k x n``); ``z`` is the empty nominal-output placeholder."""

    def __init__(self, parent: SoleHeightCallback, name: str, opts: Mapping[str, Any]) -> None:
        ca.Callback.__init__(self)
        self.parent = parent
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 2

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        p = self.parent
        return ca.Sparsity.dense(p.n, 1) if i == 0 else ca.Sparsity(p.k, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.parent.k, self.parent.n)

    def has_eval_buffer(self) -> bool:
        return True

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        if self.parent.refuses():
            return 1
        p = self.parent
        p.count.jac += 1
        q = _vec(arg[0])
        J = pin.computeFrameJacobian(
            p.stance.model, p.data, q, p.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        pin.updateFramePlacements(p.stance.model, p.data)
        r = (p.data.oMf[p.fid].rotation @ p.corners.T).T  # k x 3
        D = J[2][None, :] + r[:, 1:2] * J[3][None, :] - r[:, 0:1] * J[4][None, :]
        _vec(res[0])[:] = D.ravel(order="F")
        return 0


class FootHeightCallback(SoleHeightCallback):
    """Height ``z`` [m] of a stance model's swing-foot frame as a casadi function of
    ``q``: the one "corner" at the frame's origin; its Jacobian is the ``z`` row of the
    frame Jacobian."""

    def __init__(self, stance: StanceModel, name: str = "foot_height") -> None:
        super().__init__(stance, np.zeros((1, 3)), name)

    def height(self, q: Array) -> float:
        return float(self.heights(q)[0])


class WrenchCallback(_PinocchioCallback):
    """The ground's wrench on the stance foot ``[f; n_O]`` (6) as a casadi function of
    ``(q, v, a)`` (:func:`ballistic.feasibility.centroidal_wrench`). Its Jacobian is by
    central differences in ``q`` and ``v`` (step :data:`WRENCH_FD_STEP`) and exact in
    ``a`` (the wrench is affine in ``a``: its differences are exact up to rounding)."""

    n_inputs = 3
    out_size = 6

    def __init__(self, stance: StanceModel, name: str = "wrench") -> None:
        self._start(stance, name)

    def wrench(self, q: Array, v: Array, a: Array) -> Array:
        from ballistic.feasibility import centroidal_wrench

        f, n = centroidal_wrench(self.stance, q, v, a)
        return np.concatenate([f, n])

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        if self.refuses():
            return 1
        self.count.eval += 1
        q, v, a = (_vec(x) for x in arg)
        _vec(res[0])[:] = self.wrench(q, v, a)
        return 0

    def make_jacobian(self, name: str, opts: Mapping[str, Any]) -> ca.Callback:
        return WrenchJacobianCallback(self, name, opts)


#: central-difference step of :class:`WrenchCallback`'s Jacobian [rad, rad/s, rad/s^2]
WRENCH_FD_STEP = 1e-6


class WrenchJacobianCallback(ca.Callback):
    """``(q, v, a, w) -> (dw/dq, dw/dv, dw/da)``, ``6 x n`` blocks."""

    def __init__(self, parent: WrenchCallback, name: str, opts: Mapping[str, Any]) -> None:
        ca.Callback.__init__(self)
        self.parent = parent
        self.n = parent.n
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 4

    def get_n_out(self) -> int:
        return 3

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n, 1) if i < 3 else ca.Sparsity(6, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(6, self.n)

    def has_eval_buffer(self) -> bool:
        return True

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        if self.parent.refuses():
            return 1
        p = self.parent
        p.count.jac += 1
        x = [np.array(_vec(a)) for a in arg[:3]]
        h = WRENCH_FD_STEP
        for block, out in enumerate(res):
            if out is None:
                continue
            D = np.empty((6, self.n))
            for j in range(self.n):
                hi = [y.copy() for y in x]
                lo = [y.copy() for y in x]
                hi[block][j] += h
                lo[block][j] -= h
                D[:, j] = (p.wrench(*hi) - p.wrench(*lo)) / (2.0 * h)
            _vec(out)[:] = D.ravel(order="F")
        return 0


class BudgetCallback(ca.Callback):
    """IPOPT's intermediate callback (casadi ``iteration_callback``): records when each
    iteration ends and asks IPOPT to stop (``User_Requested_Stop``) once ``budget`` is
    spent. IPOPT's own ``max_wall_time`` counts from its start only; this holds the
    budget of the whole solve, of which the NLP's construction is a part, and also stops
    IPOPT's restoration phase, which calls it too. Inside an iteration (one of ROTTO's
    with the ground wrench takes seconds) the Pinocchio callbacks refuse every evaluation
    once the budget is spent (:meth:`_PinocchioCallback.refuses`), which ends IPOPT too."""

    def __init__(self, budget: Budget, nx: int, ng: int, name: str = "budget") -> None:
        ca.Callback.__init__(self)
        self.budget = budget
        self.nx, self.ng = nx, ng
        self.times: list[float] = []
        """``time.perf_counter()`` at the end of each iteration (the first: iteration 0)"""
        self.stopped = False
        """this callback stopped IPOPT"""
        self.construct(name, {})

    def get_n_in(self) -> int:
        return int(ca.nlpsol_n_out())

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return str(ca.nlpsol_out(i))

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: Sequence[Any]) -> list[Any]:
        self.times.append(time.perf_counter())
        self.stopped = self.budget.spent
        return [1 if self.stopped else 0]

    def iteration_s(self, start: float) -> list[float]:
        """Wall time [s] of each iteration, the first from IPOPT's ``start`` (a
        ``time.perf_counter()`` value) to iteration 0 (its set-up and the evaluations at
        the guess)."""
        return np.diff([start, *self.times]).tolist()


# ---------------------------------------------------------------------- the solver
