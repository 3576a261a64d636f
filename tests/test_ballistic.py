"""Ballistic steps: flow sensitivities, linearised guess, shooting, continuation, ladder."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from ballistic.continuation import Homotopy, continue_branch
from ballistic.dofsets import stage_stance
from ballistic.errors import IntegrationError, ProblemError
from ballistic.fivelink import FiveLinkStep
from ballistic.flow import ZeroTorqueFlow
from ballistic.linear import LinearisedModel
from ballistic.problem import RESIDUAL_TOL, LinearCondition, StepProblem
from ballistic.shooting import ShootingSettings, SingleShooting, solve_lm
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import load_model

#: exact and finite-difference Jacobians agree to this (relative to the largest entry)
RTOL_JACOBIAN = 1e-6
#: a symmetric step is symmetric to this [rad/s]
TOL_SYMMETRY = 1e-9


@pytest.fixture(scope="module")
def five() -> FiveLinkStep:
    return FiveLinkStep()


def small_step(five: FiveLinkStep, deg: float = 2.0) -> StepProblem:
    return five.problem(np.radians(deg), 0.5)


def test_sensitivities_equal_finite_differences(rng: np.random.Generator) -> None:
    st = load_model("five_link").stance("left")
    flow = ZeroTorqueFlow(st)
    x0 = np.concatenate([rng.uniform(-0.2, 0.2, 5), rng.normal(size=5)])
    exact = flow.integrate(x0, 0.3, seeds=np.eye(10)).Phi
    assert exact is not None
    fd = np.zeros((10, 10))
    h = 1e-6
    for k in range(10):
        e = np.zeros(10)
        e[k] = h
        fd[:, k] = (flow.integrate(x0 + e, 0.3).xT - flow.integrate(x0 - e, 0.3).xT) / (2 * h)
    assert np.max(np.abs(fd - exact)) / np.max(np.abs(exact)) < RTOL_JACOBIAN


@pytest.mark.parametrize("dofs", [5, 14])
def test_exact_and_fd_shooting_jacobians_agree(dofs: int) -> None:
    if dofs == 5:
        st = load_model("five_link").stance("left")
        q0 = np.radians([-4.0, 0, 4, 4, 0])
    else:
        st = stage_stance(load_model("rotto"), "left", 14)
        q0 = np.zeros(14)
        q0[st.idx_q("left_ankle_pitch")] = -0.05
        q0[st.idx_q("right_hip_pitch")] = -0.1
    p = StepProblem(st, q0, leg_swapped(st, q0), 0.3)
    z = p.pack(LinearisedModel(st).initial_velocity(p.q0, p.qT, p.T))
    J_exact = SingleShooting(p, ShootingSettings(jacobian="exact")).jacobian(z)
    J_fd = SingleShooting(p, ShootingSettings(jacobian="fd")).jacobian(z)
    assert np.max(np.abs(J_exact - J_fd)) / np.max(np.abs(J_exact)) < RTOL_JACOBIAN


def test_linearised_closed_form_equals_matrix_exponential() -> None:
    st = load_model("five_link").stance("left")
    lin = LinearisedModel(st)
    n = st.nv
    q0, qT, T = np.radians([-3.0, 1, 2, 3, -1]), np.radians([3.0, -1, -2, -3, 1]), 0.4
    v0 = lin.initial_velocity(q0, qT, T)
    A = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(lin.M, lin.K), np.zeros((n, n))]]
    )
    xT = expm(A * T) @ np.concatenate([q0, v0])  # q* = 0 and g(0) = 0 here
    assert np.allclose(xT[:n], qT, atol=1e-10)
    assert np.allclose(lin.motion(q0, v0, np.array([T]))[0], qT, atol=1e-10)


def test_multiple_shooting_solves_a_small_step(five: FiveLinkStep) -> None:
    p = small_step(five)
    v_lin = LinearisedModel(p.body).initial_velocity(p.q0, p.qT, p.T)
    res = solve_lm(p, p.pack(v_lin), ShootingSettings(segments=4))
    assert res.converged and res.residual_norm <= RESIDUAL_TOL
    # the solution replays: single shooting from v0 lands on qT
    shoot = SingleShooting(p, ShootingSettings())
    assert np.max(np.abs(shoot.residual(p.pack(res.v0)))) < 1e-8
    # ballistic: energy constant along the replay
    flow = ZeroTorqueFlow(p.body)
    sol = flow.integrate(np.concatenate([p.q0, res.v0]), p.T, dense=True).sol
    assert sol is not None
    H = [p.body.total_energy(x[:5], x[5:]) for x in sol(np.linspace(0, p.T, 50)).T]
    assert (max(H) - min(H)) / abs(H[0]) < 1e-8
    # symmetric: through the upright posture at T/2 (Fig. 5.9)
    assert five.symmetry_defect(p, res.v0) < TOL_SYMMETRY


def test_non_convergence_is_a_result_not_an_exception(five: FiveLinkStep) -> None:
    p = small_step(five)
    res = solve_lm(p, np.full(5, 40.0), ShootingSettings(max_nfev=5))
    assert not res.converged
    assert res.message


def test_non_finite_state_is_a_clear_error() -> None:
    st = load_model("five_link").stance("left")
    x0 = np.concatenate([np.zeros(5), np.full(5, np.nan)])
    with pytest.raises(IntegrationError, match="non-finite"):
        ZeroTorqueFlow(st).integrate(x0, 0.5)


def test_bad_problems_are_refused() -> None:
    st = load_model("five_link").stance("left")
    with pytest.raises(ProblemError):
        StepProblem(st, np.zeros(4), np.zeros(5), 0.5)
    with pytest.raises(ProblemError):
        StepProblem(st, np.zeros(5), np.zeros(5), -1.0)


def test_extra_condition_and_free_time_compass() -> None:
    st = load_model("compass").stance("left")
    a = np.radians(5.0)
    q0 = np.array([-a, 2 * a])
    cond = LinearCondition.zero_velocity_at_end(st, ["hip_pitch"])
    p = StepProblem(
        st,
        q0,
        leg_swapped(st, q0),
        0.6,
        free=np.array([True, False]),
        free_T=True,
        conditions=(cond,),
    )
    res = solve_lm(p, np.array([0.8, 0.6]), ShootingSettings())
    assert res.converged
    assert abs(res.T - 0.6125) < 1e-3  # ballistic.compass's 5 deg step


def test_continuation_passes_the_fold_and_reports_it(five: FiveLinkStep) -> None:
    """Natural continuation in the step size stalls at a fold near 5.3 deg (the issue's
    finding); pseudo-arclength goes round it and reports the turning point."""
    pa, pb = five.problem(np.radians(1.0)), five.problem(np.radians(12.0))
    v0 = LinearisedModel(pa.body).initial_velocity(pa.q0, pa.qT, pa.T)
    res = continue_branch(Homotopy(pa, pb), v0, ShootingSettings(segments=4), max_steps=30)
    assert res.turning_points, res.message
    fold_deg = 1.0 + 11.0 * res.turning_points[0]
    assert 5.0 < fold_deg < 5.7
    # past the fold the branch comes back to smaller steps
    assert res.branch[-1].lam < max(p.lam for p in res.branch)


def test_twelve_degree_step_by_continuation_in_time(five: FiveLinkStep) -> None:
    quick, target = five.problem(np.radians(12.0), 0.15), five.problem()
    v0 = LinearisedModel(quick.body).initial_velocity(quick.q0, quick.qT, quick.T)
    res = continue_branch(Homotopy(quick, target), v0, ShootingSettings(segments=4))
    assert res.converged and res.final is not None
    assert res.final.residual_norm <= RESIDUAL_TOL
    # the symmetric step (Fig. 5.9): through the upright posture at T/2, so time-symmetric;
    # each link ends the step turning as it began (the replay over the whole step
    # amplifies v0's rounding by ~1e5, hence the looser bound on the rate jump)
    assert five.symmetry_defect(target, res.final.v0) < TOL_SYMMETRY
    assert five.velocity_jump(target, res.final.v0) < 1e-6


@pytest.mark.parametrize("label", ["symmetric", "knee forward", "knee backward"])
def test_three_five_link_branches(five: FiveLinkStep, label: str) -> None:
    """Section 5.2.1 / Fig. 5.9: three branches at 12 deg; only the symmetric one has no
    velocity jump at the change of support."""
    from ballistic.fivelink import OUR_BRANCHES, summarise

    p = five.problem()
    seed = five.from_absolute(OUR_BRANCHES[label])
    res = solve_lm(p, p.pack(seed), ShootingSettings(segments=4))
    assert res.converged
    s = summarise(five, p, res.v0)
    assert s.label == label
    assert np.max(np.abs(s.v0_abs - OUR_BRANCHES[label])) < 1e-3
    if label == "symmetric":
        assert s.symmetry_defect < TOL_SYMMETRY and s.velocity_jump < 1e-6
    else:
        assert s.velocity_jump > 1.0 and s.symmetry_defect > 1e-3


@pytest.mark.slow
def test_ladder_reaches_fourteen_dof(ladder_stages: list) -> None:
    stages = ladder_stages
    assert [s.dofs for s in stages] == [5, 5, 5, 7, 9, 10, 14]
    assert all(s.converged for s in stages)
    last = stages[-1]
    assert last.result.residual_norm <= RESIDUAL_TOL
    # Fig. 5.10-5.11: the shoulders turn against the pelvis, the CoM leaves the foot
    from ballistic.gait import Gait
    from ballistic.ladder import step_features

    g = Gait.from_solution(last.problem, last.result)
    assert g.energy_drift() < 1e-8
    f = step_features(last.problem.body, g.q, g.com)  # type: ignore[arg-type]
    assert f.torso_pelvis_yaw_correlation < -0.9
    assert f.shoulder_yaw_amplitude < 0.5 * f.pelvis_yaw_amplitude
    assert f.com_outside_foot > 0.5
