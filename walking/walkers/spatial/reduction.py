"""ROTTO reduced to chapter 4's two-link pendulum, for the optimal laws (3.80)-(3.81).

Chapter 4's mechanism rocks on a foot edge with one shape coordinate, the body's lean. ROTTO
rocking in the frontal plane on one sole edge, its body leaned by :class:`Sway`, is such a
mechanism: rigid at a fixed lean ``alpha``, it turns about the edge by ``phi`` (the pelvis
roll, which the sway keeps equal to the sole's). What (3.76)-(3.78) need of it is computed
from the 3-D model (:class:`EdgeReduction`) on a grid of leans, per stance side, with the
stance sole flat and fixed:

* ``j1(alpha)`` [kg m^2], the moment of inertia of the whole robot about the edge (the ``x``
  axis through the sole's outer edge at mid-length): the angular momentum about the edge
  of the robot turning about it at 1 rad/s;
* ``j2(alpha)`` [kg m^2], the angular momentum about the edge per unit lean rate, the sole
  held still (the floating base's velocity from the sole's Jacobian);
* ``c(alpha)`` [m], the centre of mass relative to the edge (its ``y`` and ``z``): the
  gravity moment about the edge at a roll ``phi`` is
  ``G = -m g (c_y cos(phi) - c_z sin(phi))`` (about world ``x``), (3.76);
* ``F(alpha) = int_0^alpha j2 / j1``, (3.22), so that the momentum about the edge is
  ``K = j1 p'`` with ``p = phi + F(alpha)`` (3.20)-(3.21).

The optimal law then picks, among leans ``|a| <= alpha*``, the one whose gravity moment at
the same ``p`` (the roll ``p - F(a)``), times ``j1(a)``, tips the robot back towards double
support the most (an energy deficit) or the least (an excess), (3.78)-(3.80). That is the
sign of chapter 4's two-link model (:class:`walking.oscillators.frontal.controllers.OptimalLaw`):
there,
at a deficit the optimal lean is the one (3.83) takes, towards the side the robot will fall
to (checked in the tests on both models).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rotto_dyn.contact3d import sole_points
from rotto_dyn.multibody import Array
from rotto_dyn.params import gravity
from walking.errors import ControllerError
from walking.walkers.spatial.robot import FEET, SIDES, Rotto3D, Sway

#: the leans the reduction is tabulated over [rad] (the hip roll's range is 0.6 rad)
SPAN = 0.4
#: grid points over ``[-SPAN, SPAN]``
N_GRID = 81
#: candidates of the optimal law over ``[-alpha*, alpha*]`` (as in chapter 4's law)
N_CANDIDATES = 21


@dataclass(frozen=True)
class SideTable:
    """The reduction for one stance side (module docstring), tabulated on ``alpha``."""

    alpha: Array
    j1: Array
    j2: Array
    com: Array
    """``(n, 2)``: the centre of mass's ``y`` and ``z`` relative to the edge [m]"""
    F: Array

    def at(self, a: Array) -> tuple[Array, Array, Array, Array]:
        """``j1, F, c_y, c_z`` at leans ``a`` (linear interpolation)."""
        x = self.alpha
        return (
            np.interp(a, x, self.j1),
            np.interp(a, x, self.F),
            np.interp(a, x, self.com[:, 0]),
            np.interp(a, x, self.com[:, 1]),
        )


