"""Unit-test your own analytic model of a robot against Pinocchio in three lines.

.. code-block:: python

    from rotto_dyn.testing import assert_dynamics_match

    def test_my_model():
        assert_dynamics_match("my_robot.urdf", M=my_M, Cv=my_Cv, g=my_g,
                              joints=["hip", "knee"], states=50, seed=1, rtol=1e-9)

:func:`assert_dynamics_match` draws seeded random states, evaluates Pinocchio's

* mass matrix ``M(q)`` (CRBA, symmetrised) [kg m^2, kg m, kg],
* Coriolis and centrifugal torques ``C(q, v) v = nonLinearEffects(q, v) - g(q)`` [N m or N],
* gravity torques ``g(q) = computeGeneralizedGravity(q) = dV/dq`` [N m or N],

maps them to *your* coordinates and compares them with your functions entry by entry. On a
mismatch it raises :class:`AssertionError` naming the worst entry: the quantity, the
coordinate (or the pair of coordinates, row and column), the state, your value,
Pinocchio's, the relative error and the tolerance. :func:`compare_dynamics` returns the
same comparison as a :class:`DynamicsReport` for use outside pytest.

Your functions (any of them may be omitted; at least one is needed):

* ``M(q) -> (n, n)``, ``Cv(q, v) -> (n,)`` or ``C(q, v) -> (n, n)`` (compared as
  ``C(q, v) v``: the matrix ``C`` is not unique, ``C v`` is), ``g(q) -> (n,)``;
* each a Python callable returning numpy arrays, a ``casadi.Function`` with the same
  inputs, or a pair ``(expression, q)`` / triple ``(expression, q, v)`` of a casadi
  expression and its symbols.

Coordinates. ``joints`` lists the robot's 1-DOF joints your model describes, in your
order (default: all joints, Pinocchio's order). Their coordinates ``theta`` are the joint
angles [rad] or displacements [m] (a continuous joint's angle is ``atan2(sin, cos)`` of
Pinocchio's ``(cos, sin)``). Your coordinates may differ by a linear map

.. math:: q_{user} = S \\theta + offset, \\qquad v_{user} = S \\dot\\theta,

(``S`` square and invertible, default identity), so with ``W = S^{-1}`` the expected
values are ``W^T M W``, ``W^T C v`` and ``W^T g`` (kinetic energy and virtual work are
invariant). Joints not listed are held at their neutral configuration with zero velocity;
a free-flyer base is held at the identity placement, at rest (so a floating-base robot is
compared as the fixed-base robot bolted at its root's origin; list ``joints`` for it).

Errors are relative: ``|yours - Pinocchio's|`` over the largest ``|Pinocchio's|`` of the
same quantity over all states (``1e-9`` means nine digits of the largest entry).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from rotto_dyn.battery import VELOCITY_SCALE, random_configuration
from rotto_dyn.check import SEED
from rotto_dyn.errors import (
    DimensionError,
    ParameterError,
)
from rotto_dyn.multibody import Array, MultiBody

#: default relative tolerance: two exact computations of the same quantity in double
#: precision agree to about 1e-14 of the largest entry (``rotto check`` asserts 1e-9)
RTOL = 1e-9
#: default number of random states
STATES = 20
#: ``S`` whose condition number exceeds this is refused as singular: ``W = S^-1`` would
#: amplify rounding beyond any sensible tolerance
MAX_COND_S = 1e12

UserFunction = Any
"""A Python callable, a ``casadi.Function``, or an ``(expression, *symbols)`` tuple."""


# ============================================================================ the robot
def robot_from_urdf(path: str | Path) -> MultiBody:
    """A robot by name or URDF path (:func:`rotto_dyn.load_robot`), its root link fixed to
    the world: an analytic model is of the joints, the base held.

    Raises:
        UnknownModelError: neither a robot rotto knows nor a URDF file.
        URDFError: the URDF is not usable.
    """
    from rotto_dyn.model import load_robot

    return load_robot(path, base="fixed")


def as_robot(robot: MultiBody | str | Path) -> MultiBody:
    """``robot`` itself if it is a rotto model, else :func:`robot_from_urdf`."""
    if isinstance(robot, MultiBody):
        return robot
    if isinstance(robot, str | Path):
        return robot_from_urdf(robot)
    raise ParameterError(
        f"robot must be a rotto model (MultiBody, RobotModel) or a URDF path, not "
        f"{type(robot).__name__}"
    )


# ============================================================================ the user's model
def _as_callable(f: UserFunction, arity: int, what: str) -> Callable[..., Array]:
    """Your function as a numpy callable of ``arity`` arguments (``q`` or ``q, v``)."""
    import casadi as ca

    signature = "(q)" if arity == 1 else "(q, v)"
    if isinstance(f, ca.Function):
        if f.n_in() != arity or f.n_out() != 1:
            raise ParameterError(
                f"{what}: the casadi.Function takes {f.n_in()} inputs and gives {f.n_out()} "
                f"outputs; {what}{signature} needs {arity} inputs and one output"
            )
        return lambda *args: np.array(f(*args), dtype=float)
    if isinstance(f, tuple):
        expr, *symbols = f
        form = "(expression, q)" if arity == 1 else "(expression, q, v)"
        if len(symbols) != arity or not all(isinstance(s, ca.SX | ca.MX) for s in symbols):
            raise ParameterError(f"{what}: give {form} with casadi symbols for {what}{signature}")
        try:
            fun = ca.Function(what, symbols, [expr])
        except RuntimeError as exc:
            raise ParameterError(
                f"{what}: casadi cannot make a function of {form}: does the expression use "
                f"symbols other than those? ({str(exc).splitlines()[0]})"
            ) from None
        return lambda *args: np.array(fun(*args), dtype=float)
    if callable(f):
        return lambda *args: np.asarray(f(*args), dtype=float)
    raise ParameterError(
        f"{what} must be a callable {what}{signature}, a casadi.Function or a "
        f"(casadi expression, symbols...) tuple, not {type(f).__name__}"
    )


# ============================================================================ results
@dataclass(frozen=True)
class Mismatch:
    """The worst entry of one quantity over all states."""

    quantity: str
    """``M``, ``C v`` or ``g``"""
    row: str
    """your coordinate of the row (a joint's name when it is one)"""
    column: str | None
    """your coordinate of the column (``M`` only)"""
    state: int
    """index of the random state (0-based)"""
    q: Array
    """your configuration at that state [rad or m]"""
    v: Array
    """your velocity at that state [rad/s or m/s]"""
    yours: float
    """your value"""
    pinocchio: float
    """Pinocchio's value mapped to your coordinates"""
    error: float
    """``|yours - pinocchio|`` over :attr:`scale`"""
    scale: float
    """the largest ``|Pinocchio's value|`` of the quantity over all states"""
    tolerance: float

    @property
    def passed(self) -> bool:
        return self.error <= self.tolerance

    @property
    def entry(self) -> str:
        return (
            f"{self.quantity}[{self.row}]"
            if self.column is None
            else f"{self.quantity}[{self.row}, {self.column}]"
        )

    def describe(self) -> str:
        state = f"q = {np.array2string(self.q, precision=6)}"
        if self.quantity == "C v":
            state += f", v = {np.array2string(self.v, precision=6)}"
        verdict = "<=" if self.passed else ">"
        return (
            f"{self.entry} (row {self.row!r}"
            + ("" if self.column is None else f", column {self.column!r}")
            + f") at state {self.state} ({state}): yours {self.yours:.12g}, Pinocchio's "
            f"{self.pinocchio:.12g}, relative error {self.error:.3e} {verdict} tolerance "
            f"{self.tolerance:.1e} (relative to the largest |{self.quantity}| = "
            f"{self.scale:.6g})"
        )


@dataclass(frozen=True)
class DynamicsReport:
    """The comparison of an analytic model with Pinocchio (:func:`compare_dynamics`)."""

    model: str
    coordinates: list[str]
    """your coordinates' names, in your order"""
    states: int
    seed: int
    rtol: float
    worst: list[Mismatch]
    """the worst entry of each quantity compared, in the order M, C v, g"""
    notes: list[str] = field(default_factory=list)
    """how the states were drawn and the coordinates mapped"""

    @property
    def passed(self) -> bool:
        return all(m.passed for m in self.worst)

    @property
    def converged(self) -> bool:
        """The result convention's flag: the same as :attr:`passed`."""
        return self.passed

    @property
    def worst_entry(self) -> Mismatch:
        """The entry furthest beyond (or closest to) its tolerance."""
        return max(self.worst, key=lambda m: m.error / m.tolerance)

    @property
    def message(self) -> str:
        head = (
            f"{self.model}: your analytic model "
            + ("matches" if self.passed else "does NOT match")
            + f" Pinocchio over {self.states} random states (seed {self.seed}); coordinates "
            f"{self.coordinates}."
        )
        lines = [head, f"Worst entry: {self.worst_entry.describe()}"]
        lines += [
            f"  {m.quantity}: worst {m.entry} at state {m.state}, relative error "
            f"{m.error:.2e} ({'ok' if m.passed else 'FAIL'})"
            for m in self.worst
        ]
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


# ============================================================================ the comparison
@dataclass(frozen=True)
class _Coordinates:
    """Your coordinates on the robot: compared joints, map and names."""

    joints: list[str]
    iq: list[int]
    iv: list[int]
    nq: list[int]
    S: Array
    offset: Array
    W: Array
    names: list[str]


def _coordinates(
    robot: MultiBody,
    joints: Sequence[str] | None,
    S: Array | None,
    offset: Array | None,
    coordinate_names: Sequence[str] | None,
) -> _Coordinates:
    model = robot.model
    if joints is None:
        multi = [n for n in robot.joint_names if model.joints[model.getJointId(n)].nv != 1]
        if multi:
            raise ParameterError(
                f"{robot.name} has the multi-DOF joint(s) {multi} (a free-flyer base?): "
                "list the 1-DOF joints your model describes, joints=[...]; a free flyer is "
                "then held at the identity placement, at rest"
            )
        joints = list(robot.joint_names)
    joints = list(joints)
    if not joints:
        raise ParameterError(f"joints is empty: list the joints of {robot.name} to compare")
    if len(set(joints)) != len(joints):
        raise ParameterError(f"joints {joints} lists a joint twice")
    iq, iv, nq = [], [], []
    for name in joints:
        j = robot.joint_id(name)  # UnknownJointError with the list of joints
        jm = model.joints[j]
        if jm.nv != 1:
            raise ParameterError(
                f"joint {name!r} ({jm.shortname()}) has {jm.nv} DOF: only 1-DOF joints "
                "(revolute, continuous, prismatic) can be compared; leave it out of joints "
                "to hold it at its neutral configuration"
            )
        iq.append(jm.idx_q)
        iv.append(jm.idx_v)
        nq.append(jm.nq)
    n = len(joints)
    S_ = np.eye(n) if S is None else np.asarray(S, dtype=float)
    if S_.shape != (n, n) or not np.all(np.isfinite(S_)):
        raise DimensionError(
            f"S has shape {S_.shape}; your coordinates q_user = S q + offset need a finite "
            f"square ({n}, {n}) S for the joints {joints}"
        )
    if np.linalg.cond(S_) > MAX_COND_S:
        raise ParameterError(
            "S is singular: your coordinates must determine the joint coordinates "
            "(q = S^-1 (q_user - offset)); check S's rows"
        )
    off = np.zeros(n) if offset is None else np.asarray(offset, dtype=float)
    if off.shape != (n,) or not np.all(np.isfinite(off)):
        raise DimensionError(f"offset has shape {off.shape}, expected finite ({n},)")
    if coordinate_names is not None:
        names = list(coordinate_names)
        if len(names) != n:
            raise DimensionError(f"coordinate_names has {len(names)} names, expected {n}")
    else:
        names = []
        for i in range(n):
            nonzero = np.flatnonzero(S_[i])
            names.append(joints[int(nonzero[0])] if nonzero.size == 1 else f"q_user[{i}]")
    return _Coordinates(joints, iq, iv, nq, S_, off, np.linalg.inv(S_), names)


def _worst(
    quantity: str,
    yours: list[Array],
    theirs: list[Array],
    coords: _Coordinates,
    q_user: list[Array],
    v_user: list[Array],
    rtol: float,
) -> Mismatch:
    got, want = np.array(yours), np.array(theirs)  # (states, n) or (states, n, n)
    scale = max(float(np.max(np.abs(want))), 1e-300)
    diff = np.abs(got - want)
    err = np.where(np.isfinite(diff), diff / scale, math.inf)
    k, *index = (int(i) for i in np.unravel_index(int(np.argmax(err)), err.shape))
    return Mismatch(
        quantity,
        coords.names[index[0]],
        coords.names[index[1]] if len(index) == 2 else None,
        k,
        q_user[k],
        v_user[k],
        float(got[(k, *index)]),
        float(want[(k, *index)]),
        float(err[(k, *index)]),
        scale,
        rtol,
    )


def _fit(value: Array, shape: tuple[int, ...], what: str, names: list[str]) -> Array:
    """Your function's result in ``shape``: ``(n, 1)`` and ``(1, n)`` (casadi's columns) and
    a scalar for ``n = 1`` are accepted as they are unambiguous."""
    if value.shape == shape:
        return value
    if value.size == math.prod(shape) and value.squeeze().shape == np.empty(shape).squeeze().shape:
        return value.reshape(shape)
    raise DimensionError(
        f"your {what} returned shape {value.shape}; expected {shape} for the coordinates {names}"
    )


Evaluate = Callable[[Array, Array], Array]


def _user_checks(
    M: UserFunction | None,
    Cv: UserFunction | None,
    C: UserFunction | None,
    g: UserFunction | None,
    n: int,
    names: list[str],
) -> list[tuple[str, Evaluate]]:
    """(quantity, your value at ``(q_user, v_user)``) for each function given."""
    checks: list[tuple[str, Evaluate]] = []
    if M is not None:
        f_M = _as_callable(M, 1, "M")

        def mass(q: Array, _v: Array) -> Array:
            return _fit(f_M(q), (n, n), "M(q)", names)

        checks.append(("M", mass))
    if Cv is not None:
        f_Cv = _as_callable(Cv, 2, "Cv")

        def coriolis(q: Array, v: Array) -> Array:
            return _fit(f_Cv(q, v), (n,), "Cv(q, v)", names)

        checks.append(("C v", coriolis))
    elif C is not None:
        f_C = _as_callable(C, 2, "C")

        def coriolis_matrix(q: Array, v: Array) -> Array:
            return _fit(f_C(q, v), (n, n), "C(q, v)", names) @ v

        checks.append(("C v", coriolis_matrix))
    if g is not None:
        f_g = _as_callable(g, 1, "g")

        def gravity(q: Array, _v: Array) -> Array:
            return _fit(f_g(q), (n,), "g(q)", names)

        checks.append(("g", gravity))
    return checks


def _draw(
    model: pin.Model, coords: _Coordinates, rng: np.random.Generator
) -> tuple[Array, Array, Array, Array]:
    """A random state: Pinocchio's ``q`` and ``v`` (joints not compared at neutral, at rest)
    and the joint coordinates ``theta``, ``theta_dot`` in your joint order."""
    drawn = random_configuration(model, rng)
    q = pin.neutral(model)
    n = len(coords.joints)
    theta = np.empty(n)
    for i, (iq, nq) in enumerate(zip(coords.iq, coords.nq, strict=True)):
        q[iq : iq + nq] = drawn[iq : iq + nq]
        theta[i] = math.atan2(q[iq + 1], q[iq]) if nq == 2 else q[iq]
    theta_dot = VELOCITY_SCALE * rng.normal(size=n)
    v = np.zeros(model.nv)
    v[coords.iv] = theta_dot
    return q, v, theta, theta_dot


def _pinocchio_values(
    model: pin.Model, data: pin.Data, q: Array, v: Array, coords: _Coordinates
) -> dict[str, Array]:
    """Pinocchio's ``M``, ``C v`` and ``g`` mapped to your coordinates (``W^T ... W``)."""
    W, iv = coords.W, coords.iv
    full = pin.crba(model, data, q)
    full = np.triu(full) + np.triu(full, 1).T
    gravity = np.array(pin.computeGeneralizedGravity(model, data, q))
    cv = pin.nonLinearEffects(model, data, q, v) - gravity
    return {
        "M": W.T @ full[np.ix_(iv, iv)] @ W,
        "C v": W.T @ cv[iv],
        "g": W.T @ gravity[iv],
    }


def compare_dynamics(
    robot: MultiBody | str | Path,
    *,
    M: UserFunction | None = None,
    Cv: UserFunction | None = None,
    C: UserFunction | None = None,
    g: UserFunction | None = None,
    joints: Sequence[str] | None = None,
    S: Array | None = None,
    offset: Array | None = None,
    coordinate_names: Sequence[str] | None = None,
    states: int = STATES,
    seed: int = SEED,
    rtol: float = RTOL,
) -> DynamicsReport:
    """Compare your analytic ``M``, ``C v`` and ``g`` with Pinocchio's (module docstring).

    Args:
        robot: a rotto model (:class:`MultiBody`, ``RobotModel``, a stance model) or the path
            of a URDF (:func:`robot_from_urdf`: fixed base).
        M: your mass matrix ``M(q)`` [kg m^2, kg m, kg].
        Cv: your Coriolis and centrifugal torques ``C(q, v) v`` [N m or N].
        C: your Coriolis matrix ``C(q, v)``, compared as ``C(q, v) v`` (give ``Cv`` or ``C``).
        g: your gravity torques ``g(q) = dV/dq`` [N m or N].
        joints: the 1-DOF joints your coordinates describe, in your order (default: every
            joint of a robot whose joints are all 1-DOF).
        S: ``q_user = S theta + offset`` (square, invertible; default identity).
        offset: see ``S`` [rad or m] (default zero).
        coordinate_names: names of your coordinates for the messages (default: the joint's
            name where a row of ``S`` has one nonzero entry, else ``q_user[i]``).
        states: random states; joint coordinates uniform within finite joint limits, else
            in ``[-pi, pi]``; velocities normal with ``VELOCITY_SCALE`` (rad/s or m/s).
        seed: seed of ``numpy.random.default_rng``.
        rtol: tolerance on the relative error of every entry.

    Returns:
        The report; :attr:`DynamicsReport.passed` says whether every entry is within ``rtol``.

    Raises:
        ParameterError: no function given, both ``Cv`` and ``C``, a function of the wrong
            kind, bad ``joints``, a singular ``S``, non-positive ``states`` or ``rtol``.
        UnknownJointError: a joint the robot does not have.
        DimensionError: ``S``, ``offset`` or a function's result of the wrong shape.
    """
    body = as_robot(robot)
    _check_request(M, Cv, C, g, states, rtol)
    coords = _coordinates(body, joints, S, offset, coordinate_names)
    checks = _user_checks(M, Cv, C, g, len(coords.joints), coords.names)
    yours, theirs, q_users, v_users = _sample(body, coords, checks, int(states), seed)
    worst = [_worst(k, yours[k], theirs[k], coords, q_users, v_users, float(rtol)) for k in yours]
    return DynamicsReport(
        body.name,
        coords.names,
        int(states),
        int(seed),
        float(rtol),
        worst,
        _notes(body, coords, C is not None),
    )


def _check_request(
    M: UserFunction | None,
    Cv: UserFunction | None,
    C: UserFunction | None,
    g: UserFunction | None,
    states: int,
    rtol: float,
) -> None:
    """Raise :class:`ParameterError` unless :func:`compare_dynamics` was given something to
    compare, not both ``Cv`` and ``C``, a positive whole number of states and a finite
    positive tolerance."""
    if M is None and Cv is None and C is None and g is None:
        raise ParameterError("give at least one of M=, Cv= (or C=), g= to compare")
    if Cv is not None and C is not None:
        raise ParameterError("give Cv= (the vector C(q, v) v) or C= (the matrix), not both")
    if isinstance(states, bool) or not isinstance(states, int | np.integer) or states < 1:
        raise ParameterError(f"states = {states!r}: give a positive whole number")
    if not (isinstance(rtol, int | float) and math.isfinite(rtol) and rtol > 0):
        raise ParameterError(f"rtol = {rtol!r}: give a finite positive tolerance")


def _sample(
    body: MultiBody,
    coords: _Coordinates,
    checks: list[tuple[str, Evaluate]],
    states: int,
    seed: int,
) -> tuple[dict[str, list[Array]], dict[str, list[Array]], list[Array], list[Array]]:
    """Your values and Pinocchio's of each quantity at ``states`` random states (seeded), and
    those states ``q_user``, ``v_user`` in your coordinates."""
    model, data = body.model, body.model.createData()
    rng = np.random.default_rng(seed)
    yours: dict[str, list[Array]] = {quantity: [] for quantity, _ in checks}
    theirs: dict[str, list[Array]] = {quantity: [] for quantity, _ in checks}
    q_users, v_users = [], []
    for _ in range(states):
        q, v, theta, theta_dot = _draw(model, coords, rng)
        q_user, v_user = coords.S @ theta + coords.offset, coords.S @ theta_dot
        q_users.append(q_user)
        v_users.append(v_user)
        pinocchio = _pinocchio_values(model, data, q, v, coords)
        for quantity, evaluate in checks:
            yours[quantity].append(evaluate(q_user, v_user))
            theirs[quantity].append(pinocchio[quantity])
    return yours, theirs, q_users, v_users


def _notes(body: MultiBody, coords: _Coordinates, matrix_C: bool) -> list[str]:
    """What the report should say of how the comparison was made."""
    notes = []
    held = [name for name in body.joint_names if name not in coords.joints]
    if held:
        notes.append(
            f"held at their neutral configuration (a free flyer: the identity placement), "
            f"at rest: {held}"
        )
    n = len(coords.joints)
    if not np.array_equal(coords.S, np.eye(n)) or np.any(coords.offset):
        notes.append("your coordinates q_user = S q + offset; Pinocchio's values mapped by W^T")
    if matrix_C:
        notes.append("C compared as C(q, v) v (the matrix C is not unique)")
    return notes


def assert_dynamics_match(
    robot: MultiBody | str | Path,
    *,
    M: UserFunction | None = None,
    Cv: UserFunction | None = None,
    C: UserFunction | None = None,
    g: UserFunction | None = None,
    joints: Sequence[str] | None = None,
    S: Array | None = None,
    offset: Array | None = None,
    coordinate_names: Sequence[str] | None = None,
    states: int = STATES,
    seed: int = SEED,
    rtol: float = RTOL,
) -> DynamicsReport:
    """:func:`compare_dynamics`, raising :class:`AssertionError` with the report's message
    (the worst entry first) when any entry exceeds ``rtol``; the report otherwise.

    Raises:
        AssertionError: your model disagrees with Pinocchio.
        RottoError: bad input (see :func:`compare_dynamics`).
    """
    report = compare_dynamics(
        robot,
        M=M,
        Cv=Cv,
        C=C,
        g=g,
        joints=joints,
        S=S,
        offset=offset,
        coordinate_names=coordinate_names,
        states=states,
        seed=seed,
        rtol=rtol,
    )
    if not report.passed:
        raise AssertionError(report.message)
    return report


__all__ = [
    "DynamicsReport",
    "Mismatch",
    "as_robot",
    "assert_dynamics_match",
    "compare_dynamics",
    "robot_from_urdf",
]
