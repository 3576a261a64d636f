"""Can the robot walk a ballistic gait? Joint limits, swing clearance, ground wrench, impact.

A gait solved as a boundary-value problem (section 5.2.1) satisfies the equations of
motion of the stance model, which holds the stance foot to the ground by a bilateral
joint. A real foot only rests on the ground, and a real joint stops at its limits; the
step is *feasible* when, over the samples of :class:`~ballistic.gait.Gait`,

1. every joint stays within its URDF position limits (and velocity limits, where the URDF
   gives them), up to :attr:`FeasibilitySettings.limit_slack`;
2. the swing foot stays above the ground between lift-off and touch-down, and leaves and
   meets it moving the right way;
3. the ground can supply the wrench that holds the stance foot: a pushing normal force
   ``f_z > 0``, a friction ratio ``|f_xy| / f_z`` within the friction coefficient and, for
   a flat sole, the centre of pressure inside the sole (else the foot rolls about an edge);
   for a point foot, no moment at all: a point touching the ground carries none, so the
   moment the stance model's pivot transmits about the axes it does not turn about (a
   planar model's hinge holding the robot upright in roll) is reported, and fails the
   step when it exceeds :attr:`FeasibilitySettings.point_moment_tol`;
4. the impact at the end lifts the old stance foot, consistently with both unilateral
   conditions (:class:`rotto_dyn.impact.ImpactMap`).

The ground wrench comes from inverse dynamics of the pelvis-rooted free-flyer model
(:func:`ground_wrench`): the stance state and its zero-torque acceleration (the gait is
ballistic) are converted to the free-flyer model, whose RNEA gives at the free-flyer joint
the wrench the stance foot must receive. The CoP on the ground ``z = 0`` is the point about
which that wrench has no horizontal moment (the thesis's ZMP, section 1 (line 223)).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ballistic.budget import Budget
from ballistic.gait import Gait
from rotto_dyn.errors import ImpactError
from rotto_dyn.geometry import polygon_margin
from rotto_dyn.impact import ImpactMap
from rotto_dyn.multibody import Array
from rotto_dyn.spec import PIVOT_AXES
from rotto_dyn.stance import LIMIT_TOL, StanceModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: the checks of a report, by name (:attr:`FeasibilityReport.failed_checks`)
CHECKS: tuple[str, ...] = (
    "position limits",
    "rate limits",
    "clearance",
    "normal force",
    "friction",
    "centre of pressure",
    "point-foot moment",
    "impact",
)
#: the checks of the motion itself (what the joints and the swing foot do), as opposed to
#: what the ground must supply; the ladder follows a branch on which these hold
KINEMATIC_CHECKS: tuple[str, ...] = ("position limits", "rate limits", "clearance")


class _Failures:
    """Failure lines and the names of the checks they belong to."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.checks: list[str] = []

    def add(self, check: str, line: str) -> None:
        assert check in CHECKS, check
        self.lines.append(line)
        if check not in self.checks:
            self.checks.append(check)


@dataclass(frozen=True)
class FeasibilitySettings:
    """What counts as feasible."""

    limit_slack: float = LIMIT_TOL
    """how far [rad or m, rad/s] a joint may pass its URDF limit and still be inside"""
    clearance_tol: float = 1e-6
    """how far [m] the swing sole may be below the ground near lift-off and touch-down, and
    how far above it it must be in between"""
    end_window: float = 0.05
    """fraction of the step time at each end (lift-off, touch-down) left out of the minimum
    swing clearance: there the foot is on the ground by construction; it must still not be
    below it by more than :attr:`clearance_tol`"""
    friction_coefficient: float = 0.8
    """Coulomb friction coefficient [-] of sole on floor: assumed (rubber on a hard floor);
    the thesis gives none"""
    min_normal_force: float = 0.0
    """normal force [N] the ground must at least push with (a unilateral contact)"""
    point_moment_tol: float = 1e-6
    """largest moment [N m] a point foot may need from the ground: none, up to the round-off
    of a ballistic state's inverse dynamics (1e-9 N m and below on the bundled models)"""