class EdgeReduction:
    """ROTTO as a two-link pendulum on a sole edge, about a leg posture (module docstring).

    ``posture``: the twelve leg set points the lean is added to (:meth:`Rotto3D.bent`)."""

    def __init__(
        self, robot: Rotto3D, posture: Array, span: float = SPAN, n_grid: int = N_GRID
    ) -> None:
        if not (0 < span <= 0.6 and n_grid >= 5):
            raise ControllerError(f"reduction span {span} rad in (0, 0.6], n_grid {n_grid} >= 5")
        self.robot, self.posture = robot, np.asarray(posture, float)
        self.sway = Sway.of(robot)
        self.mass = robot.mass
        #: |g| [m/s^2], read once: :func:`rotto_dyn.params.gravity` parses the parameter
        #: file's sets on each call, and :meth:`moment` runs at every right-hand side of a
        #: run under the optimal law (measured: 40 % of such a run's time)
        self.g = gravity()
        alpha = np.linspace(-span, span, n_grid)
        self.tables = {side: self._table(side, alpha) for side in SIDES}

    def configuration(self, alpha: float) -> Array:
        """``q`` with the pelvis at the origin, level, and the legs at the posture leaned by
        ``alpha`` (the soles flat: the sway keeps them parallel to the pelvis)."""
        body = self.robot.body
        q = np.zeros(body.nq)
        q[self.robot.legs] = self.sway.apply(self.posture.copy(), alpha)
        return q

    def edge(self, q: Array, side: str) -> Array:
        """The stance sole's outer edge at mid-length, in the world [m]."""
        pts = sole_points()
        sole = self.robot.body.frame_placement(q, FEET[side])
        world = np.array([sole.act(p) for p in pts])
        outer = (
            world[:, 1] <= world[:, 1].min() + 1e-9
            if side == "right"
            else (world[:, 1] >= world[:, 1].max() - 1e-9)
        )
        return world[outer].mean(axis=0)

    def _table(self, side: str, alpha: Array) -> SideTable:
        body = self.robot.body
        model, data = body.model, body.data
        fid = body.frame_id(FEET[side])
        dq = np.zeros(body.nv)
        dq[list(self.sway.hips)] = 1.0
        dq[list(self.sway.ankles)] = -1.0
        base = np.arange(6)
        j1s, j2s, coms = [], [], []
        for a in alpha:
            q = self.configuration(float(a))
            o = self.edge(q, side)
            p = q[:3]
            # turning about the edge at 1 rad/s: the base roll rate 1, its origin moving
            # as e_x x (p - o)
            v = np.zeros(body.nv)
            v[5] = 1.0
            v[:3] = np.cross([1.0, 0.0, 0.0], p - o)
            j1s.append(float(body.angular_momentum_about(q, v, o)[0]))
            # leaning at 1 rad/s with the stance sole still
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            w = dq.copy()
            w[base] = np.linalg.solve(J[:, base], -J @ dq)
            j2s.append(float(body.angular_momentum_about(q, w, o)[0]))
            c = np.asarray(body.com(q), float)
            coms.append([c[1] - o[1], c[2] - o[2]])
        j1, j2 = np.array(j1s), np.array(j2s)
        ratio = j2 / j1
        F = np.concatenate([[0.0], np.cumsum(np.diff(alpha) * (ratio[1:] + ratio[:-1]) / 2)])
        F -= np.interp(0.0, alpha, F)
        return SideTable(alpha, j1, j2, np.array(coms), F)

    def lean(self, q: Array, side: str) -> float:
        """The stance leg's lean in ``q`` [rad]: its hip roll less its ankle roll, halved,
        above the posture's."""
        k = SIDES.index(side)
        h, a = self.sway.hips[k], self.sway.ankles[k]
        rh, ra = self.sway.ref_hips[k], self.sway.ref_ankles[k]
        return 0.5 * float((q[h] - self.posture[rh]) - (q[a] - self.posture[ra]))

    def moment(self, side: str, phi: Array | float, alpha: Array | float) -> Array:
        """The gravity moment about the edge (world ``x``) [N m] at roll ``phi`` and lean
        ``alpha``, (3.76)."""
        _, _, cy, cz = self.tables[side].at(np.asarray(alpha, float))
        ph = np.asarray(phi, float)
        return -self.mass * self.g * (cy * np.cos(ph) - cz * np.sin(ph))

    def gain(self, side: str, p: float, alpha: Array) -> Array:
        """``f(p, alpha) j1(alpha)`` of (3.78)-(3.80) in the thesis's sign (module
        docstring): the moment tipping the robot back towards double support, times
        ``j1``."""
        j1, F, _, _ = self.tables[side].at(alpha)
        s = 1.0 if side == "right" else -1.0
        return -s * self.moment(side, p - F, alpha) * j1

    def optimal(self, q: Array, stance: float, a_star: float, deficit: bool) -> float:
        """(3.80): the lean [rad] in ``[-a_star, a_star]`` that maximizes (``deficit``) or
        minimizes the gain at the current ``p``; ``stance`` +1 for the right sole, -1 for
        the left."""
        side = "right" if stance > 0 else "left"
        table = self.tables[side]
        F_now = float(np.interp(self.lean(q, side), table.alpha, table.F))
        p = float(q[5]) + F_now
        cand = np.linspace(-a_star, a_star, N_CANDIDATES)
        g = self.gain(side, p, cand)
        return float(cand[int(np.argmax(g) if deficit else np.argmin(g))])
