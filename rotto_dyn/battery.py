"""A dynamics battery for any robot: Pinocchio's algorithms checked against each other, against
finite differences, against energy conservation and against MuJoCo.

:func:`run_battery` takes any :class:`~rotto_dyn.multibody.MultiBody` (a bundled model, a
foreign URDF, a stance model), fixed or free-flyer base, with any of the joints Pinocchio
builds from a URDF (revolute, unaligned revolute, continuous joints with ``(cos, sin)``
configurations, prismatic), and returns one :class:`~rotto_dyn.check.CheckResult` per row:

1. RNEA against ``M(q) a + h(q, v)`` (CRBA symmetrised, ``nonLinearEffects``);
2. ABA inverts RNEA: ``ABA(q, v, RNEA(q, v, a)) = a``;
3. ``M(q)`` symmetric positive definite (its condition number ``lambda_max / lambda_min``);
4. ``computeRNEADerivatives`` and ``computeABADerivatives`` against central differences
   (six rows), configurations perturbed in the tangent space, ``q (+) eps e_i``;
5. total energy conserved on an unactuated swing (``tau = 0``, gravity on);
6. MuJoCo's mass matrix and inverse dynamics from the same URDF (skipped, not failed, when
   ``mujoco`` is not installed or no URDF is known): :mod:`rotto_dyn.mujoco_check`;
0. for a model built from a URDF, M and RNEA against Pinocchio's own parser on the same text.

Rows 1-5 compare Pinocchio with itself, so they catch a broken *model* (row 3: a joint that
moves no mass) and a broken *override* (a :class:`MultiBody` subclass whose ``rnea``,
``aba``, ``mass_matrix``, ``nonlinear_effects`` or ``total_energy`` is wrong): rows 1, 2, 3
and 5 and the finite-difference side of row 4 call those methods, the analytic side of row 4
calls Pinocchio directly. Row 6 is the one independent implementation: it also catches a
model that is not its URDF. ``tests/test_battery.py`` names the mutation each row catches.

Random states (:func:`random_state`) are drawn from ``numpy.random.default_rng(seed)``:
configurations per joint type (:func:`random_configuration`), velocities and accelerations
normal with the scales :data:`VELOCITY_SCALE` and :data:`ACCELERATION_SCALE`, and the
torques that produce those accelerations (:class:`State`). Errors are relative to the
largest magnitude of the reference over all states (:func:`~rotto_dyn.check.relative_error`),
so ``1e-9`` means nine digits.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from rotto_dyn.check import SEED, CheckResult, compared, relative_error
from rotto_dyn.errors import ParameterError
from rotto_dyn.mujoco_check import MujocoFactory, check_mujoco
from rotto_dyn.multibody import Array, MultiBody

Progress = Callable[[int, int, str], None]

# ---------------------------------------------------------------------------- sampling
#: standard deviation of the random joint velocities [rad/s or m/s]
VELOCITY_SCALE = 1.0
#: standard deviation of the random joint accelerations [rad/s^2 or m/s^2]
ACCELERATION_SCALE = 1.0
#: half-width [m] of the box a free-flyer's position is drawn in
FREE_FLYER_BOX = 1.0
#: a joint limit at or beyond this magnitude counts as none (Pinocchio writes ``DBL_MAX``
#: for "no limit") [rad or m]
NO_LIMIT = 1e10

# ---------------------------------------------------------------------------- tolerances
RTOL_RNEA_CRBA = 1e-10
"""RNEA against ``M a + h``. Both sides are the same rigid-body quantity computed by two
recursions in double precision; each adds ``O(depth)`` rounding errors of relative size
``eps = 2.2e-16``, so they agree to ``1e-14`` relative to the largest torque even for a
humanoid's 40 DOF. 1e-10 leaves four decades for cancellation; a modelling slip (a term
dropped, one inertia changed by 1 %) gives errors of 1e-3 and more."""

RTOL_ABA_RNEA = 1e-8
"""ABA inverts RNEA. ABA solves ``M a = tau - h`` by a backward-stable recursion, so the
recovered ``a`` carries a relative error of about ``cond(M) eps``: 1e-8 holds for
``cond(M)`` up to 4e7, beyond the condition numbers of real robots (row 3 reports it)."""

SPD_MIN_RATIO = 1e-12
"""Smallest eigenvalue of ``M`` over its largest. ``numpy.linalg.eigvalsh`` returns each
eigenvalue with an absolute error of about ``n eps lambda_max`` (``< 1e-14 lambda_max``
for ``n <= 50`` DOF): a ratio below 1e-12, a hundred times that, cannot be told from a
singular matrix (a joint that moves no mass). The row reports the condition number
``lambda_max / lambda_min`` against ``1 / SPD_MIN_RATIO``; an ``M`` that is not symmetric to
:data:`RTOL_RNEA_CRBA` (relative to its largest entry) fails it outright."""

FD_STEP_Q = 1e-4
"""Step in the tangent space of ``q`` [rad or m] of the differences in ``q``. A central
difference ``D(h) = (f(q (+) h e_i) - f(q (-) h e_i)) / 2h`` errs by the truncation
``h^2 f''' / 6`` plus the rounding ``eps_f |f| / h`` (``eps_f`` the relative rounding of
``f``). Light links (ROTTO's tiny housings) make the higher derivatives of ABA large, so the
truncation dominates at any step that keeps the rounding small; the Richardson
extrapolation ``(4 D(h/2) - D(h)) / 3`` cancels the ``h^2`` term, leaving a truncation of
order ``h^4 f^(5)`` and a rounding of about ``3 eps_f |f| / h``, ``7e-12 |f|`` at this step."""

FD_STEP_LINEAR = 1e-2
"""Central-difference step for ``v``, ``a`` and ``tau``, times ``max(1, |x|_inf)`` of the
vector differentiated. RNEA and ABA are linear in ``a`` and ``tau`` and quadratic in ``v``,
where central differences have no truncation error at all, so a large step only reduces
the rounding ``eps_f |f| / h``."""

RTOL_FD = 1e-6
"""Analytic derivatives against central differences, relative to the largest entry of the
analytic Jacobian. The differences err by about ``1e-11 |f|`` (:data:`FD_STEP_Q`,
:data:`FD_STEP_LINEAR`) where ``|f|`` is the size of the differentiated values. ABA is
differentiated at ``tau = RNEA(q, v, a)`` (:attr:`State.tau`), so its values have the scale
of ``a`` on every joint even when ``M`` is ill-conditioned (light links); at a random torque
they would be ``M^-1 tau``, huge on a light link, and their rounding would swamp the
differences. 1e-6 leaves five decades above that error; a wrong derivative (a sign
flipped, a term dropped) errs by order 1."""

SWING_TIME = 0.5
"""Duration [s] of each unactuated swing of row 5."""
SWINGS = 2
"""Number of unactuated swings (random initial states) of row 5."""
SWING_SEGMENTS = 10
"""The swing is integrated in this many segments, each from a new anchor configuration
``q_k`` (the tangent coordinates ``xi`` of ``q = q_k (+) xi`` stay small, far from the
exponential map's singularity at ``|xi_rotation| = 2 pi``), and ``H`` is sampled at the
segments' ends."""
SWING_RTOL = 1e-12
"""Relative tolerance of the DOP853 integrator on the swing (its absolute tolerance is
``SWING_RTOL`` times the scale of each state component)."""
SWING_MAX_CALLS = 200_000
"""ABA calls after which a swing is abandoned as a failure (a well-posed swing of
:data:`SWING_TIME` takes a few thousand; stiff or blown-up dynamics would take forever)."""
RTOL_ENERGY = 1e-8
"""Largest ``|H(t) - H(0)|`` over the largest kinetic energy of the swing. DOP853 keeps the
local error of each step below ``SWING_RTOL`` times the state's scale; over the at most few
hundred steps of a swing the state, hence ``H``, drifts by ``1e-10`` relative at most. A wrong force
term (the Coriolis forces dropped from ABA, one inertia changed by 1 % on one side) does
work of the order of the kinetic energy within the swing."""

#: rotto's model against Pinocchio's own URDF parser on the same text (and
#: ``buildReducedModel`` for its locks): the same algorithm on the same numbers, so equal
#: to rounding; 1e-12 of the largest entry leaves room for the order of a sum only
RTOL_PLAIN_PINOCCHIO = 1e-12


# ============================================================================ random states
@dataclass(frozen=True)
class State:
    """A random state of a robot: configuration and tangent-space vectors."""

    q: Array
    """configuration (``nq``): quaternions (x, y, z, w), continuous joints (cos, sin)"""
    v: Array
    """velocity (``nv``) [rad/s or m/s; free flyer: its own frame's linear and angular]"""
    a: Array
    """acceleration (``nv``) [rad/s^2 or m/s^2]"""
    tau: Array
    """generalized force (``nv``) [N m or N] that produces ``a``: ``RNEA(q, v, a)``. Drawn
    this way rather than as a random torque so that ABA's output has the scale of ``a`` on
    every joint: ``M^-1`` of a random torque is huge on a light link (an ill-conditioned
    ``M``), and its rounding would swamp the central differences of ABA in row 4."""


def _unit_quaternion(rng: np.random.Generator) -> Array:
    """A unit quaternion uniform on the 3-sphere (a uniform rotation)."""
    x = rng.normal(size=4)
    return x / np.linalg.norm(x)


def _bounded(lo: Array, hi: Array) -> Array:
    return (np.abs(lo) < NO_LIMIT) & (np.abs(hi) < NO_LIMIT) & (hi > lo)


def random_configuration(model: pin.Model, rng: np.random.Generator) -> Array:
    """A random configuration, drawn per joint type.

    * free flyer: position uniform in ``[-FREE_FLYER_BOX, FREE_FLYER_BOX]^3`` [m], a uniform
      unit quaternion;
    * spherical joint: a uniform unit quaternion;
    * continuous (unbounded revolute) joints, ``nq = 2``: ``(cos theta, sin theta)`` with
      ``theta`` uniform in ``[-pi, pi]``;
    * joints with ``nq = nv`` (revolute, unaligned revolute, prismatic, ...): each coordinate
      uniform within its finite limits, else in ``[-pi, pi]`` (a bound beyond
      :data:`NO_LIMIT` or an empty range counts as none);
    * any other joint (planar, composite, ...): its neutral configuration moved along a
      tangent vector uniform in ``[-pi, pi]^nv`` (``pin.integrate``).

    Args:
        model: the Pinocchio model.
        rng: the random generator (seed it for reproducible states).

    Returns:
        ``q`` of size ``model.nq``.
    """
    q = pin.neutral(model)
    xi = np.zeros(model.nv)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        iq, iv, nq, nv = jm.idx_q, jm.idx_v, jm.nq, jm.nv
        kind = jm.shortname()
        if kind == "JointModelFreeFlyer":
            q[iq : iq + 3] = rng.uniform(-FREE_FLYER_BOX, FREE_FLYER_BOX, 3)
            q[iq + 3 : iq + 7] = _unit_quaternion(rng)
        elif kind == "JointModelSpherical":
            q[iq : iq + 4] = _unit_quaternion(rng)
        elif nq == 2 and nv == 1:
            theta = rng.uniform(-math.pi, math.pi)
            q[iq : iq + 2] = (math.cos(theta), math.sin(theta))
        elif nq == nv:
            lo = model.lowerPositionLimit[iq : iq + nq]
            hi = model.upperPositionLimit[iq : iq + nq]
            bounded = _bounded(lo, hi)
            q[iq : iq + nq] = rng.uniform(
                np.where(bounded, lo, -math.pi), np.where(bounded, hi, math.pi)
            )
        else:
            xi[iv : iv + nv] = rng.uniform(-math.pi, math.pi, nv)
    return pin.integrate(model, q, xi) if xi.any() else q


def random_state(robot: MultiBody, rng: np.random.Generator) -> State:
    """A random configuration (:func:`random_configuration`) with normal velocity and
    acceleration of scales :data:`VELOCITY_SCALE` and :data:`ACCELERATION_SCALE`, and the
    torque ``RNEA(q, v, a)`` (:attr:`State.tau`)."""
    q = random_configuration(robot.model, rng)
    v = VELOCITY_SCALE * rng.normal(size=robot.nv)
    a = ACCELERATION_SCALE * rng.normal(size=robot.nv)
    return State(q, v, a, robot.rnea(q, v, a))


def dof_names(model: pin.Model) -> list[str]:
    """Name of each velocity coordinate: the joint's name, with ``[k]`` for the ``k``-th
    DOF of a multi-DOF joint (a free flyer: ``[0:3]`` linear, ``[3:6]`` angular)."""
    names: list[str] = []
    for j in range(1, model.njoints):
        nv = model.nvs[j]
        names += [model.names[j]] if nv == 1 else [f"{model.names[j]}[{k}]" for k in range(nv)]
    return names


# ============================================================================ rows
def check_rnea_decomposition(robot: MultiBody, states: list[State]) -> CheckResult:
    """Row 1: ``RNEA(q, v, a) = M(q) a + h(q, v)``, ``M`` from CRBA (symmetrised by
    :meth:`MultiBody.mass_matrix`), ``h`` from ``nonLinearEffects``; relative to the largest
    torque [N m or N] (:data:`RTOL_RNEA_CRBA`)."""
    t0 = time.perf_counter()
    got, want = [], []
    for s in states:
        got.append(robot.rnea(s.q, s.v, s.a))
        want.append(robot.mass_matrix(s.q) @ s.a + robot.nonlinear_effects(s.q, s.v))
    return compared(
        robot, "RNEA = M a + h", got, want, RTOL_RNEA_CRBA, "M from CRBA, h from NLE", t0
    )


def check_aba_inverts_rnea(robot: MultiBody, states: list[State]) -> CheckResult:
    """Row 2: ``ABA(q, v, RNEA(q, v, a)) = a``, relative to the largest acceleration
    (:data:`RTOL_ABA_RNEA`)."""
    t0 = time.perf_counter()
    got = [robot.aba(s.q, s.v, robot.rnea(s.q, s.v, s.a)) for s in states]
    return compared(robot, "ABA(RNEA(a)) = a", got, [s.a for s in states], RTOL_ABA_RNEA, "", t0)


def check_mass_matrix_spd(robot: MultiBody, states: list[State]) -> CheckResult:
    """Row 3: ``M(q)`` symmetric positive definite at every state.

    The error is the worst condition number ``lambda_max / lambda_min`` of ``M``
    (``inf`` when ``lambda_min <= 0``, ``M`` is not finite, or ``M`` is not symmetric to
    :data:`RTOL_RNEA_CRBA`), the tolerance ``1 / SPD_MIN_RATIO``. A failing row names the
    joint with the smallest diagonal entry of ``M`` at the worst state: a joint that moves
    no mass has a zero row and column.
    """
    t0 = time.perf_counter()
    names = dof_names(robot.model)
    worst_ratio, worst_k, worst_M, problem = math.inf, 0, np.eye(robot.nv), ""
    for k, s in enumerate(states):
        M = robot.mass_matrix(s.q)
        if not np.all(np.isfinite(M)):
            worst_ratio, worst_k, worst_M, problem = -math.inf, k, M, "M is not finite"
            break
        asym = relative_error(M, M.T)
        if asym > RTOL_RNEA_CRBA:
            worst_ratio, worst_k, worst_M = -math.inf, k, M
            problem = f"M is not symmetric: |M - M^T| / |M| = {asym:.1e}"
            break
        eig = np.linalg.eigvalsh(M)
        ratio = float(eig[0] / eig[-1]) if eig[-1] > 0 else -math.inf
        if ratio < worst_ratio:
            worst_ratio, worst_k, worst_M = ratio, k, M
    error = 1.0 / worst_ratio if worst_ratio > 0 else math.inf
    note = (
        f"lambda_min / lambda_max = {worst_ratio:.2e} at state {worst_k}"
        if not problem
        else f"{problem} at state {worst_k}"
    )
    if error > 1.0 / SPD_MIN_RATIO and not problem:
        i = int(np.argmin(np.diag(worst_M)))
        note += (
            f"; smallest diagonal entry M[{i}, {i}] = {worst_M[i, i]:.2e} at joint "
            f"{names[i]!r} (does it move any mass?)"
        )
    return CheckResult(
        robot.name,
        "M positive definite: cond(M)",
        error,
        1.0 / SPD_MIN_RATIO,
        len(states),
        note,
        time.perf_counter() - t0,
        {"min_eigen_ratio": worst_ratio, "state": worst_k},
    )


def _central_tangent(f: Callable[[Array], Array], model: pin.Model, q: Array, h: float) -> Array:
    """Central differences of ``f`` along ``q (+) h e_i``, one column per tangent direction."""
    cols = []
    for i in range(model.nv):
        e = np.zeros(model.nv)
        e[i] = h
        cols.append((f(pin.integrate(model, q, e)) - f(pin.integrate(model, q, -e))) / (2 * h))
    return np.column_stack(cols)


def _fd_tangent(f: Callable[[Array], Array], model: pin.Model, q: Array) -> Array:
    """Richardson-extrapolated central differences of ``f`` in the tangent space of ``q``,
    ``(4 D(h/2) - D(h)) / 3`` with ``h =`` :data:`FD_STEP_Q`."""
    h = FD_STEP_Q
    return (4.0 * _central_tangent(f, model, q, h / 2) - _central_tangent(f, model, q, h)) / 3.0


def _fd_linear(f: Callable[[Array], Array], x: Array) -> Array:
    """Central differences of ``f`` at ``x`` with :data:`FD_STEP_LINEAR` times
    ``max(1, |x|_inf)``."""
    h = FD_STEP_LINEAR * max(1.0, float(np.max(np.abs(x), initial=0.0)))
    cols = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.column_stack(cols)


def check_derivatives(robot: MultiBody, states: list[State]) -> list[CheckResult]:
    """Row 4: ``pin.computeRNEADerivatives`` (``dtau/dq``, ``dtau/dv``, ``dtau/da = M``) and
    ``pin.computeABADerivatives`` (``dddq/dq``, ``dddq/dv``, ``dddq/dtau = M^-1``) against
    central differences of :meth:`MultiBody.rnea` and :meth:`MultiBody.aba`.

    ``q`` is perturbed in the tangent space, ``q (+) h e_i = pin.integrate(q, h e_i)`` (the
    convention of Pinocchio's derivatives; valid for free flyers and continuous joints,
    ``nq != nv``). Steps and tolerance: :data:`FD_STEP_Q`, :data:`FD_STEP_LINEAR`,
    :data:`RTOL_FD`.
    """
    model = robot.model
    data = model.createData()  # the robot's own data serves its methods
    names = ("dtau/dq", "dtau/dv", "dtau/da", "dddq/dq", "dddq/dv", "dddq/dtau")
    got: list[list[Array]] = [[] for _ in names]
    want: list[list[Array]] = [[] for _ in names]
    t0 = time.perf_counter()
    for s in states:
        for k, (analytic, fd) in enumerate(_derivative_pairs(robot, data, s)):
            got[k].append(fd)
            want[k].append(analytic)
    share = (time.perf_counter() - t0) / len(names)
    out = []
    for n, g, w in zip(names, got, want, strict=True):
        algo = "computeRNEADerivatives" if n.startswith("dtau") else "computeABADerivatives"
        res = compared(robot, f"{n} vs central FD", g, w, RTOL_FD, f"{algo}, q (+) h e_i", 0.0)
        out.append(replace(res, wall_s=share))
    return out


def _derivative_pairs(robot: MultiBody, data: pin.Data, s: State) -> list[tuple[Array, Array]]:
    """(analytic, finite-difference) Jacobians at ``s``, in the order of
    :func:`check_derivatives`'s rows."""
    model = robot.model

    def rnea_q(q: Array) -> Array:
        return robot.rnea(q, s.v, s.a)

    def rnea_v(v: Array) -> Array:
        return robot.rnea(s.q, v, s.a)

    def rnea_a(a: Array) -> Array:
        return robot.rnea(s.q, s.v, a)

    def aba_q(q: Array) -> Array:
        return robot.aba(q, s.v, s.tau)

    def aba_v(v: Array) -> Array:
        return robot.aba(s.q, v, s.tau)

    def aba_tau(tau: Array) -> Array:
        return robot.aba(s.q, s.v, tau)

    analytic = [np.array(x) for x in pin.computeRNEADerivatives(model, data, s.q, s.v, s.a)]
    analytic += [np.array(x) for x in pin.computeABADerivatives(model, data, s.q, s.v, s.tau)]
    fd = [
        _fd_tangent(rnea_q, model, s.q),
        _fd_linear(rnea_v, s.v),
        _fd_linear(rnea_a, s.a),
        _fd_tangent(aba_q, model, s.q),
        _fd_linear(aba_v, s.v),
        _fd_linear(aba_tau, s.tau),
    ]
    return list(zip(analytic, fd, strict=True))


class _SwingError(Exception):
    """A swing that cannot go on (non-finite dynamics, too many steps): a failing row."""


@dataclass(frozen=True)
class Swing:
    """One unactuated swing of row 5."""

    drift: float
    """largest ``|H(t) - H(0)|`` at the segment ends [J]"""
    kinetic: float
    """largest kinetic energy at the segment ends (and at ``t = 0``) [J]"""
    nfev: int
    """right-hand-side evaluations"""
    message: str
    """why the swing failed (the integrator's message, a non-finite energy), else ``""``"""


def swing(robot: MultiBody, q0: Array, v0: Array, duration: float = SWING_TIME) -> Swing:
    """Integrate the unactuated dynamics ``a = ABA(q, v, 0)`` for ``duration`` [s].

    The configuration moves on its manifold: each of :data:`SWING_SEGMENTS` segments
    integrates tangent coordinates ``xi`` with ``q = q_k (+) xi`` from an anchor ``q_k``,

    .. math:: \\dot\\xi = J(\\xi)^{-1} v, \\qquad \\dot v = \\mathrm{ABA}(q, v, 0),

    ``J = pin.dIntegrate(q_k, xi)`` (the velocity of ``q_k (+) xi`` in the tangent space
    at that point), so any high-order integrator keeps its order on free flyers and
    continuous joints; DOP853 at :data:`SWING_RTOL`.
    """
    model, nv = robot.model, robot.nv
    zero = np.zeros(nv)
    h0 = robot.total_energy(q0, v0)
    drift, kinetic = 0.0, robot.kinetic_energy(q0, v0)
    calls = [0]  # right-hand-side evaluations, all segments
    q, v = np.array(q0, float), np.array(v0, float)
    dt = duration / SWING_SEGMENTS
    for _ in range(SWING_SEGMENTS):
        anchor = q

        def rhs(_t: float, y: Array, anchor: Array = anchor) -> Array:
            calls[0] += 1
            if calls[0] > SWING_MAX_CALLS:
                raise _SwingError(f"more than {SWING_MAX_CALLS} ABA calls (stiff dynamics?)")
            xi, vel = y[:nv], y[nv:]
            jac = pin.dIntegrate(model, anchor, xi, pin.ArgumentPosition.ARG1)
            out = np.concatenate(
                [np.linalg.solve(jac, vel), robot.aba(pin.integrate(model, anchor, xi), vel, zero)]
            )
            if not np.all(np.isfinite(out)):
                raise _SwingError("ABA returned a non-finite acceleration")
            return out

        scale = np.concatenate([np.ones(nv), np.full(nv, max(1.0, float(np.max(np.abs(v)))))])
        try:
            sol = solve_ivp(
                rhs,
                (0.0, dt),
                np.concatenate([zero, v]),
                method="DOP853",
                rtol=SWING_RTOL,
                atol=SWING_RTOL * scale,
            )
        except _SwingError as exc:
            return Swing(math.inf, kinetic, calls[0], str(exc))
        if not sol.success:
            return Swing(math.inf, kinetic, calls[0], str(sol.message))
        q, v = pin.integrate(model, anchor, sol.y[:nv, -1]), sol.y[nv:, -1]
        energy = robot.total_energy(q, v)
        if not (math.isfinite(energy) and math.isfinite(h0)):
            return Swing(math.inf, kinetic, calls[0], "the energy is not finite")
        drift = max(drift, abs(energy - h0))
        kinetic = max(kinetic, robot.kinetic_energy(q, v))
    return Swing(drift, kinetic, calls[0], "")


def check_energy(
    robot: MultiBody,
    states: list[State],
    duration: float = SWING_TIME,
) -> CheckResult:
    """Row 5: ``H = T + V`` conserved on unactuated swings (:func:`swing`) from each of
    ``states``; the error is the largest ``|H(t) - H(0)|`` over the largest kinetic energy
    of the same swing (:data:`RTOL_ENERGY`). Gravity acts; a free flyer falls freely, which
    conserves ``H`` as well."""
    t0 = time.perf_counter()
    error, nfev, message = 0.0, 0, ""
    for s in states:
        sw = swing(robot, s.q, s.v, duration)
        nfev += sw.nfev
        if sw.message:
            error, message = math.inf, f"swing failed: {sw.message}"
            break
        error = max(error, sw.drift / max(sw.kinetic, 1e-300))
    note = message or (
        f"DOP853 rtol {SWING_RTOL:.0e} on q = q_k (+) xi, {duration:g} s, tau = 0, "
        f"|H(t) - H(0)| / max T; {nfev} ABA calls"
    )
    return CheckResult(
        robot.name,
        "energy conserved, tau = 0 swing",
        error,
        RTOL_ENERGY,
        len(states),
        note,
        time.perf_counter() - t0,
        {"nfev": nfev},
    )


def _positive_int(value: object, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(f"{what} = {value!r}: give a positive whole number")
    return int(value)


def check_plain_pinocchio(robot: MultiBody, states: list[State]) -> list[CheckResult]:
    """Row 0, for a model built from a URDF: ``M(q)`` and RNEA of rotto's model against
    those of ``pin.buildModelFromXML`` on its URDF text (a free flyer at the root when
    rotto has one, its locked joints reduced by ``pin.buildReducedModel``), at the same
    states. rotto's model must be Pinocchio's: nothing altered."""
    text = getattr(robot, "urdf_text", None)
    if not text:
        return [
            CheckResult(robot.name, qty, math.nan, None, 0, "skipped: not built from a URDF")
            for qty in ("M vs plain Pinocchio", "RNEA vs plain Pinocchio")
        ]
    t0 = time.perf_counter()
    free = robot.model.njoints > 1 and robot.model.joints[1].shortname() == "JointModelFreeFlyer"
    ref = (
        pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
        if free
        else pin.buildModelFromXML(text)
    )
    locked = dict(getattr(robot, "locked", {}) or {})
    if locked:
        q_lock = pin.neutral(ref)
        for name, value in locked.items():
            jm = ref.joints[ref.getJointId(name)]
            q_lock[jm.idx_q : jm.idx_q + jm.nq] = (
                [math.cos(value), math.sin(value)] if jm.nq == 2 else [value]
            )
        ref = pin.buildReducedModel(ref, [ref.getJointId(n) for n in locked], q_lock)
    ref.gravity = robot.model.gravity
    ref.armature = robot.model.armature.copy()
    data = ref.createData()
    M_got, M_want, t_got, t_want = [], [], [], []
    for st in states:
        M_got.append(robot.mass_matrix(st.q))
        upper = np.triu(pin.crba(ref, data, st.q))
        M_want.append(upper + np.triu(upper, 1).T)
        t_got.append(robot.rnea(st.q, st.v, st.a))
        t_want.append(pin.rnea(ref, data, st.q, st.v, st.a))
    note = "pin.buildModelFromXML on the same URDF text" + (
        f", {len(locked)} locked joints reduced" if locked else ""
    )
    wall = time.perf_counter() - t0
    return [
        CheckResult(robot.name, "M vs plain Pinocchio", relative_error(M_got, M_want),
                    RTOL_PLAIN_PINOCCHIO, len(states), note, wall),
        CheckResult(robot.name, "RNEA vs plain Pinocchio", relative_error(t_got, t_want),
                    RTOL_PLAIN_PINOCCHIO, len(states), note, wall),
    ]  # fmt: skip


def run_battery(
    robot: MultiBody,
    states: int = 20,
    seed: int = SEED,
    progress: Progress | None = None,
    *,
    swings: int = SWINGS,
    swing_time: float = SWING_TIME,
    urdf: str | Path | None = None,
    mujoco_model_factory: MujocoFactory | None = None,
) -> list[CheckResult]:
    """Every row of the battery (module docstring) on ``robot``.

    Args:
        robot: any rotto model (``.model``, ``.data``, ``.name`` and the dynamics methods
            of :class:`MultiBody`).
        states: random states per row (rows 1-4, 6).
        seed: seed of ``numpy.random.default_rng``; the same seed gives the same rows.
        progress: ``progress(done, total, what)`` after each row group.
        swings: unactuated swings of row 5 (its states are the first ``swings`` states,
            ``states`` is raised to at least ``swings``).
        swing_time: duration of each swing [s].
        urdf: the URDF the model was built from, for MuJoCo (a :class:`RobotModel` knows
            its own).
        mujoco_model_factory: builds MuJoCo's model instead of :func:`mujoco_from_urdf`.

    Returns:
        The rows, in the order of the module docstring.

    Raises:
        ParameterError: a robot without degrees of freedom, ``states`` or ``swings`` not a
            positive whole number, a ``swing_time`` that is not finite and positive.
    """
    if robot.nv == 0:
        raise ParameterError(f"{robot.name} has no degree of freedom: there is nothing to check")
    n = _positive_int(states, "states")
    n_swings = _positive_int(swings, "swings")
    if not (isinstance(swing_time, int | float) and math.isfinite(swing_time) and swing_time > 0):
        raise ParameterError(f"swing_time = {swing_time!r} s: give a finite positive duration")
    rng = np.random.default_rng(seed)
    sample = [random_state(robot, rng) for _ in range(max(n, n_swings))]
    groups: list[tuple[str, Callable[[], list[CheckResult]]]] = [
        ("plain Pinocchio", lambda: check_plain_pinocchio(robot, sample[:n])),
        ("RNEA = M a + h", lambda: [check_rnea_decomposition(robot, sample[:n])]),
        ("ABA inverts RNEA", lambda: [check_aba_inverts_rnea(robot, sample[:n])]),
        ("M positive definite", lambda: [check_mass_matrix_spd(robot, sample[:n])]),
        ("derivatives vs finite differences", lambda: check_derivatives(robot, sample[:n])),
        ("energy on tau = 0 swings", lambda: [check_energy(robot, sample[:n_swings], swing_time)]),
        ("MuJoCo", lambda: check_mujoco(robot, sample[:n], urdf, mujoco_model_factory)),
    ]
    results: list[CheckResult] = []
    for k, (what, run) in enumerate(groups, 1):
        results += run()
        if progress is not None:
            progress(k, len(groups), f"{robot.name}: {what}")
    return results