@dataclass(frozen=True)
class ContactWrench:
    """The wrench of the ground on the stance foot, in the stance model's world frame."""

    force: Array
    """force [N], world axes, (3,)"""
    moment: Array
    """moment [N m] about the world origin (the stance foot's ground point), (3,)"""
    joint_torque_residual: float
    """max |tau_joints - J_foot^T F| [N m]: the joint torques the motion needs besides the
    contact wrench; zero for a ballistic state and a right contact wrench"""

    @property
    def normal_force(self) -> float:
        """``f_z`` [N] (the ground is ``z = 0``, its normal ``+z``)."""
        return float(self.force[2])

    @property
    def friction_ratio(self) -> float:
        """``|f_xy| / f_z`` [-]; inf when the ground does not push (``f_z <= 0``)."""
        fz = self.normal_force
        return float(np.hypot(*self.force[:2]) / fz) if fz > 0.0 else math.inf

    @property
    def cop(self) -> Array:
        """Centre of pressure [m] on the ground: ``e_z x n_O / f_z``, the point about which
        the horizontal moment vanishes (``n_c = n_O - c x f``, ``c_z = 0``); nan when
        ``f_z = 0``."""
        fz = self.normal_force
        if fz == 0.0:
            return np.full(3, math.nan)
        n = self.moment
        return np.array([-n[1] / fz, n[0] / fz, 0.0])


def ground_wrench(stance: StanceModel, q: Array, v: Array, a: Array) -> ContactWrench:
    """The ground's wrench on the stance foot for the stance state ``(q, v)`` moving with
    acceleration ``a`` (all in stance coordinates) and no joint torques.

    The state is converted to the free-flyer model; the root's acceleration is the root
    frame's spatial acceleration in its own frame (the time derivative of the free-flyer
    velocity). ``RNEA(q, v, a) = J_foot^T F`` with zero joint torques: its free-flyer rows
    are ``F`` seen from the root (the foot-to-root block of ``J_foot`` is the rigid
    transformation), moved here to the world; its joint rows give the residual.
    """
    fl = stance.floating
    q_ff, v_ff = stance.to_floating(q, v)
    _, a_ff = stance.to_floating(q, a)
    assert v_ff is not None and a_ff is not None
    pin.forwardKinematics(stance.model, stance.data, q, v, a)
    root = stance.frame_id(fl.root_link)
    a_ff[:6] = pin.getFrameAcceleration(
        stance.model, stance.data, root, pin.ReferenceFrame.LOCAL
    ).vector
    tau = pin.rnea(fl.model, fl.data, q_ff, v_ff, a_ff)
    world = pin.XYZQUATToSE3(q_ff[:7]).act(pin.Force(tau[:6]))
    foot = fl.frame_id(stance.foot)
    pin.computeJointJacobians(fl.model, fl.data, q_ff)
    pin.updateFramePlacements(fl.model, fl.data)
    J = pin.getFrameJacobian(fl.model, fl.data, foot, pin.ReferenceFrame.LOCAL)
    f_foot = fl.data.oMf[foot].actInv(world).vector
    residual = float(np.max(np.abs(tau[6:] - J[:, 6:].T @ f_foot), initial=0.0))
    return ContactWrench(np.array(world.linear), np.array(world.angular), residual)


def centroidal_wrench(stance: StanceModel, q: Array, v: Array, a: Array) -> tuple[Array, Array]:
    """The ground's wrench on the stance foot from the momentum rate of the moving bodies:
    force ``f = dP/dt - m g`` and moment about the world origin ``n_O = dh_G/dt + c x dP/dt
    - (m_moving c + m_foot c_foot) x g`` (the welded foot adds only its weight); the same
    wrench as :func:`ground_wrench` by another route (the tests compare them), cheaper:
    the collocation constraints of :mod:`ballistic.ipopt` use it."""
    m, d = stance.model, stance.data
    pin.computeCentroidalMomentumTimeVariation(m, d, q, v, a)
    g = m.gravity.linear
    c = d.com[0]
    f = d.dhg.linear - stance.total_mass * g
    n = (
        d.dhg.angular
        + np.cross(c, d.dhg.linear)
        - np.cross(stance.moving_mass * c + stance.fixed_mass * stance.fixed_com, g)
    )
    return np.array(f), np.array(n)


