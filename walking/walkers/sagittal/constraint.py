"""The step's virtual constraint ``phi2 = f_sri(phi1)`` (thesis (4.17)) from a ballistic motion.

Conventions (the five-mass biped's stance model, x forward, z up; an angle of a line from
the vertical is positive when its upper end is ahead):

* ``phi1``, the support-leg angle: the line from the stance foot to the hip;
* ``phi2``, the inter-leg angle: the support-leg line's angle minus the swing-leg line's
  (hip to swing foot), so positive when the swing foot is ahead of the hip. A forward step
  takes it from ``-A`` (the swing foot behind, just lifted) to ``+A`` (ahead, landing);
  ``A`` is the thesis's ``phi_2max`` (20 deg in section 5.3: a step of ``2 l sin(A / 2)``,
  0.24 m for the 0.7 m leg).

The compass of section 5.2.3 gives ``alpha = f(phi)`` (Fig. 5.13a); in these conventions
``phi1 = phi`` and ``phi2 = -alpha``. The constraint is a smooth interpolant (a cubic
spline) of knots taken from the motion's samples (:class:`StepConstraint`, held at its
end values outside them), with its error on all the samples.
The thesis notes that ``f`` scales with the step length (Fig. 5.13a); :meth:`scaled`
rescales both angles to another amplitude ``A``. A ballistic motion run backwards is
ballistic too, so the same ``f`` serves the backward branch (the support angle then
decreases along the step).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from rotto_dyn.multibody import Array
from walking.errors import ControllerError

#: knots of a fitted constraint
DEFAULT_KNOTS = 101
#: the key of a gait file's ``extras`` that holds a constraint (:meth:`StepConstraint.as_dict`)
EXTRAS_KEY = "sagittal_constraint"
#: models whose gaits give a sagittal step constraint (planar point-foot bipeds)
SAGITTAL_MODELS = ("compass", "five_mass", "five_link")


class ConstraintError(ControllerError):
    """A motion that gives no step constraint, or a constraint that cannot be used."""


@dataclass(frozen=True)
class StepConstraint:
    """``phi2 = f(phi1)`` of one step [rad] (module docstring): the natural cubic spline
    (continuous curvature: the loops' D terms use its slope, and a kink in that slows the
    integrator at every knot) through knots ``(phi1_k, phi2_k)``.
    A ballistic step's ``f`` can be nearly a jump (the compass's stance leg almost stalls at
    mid-step while the swing leg passes it): a global polynomial (Bézier) of degree 6 misses
    it by 7 deg there, degree 20 still by 4 deg; the interpolant of 101 knots by 0.02 deg."""

    phi1: tuple[float, ...]
    """knots: support angles from lift-off to touchdown [rad], strictly monotonic"""
    phi2: tuple[float, ...]
    """knots: inter-leg angles [rad]"""
    max_error: float = 0.0
    """max |phi2 - f(phi1)| over the motion's samples between the knots [rad]"""
    source: str = ""
    """where it comes from (a ballistic step, or ``linear`` / ``sinusoidal``)"""

    def __post_init__(self) -> None:
        x, y = np.asarray(self.phi1, float), np.asarray(self.phi2, float)
        if x.ndim != 1 or x.shape != y.shape or x.size < 2:
            raise ConstraintError(
                f"a constraint needs >= 2 knots of (phi1, phi2), got {x.shape}, {y.shape}"
            )
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ConstraintError("the constraint's knots must be finite")
        d = np.diff(x)
        if not (np.all(d > 0) or np.all(d < 0)):
            raise ConstraintError(
                "the support-leg angle must move monotonically over the step: the inter-leg "
                "angle is no function of it otherwise"
            )
        order = np.argsort(x)
        xs, ys = x[order], y[order]
        if xs.size == 2:
            c = np.array([[0.0], [0.0], [(ys[1] - ys[0]) / (xs[1] - xs[0])], [ys[0]]])
        else:
            c = CubicSpline(xs, ys, bc_type="natural").c
        # plain floats for the evaluation at every right-hand side (numpy scalars are slow)
        object.__setattr__(self, "_xl", xs.tolist())
        cl = [tuple(float(x) for x in col) for col in c.T]
        object.__setattr__(self, "_cl", cl)
        h = float(xs[-1] - xs[-2])
        a_, b_, c_, d_ = cl[-1]
        object.__setattr__(self, "_end", ((a_ * h + b_) * h + c_) * h + d_)

    @property
    def phi1_start(self) -> float:
        return self.phi1[0]

    @property
    def phi1_end(self) -> float:
        return self.phi1[-1]

    @property
    def amplitude(self) -> float:
        """``A = (f(end) - f(start)) / 2`` [rad]: the inter-leg angle at touchdown of a
        symmetric step (the thesis's ``phi_2max``)."""
        return 0.5 * (self.phi2[-1] - self.phi2[0])

    def __call__(self, phi1: float) -> tuple[float, float]:
        """``(f(phi1), df/dphi1)`` [rad, -]; held at the end values outside the knots."""
        xs: list[float] = self._xl  # type: ignore[attr-defined]
        cs: list[tuple[float, float, float, float]] = self._cl  # type: ignore[attr-defined]
        if phi1 <= xs[0]:
            return cs[0][3], 0.0
        if phi1 >= xs[-1]:
            return self._end, 0.0  # type: ignore[attr-defined]
        i = bisect.bisect_right(xs, phi1) - 1
        h = phi1 - xs[i]
        a, b, c, d = cs[i]
        return ((a * h + b) * h + c) * h + d, (3.0 * a * h + 2.0 * b) * h + c

    def evaluate(self, phi1: Array) -> Array:
        """``f`` at many support angles [rad]."""
        return np.array([self(float(p))[0] for p in np.asarray(phi1, float)])

    def scaled(self, amplitude: float) -> StepConstraint:
        """The same constraint for inter-leg amplitude ``amplitude`` [rad]: both angles
        scaled by ``amplitude / self.amplitude`` (the scaling of Fig. 5.13a)."""
        if not (amplitude > 0 and math.isfinite(amplitude)):
            raise ConstraintError(f"amplitude {amplitude} rad must be positive and finite")
        k = amplitude / self.amplitude
        if not (k > 0 and math.isfinite(k)):
            raise ConstraintError(
                f"a constraint of amplitude {self.amplitude} rad cannot be scaled"
            )
        return replace(
            self,
            phi1=tuple(k * x for x in self.phi1),
            phi2=tuple(k * x for x in self.phi2),
            max_error=self.max_error * k,
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "phi1": list(self.phi1),
            "phi2": list(self.phi2),
            "max_error": self.max_error,
            "source": self.source,
            "kind": "natural cubic spline",
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> StepConstraint:
        try:
            return cls(
                tuple(float(x) for x in d["phi1"]),
                tuple(float(x) for x in d["phi2"]),
                float(d.get("max_error", 0.0)),
                str(d.get("source", "")),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConstraintError(f"not a step constraint: {exc}") from None


def fit_constraint(
    phi1: Array, phi2: Array, knots: int = DEFAULT_KNOTS, source: str = ""
) -> StepConstraint:
    """The constraint through ``knots`` of a step's samples ``phi2(phi1)`` [rad] (equally
    spaced in the sample index, ends included); its error is measured on all the samples.

    Raises:
        ConstraintError: ``phi1`` does not move monotonically (no function of it), or
            fewer samples than knots.
    """
    phi1, phi2 = np.asarray(phi1, float), np.asarray(phi2, float)
    if phi1.shape != phi2.shape or phi1.ndim != 1 or phi1.size < max(knots, 2):
        raise ConstraintError(
            f"need >= {knots} samples of phi1 and phi2 of one size, got {phi1.shape}, {phi2.shape}"
        )
    d = np.diff(phi1)
    if not (np.all(d > 0) or np.all(d < 0)):
        turn = int(np.argmax(np.sign(d) != np.sign(d[0])))
        raise ConstraintError(
            "the support-leg angle does not move monotonically over the step (it turns at "
            f"{phi1[turn]:.4g} rad): the inter-leg angle is no function of it"
        )
    idx = np.unique(np.round(np.linspace(0, phi1.size - 1, knots)).astype(int))
    c = StepConstraint(tuple(phi1[idx].tolist()), tuple(phi2[idx].tolist()), 0.0, source)
    err = float(np.max(np.abs(c.evaluate(phi1) - phi2)))
    return replace(c, max_error=err)


def linear(amplitude: float) -> StepConstraint:
    """``phi2 = 2 phi1`` over ``phi1`` in ``[-A/2, A/2]``: the legs mirror each other
    about the vertical (a plain linear constraint of the same amplitude)."""
    a = float(amplitude)
    return StepConstraint((-a / 2, a / 2), (-a, a), 0.0, "linear")


def sinusoidal(amplitude: float) -> StepConstraint:
    """``phi2 = -A cos(pi s)``, ``s = (phi1 + A/2) / A``: the swing leg at rest relative to
    the support angle at both ends (a plain sinusoidal constraint of the same amplitude)."""
    a = float(amplitude)
    s = np.linspace(0.0, 1.0, 401)
    phi1 = -a / 2 + a * s
    return replace(fit_constraint(phi1, -a * np.cos(np.pi * s)), source="sinusoidal")


def step_angles(hip: Array, swing_foot: Array) -> tuple[Array, Array]:
    """``(phi1, phi2)`` [rad] of samples from the hip and swing-foot positions in the
    stance frame (N x 3 each; the stance foot at the origin)."""
    hip, foot = np.asarray(hip, float), np.asarray(swing_foot, float)
    phi1 = np.arctan2(hip[:, 0], hip[:, 2])
    swing = np.arctan2(hip[:, 0] - foot[:, 0], hip[:, 2] - foot[:, 2])
    return phi1, phi1 - swing


def from_gait(gait: Any, knots: int = DEFAULT_KNOTS) -> StepConstraint:
    """The constraint a ballistic gait (:class:`ballistic.gait.Gait`) carries in its extras
    (:data:`EXTRAS_KEY`), or else the fit to its samples (hip and swing foot).

    Raises:
        ConstraintError: a gait of a model that is no planar point-foot biped, or one whose
            support angle is not monotonic.
    """
    if gait.model not in SAGITTAL_MODELS:
        raise ConstraintError(
            f"gait {gait.name!r} is a step of model {gait.model!r}: a sagittal step constraint "
            f"comes from a step of {', '.join(SAGITTAL_MODELS)}"
        )
    stored = gait.extras.get(EXTRAS_KEY) if isinstance(gait.extras, dict) else None
    if stored is not None:
        return StepConstraint.from_dict(stored)
    st = gait.stance_model()
    root = st.floating.root_link
    hip = np.array([st.frame_placement(q, root).translation for q in gait.q])
    phi1, phi2 = step_angles(hip, np.asarray(gait.swing_foot))
    return replace(
        fit_constraint(phi1, phi2, knots), source=f"gait {gait.name} of model {gait.model}"
    )


def rotto_step_constraint(gait: Any, knots: int = DEFAULT_KNOTS) -> StepConstraint:
    """The constraint of a ROTTO ballistic step (the DOF ladder's 14- or 15-DOF step,
    :mod:`ballistic.ladder`), in the sagittal plane: ``phi1`` the stance leg's line from its
    sole to its hip, ``phi2`` that angle less the swing leg's (its hip to its sole), both
    in the ``x``-``z`` projection of the stance frame, centred on the step's midpoint.

    Centred, because the ladder's step is no symmetric step about the vertical: its support
    leg leans ahead throughout (from about 6 to 16 deg, the stance knee bent) while the
    inter-leg angle runs symmetrically from ``-A`` to ``+A``. The walk's support leg
    sweeps about the vertical (:mod:`walking.walkers.spatial.walk`), so it takes the step's shape,
    ``phi2`` against the support angle's progress, about the midpoint.

    Raises:
        ConstraintError: a gait of another model, or one whose support angle is not
            monotonic.
    """
    if gait.model != "rotto":
        raise ConstraintError(f"gait {gait.name!r} is a step of {gait.model!r}, not of ROTTO")
    st = gait.stance_model()
    stance = gait.stance_side
    swing = "right" if stance == "left" else "left"

    def path(frame: str) -> Array:
        return np.array([st.frame_placement(q, frame).translation for q in gait.q])

    hs, ss = path(f"{stance}_hip_pitch"), path(f"{stance}_sole")
    hw, sw = path(f"{swing}_hip_pitch"), path(f"{swing}_sole")
    phi1 = np.arctan2(hs[:, 0] - ss[:, 0], hs[:, 2] - ss[:, 2])
    phi2 = phi1 - np.arctan2(hw[:, 0] - sw[:, 0], hw[:, 2] - sw[:, 2])
    mid = 0.5 * (phi1[0] + phi1[-1])
    src = (
        f"ROTTO ballistic step {gait.name} ({gait.q.shape[1]} DOF), support angle centred "
        f"on {math.degrees(mid):.3g} deg"
    )
    return fit_constraint(phi1 - mid, phi2, knots, src)


def compass_constraint(
    amplitude: float = math.radians(20.0),
    nonlinear: bool = True,
    knots: int = DEFAULT_KNOTS,
    samples: int = 1001,
) -> tuple[StepConstraint, float]:
    """The constraint of the compass's symmetric ballistic step (section 5.2.3: the bundled
    ``compass``, one five-mass leg's parameters) of inter-leg amplitude ``amplitude``
    [rad] -- the exact model's step (default) or the linear one (4.12) -- and its step time
    [s]."""
    from ballistic.compass import virtual_constraint

    vc = virtual_constraint(amplitude / 2.0, samples, nonlinear=nonlinear)
    kind = "exact" if nonlinear else "linear (4.12)"
    T = float(vc.t[-1])
    c = fit_constraint(vc.phi, -vc.alpha, knots, f"compass ballistic step ({kind}), T = {T:.4f} s")
    return c, T


#: the joints the reduced mechanism (Fig. 5.14 b) holds: the knees straight and the body on
#: the support leg
REDUCED_LOCKS = {"left_knee_pitch": 0.0, "right_knee_pitch": 0.0, "left_hip_pitch": 0.0}


def reduced_step(amplitude: float = math.radians(20.0)) -> Any:
    """The symmetric ballistic step of the five-mass biped reduced as in Fig. 5.14 b (knees
    straight, the body held on the support leg: the 2-DOF compass with the five-mass's
    masses, the 12 kg body above the hip), of inter-leg amplitude ``amplitude`` [rad], as a
    :class:`ballistic.gait.Gait` carrying its constraint in its extras (:data:`EXTRAS_KEY`).

    The boundary-value problem is (4.14)'s: ``q(0) = [-A/2, A]`` (support leg behind the
    vertical... leaning back, swing leg behind), ``q(T) = -q(0)``, the inter-leg rate zero
    at both ends; unknowns ``phi1'(0)`` and ``T``, solved by Levenberg-Marquardt shooting.

    Raises:
        ConstraintError: the problem has no solution from the linear guess.
    """
    from ballistic.gait import Gait
    from ballistic.problem import LinearCondition, StepProblem
    from ballistic.shooting import solve_lm
    from rotto_dyn.model import load_model

    if not (0 < amplitude < math.radians(80)):
        raise ConstraintError(f"amplitude {amplitude} rad: between 0 and 80 deg")
    robot = load_model("five_mass").locked_variant(REDUCED_LOCKS)
    st = robot.stance("left")
    swing = "right_hip_pitch"
    q0 = np.array([-amplitude / 2.0, amplitude])
    # the small-angle guess: phi1 rises at about A / T with T ~ 0.8 s (the pendulum's scale)
    problem = StepProblem(
        st,
        q0,
        -q0,
        0.8,
        free=np.array([True, False]),
        v0_fixed=np.zeros(2),
        free_T=True,
        conditions=(LinearCondition.zero_velocity_at_end(st, [swing]),),
    )
    result = solve_lm(problem, np.array([amplitude / 0.45, 0.8]))
    if not result.converged:
        raise ConstraintError(
            f"no symmetric ballistic step of the reduced five-mass biped of amplitude "
            f"{math.degrees(amplitude):.3g} deg: {result.message}"
        )
    gait = Gait.from_solution(
        problem, result, samples=1001, name=f"five_mass_reduced_A{math.degrees(amplitude):.4g}"
    )
    root = robot.root_link
    hip = np.array([st.frame_placement(q, root).translation for q in gait.q])
    phi1, phi2 = step_angles(hip, np.asarray(gait.swing_foot))
    c = fit_constraint(
        phi1, phi2, DEFAULT_KNOTS, f"reduced five-mass ballistic step, T = {gait.T:.4f} s"
    )
    return replace(gait, extras={**gait.extras, EXTRAS_KEY: c.as_dict()})


def reduced_constraint(amplitude: float = math.radians(20.0)) -> StepConstraint:
    """The constraint of :func:`reduced_step` (the default of a walk)."""
    return StepConstraint.from_dict(reduced_step(amplitude).extras[EXTRAS_KEY])
