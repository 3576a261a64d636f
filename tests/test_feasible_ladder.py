"""The ladder's boundaries and solvers respect what ROTTO can do (project issue 11).

References: closed forms of the bent-knee posture (planar geometry of two equal segments:
knee flexion = shank tilt +- half inter-leg angle, both soles on the ground), the
mirror symmetry of the boundaries, the sign of the swing knee on each five-link branch,
and IPOPT's least torque as the test of whether a constrained ballistic step exists.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ballistic.budget import Budget
from ballistic.dofsets import stage_stance
from ballistic.feasibility import feasibility
from ballistic.fivelink import branch_feasibility, knee_motion
from ballistic.gait import Gait
from ballistic.ladder import LadderGoals, bent_knee_posture, run_ladder, swing_ankle_lock
from ballistic.problem import StepProblem
from ballistic.solve import SolveSettings, solve_step
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.stance import StanceModel
from tests.conftest import model

#: forward kinematics of a posture: rounding of a few products of rotations [m, rad]
KIN_TOL = 1e-12

A, TILT = math.radians(10.0), math.radians(26.0)


@pytest.fixture(scope="module")
def stance() -> StanceModel:
    robot = model("rotto")
    return stage_stance(robot, "left", 5, reference=swing_ankle_lock(robot, "left", TILT))


def _sole_heights(stance: StanceModel, q: np.ndarray) -> np.ndarray:
    foot = stance.swing_foot_placement(q)
    return foot.rotation[2] @ stance.sole_polygon().T + foot.translation[2]


def test_bent_knee_posture_has_both_soles_flat_and_the_knees_forward(stance: StanceModel) -> None:
    q0 = bent_knee_posture(stance, A, TILT, math.radians(3.0))
    # the swing sole's four corners on the ground: the sole is flat and at z = 0
    np.testing.assert_allclose(_sole_heights(stance, q0), 0.0, atol=KIN_TOL)
    # knee flexion = shank tilt +- half angle (stance knee negative in stance coordinates)
    assert q0[stance.idx_q("left_knee_pitch")] == pytest.approx(-(TILT + A), abs=KIN_TOL)
    assert q0[stance.idx_q("right_knee_pitch")] == pytest.approx(TILT - A, abs=KIN_TOL)
    assert stance.posture_problems(q0) == []
    # the end is the exact mirror, feet included: the swing sole is flat on the ground at T
    qT = leg_swapped(stance, q0)
    np.testing.assert_allclose(_sole_heights(stance, qT), 0.0, atol=KIN_TOL)
    assert qT[stance.idx_q("right_knee_pitch")] == pytest.approx(TILT + A, abs=KIN_TOL)
    assert qT[stance.idx_q("left_knee_pitch")] == pytest.approx(-(TILT - A), abs=KIN_TOL)


def test_feasible_solve_finds_a_zero_torque_step_inside_the_limits(stance: StanceModel) -> None:
    q0 = bent_knee_posture(stance, math.radians(7.0), TILT, 0.0)
    p = StepProblem(stance, q0, leg_swapped(stance, q0), 0.35)
    res = solve_step(p, settings=SolveSettings(feasible=True))
    assert res.converged, res.message
    assert res.extras["ipopt"]["max_abs_tau"] < 1e-6  # IPOPT's optimum needs no torque: ballistic
    r = feasibility(Gait.from_solution(p, res))
    assert r.kinematically_feasible, r.failures
    # a clearance the leg cannot give: the least-torque step needs torque, so no result
    high = solve_step(p, settings=SolveSettings(feasible=True, clearance=0.12))
    assert not high.converged
    assert "needs max |tau|" in high.message


#: the ladder's budget in the test below [s]: IPOPT's verdict within the limits comes in
#: under 4 s (measured); the unbounded fallback after it, 50 s in full, is cut short by it
LADDER_BUDGET = 20.0


def test_ladder_states_where_no_ballistic_step_fits() -> None:
    # at T = 0.6 s the swing leg is too slow for a zero-torque step inside the limits
    stages = run_ladder(model("rotto"), goals=LadderGoals(T=0.6), budget=Budget(LADDER_BUDGET))
    assert len(stages) == 1 and not stages[0].converged and not stages[0].on_branch
    message = stages[0].result.message
    assert "no zero-torque step within the joint limits" in message
    assert "without bounds" in message  # and the unbounded strategies were tried after it


def test_knee_motion_in_words() -> None:
    t = np.linspace(0.0, 1.0, 101)
    assert knee_motion(np.radians(40.0) * np.sin(np.pi * t)) == "flexes forward to 40 deg"
    assert knee_motion(-np.radians(30.0) * np.sin(2 * np.pi * t)) == (
        "hyperextends to -30 deg, then flexes forward to 30 deg"
    )
    assert knee_motion(np.zeros(5)) == "stays straight"


@pytest.mark.slow
def test_five_link_branches_labelled_by_their_knees() -> None:
    rows = {b.name: b for b in branch_feasibility()}
    assert rows["symmetric"].knees.startswith("hyperextends")
    assert rows["knee forward"].knees.startswith("flexes forward")
    assert rows["knee backward"].knees.startswith("hyperextends")
    # the symmetric step is its own mirror image in time: at T/2 the legs are side by
    # side and the straight swing leg reaches the ground, so it cannot clear it
    sym = rows["symmetric"].report
    assert "clearance" in sym.failed_checks and abs(sym.clearance) < 1e-6
    for b in rows.values():
        assert not b.report.feasible


#: central differences of smooth kinematics at h = 1e-6: truncation ~h^2, rounding ~1e-10
FD_TOL = 1e-7
#: ground wrench of two exact routes (centroidal momentum rate, free-flyer RNEA) [N, N m]
WRENCH_TOL = 1e-8


def test_sole_corner_heights_and_their_jacobian(
    stance: StanceModel, rng: np.random.Generator
) -> None:
    from ballistic.ipopt import SoleHeightCallback
    from rotto_dyn.impact import ImpactMap

    corners = ImpactMap(stance).new_stance.sole_polygon()
    cb = SoleHeightCallback(stance, corners)
    q = bent_knee_posture(stance, A, TILT, 0.0) + 0.2 * rng.standard_normal(stance.nq)
    np.testing.assert_allclose(cb.heights(q), _sole_heights(stance, q), atol=KIN_TOL)
    jac = cb.jacobian()(q, np.zeros(4)).full()
    h = 1e-6
    fd = np.column_stack(
        [(cb.heights(q + h * e) - cb.heights(q - h * e)) / (2 * h) for e in np.eye(stance.nv)]
    )
    np.testing.assert_allclose(jac, fd, atol=FD_TOL)


def test_wrench_callback_is_the_rnea_wrench(ladder_stages: list, rng: np.random.Generator) -> None:
    """Value: the free-flyer RNEA route (:func:`ground_wrench`). Derivative in ``a``: the
    centroidal momentum matrix ``A_G`` (``dP/dt`` and ``dh_G/dt`` grow by ``A_G da``),
    moved to the origin: force rows ``A_G[:3]``, moment rows ``A_G[3:] + [c] x A_G[:3]``."""
    import pinocchio as pin

    from ballistic.feasibility import ground_wrench
    from ballistic.ipopt import WrenchCallback

    st = ladder_stages[-1].problem.body
    cb = WrenchCallback(st)
    q = ladder_stages[-1].problem.q0 + 0.1 * rng.standard_normal(st.nq)
    v, a = rng.standard_normal(st.nv), rng.standard_normal(st.nv)
    w = ground_wrench(st, q, v, a)
    np.testing.assert_allclose(cb.wrench(q, v, a), np.r_[w.force, w.moment], atol=WRENCH_TOL)
    blocks = cb.jacobian()(q, v, a, np.zeros(6))
    Ag = pin.computeCentroidalMap(st.model, st.model.createData(), q)
    c = pin.centerOfMass(st.model, st.model.createData(), q)
    cross = np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])
    expected = np.vstack([Ag[:3], Ag[3:] + cross @ Ag[:3]])
    np.testing.assert_allclose(blocks[2].full(), expected, atol=1e-6 * np.abs(expected).max())


@pytest.mark.slow
def test_contact_constraints_hold_and_tell_which_ankle_works(ladder_stages: list) -> None:
    """IPOPT with the ground wrench constrained: at 7 DOF (stance ankle roll locked) its
    least-torque step needs torque, and that step's CoP, recomputed by RNEA at the knots,
    is inside the sole; at 15 DOF (ankle roll passive) the ladder's ballistic step meets
    the constraints, so the optimum is zero torque."""
    from ballistic.feasibility import ground_wrench, polygon_margin
    from ballistic.ladder import contact_evidence

    locked = next(s for s in ladder_stages if s.dofs == 7)
    ev = contact_evidence(locked)
    assert ev.extras["max_abs_tau"] > 0.5
    st = locked.problem.body
    ex = ev.extras
    for q, v, tau in zip(ex["q"], ex["v"], ex["tau"], strict=True):
        w = ground_wrench(st, q, v, st.aba(q, v, tau))
        assert polygon_margin(st.sole_polygon(), w.cop) > 0.005 - 1e-6
        assert w.normal_force >= 1.0 - 1e-6
    passive = ladder_stages[-1]
    ev15 = contact_evidence(passive, intervals=20)
    assert ev15.extras["ipopt_status"] == "Solve_Succeeded"
    assert ev15.extras["max_abs_tau"] < 1e-6
