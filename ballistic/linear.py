"""Analytic solution of the linearised boundary-value problem (section 5.2.1, (4.10)-(4.12)).

About a configuration ``q*`` (by default the stance model's zero: every link upright) the
zero-torque dynamics ``M(q) q'' + h(q, q') = 0`` linearise to
``M* d'' + K d + g* = 0`` with ``d = q - q*``, ``M* = M(q*)``, ``K = dg/dq(q*)``,
``g* = g(q*)``. The modal transformation ``d = d_p + R x`` with ``K R = M* R diag(w2)``,
``R^T M* R = I`` and ``d_p = -K^-1 g*`` decouples it into ``x_i'' + w2_i x_i = 0`` (4.11):
oscillating modes for ``w2 > 0``, diverging ones for ``w2 < 0``. Each mode's boundary
problem has the closed form (4.12); its initial rate is
``x'(0) = w (x(T) - x(0) cos wT) / sin wT`` or ``w (x(T) - x(0) cosh wT) / sinh wT``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import scipy.linalg

from ballistic.errors import ProblemError
from rotto_dyn.multibody import Array, MultiBody


class LinearisedModel:
    """The linearisation of ``body`` about ``q_star`` and its modes."""

    def __init__(self, body: MultiBody, q_star: Array | None = None) -> None:
        self.body = body
        self.q_star = body.neutral() if q_star is None else np.asarray(q_star, float)
        self.M = body.mass_matrix(self.q_star)
        self.K = pin.computeGeneralizedGravityDerivatives(body.model, body.data, self.q_star)
        self.K = 0.5 * (self.K + self.K.T)
        self.g = body.gravity(self.q_star).copy()
        w2, R = scipy.linalg.eigh(self.K, self.M)
        # gravity does not act on some modes (a yaw joint turns about the vertical): they
        # are neutral, x'' = 0, and move at constant rate
        scale = max(float(np.max(np.abs(w2))), 1.0)
        w2[np.abs(w2) < 1e-9 * scale] = 0.0
        self.w2, self.R = w2, R
        # static offset d_p = -K^-1 g* within the modes gravity acts on
        gm = R.T @ self.g
        xp = np.zeros_like(w2)
        acting = w2 != 0.0
        xp[acting] = -gm[acting] / w2[acting]
        if np.any(np.abs(gm[~acting]) > 1e-9 * max(float(np.max(np.abs(gm))), 1.0)):
            raise ProblemError(
                f"{body.name}: gravity drives a neutral mode at the "
                "linearisation point: no static offset exists"
            )
        self.d_p = R @ xp

    def initial_velocity(self, q0: Array, qT: Array, T: float) -> Array:
        """``v(0)`` of the linear motion from ``q0`` to ``qT`` in ``T`` [rad/s] (4.12)."""
        Rinv = self.R.T @ self.M  # R^-1 since R^T M R = I
        x0 = Rinv @ (np.asarray(q0, float) - self.q_star - self.d_p)
        xT = Rinv @ (np.asarray(qT, float) - self.q_star - self.d_p)
        dx0 = np.empty_like(x0)
        for i, w2 in enumerate(self.w2):
            w = math.sqrt(abs(w2))
            if w2 == 0.0:
                dx0[i] = (xT[i] - x0[i]) / T
            elif w2 > 0:
                s = math.sin(w * T)
                if abs(s) < 1e-9:
                    raise ProblemError(
                        f"mode {i}: T = {T} s is a multiple of its half period; "
                        "the linear problem has no unique solution"
                    )
                dx0[i] = w * (xT[i] - x0[i] * math.cos(w * T)) / s
            else:
                dx0[i] = w * (xT[i] - x0[i] * math.cosh(w * T)) / math.sinh(w * T)
        return self.R @ dx0

    def motion(self, q0: Array, v0: Array, t: Array) -> Array:
        """The linear motion ``q(t)`` (rows) from ``(q0, v0)``: for tests and plots."""
        Rinv = self.R.T @ self.M
        x0 = Rinv @ (np.asarray(q0, float) - self.q_star - self.d_p)
        dx0 = Rinv @ np.asarray(v0, float)
        t = np.asarray(t, float)[:, None]
        w = np.sqrt(np.abs(self.w2))[None, :]
        osc = self.w2 > 0
        neutral = self.w2 == 0.0
        w = np.where(neutral, 1.0, w)
        x = np.where(
            osc,
            x0 * np.cos(w * t) + dx0 / w * np.sin(w * t),
            x0 * np.cosh(w * t) + dx0 / w * np.sinh(w * t),
        )
        x = np.where(neutral, x0 + dx0 * t, x)
        return self.q_star + self.d_p + x @ self.R.T