@dataclass
class FeasibilityReport:
    """What :func:`feasibility` found: the verdict, what fails, and the numbers.

    Times are the gait's sample times [s] where each worst value occurs.
    """

    feasible: bool
    failures: list[str]
    """one line per failed check, naming the joint or quantity, its value and time"""
    failed_checks: list[str]
    """the names (:data:`CHECKS`) of the checks that fail, in :data:`CHECKS` order"""
    limit_margin: float
    """worst position-limit margin [rad or m] over joints and samples (< 0: outside)"""
    limit_joint: str
    limit_time: float
    rate_margin: float | None
    """worst velocity-limit margin [rad/s]; None when the URDF gives no velocity limits"""
    rate_joint: str | None
    rate_time: float | None
    clearance: float
    """lowest height [m] of the swing sole (corners of a flat sole, the point of a point
    foot) above the ground between the end windows"""
    clearance_time: float
    end_window_s: float
    """length [s] of each end window left out of :attr:`clearance`"""
    lowest_at_ends: float
    """lowest height [m] of the swing sole within the end windows"""
    liftoff_velocity: float
    """vertical velocity [m/s] of the swing-foot frame at t = 0 (>= 0 leaves the ground)"""
    touchdown_velocity: float
    """vertical velocity [m/s] of the swing-foot frame at t = T (< 0 approaches it)"""
    min_normal_force: float
    """smallest ground normal force [N] on the stance foot"""
    normal_force_time: float
    max_friction_ratio: float
    """largest ``|f_xy| / f_z`` [-] over the samples where the ground pushes (``f_z > 0``)"""
    friction_time: float
    friction_coefficient: float
    cop_margin: float | None
    """smallest distance [m] of the CoP to the sole's edge (< 0: outside, the foot rolls)
    over the samples where the ground pushes; None for a point foot"""
    cop_time: float | None
    cop: Array | None
    """CoP [m] at :attr:`cop_time` (world frame, ground z = 0)"""
    point_moment: float | None
    """point foot: the largest moment [N m] the ground would have to give the foot about the
    axes its pivot does not turn about (a point carries none); None for a flat foot"""
    point_moment_time: float | None
    point_moment_axes: list[str] | None
    """the axes (of pitch, roll, yaw) the pivot does not turn about"""
    joint_torque_residual: float
    """max over samples of :attr:`ContactWrench.joint_torque_residual` [N m]"""
    old_foot_lifts: bool
    impact_consistent: bool
    impact_message: str
    """why the impact could not be evaluated, else empty"""
    samples: dict[str, Array] = field(default_factory=dict, repr=False)
    """per-sample arrays: ``clearance`` [m], ``normal_force`` [N], ``friction_ratio``,
    ``cop`` [m] (N x 3)"""

    @property
    def kinematically_feasible(self) -> bool:
        """The joints stay within their limits and the swing foot above the ground (the
        :data:`KINEMATIC_CHECKS`), whatever the ground wrench."""
        return not set(self.failed_checks) & set(KINEMATIC_CHECKS)

    def summary(self) -> str:
        """``feasible: yes`` or ``feasible: NO — <failures>``."""
        return "feasible: yes" if self.feasible else "feasible: NO — " + "; ".join(self.failures)

    def as_dict(self) -> dict[str, Any]:
        """JSON-serialisable fields (the per-sample arrays left out)."""
        out = asdict(self)
        out.pop("samples")
        out["cop"] = None if self.cop is None else [float(x) for x in self.cop]
        return {
            k: (None if isinstance(x, float) and not math.isfinite(x) else x)
            for k, x in out.items()
        }


def feasibility(
    gait: Gait, settings: FeasibilitySettings | None = None, budget: Budget | None = None
) -> FeasibilityReport:
    """The feasibility report of ``gait`` (see the module docstring for the checks).

    ``budget``: the wall-clock budget of the solve the gait comes from, checked at every
    sample; once it is spent the check stops (:class:`~ballistic.errors.SolveTimeoutError`).
    """
    s = settings or FeasibilitySettings()
    stance = gait.stance_model()
    failures = _Failures()
    limits = _position_limits(stance, gait, s, failures)
    rates = _rate_limits(stance, gait, s, failures)
    impact_map = ImpactMap(stance)
    clearance = _clearance(stance, impact_map.new_stance, gait, s, failures, budget)
    wrench = _wrench(stance, gait, s, failures, budget)
    impact = _impact(impact_map, gait, failures)
    samples = clearance.pop("samples") | wrench.pop("samples")
    return FeasibilityReport(
        feasible=not failures.lines,
        failures=failures.lines,
        failed_checks=[c for c in CHECKS if c in failures.checks],
        **limits,
        **rates,
        **clearance,
        **wrench,
        **impact,
        samples=samples,
    )


