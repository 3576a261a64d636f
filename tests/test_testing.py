"""Testing an analytic model against Pinocchio (:mod:`rotto_dyn.testing`) and its pytest
plugin (:mod:`rotto_dyn.pytest_plugin`): the thesis's analytic references pass through the
API with their coordinate maps; one wrong term fails with a message naming its entry; casadi
expressions work; the plugin's fixtures pass and fail a user's test file."""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import TypedDict

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn.check import RTOL_DYNAMICS, Pairing, pairings
from rotto_dyn.check import SEED as CHECK_SEED
from rotto_dyn.errors import (
    DimensionError,
    ParameterError,
    UnknownJointError,
    UnknownModelError,
)
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.params import gravity, urdf_dir
from rotto_dyn.testing import STATES, assert_dynamics_match, compare_dynamics

pytest_plugins = ["pytester"]

BIPED = Path(__file__).parent / "fixtures" / "continuous_biped.urdf"
#: random states per comparison
N_STATES = 30
SEED = 1


def pairing(name: str) -> Pairing:
    """``rotto check``'s pairing of a bundled model with its analytic reference."""
    return next(p for p in pairings() if p.name == name)


class Reference(TypedDict):
    M: Callable[[Array], Array]
    Cv: Callable[[Array, Array], Array]
    g: Callable[[Array], Array]


def reference_functions(pair: Pairing) -> Reference:
    """The analytic reference's ``M``, ``C v`` and ``g`` as plain callables."""
    ref = pair.ref
    return Reference(
        M=ref.mass_matrix,
        Cv=lambda q, v: ref.bias(q, v) - ref.gravity(q),
        g=ref.gravity,
    )


# ------------------------------------------------------------------ correct models pass
@pytest.mark.parametrize(
    "name",
    ["double_pendulum", "frontal (right stance)", "five_link (left stance)"],
)
def test_the_thesis_references_match_through_the_api(name: str) -> None:
    """The double pendulum (identity map), the frontal mechanism (``alpha = body_roll +
    gamma1``: an offset) and the five-link biped (absolute link angles: a full ``S``)."""
    pair = pairing(name)
    report = assert_dynamics_match(
        pair.body,
        **reference_functions(pair),
        S=pair.S,
        offset=pair.offset,
        states=N_STATES,
        seed=SEED,
        rtol=RTOL_DYNAMICS,
    )
    assert report.passed and report.states == N_STATES
    assert [m.quantity for m in report.worst] == ["M", "C v", "g"]
    assert max(m.error for m in report.worst) < RTOL_DYNAMICS


def test_a_coriolis_matrix_is_compared_through_c_v() -> None:
    """The double pendulum's ``C(q, v)`` written as a matrix (one of its valid
    factorisations), with ``s = a12 sin(alpha + eps)``."""
    pair = pairing("double_pendulum")
    ref = pair.ref

    def C(q: Array, v: Array) -> Array:
        s = ref.a12 * math.sin(q[1] + ref.eps)  # type: ignore[attr-defined]
        return np.array([[-s * v[1], -s * (v[0] + v[1])], [s * v[0], 0.0]])

    report = assert_dynamics_match(pair.body, C=C, states=N_STATES, seed=SEED)
    assert any("C(q, v) v" in n for n in report.notes)
    wrong = compare_dynamics(pair.body, C=lambda q, v: C(q, v).T, states=N_STATES, seed=SEED)
    assert not wrong.passed and wrong.worst[0].quantity == "C v"


def test_joint_names_in_your_order_build_the_permutation() -> None:
    """``joints=["joint_B", "joint_O"]``: the user's coordinates are the reversed joints.
    The reference reordered matches; the reference left in Pinocchio's order does not."""
    pair = pairing("double_pendulum")
    f = reference_functions(pair)
    P = np.array([[0.0, 1.0], [1.0, 0.0]])
    report = assert_dynamics_match(
        pair.body,
        M=lambda q: P @ f["M"](P @ q) @ P,
        Cv=lambda q, v: P @ f["Cv"](P @ q, P @ v),
        g=lambda q: P @ f["g"](P @ q),
        joints=["joint_B", "joint_O"],
        states=N_STATES,
    )
    assert report.coordinates == ["joint_B", "joint_O"]
    with pytest.raises(AssertionError, match=r"joint_B|joint_O"):
        assert_dynamics_match(pair.body, M=f["M"], joints=["joint_B", "joint_O"])


