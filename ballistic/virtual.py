"""Virtual constraints of a gait: its joint angles as Bézier polynomials of a phase.

Hybrid-zero-dynamics controllers take a gait in this form: a phase variable ``theta`` that
grows monotonically over the step (here the support-leg angle, the angle from the vertical
of the line from the stance foot's ground point to the hip), normalised to ``s = (theta -
theta_0) / (theta_T - theta_0)`` in ``[0, 1]``, and for every joint ``q_j(s) = sum_k
alpha_jk B_k(s)`` with the Bernstein polynomials ``B_k(s) = C(M, k) s^k (1 - s)^(M - k)``
of degree ``M``. The coefficients are a least-squares fit to the gait's samples; the fit
error is reported (max |q - q_fit| over the samples). A ballistic step need not move its
support leg monotonically (the hip may first roll back); then the support-leg angle is no
phase variable, and the fit is made in the normalised time ``t / T`` instead. Where the
support-leg angle is monotonic but nearly stalls (five-link steps at T >= 0.45 s: it moves
1e-5 rad between samples mid-step), the joint angles are steep in it and the time fit is
the closer one; the fit kept is the closer of the two, and the result says which
(:attr:`VirtualConstraints.phase`) and how close (:attr:`VirtualConstraints.max_error`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ballistic.errors import GaitError
from ballistic.gait import Gait
from rotto_dyn.multibody import Array

DEFAULT_DEGREE = 6


def bernstein(s: Array, degree: int) -> Array:
    """The Bernstein basis at ``s`` (N,): an ``N x (degree + 1)`` matrix."""
    s = np.asarray(s, float)[:, None]
    k = np.arange(degree + 1)[None, :]
    binom = np.array([math.comb(degree, int(i)) for i in range(degree + 1)])[None, :]
    return np.asarray(binom * s**k * (1.0 - s) ** (degree - k))


@dataclass(frozen=True)
class VirtualConstraints:
    """Bézier fit of a gait's joint angles in its normalised support-leg angle."""

    degree: int
    phase: str
    """``"support-leg angle"`` [rad] or, when that is not monotonic, ``"time"`` [s]"""
    theta_0: float
    """phase at lift-off: the support-leg angle (from the vertical, positive leaning
    forward) [rad], or 0 s"""
    theta_T: float
    """phase at touch-down [rad or s]"""
    joint_names: list[str]
    coefficients: list[list[float]]
    """``alpha[j][k]`` [rad]: joint ``j``, Bernstein polynomial ``k``"""
    max_error: float
    """max |q - q_fit| over the samples [rad]"""

    def evaluate(self, s: Array) -> Array:
        """Joint angles [rad] at phases ``s`` (N,): ``N x n``."""
        return bernstein(s, self.degree) @ np.asarray(self.coefficients).T

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def support_leg_angle(gait: Gait) -> Array:
    """Angle [rad] from the vertical of the line from the stance foot's ground point (the
    stance model's origin) to the hip (the root link), at every sample; positive when the
    hip is ahead (+x) of the foot."""
    st = gait.stance_model()
    root = st.floating.root_link
    hips = np.array([st.frame_placement(q, root).translation for q in gait.q])
    return np.asarray(np.arctan2(hips[:, 0], hips[:, 2]))


def fit(gait: Gait, degree: int = DEFAULT_DEGREE) -> VirtualConstraints:
    """The virtual constraints of ``gait`` (module docstring).

    Raises:
        GaitError: fewer samples than coefficients.
    """
    if len(gait.t) <= degree:
        raise GaitError(f"{len(gait.t)} samples cannot fit {degree + 1} Bézier coefficients")
    candidates = [("time", np.asarray(gait.t, float))]
    theta = support_leg_angle(gait)
    if np.all(np.diff(theta) > 0.0):
        candidates.insert(0, ("support-leg angle", theta))
    best: VirtualConstraints | None = None
    for phase, x in candidates:
        s = (x - x[0]) / (x[-1] - x[0])
        B = bernstein(s, degree)
        alpha, *_ = np.linalg.lstsq(B, gait.q, rcond=None)  # (degree + 1) x n
        error = float(np.max(np.abs(B @ alpha - gait.q)))
        if best is None or error < best.max_error:
            best = VirtualConstraints(
                degree,
                phase,
                float(x[0]),
                float(x[-1]),
                list(gait.joint_names),
                alpha.T.tolist(),
                error,
            )
    assert best is not None
    return best