def _check(budget: Budget | None, what: str) -> None:
    if budget is not None:
        budget.check(f"checking {what}")


def _at(gait: Gait, i: int) -> str:
    return f"t = {gait.t[i]:.4g} s"


def _position_limits(
    stance: StanceModel, gait: Gait, s: FeasibilitySettings, failures: _Failures
) -> dict[str, Any]:
    # a stance model's coordinates are its configuration (one-DOF joints and a pivot's
    # axes: nq = nv), in the gait's column order
    lo = stance.model.lowerPositionLimit
    hi = stance.model.upperPositionLimit
    margin = np.minimum(gait.q - lo, hi - gait.q)  # (N, n); inf for unlimited joints
    for j, name in enumerate(gait.joint_names):
        i = int(np.argmin(margin[:, j]))
        if margin[i, j] < -s.limit_slack:
            q = gait.q[i, j]
            side, bound = ("lower", lo[j]) if q - lo[j] < hi[j] - q else ("upper", hi[j])
            failures.add(
                "position limits",
                f"{name}: position {q:.4g} rad ({math.degrees(q):.4g} deg) beyond its {side} "
                f"limit {bound:.4g} rad by {-margin[i, j]:.3g} rad at {_at(gait, i)}",
            )
    return _worst(gait, margin, "limit")


def _worst(gait: Gait, margin: Array, kind: str) -> dict[str, Any]:
    """The smallest margin (samples x joints) and where it is: ``{kind}_margin``,
    ``{kind}_joint``, ``{kind}_time``."""
    i, j = (int(k) for k in np.unravel_index(int(np.argmin(margin)), margin.shape))
    return {
        f"{kind}_margin": float(margin[i, j]),
        f"{kind}_joint": gait.joint_names[j],
        f"{kind}_time": float(gait.t[i]),
    }


def _velocity_limits(stance: StanceModel, names: list[str]) -> Array:
    """URDF velocity limit [rad/s] of each stance joint (inf where it gives none): read
    from the URDF because locking joints (``pinocchio.graph.lockJoints``) drops them."""
    urdf = {j.name: j.limit for j in stance.floating.urdf.robot.joints}
    jm = stance.joint_map()  # a pivot's coordinates are not in it: no limit
    out = np.full(len(names), math.inf)
    for k, name in enumerate(names):
        lim = urdf.get(jm[name][0]) if name in jm else None
        if lim is not None and lim.velocity is not None and lim.velocity > 0:
            out[k] = float(lim.velocity)
    return out


def _rate_limits(
    stance: StanceModel, gait: Gait, s: FeasibilitySettings, failures: _Failures
) -> dict[str, Any]:
    vmax = _velocity_limits(stance, gait.joint_names)
    if not np.any(np.isfinite(vmax)):
        return {"rate_margin": None, "rate_joint": None, "rate_time": None}
    margin = vmax - np.abs(gait.v)
    for j, name in enumerate(gait.joint_names):
        i = int(np.argmin(margin[:, j]))
        if margin[i, j] < -s.limit_slack:
            failures.add(
                "rate limits",
                f"{name}: rate {gait.v[i, j]:.4g} rad/s beyond its limit {vmax[j]:.4g} rad/s "
                f"at {_at(gait, i)}",
            )
    return _worst(gait, margin, "rate")