def test_a_floating_base_robot_is_compared_with_its_base_held_at_identity() -> None:
    """The continuous biped on a free flyer against the same URDF parsed as a fixed-base
    model (the "analytic" side), joints in a shuffled order, continuous hips as angles."""
    floating = MultiBody(pin.buildModelFromUrdf(str(BIPED), pin.JointModelFreeFlyer()), "ff")
    fixed = pin.buildModelFromUrdf(str(BIPED))
    data = fixed.createData()
    order = ["right_knee", "left_hip", "right_ankle", "right_hip", "left_ankle", "left_knee"]
    idx = [fixed.idx_vs[fixed.getJointId(n)] for n in order]

    def q_of(theta: Array) -> Array:
        q = pin.neutral(fixed)
        for name, value in zip(order, theta, strict=True):
            jm = fixed.joints[fixed.getJointId(name)]
            q[jm.idx_q : jm.idx_q + jm.nq] = (
                (math.cos(value), math.sin(value)) if jm.nq == 2 else value
            )
        return q

    def v_of(theta_dot: Array) -> Array:
        v = np.zeros(fixed.nv)
        v[idx] = theta_dot
        return v

    def M(theta: Array) -> Array:
        full = pin.crba(fixed, data, q_of(theta))
        return (np.triu(full) + np.triu(full, 1).T)[np.ix_(idx, idx)]

    def Cv(theta: Array, theta_dot: Array) -> Array:
        q = q_of(theta)
        h = pin.nonLinearEffects(fixed, data, q, v_of(theta_dot))
        return (h - pin.computeGeneralizedGravity(fixed, data, q))[idx]

    def g(theta: Array) -> Array:
        return pin.computeGeneralizedGravity(fixed, data, q_of(theta))[idx]

    report = assert_dynamics_match(floating, M=M, Cv=Cv, g=g, joints=order, states=10)
    assert any("root_joint" in n and "identity" in n for n in report.notes)
    with pytest.raises(ParameterError, match=r"joints=\[\.\.\.\]"):
        compare_dynamics(floating, M=M)


# ------------------------------------------------------------------ wrong models fail
def test_one_flipped_mass_matrix_entry_is_named() -> None:
    """Mutation: the sign of the double pendulum's ``M[0, 1]`` flipped (the coupling term
    ``a22 + a12 cos(alpha)`` of (3.5) negated above the diagonal only)."""
    pair = pairing("double_pendulum")
    f = reference_functions(pair)

    def wrong_M(q: Array) -> Array:
        M = np.array(f["M"](q))
        M[0, 1] = -M[0, 1]
        return M

    with pytest.raises(AssertionError) as info:
        assert_dynamics_match(pair.body, M=wrong_M, Cv=f["Cv"], g=f["g"], states=N_STATES)
    message = str(info.value)
    assert "does NOT match" in message
    assert "Worst entry: M[joint_O, joint_B] (row 'joint_O', column 'joint_B')" in message
    for part in ("at state ", "yours ", "Pinocchio's ", "relative error ", "tolerance 1.0e-09"):
        assert part in message
    assert "C v: worst" in message and "(ok)" in message  # the other quantities hold


def test_a_dropped_gravity_term_is_named() -> None:
    """Mutation: the gravity torque of the second joint dropped (``g[1] = 0``)."""
    pair = pairing("double_pendulum")
    f = reference_functions(pair)

    def wrong_g(q: Array) -> Array:
        return np.array([f["g"](q)[0], 0.0])

    report = compare_dynamics(pair.body, M=f["M"], g=wrong_g, states=N_STATES)
    assert not report.passed
    worst = report.worst_entry
    assert (worst.quantity, worst.row, worst.column) == ("g", "joint_B", None)
    assert worst.yours == 0.0 and abs(worst.pinocchio) > 0.1
    assert worst.error == pytest.approx(abs(worst.pinocchio) / worst.scale)
    with pytest.raises(AssertionError, match=r"Worst entry: g\[joint_B\]"):
        assert_dynamics_match(pair.body, M=f["M"], g=wrong_g, states=N_STATES)


def test_a_forgotten_offset_fails() -> None:
    """Mutation: the frontal mechanism compared without ``alpha = body_roll + gamma1``."""
    pair = pairing("frontal (right stance)")
    report = compare_dynamics(pair.body, **reference_functions(pair), S=pair.S)
    assert not report.passed


# ------------------------------------------------------------------ casadi
def pendulum_urdf(tmp_path: Path, mass: float, length: float, inertia: float) -> Path:
    """A simple pendulum: a continuous joint about +y at the origin, the bob's centre of
    mass ``length`` below it, ``inertia`` [kg m^2] about the bob's centre of mass."""
    path = tmp_path / "pendulum.urdf"
    path.write_text(
        textwrap.dedent(
            f"""\
            <robot name="pendulum">
              <link name="base"/>
              <link name="bob">
                <inertial>
                  <origin xyz="0 0 {-length}"/>
                  <mass value="{mass}"/>
                  <inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia}"
                           ixy="0" ixz="0" iyz="0"/>
                </inertial>
              </link>
              <joint name="hinge" type="continuous">
                <parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>
              </joint>
            </robot>
            """
        )
    )
    return path


