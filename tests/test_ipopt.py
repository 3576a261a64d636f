"""Collocation + IPOPT (``ballistic.ipopt``): callback derivatives, the ballistic 2 degree
five-link step against the LM multiple-shooting reference, and a step that the clearance
constraint makes non-ballistic."""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np
import pytest
from conftest import model

from ballistic.errors import ProblemError
from ballistic.flow import ZeroTorqueFlow
from ballistic.ipopt import AbaCallback, FootHeightCallback, IpoptSettings, solve_ipopt
from ballistic.linear import LinearisedModel
from ballistic.problem import BVPResult, LinearCondition, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.stance import StanceModel

#: central-difference step [rad, rad/s, N m] and the relative agreement it allows
FD_STEP = 1e-6
FD_RTOL = 1e-6
#: at a ballistic optimum tau is zero to IPOPT's tolerance (the discretised problem has a
#: zero-torque solution: n free velocities for n end conditions), not to the collocation
#: error; measured 1e-11 .. 4e-11 N m for N = 20 .. 80
TAU_ZERO = 1e-8
#: |v0 - v0_LM| [rad/s] of Hermite-Simpson at N = 40 (measured 1.6e-5)
V0_TOL_N40 = 1e-4
#: error ratio per doubling of N: 16 for O(h^4) (Hermite-Simpson), 4 for O(h^2) (trapezoid)
HS_RATIO, TRAPEZOID_RATIO = 10.0, 3.0
#: clearance asked above the ballistic swing foot's lowest point in the window [m]
EXTRA_CLEARANCE = 5e-3
#: IPOPT's tolerance on the clearance constraint [m]
CLEARANCE_SLACK = 1e-8


def stance() -> StanceModel:
    return model("five_link").stance("left")


@cache
def step_2deg() -> tuple[StepProblem, BVPResult]:
    """The 2 degree five-link step and its LM multiple-shooting solution (ballistic)."""
    st = stance()
    a = np.radians(2.0)
    q0 = np.array([-a, 0.0, a, a, 0.0])
    p = StepProblem(st, q0, leg_swapped(st, q0), 0.5)
    v0 = LinearisedModel(st).initial_velocity(p.q0, p.qT, p.T)
    ref = solve_lm(p, p.pack(v0), ShootingSettings(segments=4))
    assert ref.converged
    return p, ref


def relative_error(A: np.ndarray, B: np.ndarray) -> float:
    return float(np.abs(A - B).max() / np.abs(B).max())


# ---------------------------------------------------------------------- derivatives
def test_aba_callback_jacobian_matches_finite_differences(rng: np.random.Generator) -> None:
    st = stance()
    aba = AbaCallback(st)
    n = st.nv
    q, v, tau = ca.MX.sym("q", n), ca.MX.sym("v", n), ca.MX.sym("tau", n)
    x = ca.vertcat(q, v, tau)
    jac = ca.Function("aba_jacobian", [q, v, tau], [ca.jacobian(aba(q, v, tau), x)])

    def a(z: np.ndarray) -> np.ndarray:
        return np.asarray(aba(z[:n], z[n : 2 * n], z[2 * n :])).ravel()

    for _ in range(5):
        z = np.concatenate([rng.uniform(-1, 1, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)])
        J = np.asarray(jac(z[:n], z[n : 2 * n], z[2 * n :]))
        E = np.eye(3 * n) * FD_STEP
        J_fd = np.stack([(a(z + e) - a(z - e)) / (2 * FD_STEP) for e in E], axis=1)
        assert relative_error(J, J_fd) < FD_RTOL
    assert aba.count.jac == 5  # the analytic Jacobian was used, once per state


def test_foot_height_callback_jacobian_matches_finite_differences(
    rng: np.random.Generator,
) -> None:
    st = stance()
    foot = FootHeightCallback(st)
    q = ca.MX.sym("q", st.nv)
    jac = ca.Function("foot_height_jacobian", [q], [ca.jacobian(foot(q), q)])
    for _ in range(5):
        q0 = rng.uniform(-1, 1, st.nv)
        assert float(foot(q0)) == pytest.approx(st.swing_foot_placement(q0).translation[2])
        E = np.eye(st.nv) * FD_STEP
        J_fd = np.array([(float(foot(q0 + e)) - float(foot(q0 - e))) / (2 * FD_STEP) for e in E])
        assert relative_error(np.asarray(jac(q0)).ravel(), J_fd) < FD_RTOL


