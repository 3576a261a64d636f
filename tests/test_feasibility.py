"""Feasibility of a gait (issue 11): limits, swing clearance, ground wrench, impact.

References: a static posture solved by hand (the ground carries the weight at the CoM's
ground projection, no friction), the ground wrench from the centroidal momentum rate of
the stance model (independent of the free-flyer RNEA and the state conversion behind
:func:`ground_wrench`), a swing foot pushed into the ground, and ROTTO's ladder gait whose
swing knee bends backwards.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from ballistic.feasibility import ContactWrench, feasibility, ground_wrench, polygon_margin
from ballistic.feasibility import centroidal_wrench as momentum_wrench
from ballistic.fivelink import FiveLinkStep
from ballistic.gait import Gait
from ballistic.solve import solve_step
from rotto_dyn.stance import StanceModel
from tests.conftest import model

#: ground wrench of two methods on a gait: both exact, they differ by rounding
WRENCH_TOL = 1e-8  # [N, N m]
#: static references: rounding of sums over ~20 bodies
STATIC_TOL = 1e-9  # [N, m]


@pytest.fixture(scope="module")
def five_link_gait() -> Gait:
    p = FiveLinkStep().problem()
    return Gait.from_solution(p, solve_step(p))


@pytest.fixture(scope="module")
def ladder_gait(ladder_stages: list) -> Gait:
    """The thesis's 14-DOF step (stance ankle roll locked)."""
    stage = next(s for s in ladder_stages if s.dofs == 14)
    assert stage.converged and stage.gait is not None
    return stage.gait


@pytest.fixture(scope="module")
def passive_ankle_gait(ladder_stages: list) -> Gait:
    """The ladder's last step: 14 DOF + the stance ankle roll, passive."""
    stage = ladder_stages[-1]
    assert stage.dofs == 15 and stage.converged and stage.gait is not None
    return stage.gait