def _clearance(
    stance: StanceModel,
    new_stance: StanceModel,
    gait: Gait,
    s: FeasibilitySettings,
    failures: _Failures,
    budget: Budget | None,
) -> dict[str, Any]:
    # the swing sole in the swing-foot frame: the new stance model's world is that frame
    sole = new_stance.sole_polygon().T
    fid = stance.frame_id(stance.swing_foot)
    height = np.empty(len(gait.t))
    for i, q in enumerate(gait.q):
        _check(budget, "the swing foot's clearance")
        foot = stance.swing_foot_placement(q)
        height[i] = float(np.min(foot.rotation[2] @ sole + foot.translation[2]))
    vz = []
    for k in (0, -1):
        pin.forwardKinematics(stance.model, stance.data, gait.q[k], gait.v[k])
        vz.append(float(pin.getFrameVelocity(stance.model, stance.data, fid, _LWA).linear[2]))
    w = s.end_window * gait.T
    inner = (gait.t >= w) & (gait.t <= gait.T - w)
    ends = ~inner
    i = int(np.flatnonzero(inner)[np.argmin(height[inner])]) if inner.any() else 0
    clearance = float(height[i]) if inner.any() else math.inf
    lowest_ends = float(np.min(height[ends])) if ends.any() else math.inf
    foot = stance.swing_foot
    if clearance <= s.clearance_tol:
        failures.add(
            "clearance",
            f"swing foot {foot}: clearance {clearance:.4g} m (not above the ground) at "
            f"{_at(gait, i)}",
        )
    if lowest_ends < -s.clearance_tol:
        k = int(np.flatnonzero(ends)[np.argmin(height[ends])])
        failures.add(
            "clearance",
            f"swing foot {foot}: {-lowest_ends:.4g} m below the ground near "
            f"{'lift-off' if gait.t[k] < gait.T / 2 else 'touch-down'} at {_at(gait, k)}",
        )
    if vz[0] < 0.0:
        failures.add(
            "clearance", f"swing foot {foot}: lift-off velocity {vz[0]:.4g} m/s into the ground"
        )
    if vz[1] >= 0.0:
        failures.add(
            "clearance",
            f"swing foot {foot}: touch-down velocity {vz[1]:.4g} m/s does not approach the ground",
        )
    return {
        "clearance": clearance,
        "clearance_time": float(gait.t[i]),
        "end_window_s": w,
        "lowest_at_ends": lowest_ends,
        "liftoff_velocity": vz[0],
        "touchdown_velocity": vz[1],
        "samples": {"clearance": height},
    }


def _wrench(
    stance: StanceModel,
    gait: Gait,
    s: FeasibilitySettings,
    failures: _Failures,
    budget: Budget | None,
) -> dict[str, Any]:
    N = len(gait.t)
    fz, ratio, margin, cop, moments, residual = _wrench_samples(stance, gait, budget)
    flat = stance.contact == "flat"
    # friction and the CoP mean something only where the ground pushes; a sample where it
    # would pull fails the normal-force check (and counts as inf / -inf in the arrays)
    pushing = fz > 0.0
    i_f = int(np.argmin(fz))
    i_r = int(np.argmax(np.where(pushing, ratio, -math.inf))) if pushing.any() else i_f
    if fz[i_f] <= s.min_normal_force:
        failures.add(
            "normal force",
            f"stance foot {stance.foot}: normal force {fz[i_f]:.4g} N (the ground would pull) "
            f"at {_at(gait, i_f)}"
            + (
                f"; it pulls at {int(np.sum(~pushing))} of {N} samples" if not pushing.all() else ""
            ),
        )
    if pushing.any() and ratio[i_r] > s.friction_coefficient:
        failures.add(
            "friction",
            f"stance foot {stance.foot}: friction ratio {ratio[i_r]:.4g} > "
            f"{s.friction_coefficient:g} (assumed coefficient; it slips) at {_at(gait, i_r)}",
        )
    out: dict[str, Any] = {
        "min_normal_force": float(fz[i_f]),
        "normal_force_time": float(gait.t[i_f]),
        "max_friction_ratio": float(ratio[i_r]),
        "friction_time": float(gait.t[i_r]),
        "friction_coefficient": s.friction_coefficient,
        "cop_margin": None,
        "cop_time": None,
        "cop": None,
        "joint_torque_residual": residual,
        "point_moment": None,
        "point_moment_time": None,
        "point_moment_axes": None,
    }
    if not flat:
        out |= _point_moment(stance, gait, moments, s, failures)
    if flat:
        i_c = int(np.argmin(np.where(pushing, margin, math.inf))) if pushing.any() else i_f
        out |= {"cop_margin": float(margin[i_c]), "cop_time": float(gait.t[i_c]), "cop": cop[i_c]}
        if pushing.any() and margin[i_c] < 0.0:
            failures.add(
                "centre of pressure",
                f"stance foot {stance.foot}: centre of pressure ({cop[i_c, 0]:.4g}, "
                f"{cop[i_c, 1]:.4g}) m is {-margin[i_c]:.3g} m outside the sole (the foot "
                f"rolls) at {_at(gait, i_c)}",
            )
    out["samples"] = {"normal_force": fz, "friction_ratio": ratio, "cop": cop, "moment": moments}
    return out