# ---------------------------------------------------------------------- ballistic step
@pytest.mark.parametrize(
    ("scheme", "ratio"), [("hermite-simpson", HS_RATIO), ("trapezoidal", TRAPEZOID_RATIO)]
)
def test_ballistic_step_matches_shooting_with_collocation_order(scheme: str, ratio: float) -> None:
    p, ref = step_2deg()
    errors, defects = [], []
    for N in (20, 40, 80):
        res = solve_ipopt(p, IpoptSettings(scheme=scheme, N=N))  # straight-line guess
        assert res.extras["ipopt_status"] == "Solve_Succeeded", res.message
        assert res.extras["max_abs_tau"] < TAU_ZERO
        assert res.extras["tau"][:, 0].max() == 0.0  # the stance pivot is unactuated
        errors.append(np.abs(res.v0 - ref.v0).max())
        defects.append(res.residual_norm)
    # v0 and the zero-torque defects between knots converge at the scheme's order
    assert errors[0] / errors[1] > ratio and errors[1] / errors[2] > ratio
    assert defects[0] / defects[1] > ratio and defects[1] / defects[2] > ratio
    if scheme == "hermite-simpson":
        assert errors[1] < V0_TOL_N40


def test_ballistic_step_is_converged_and_warm_starts() -> None:
    p, ref = step_2deg()
    coarse = solve_ipopt(p)
    assert coarse.converged and coarse.extras["ballistic"], coarse.message
    assert coarse.solver == "ipopt-hermite-simpson"
    assert coarse.nfev > 0 and coarse.njev > 0 and coarse.iterations > 0
    fine = solve_ipopt(p, IpoptSettings(N=80), guess=coarse)
    assert fine.extras["guess"] == "trajectory"
    assert fine.converged and fine.iterations <= coarse.iterations
    assert np.abs(fine.v0 - ref.v0).max() < np.abs(coarse.v0 - ref.v0).max()
    from_v0 = solve_ipopt(p, guess=ref.v0)
    assert from_v0.extras["guess"] == "zero-torque motion from v0"
    np.testing.assert_allclose(from_v0.v0, coarse.v0, atol=1e-8)


# ---------------------------------------------------------------------- clearance
def test_clearance_above_the_ballistic_swing_foot_needs_torque() -> None:
    p, ref = step_2deg()
    st = stance()
    run = ZeroTorqueFlow(st).integrate(np.concatenate([p.q0, ref.v0]), p.T, dense=True)
    assert run.sol is not None
    t = np.linspace(0.1 * p.T, 0.9 * p.T, 201)
    lowest = min(st.swing_foot_placement(run.sol(ti)[: st.nq]).translation[2] for ti in t)
    h_min = lowest + EXTRA_CLEARANCE
    res = solve_ipopt(p, IpoptSettings(foot_clearance=True, h_min=h_min))
    assert res.converged, res.message
    assert not res.extras["ballistic"]
    assert res.extras["max_abs_tau"] > 1e-2  # N m: far from the ballistic 1e-11
    assert res.extras["int_tau2"] > 0.0
    assert res.extras["min_foot_height"] >= h_min - CLEARANCE_SLACK
    assert res.extras["callback_counts"]["foot_height"]["jac"] > 0
    # the torque-free replay from its v0 is not a step: the torques are needed
    assert res.extras["replay_residual"] > 1e-2


def test_conditions_and_fixed_velocities_are_constraints() -> None:
    p, _ = step_2deg()
    st = stance()
    free = np.ones(st.nv, bool)
    free[-1] = False
    cond = LinearCondition.zero_velocity_at_end(st, ["right_knee_pitch"])
    q = StepProblem(st, p.q0, p.qT, p.T, free=free, v0_fixed=np.zeros(st.nv), conditions=(cond,))
    res = solve_ipopt(q, IpoptSettings(N=20))
    assert res.converged, res.message
    assert res.v0[-1] == 0.0
    assert abs(res.extras["v"][-1, st.idx_v("right_knee_pitch")]) < 1e-9


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"scheme": "euler"}, "collocation scheme"),
        ({"hessian": "bfgs"}, "hessian"),
        ({"N": 1}, "at least 2"),
        ({"clearance_window": (0.5, 0.2)}, "clearance_window"),
    ],
)
def test_bad_settings_are_refused(settings: dict[str, object], match: str) -> None:
    with pytest.raises(ProblemError, match=match):
        IpoptSettings(**settings)  # type: ignore[arg-type]


def test_free_step_time_is_refused() -> None:
    p, _ = step_2deg()
    cond = LinearCondition.zero_velocity_at_end(p.body, ["right_knee_pitch"])
    q = StepProblem(p.body, p.q0, p.qT, p.T, free_T=True, conditions=(cond,))
    with pytest.raises(ProblemError, match="fixed step time"):
        solve_ipopt(q)