def test_a_casadi_pendulum_passes_and_a_wrong_one_fails(tmp_path: Path) -> None:
    """``M = I + m l^2`` and ``g = m g0 l sin(theta)`` (a rotation about +y moves the bob
    to -x and up) as casadi expressions and a ``casadi.Function``; the URDF given as a
    path. Mutation: ``cos`` for ``sin`` in the gravity torque."""
    m, length, inertia = 1.3, 0.7, 0.02
    path = pendulum_urdf(tmp_path, m, length, inertia)
    q = ca.SX.sym("q", 1)
    v = ca.SX.sym("v", 1)
    M = (ca.reshape(inertia + m * length**2 + 0 * q, 1, 1), q)
    Cv = (ca.SX.zeros(1), q, v)
    g = ca.Function("g", [q], [m * gravity() * length * ca.sin(q)])
    report = assert_dynamics_match(str(path), M=M, Cv=Cv, g=g, states=N_STATES)
    assert report.model == "pendulum" and report.coordinates == ["hinge"]
    bad = ca.Function("g", [q], [m * gravity() * length * ca.cos(q)])
    with pytest.raises(AssertionError, match=r"Worst entry: g\[hinge\]"):
        assert_dynamics_match(path, M=M, g=bad, states=N_STATES)


# ------------------------------------------------------------------ bad input
def test_bad_input_says_what_to_do(tmp_path: Path) -> None:
    pair = pairing("double_pendulum")
    body, f = pair.body, reference_functions(pair)
    with pytest.raises(ParameterError, match="at least one of"):
        compare_dynamics(body)
    with pytest.raises(ParameterError, match="not both"):
        compare_dynamics(body, Cv=f["Cv"], C=f["Cv"])
    with pytest.raises(ParameterError, match="joints is empty"):
        compare_dynamics(body, M=f["M"], joints=[])
    with pytest.raises(ParameterError, match="twice"):
        compare_dynamics(body, M=f["M"], joints=["joint_O", "joint_O"])
    with pytest.raises(UnknownJointError, match="knee"):
        compare_dynamics(body, M=f["M"], joints=["knee"])
    with pytest.raises(ParameterError, match="singular"):
        compare_dynamics(body, M=f["M"], S=np.ones((2, 2)))
    with pytest.raises(DimensionError, match=r"\(2, 2\)"):
        compare_dynamics(body, M=f["M"], S=np.eye(3))
    with pytest.raises(DimensionError, match=r"returned shape \(3,\)"):
        compare_dynamics(body, g=lambda q: np.zeros(3))
    with pytest.raises(ParameterError, match="casadi.Function takes 1 inputs"):
        x = ca.SX.sym("x", 2)
        compare_dynamics(body, Cv=ca.Function("f", [x], [x]))
    with pytest.raises(ParameterError, match="symbols other than"):
        y, z = ca.SX.sym("y"), ca.SX.sym("z")
        compare_dynamics(body, g=(y * z, y))
    with pytest.raises(ParameterError, match=r"give \(expression, q, v\)"):
        compare_dynamics(body, Cv=(ca.SX.sym("y"),))
    with pytest.raises(ParameterError, match="must be a callable"):
        compare_dynamics(body, M=np.eye(2))
    with pytest.raises(ParameterError, match="states = 0"):
        compare_dynamics(body, M=f["M"], states=0)
    with pytest.raises(ParameterError, match="rtol"):
        compare_dynamics(body, M=f["M"], rtol=-1.0)
    with pytest.raises(UnknownModelError, match="not an existing URDF or spec file"):
        compare_dynamics(tmp_path / "missing.urdf", M=f["M"])


# ------------------------------------------------------------------ the pytest plugin
USER_TESTS = f"""
import numpy as np
from rotto_dyn.analytic import TwoLinkPendulum

URDF = {str(urdf_dir() / "double_pendulum.urdf")!r}
REF = TwoLinkPendulum.double_pendulum()


def cv(q, v):
    return REF.bias(q, v) - REF.gravity(q)


def test_right(rotto_robot, dynamics_match, request):
    robot = rotto_robot(URDF)
    assert rotto_robot(URDF) is robot  # parsed once
    report = dynamics_match(robot, M=REF.mass_matrix, Cv=cv, g=REF.gravity)
    assert report.states == request.config.getoption("--rotto-states")


def test_wrong(dynamics_match):
    dynamics_match(URDF, M=lambda q: 2.0 * REF.mass_matrix(q), g=REF.gravity)
"""


def test_the_plugin_passes_a_right_model_and_fails_a_wrong_one(
    pytester: pytest.Pytester,
) -> None:
    """A user's conftest enables the plugin; a right model passes, a mass matrix doubled
    fails with the worst entry named; ``--rotto-states`` and ``--rotto-seed`` reach it."""
    pytester.makeconftest('pytest_plugins = ["rotto_dyn.pytest_plugin"]')
    pytester.makepyfile(test_user=USER_TESTS)
    options = ("--rotto-states", "7", "--rotto-seed", "5", "-p", "no:cacheprovider")
    result = pytester.runpytest_inprocess(*options)
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(
        [
            "*AssertionError: double_pendulum: your analytic model does NOT match Pinocchio"
            " over 7 random states (seed 5)*",
            "*Worst entry: M[[]joint_O, joint_O[]]*",
        ]
    )
    default = pytester.runpytest_inprocess("-p", "no:cacheprovider")
    default.assert_outcomes(passed=1, failed=1)
    default.stdout.fnmatch_lines([f"*over {STATES} random states (seed {CHECK_SEED})*"])