def _wrench_samples(
    stance: StanceModel, gait: Gait, budget: Budget | None
) -> tuple[Array, Array, Array, Array, Array, float]:
    """The ground wrench at every sample of zero torque: normal force [N], friction ratio,
    CoP margin inside the sole [m] (a flat foot; -inf where the ground would pull, nan for
    a point foot), CoP [m], moment [N m], and the largest joint-torque residual [N m]."""
    N = len(gait.t)
    fz, ratio, margin = np.empty(N), np.empty(N), np.full(N, math.nan)
    cop, moments = np.empty((N, 3)), np.empty((N, 3))
    residual = 0.0
    flat = stance.contact == "flat"
    sole = stance.sole_polygon()
    zero = np.zeros(stance.nv)
    for i, (q, v) in enumerate(zip(gait.q, gait.v, strict=True)):
        _check(budget, "the ground wrench")
        # ballistic: the acceleration of zero torque (the solver's own dynamics)
        w = ground_wrench(stance, q, v, stance.aba(q, v, zero))
        fz[i], ratio[i], cop[i], moments[i] = w.normal_force, w.friction_ratio, w.cop, w.moment
        residual = max(residual, w.joint_torque_residual)
        if flat:
            margin[i] = polygon_margin(sole, cop[i]) if fz[i] > 0.0 else -math.inf
    return fz, ratio, margin, cop, moments, residual


def _point_moment(
    stance: StanceModel,
    gait: Gait,
    moments: Array,
    s: FeasibilitySettings,
    failures: _Failures,
) -> dict[str, Any]:
    """A point foot's check: the ground's moment about the axes its pivot does not turn
    about, at most ``s.point_moment_tol``."""
    N = len(gait.t)
    held = [a for a in PIVOT_AXES if a not in stance.pivot_axes]
    axes = np.array([PIVOT_AXES[a] for a in held]).reshape(-1, 3)
    moment = np.linalg.norm(moments @ axes.T, axis=1) if held else np.zeros(N)
    i_m = int(np.argmax(moment))
    if moment[i_m] > s.point_moment_tol:
        failures.add(
            "point-foot moment",
            f"stance foot {stance.foot}: a point foot carries no moment, but this step needs "
            f"{moment[i_m]:.4g} N m from the ground about {', '.join(held)} at "
            f"{_at(gait, i_m)} (its pivot turns only about {', '.join(stance.pivot_axes)}: "
            "free more axes, a later ladder stage)",
        )
    return {
        "point_moment": float(moment[i_m]),
        "point_moment_time": float(gait.t[i_m]),
        "point_moment_axes": held,
    }


def _impact(impact_map: ImpactMap, gait: Gait, failures: _Failures) -> dict[str, Any]:
    try:
        r = impact_map(gait.q[-1], gait.v[-1])
    except ImpactError as exc:
        failures.add("impact", f"impact at t = {gait.T:.4g} s: not evaluated ({exc})")
        return {"old_foot_lifts": False, "impact_consistent": False, "impact_message": str(exc)}
    if not r.old_foot_lifts:
        failures.add(
            "impact",
            f"impact at t = {gait.T:.4g} s: the old stance foot does not lift (its vertical "
            f"velocity with it free would be {r.old_foot_vertical_velocity:.4g} m/s)",
        )
    if not r.consistent:
        failures.add(
            "impact",
            f"impact at t = {gait.T:.4g} s: unilateral conditions disagree (double-support "
            f"vertical impulse {r.old_vertical_impulse_double_support:.4g} N s on the old foot)",
        )
    return {
        "old_foot_lifts": r.old_foot_lifts,
        "impact_consistent": r.consistent,
        "impact_message": "",
    }