def centroidal_wrench(
    stance: StanceModel, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> ContactWrench:
    """Ground wrench from the momentum rate of the stance model
    (:func:`ballistic.feasibility.centroidal_wrench`, the route IPOPT's contact constraints
    take), to be compared with the free-flyer RNEA of :func:`ground_wrench`."""
    f, n = momentum_wrench(stance, q, v, a)
    assert stance.data.mass[0] == pytest.approx(stance.moving_mass)
    return ContactWrench(f, n, 0.0)


@pytest.mark.parametrize(("name", "q_scale"), [("rotto", 0.3), ("five_link", 0.3)])
def test_static_posture_carries_the_weight_at_the_com(
    name: str, q_scale: float, rng: np.random.Generator
) -> None:
    stance = model(name).stance("left")
    fl = stance.floating
    q = stance.random_configuration(rng, q_scale)
    zero = np.zeros(stance.nv)
    w = ground_wrench(stance, q, zero, zero)
    q_ff, _ = stance.to_floating(q)
    com = pin.centerOfMass(fl.model, fl.data, q_ff)
    weight = pin.computeTotalMass(fl.model) * 9.81
    np.testing.assert_allclose(w.force, [0.0, 0.0, weight], atol=STATIC_TOL * weight)
    assert w.friction_ratio == pytest.approx(0.0, abs=STATIC_TOL)
    np.testing.assert_allclose(w.cop[:2], com[:2], atol=STATIC_TOL)


def test_polygon_margin_of_a_unit_square() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert polygon_margin(square, [0.5, 0.25]) == pytest.approx(0.25)
    assert polygon_margin(square[::-1], [0.5, 0.25]) == pytest.approx(0.25)
    assert polygon_margin(square, [0.5, -0.1]) == pytest.approx(-0.1)


def assert_wrench_agrees(gait: Gait, stride: int) -> None:
    """The free-flyer RNEA wrench equals the momentum-rate one at every ``stride``-th
    sample of ``gait``, its CoP too, with no joint torque left over (a ballistic state)."""
    stance = gait.stance_model()
    zero = np.zeros(stance.nv)
    for q, v in zip(gait.q[::stride], gait.v[::stride], strict=True):
        a = stance.aba(q, v, zero)
        w, ref = ground_wrench(stance, q, v, a), centroidal_wrench(stance, q, v, a)
        np.testing.assert_allclose(w.force, ref.force, atol=WRENCH_TOL)
        np.testing.assert_allclose(w.moment, ref.moment, atol=WRENCH_TOL)
        np.testing.assert_allclose(w.cop, ref.cop, atol=WRENCH_TOL)
        assert w.joint_torque_residual < WRENCH_TOL


def test_wrench_agrees_with_the_momentum_rate_on_the_five_link_step(five_link_gait: Gait) -> None:
    assert_wrench_agrees(five_link_gait, 20)


def test_five_link_step_report(five_link_gait: Gait) -> None:
    r = feasibility(five_link_gait)
    # its swing leg passes through the stance leg at T/2 (the step is symmetric under
    # time reversal with the legs swapped): the foot touches the ground there
    assert r.clearance == pytest.approx(0.0, abs=1e-12)
    assert r.clearance_time == pytest.approx(five_link_gait.T / 2)
    assert len(r.failures) == 1 and "clearance" in r.failures[0], r.failures
    assert r.limit_margin > 0 and r.rate_margin is not None and r.rate_margin > 0
    assert r.min_normal_force > 0 and r.max_friction_ratio < r.friction_coefficient
    assert r.touchdown_velocity < 0 < r.liftoff_velocity
    assert r.old_foot_lifts and r.impact_consistent
    assert r.cop_margin is None
    assert r.joint_torque_residual < WRENCH_TOL
    assert r.summary().startswith("feasible: NO — swing foot right_foot: clearance")


def test_clearance_detects_a_scuffing_foot(five_link_gait: Gait) -> None:
    g = five_link_gait
    stance = g.stance_model()
    # bend the stance knee by up to 30 deg around T/2, the foot pivot and the hip by half
    # as much the other way: the torso and the swing leg keep their orientation, the hip
    # drops with the shorter stance leg and the swing foot with it, ~1.7 cm at T/2
    bump = np.radians(30.0) * np.sin(np.pi * g.t / g.T) ** 2
    q = g.q.copy()
    for joint, share in [
        ("left_foot_pivot", -0.5),
        ("left_knee_pitch", 1.0),
        ("left_hip_pitch", -0.5),
    ]:
        q[:, stance.idx_q(joint)] += share * bump
    r = feasibility(replace(g, q=q))
    assert r.clearance < -0.01
    assert abs(r.clearance_time - g.T / 2) < 0.1 * g.T
    assert any(f.startswith("swing foot right_foot: clearance -") for f in r.failures), r.failures


def test_backward_knee_step_is_infeasible_at_the_knee(backward_knee_gait: Gait) -> None:
    r = feasibility(backward_knee_gait)
    assert not r.feasible and not r.kinematically_feasible
    assert r.limit_joint == "right_knee_pitch" and r.limit_margin < -1.0  # bent > 57 deg back
    assert any(f.startswith("right_knee_pitch: position") for f in r.failures), r.failures
    assert "position limits" in r.failed_checks and "clearance" in r.failed_checks
    assert r.cop_margin is not None and r.joint_torque_residual < WRENCH_TOL


@pytest.mark.slow
def test_ladder_step_keeps_the_knees_forward_and_the_foot_up(ladder_gait: Gait) -> None:
    """The thesis's 14-DOF step: every joint inside its URDF limits (the swing knee flexes
    forward, the stance knee never hyperextends), the swing sole above the ground, the
    ground pushing; whatever fails concerns the centre of pressure only (the locked stance
    ankle roll carries the frontal moment)."""
    r = feasibility(ladder_gait)
    assert r.kinematically_feasible, r.failures
    assert r.limit_margin >= 0.0 and r.clearance > 0.005
    assert r.liftoff_velocity > 0.0 > r.touchdown_velocity
    assert r.min_normal_force > 0.0 and r.max_friction_ratio < r.friction_coefficient
    assert r.old_foot_lifts and r.impact_consistent
    assert set(r.failed_checks) <= {"centre of pressure"}, r.failures
    st = ladder_gait.stance_model()
    lo, hi = st.model.lowerPositionLimit, st.model.upperPositionLimit
    for name in ("left_knee_pitch", "right_knee_pitch"):
        k, j = st.idx_q(name), ladder_gait.joint_names.index(name)
        assert lo[k] <= ladder_gait.q[:, j].min() and ladder_gait.q[:, j].max() <= hi[k]
    swing = ladder_gait.q[:, ladder_gait.joint_names.index("right_knee_pitch")]
    assert swing.max() > np.radians(30.0)  # it folds forward, a human knee


@pytest.mark.slow
def test_wrench_agrees_with_the_momentum_rate_on_the_ladder_gait(ladder_gait: Gait) -> None:
    assert_wrench_agrees(ladder_gait, 25)


@pytest.mark.slow
def test_the_demo_step_is_feasible(passive_ankle_gait: Gait) -> None:
    """The step ``rotto demo`` plays passes every check; with the stance ankle passive in
    pitch and roll the ground's moment about the ankle is the foot's own weight alone, so
    the CoP lies within a few mm of the point under the ankle."""
    r = feasibility(passive_ankle_gait)
    assert r.feasible, r.failures
    assert r.cop_margin is not None and r.cop_margin > 0.04
    cop = r.samples["cop"]
    assert np.max(np.abs(cop[:, 1])) < 0.005
    st = passive_ankle_gait.stance_model()
    swing = passive_ankle_gait.q[:, passive_ankle_gait.joint_names.index("right_knee_pitch")]
    assert swing.min() >= st.model.lowerPositionLimit[st.idx_q("right_knee_pitch")]
    assert swing.max() > np.radians(30.0)


@pytest.mark.slow
def test_reversed_step_leaves_no_foot_the_right_way(passive_ankle_gait: Gait) -> None:
    """Time reversal: the states ``(q, -v)``. Positions are the same (limits, clearance
    unchanged), the feet's vertical velocities change sign (the swing foot would sink at
    lift-off and rise at touch-down, so no impact lifts the old foot), and the zero-torque
    acceleration is even in ``v`` (Coriolis and centrifugal terms are quadratic), so the
    ground wrench is unchanged."""
    g = passive_ankle_gait
    r0, r = feasibility(g), feasibility(replace(g, v=-g.v))
    assert r.limit_margin == r0.limit_margin and r.clearance == r0.clearance
    assert r.liftoff_velocity == pytest.approx(-r0.liftoff_velocity, abs=1e-12)
    assert r.touchdown_velocity == pytest.approx(-r0.touchdown_velocity, abs=1e-12)
    assert r.liftoff_velocity < 0.0 < r.touchdown_velocity
    assert {"clearance", "impact"} <= set(r.failed_checks) and not r.old_foot_lifts
    np.testing.assert_allclose(
        r.samples["normal_force"], r0.samples["normal_force"], atol=WRENCH_TOL
    )


@pytest.mark.slow
def test_fast_step_exceeds_the_rates_and_pulls_on_the_ground(passive_ankle_gait: Gait) -> None:
    """The states ``(q, k v)``, k = 3: rates beyond the URDF's 20 rad/s where ``k |v|`` is;
    the zero-torque acceleration is ``a(q, 0) + k^2 (a(q, v) - a(q, 0))`` and the wrench is
    affine in it, so ``f_z(k) = f_z(0) + k^2 (f_z(1) - f_z(0))`` with ``f_z(0)`` the
    wrench of the same posture at rest: where that is negative the ground would pull."""
    g, k = passive_ankle_gait, 3.0
    st = g.stance_model()
    r = feasibility(replace(g, v=k * g.v))
    fast = {n for j, n in enumerate(g.joint_names) if k * np.abs(g.v[:, j]).max() > 20.0}
    named = {f.split(":")[0] for f in r.failures if ": rate " in f}
    assert fast and named == fast
    zero = np.zeros(st.nv)
    rest = np.array([ground_wrench(st, q, zero, st.aba(q, zero, zero)).normal_force for q in g.q])
    moving = feasibility(g).samples["normal_force"]
    expected = rest + k**2 * (moving - rest)
    np.testing.assert_allclose(r.samples["normal_force"], expected, atol=1e-6)
    assert expected.min() < 0.0 and "normal force" in r.failed_checks
    assert r.min_normal_force == pytest.approx(expected.min(), abs=1e-6)
