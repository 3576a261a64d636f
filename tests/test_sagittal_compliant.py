"""The sagittal walk on compliant ground (issue 14): the floating model's coordinates against
the stance model's kinematics, the ground's forces against their closed form and their
virtual power, the walk's energy balance, and a slip ending the run.

Expected values are independent: the stance model's own forward kinematics (Pinocchio on
the stance-rooted tree), the spring-damper formulas, the power balance
``d(T + V)/dt = tau . v`` of the equations of motion, and the geometry of a slip."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn.hybrid import SimulationSettings
from walking.walkers.sagittal.compliant import (
    FEET,
    GRIP_STIFFNESS,
    SLIP_DISTANCE,
    CompliantWalker,
    to_stance,
    torque_to_floating,
)
from walking.walkers.walker import WalkError

#: coordinates and positions through the two models' kinematics (exact up to rounding)
KINEMATICS_TOL = 1e-12
#: the energy balance over a walk, relative to the absolute work done: trapezoid sums of
#: tau . v on 0.1 ms samples (measured 6e-6; on the walk's usual 2 ms samples 4e-4: the
#: ground's forces rise within milliseconds at a landing)
BALANCE_RTOL = 1e-4


@pytest.fixture(scope="module")
def wood() -> CompliantWalker:
    return CompliantWalker(1.0, "wood")


@pytest.mark.parametrize("side", ["left", "right"])
def test_floating_state_matches_the_stance_model(wood: CompliantWalker, side: str, rng) -> None:  # type: ignore[no-untyped-def]
    """From random stance coordinates: the floating state puts the stance foot at rest at its
    static sink and the swing foot where (and as fast as) the stance model puts it; the
    stance coordinates come back."""
    st = wood.rigid.stance
    fid = st.frame_id("right_foot")  # the left stance model's swing foot
    for _ in range(5):
        q = rng.uniform(-0.6, 0.6, 5)
        v = rng.uniform(-2.0, 2.0, 5)
        qf, vf, z = wood.from_stance(side, q, v, np.zeros(0))
        q2, v2 = to_stance(side, qf, vf)
        np.testing.assert_allclose(q2, q, atol=KINEMATICS_TOL)
        np.testing.assert_allclose(v2, v, atol=KINEMATICS_TOL)
        feet = wood.feet(qf, vf)
        stance, swing = feet[side], feet["right" if side == "left" else "left"]
        np.testing.assert_allclose(stance, [0.0, -wood.sink, 0.0, 0.0], atol=KINEMATICS_TOL)
        pin.forwardKinematics(st.model, st.data, q, v)
        p = pin.updateFramePlacement(st.model, st.data, fid).translation
        lin = pin.getFrameVelocity(
            st.model, st.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).linear
        np.testing.assert_allclose(
            swing, [p[0], p[2] - wood.sink, lin[0], lin[2]], atol=KINEMATICS_TOL
        )
        assert z.tolist() == [0.0]


@pytest.mark.parametrize("side", ["left", "right"])
def test_joint_torques_keep_their_power(side: str, rng) -> None:  # type: ignore[no-untyped-def]
    for _ in range(5):
        qf, vf = rng.normal(size=7), rng.normal(size=7)
        tau = np.concatenate([[0.0], rng.normal(size=4)])  # the pivot is passive
        _, v = to_stance(side, qf, vf)
        assert torque_to_floating(side, tau) @ vf == pytest.approx(tau @ v, rel=1e-12)


def test_ground_forces_closed_form_and_virtual_power(wood: CompliantWalker, rng) -> None:  # type: ignore[no-untyped-def]
    """A foot pressed in by ``d`` moving at ``(x', z')``: ``F_n = k d - c z'``, the stance
    foot's grip ``-k_t (x - x_0) - c_t x'`` (the other's ``-c_t x'``) capped at ``mu F_n``;
    their generalized forces do the work ``F . v_foot``."""
    g = wood.ground
    qf, vf, _ = wood.from_stance(
        "left", np.array([0.05, 0.0, -0.1, -0.1, 0.3]), rng.normal(size=5) * 0.3, np.zeros(0)
    )
    feet = wood.feet(qf, vf)
    x, z, dx, dz = feet["left"]
    anchor = x + 1e-4
    forces = wood.contact.forces(qf, vf, "left", anchor)
    fn = -g.stiffness * z - g.damping * dz
    ft = -GRIP_STIFFNESS * (x - anchor) - g.tangential_damping * dx
    assert forces["left"][1] == pytest.approx(max(fn, 0.0), rel=1e-12)
    assert forces["left"][0] == pytest.approx(
        np.clip(ft, -g.friction * fn, g.friction * fn), rel=1e-12
    )
    assert forces["right"].tolist() == [0.0, 0.0]  # the swing foot is above the ground
    # the other role: no spring to the landing place
    forces = wood.contact.forces(qf, vf, "right", anchor)
    ft = -g.tangential_damping * dx
    assert forces["left"][0] == pytest.approx(
        np.clip(ft, -g.friction * fn, g.friction * fn), rel=1e-12
    )
    gen = wood.contact(qf, vf, "left", anchor)
    power = sum(
        forces_i @ feet[s][2:]
        for s, forces_i in wood.contact.forces(qf, vf, "left", anchor).items()
    )
    assert gen @ vf == pytest.approx(power, rel=1e-10)


def test_walks_on_wood_with_its_energy_balanced(wood: CompliantWalker) -> None:
    """A 3 s walk from standing: it does not fall, takes steps, the stance foot sticks, the
    energy has no jump at a touchdown (no impulse on a compliant ground), and the floating
    model's energy changes by the work of all its generalized forces (loops, knee stops,
    ground) plus the knee strikes' jumps."""
    s = SimulationSettings(dt_log=1e-4, rtol=1e-7, atol=1e-7, max_events=1000, method="LSODA")
    res = wood.run(3.0, settings=s)
    assert res.status == "walking", res.message
    assert res.step_times.size >= 4
    assert np.all(res.step_lengths > 0.15)
    g = res.metrics["ground"]
    assert g["max_creep_m"] < 0.2 * SLIP_DISTANCE
    assert g["max_depth_m"] > g["static_sink_m"] > 0
    log = res.world_log
    assert log is not None and set(log.mode) == {"left", "right"}
    work, jumps = 0.0, 0.0
    cut = [0, *[int(np.flatnonzero(log.t == e.t)[-1]) for e in log.events], log.t.size]
    for a, b in zip(cut[:-1], cut[1:], strict=True):
        seg = slice(a, b)
        work += float(np.trapezoid(np.sum(log.tau[seg] * log.v[seg], axis=1), log.t[seg]))
    for e in log.events:
        i = np.flatnonzero(log.t == e.t)
        jump = float(log.energy[i[-1]] - log.energy[i[0]])
        if e.guard == "touchdown":
            assert abs(jump) < 1e-12  # the state is not reset
            assert abs(res.H[i[-1]] - res.H[i[0]]) < 1e-12
        else:
            assert e.guard.startswith("knee strike") and jump <= 1e-12  # inelastic
        jumps += jump
    change = float(log.energy[-1] - log.energy[0])
    total = float(np.trapezoid(np.abs(np.sum(log.tau * log.v, axis=1)), log.t))
    assert abs(change - work - jumps) < BALANCE_RTOL * total


def test_a_slip_ends_the_run() -> None:
    """On the soft carpet the stance foot sinks 2 cm and the swing foot, which clears a rigid
    ground by about 3 cm, lands short at the first step and slides: the run ends with the
    fall ``slip``, the stance foot a slip distance from where it landed."""
    walker = CompliantWalker(1.0, "carpet")
    res = walker.run(2.0)
    assert res.status == "fell" and res.fall == "slip", res.message
    world = res.world_log
    assert world is not None
    side = world.mode[-1]
    x = walker.feet(world.q[-1])[side][0]
    assert abs(x - world.z[-1, -1]) == pytest.approx(SLIP_DISTANCE, abs=1e-6)


def test_bad_ground_is_refused() -> None:
    with pytest.raises(WalkError, match="unknown ground"):
        CompliantWalker(1.0, "ice")
    assert set(FEET) == {"left", "right"}
