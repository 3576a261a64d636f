"""Ballistic steps: flow sensitivities, linearised guess, shooting, continuation, ladder."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import root

from ballistic.compass import linear_symmetric_step
from ballistic.continuation import (
    ContinuationResult,
    Homotopy,
    StepContinuationSettings,
    continue_branch,
)
from ballistic.dofsets import stage_stance
from ballistic.errors import IntegrationError, ProblemError
from ballistic.fivelink import CONVENTIONS, OUR_BRANCHES, THESIS_V0, FiveLinkStep, summarise
from ballistic.flow import ZeroTorqueFlow
from ballistic.gait import Gait
from ballistic.linear import LinearisedModel
from ballistic.problem import RESIDUAL_TOL, BVPResult, LinearCondition, StepProblem
from ballistic.shooting import ShootingSettings, SingleShooting, solve_lm
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import load_model

#: exact and finite-difference Jacobians agree to this (relative to the largest entry)
RTOL_JACOBIAN = 1e-6
#: a symmetric step is symmetric to this [rad/s]
TOL_SYMMETRY = 1e-9
#: link rates after a replay over a whole 12 deg step [rad/s]: it amplifies v0's rounding
#: by ~1e5
TOL_RATES = 1e-6
#: two solutions of one 12 deg step found from different seeds agree to this [rad/s]
TOL_SAME_SOLUTION = 1e-8
#: relative energy drift of a replay [-]
ENERGY_RTOL = 1e-8
#: independent replay of a step against its samples [rad], [rad/s] (measured up to
#: 7.9e-9 rad, 3.1e-7 rad/s on the 12 deg five-link branches, 6.3e-9 rad, 2.4e-7 rad/s on
#: the 14-DOF step; see tests/test_gait.py)
REPLAY_TOL_Q, REPLAY_TOL_V = 3e-8, 1e-6
#: second order: doubling the samples divides the required torque by 4 within this
#: (relative; measured 3.93 on the 14-DOF step)
ORDER_RTOL = 0.1
#: torque the 401 samples (h = 1.25 ms) of a 12 deg branch need [N m]: the central
#: differences' O(h^2) error, measured 4.4e-3 for the knee branches (swing shank up to
#: 21 rad/s), 2.8e-4 for the symmetric one, against gravity torques up to 12 N m
BRANCH_TORQUE_TOL = 1e-2
#: the thesis's published v(0) and the reading of it (ballistic.fivelink.CONVENTIONS) from
#: which LM finds each of our branches (ballistic.fivelink.compare_with_thesis)
THESIS_SEEDS = {
    "symmetric": (
        "symmetric",
        "sign +1: a1=stance shank, a2=swing thigh, b1=stance thigh, b2=swing shank",
    ),
    "knee forward": (
        "knee forward",
        "sign +1: a1=stance shank, a2=swing thigh, b1=stance thigh, b2=swing shank",
    ),
    "knee backward": (
        "symmetric",
        "sign -1: a1=swing shank, a2=stance thigh, b1=swing thigh, b2=stance shank",
    ),
}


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
    # a derivative check, not a step: the 14-DOF posture may put the swing sole under the
    # ground, so the posture check is off
    p = StepProblem(st, q0, leg_swapped(st, q0), 0.3, check_posture=False)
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


def compass_half_step(phi0: float) -> tuple[float, float]:
    """``(phi'(0) [rad/s], T [s])`` of the compass's symmetric step by another route than
    the full step with ``alpha'(T) = 0``: the mechanism is unchanged by the reflection
    ``q -> -q`` combined with time reversal, so a motion from ``q(0) = [-phi0, 2 phi0]``,
    ``alpha'(0) = 0`` through the upright ``q = 0`` at ``tau`` continues to
    ``q(2 tau) = -q(0)`` (the legs swapped) with ``v(2 tau) = v(0)``. Two equations
    ``q(tau) = 0`` in ``(phi'(0), tau)``, solved by MINPACK's hybrid Powell method on a
    multistep integrator (LSODA) from the linear closed form (4.12)-(4.14)."""
    st = load_model("compass").stance("left")
    lin = linear_symmetric_step(phi0)
    zero = np.zeros(2)

    def upright_defect(z: np.ndarray) -> np.ndarray:
        x0 = np.array([-phi0, 2 * phi0, z[0], 0.0])
        sol = solve_ivp(
            lambda _t, x: np.concatenate([x[2:], st.aba(x[:2], x[2:], zero)]),
            (0.0, z[1]), x0, "LSODA", rtol=1e-13, atol=1e-13,
        )  # fmt: skip
        return sol.y[:2, -1]

    found = root(upright_defect, [lin.phidot0, 0.5 * lin.T], method="hybr", tol=1e-14)
    assert found.success and np.max(np.abs(found.fun)) < 1e-12, found.message
    return float(found.x[0]), 2.0 * float(found.x[1])


def test_extra_condition_and_free_time_compass() -> None:
    """A free step time and a condition on v(T): the compass's symmetric 5 deg step, whose
    T and phi'(0) come out of the half-step problem (:func:`compass_half_step`) too."""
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
    phidot0, T = compass_half_step(a)
    assert abs(res.T - T) < 1e-9 and abs(res.v0[0] - phidot0) < 1e-8
    # not imposed: phi'(T) = phi'(0), the symmetry of the solution
    xT = ZeroTorqueFlow(st).integrate(np.concatenate([q0, res.v0]), res.T).xT
    assert np.max(np.abs(xT[2:] - res.v0)) < 1e-7


def test_continuation_passes_the_fold_and_reports_it(five: FiveLinkStep) -> None:
    """Natural continuation in the step size stalls at a fold near 5.3 deg (the issue's
    finding); pseudo-arclength goes round it and reports the turning point.

    That it is a fold is checked apart from the continuation's exact multiple-shooting
    Jacobians: the finite-difference Jacobian ``dq(T)/dv(0)`` of single shooting is
    singular there, its determinant changing sign between the branch points on either side
    of the turning point, and having the sign of the start before, of the end after. The
    bounds 5.0-5.7 deg on its place have no independent derivation: they pin the issue's
    finding. (The reported place is the middle of the two points around the turn, 5.22
    deg; the farther of them, a solution at 5.33 deg, shows the fold lies beyond it.)"""
    pa, pb = five.problem(np.radians(1.0)), five.problem(np.radians(12.0))
    hom = Homotopy(pa, pb)
    v0 = LinearisedModel(pa.body).initial_velocity(pa.q0, pa.qT, pa.T)
    res = continue_branch(
        hom, v0, ShootingSettings(segments=4), StepContinuationSettings(max_steps=30)
    )
    assert len(res.turning_points) == 1, res.message
    fold_deg = 1.0 + 11.0 * res.turning_points[0]
    assert 5.0 < fold_deg < 5.7
    # past the fold the branch comes back to smaller steps
    assert res.branch[-1].lam < max(p.lam for p in res.branch)
    b = res.branch
    i = next(k for k in range(len(b) - 1) if b[k].tangent_lam * b[k + 1].tangent_lam < 0)
    fd = ShootingSettings(jacobian="fd")
    det = [
        np.linalg.det(SingleShooting(hom.at(pt.lam), fd).jacobian(pt.v0))
        for pt in (b[0], b[i], b[i + 1], b[-1])
    ]
    assert det[1] * det[2] < 0 and det[0] * det[1] > 0 and det[2] * det[3] > 0, det


@pytest.fixture(scope="module")
def symmetric_by_continuation(five: FiveLinkStep) -> ContinuationResult:
    """The 12 deg step by continuation in T from the linearised guess at T = 0.15 s."""
    quick, target = five.problem(np.radians(12.0), 0.15), five.problem()
    v0 = LinearisedModel(quick.body).initial_velocity(quick.q0, quick.qT, quick.T)
    return continue_branch(Homotopy(quick, target), v0, ShootingSettings(segments=4))


def test_twelve_degree_step_by_continuation_in_time(
    five: FiveLinkStep, symmetric_by_continuation: ContinuationResult
) -> None:
    res, target = symmetric_by_continuation, five.problem()
    assert res.converged and res.final is not None
    assert res.final.residual_norm <= RESIDUAL_TOL
    # the symmetric step (Fig. 5.9): through the upright posture at T/2, so time-symmetric;
    # each link ends the step turning as it began (the replay over the whole step
    # amplifies v0's rounding by ~1e5, hence the looser bound on the rate jump)
    assert five.symmetry_defect(target, res.final.v0) < TOL_SYMMETRY
    assert five.velocity_jump(target, res.final.v0) < TOL_RATES


@cache
def branch(five: FiveLinkStep, label: str) -> BVPResult:
    """A 12 deg branch solved by LM from a vector of the thesis's table read as
    :data:`THESIS_SEEDS` says: not from our own numbers (solved once per session)."""
    p = five.problem()
    vector, reading = THESIS_SEEDS[label]
    convention = next(c for c in CONVENTIONS if c.name == reading)
    seed = five.from_absolute(convention.read(THESIS_V0[vector]))
    return solve_lm(p, p.pack(seed), ShootingSettings(segments=4))


@pytest.mark.parametrize("label", ["symmetric", "knee forward", "knee backward"])
def test_three_five_link_branches(
    five: FiveLinkStep, symmetric_by_continuation: ContinuationResult, label: str
) -> None:
    """Section 5.2.1 / Fig. 5.9: three branches at 12 deg, found from the thesis's published
    v(0) (:data:`THESIS_SEEDS`), each replayed over the whole step: the zero-torque motion
    from v(0) meets q(T), an independent integrator stays on it, the energy is conserved
    and the sampled motion needs no torque. Only the symmetric one has no velocity jump at
    the change of support; it equals the step continuation in T finds from the linearised
    guess. The knee branches are derived from each other in
    :func:`test_knee_branches_are_mirror_images`; the comparison with
    :data:`~ballistic.fivelink.OUR_BRANCHES` (1e-3 rad/s) only pins the recorded digits."""
    p = five.problem()
    res = branch(five, label)
    assert res.converged and res.residual_norm <= RESIDUAL_TOL
    gait = Gait.from_solution(p, res, samples=401)
    assert gait.replay_residual <= RESIDUAL_TOL
    assert gait.replay_deviation_q < REPLAY_TOL_Q
    assert gait.replay_deviation_v < REPLAY_TOL_V
    assert gait.energy_drift() < ENERGY_RTOL
    assert gait.max_torque() < BRANCH_TORQUE_TOL
    s = summarise(five, p, res.v0)
    assert s.label == label
    assert np.max(np.abs(s.v0_abs - OUR_BRANCHES[label])) < 1e-3
    if label == "symmetric":
        assert s.symmetry_defect < TOL_SYMMETRY and s.velocity_jump < TOL_RATES
        final = symmetric_by_continuation.final
        assert final is not None
        np.testing.assert_allclose(res.v0, final.v0, atol=TOL_SAME_SOLUTION, rtol=0)
    else:
        assert s.velocity_jump > 1.0 and s.symmetry_defect > 1e-3


def test_knee_branches_are_mirror_images(five: FiveLinkStep) -> None:
    """The model is unchanged by the reflection x -> -x with time reversal, and so is the
    step's boundary (``q(T) = -q(0)`` in absolute angles): the image
    ``p(t) = -q_abs(T - t)`` of a step is a step, which starts with the link rates
    ``q_abs'(T)`` the original ends with. The two knee branches, found from two different
    vectors of the thesis, are such a pair (the symmetric step is its own image)."""
    p = five.problem()
    fwd, bwd = (branch(five, k).v0 for k in ("knee forward", "knee backward"))
    np.testing.assert_allclose(
        five.end_rates(p, fwd)[1], five.to_absolute(bwd), atol=TOL_RATES, rtol=0
    )
    np.testing.assert_allclose(
        five.end_rates(p, bwd)[1], five.to_absolute(fwd), atol=TOL_RATES, rtol=0
    )


@pytest.mark.slow
def test_ladder_reaches_fourteen_dof(ladder_stages: list) -> None:
    stages = ladder_stages
    assert [s.dofs for s in stages] == [5, 5, 5, 7, 9, 10, 14, 15]
    assert all(s.converged and s.on_branch for s in stages)
    last = stages[-2]  # the thesis's 14-DOF step
    assert last.result.residual_norm <= RESIDUAL_TOL
    from ballistic.ladder import step_features

    # the 14-DOF step replayed: an independent integrator stays on it, and the torque its
    # samples need is the differencing error alone (it falls 4 times when they double)
    g = Gait.from_solution(last.problem, last.result)
    assert g.energy_drift() < ENERGY_RTOL
    assert g.replay_deviation_q < REPLAY_TOL_Q and g.replay_deviation_v < REPLAY_TOL_V
    fine = Gait.from_solution(last.problem, last.result, samples=2 * g.t.size - 1)
    assert abs(g.max_torque() / fine.max_torque() / 4.0 - 1.0) < ORDER_RTOL
    # Fig. 5.10-5.11: the shoulders turn against the pelvis, the CoM leaves the foot
    f = step_features(last.problem.body, g.q, g.com)  # type: ignore[arg-type]
    assert f.torso_pelvis_yaw_correlation < -0.9
    assert f.shoulder_yaw_amplitude < 0.5 * f.pelvis_yaw_amplitude
    assert f.com_outside_foot > 0.5
