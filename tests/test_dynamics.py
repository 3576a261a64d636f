"""Pinocchio against the analytic references, conservation laws and the impact map."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import model
from scipy.integrate import solve_ivp

from ballistic.dofsets import stage_stance
from rotto_dyn.check import (
    check_frontal_impact,
    check_stance_vs_contact,
    compare,
    pairings,
)
from rotto_dyn.impact import ImpactMap
from walking.cli import main

#: free motion conserves the total energy to this relative error over 5 s
RTOL_ENERGY = 1e-8
#: impulse-momentum identities of the impact map (exact up to rounding)
RTOL_MOMENTUM = 1e-10

PAIRS = {p.name: p for p in pairings()}


@pytest.mark.parametrize("name", list(PAIRS))
def test_pinocchio_equals_analytic_model(name: str) -> None:
    results = compare(PAIRS[name], n=100)
    assert {r.quantity for r in results} == {"M", "rnea", "aba", "gravity", "energy"}
    for r in results:
        assert r.n >= 100
        assert r.passed, f"{r.model} {r.quantity}: {r.error:.2e} > {r.tolerance}"


def test_check_detects_a_wrong_reference() -> None:
    """The comparison can fail: a reference with another mass is caught."""
    import dataclasses

    pair = dataclasses.replace(PAIRS["double_pendulum"])
    pair.ref = dataclasses.replace(pair.ref, a22=pair.ref.a22 * 1.001)  # type: ignore[type-var]
    assert not all(r.passed for r in compare(pair, n=10))


@pytest.mark.parametrize(
    "name,side",
    [
        ("double_pendulum", None),
        ("double_pendulum_experimental", None),
        ("frontal", "right"),
        ("compass", "left"),
        ("five_link", "left"),
    ],
)
def test_free_motion_conserves_energy(
    name: str, side: str | None, rng: np.random.Generator
) -> None:
    body = model(name) if side is None else model(name).stance(side)  # type: ignore[arg-type]
    n = body.nv
    zero = np.zeros(n)
    q0 = rng.uniform(-0.5, 0.5, n)
    v0 = rng.normal(size=n) * 0.5

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[n:], body.aba(x[:n], x[n:], zero)])

    sol = solve_ivp(
        f,
        (0.0, 5.0),
        np.concatenate([q0, v0]),
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=False,
    )
    assert sol.success
    h = np.array([body.total_energy(x[:n], x[n:]) for x in sol.y.T])
    scale = max(abs(h[0]), float(np.max([body.kinetic_energy(x[:n], x[n:]) for x in sol.y.T])))
    assert np.max(np.abs(h - h[0])) / scale < RTOL_ENERGY


def test_impulse_dynamics_equals_thesis_impact_equations() -> None:
    results = check_frontal_impact(n=100)
    asserted = [r for r in results if r.tolerance is not None]
    assert len(asserted) == 2
    for r in asserted:
        assert r.passed, f"{r.quantity}: {r.error:.2e}"


@pytest.mark.parametrize(
    "name,dofs",
    [("frontal", None), ("five_link", None), ("compass", None), ("rotto", 14), ("rotto", 5)],
)
def test_impact_conserves_momentum_about_striking_foot(
    name: str, dofs: int | None, rng: np.random.Generator
) -> None:
    r = model(name)
    st = stage_stance(r, "left", dofs) if dofs else r.stance("left")
    # random postures put the striking foot in the air: this tests the map as a formula
    # (ground_tol=None); physical impacts are refused there (test_bad_input)
    im = ImpactMap(st, ground_tol=None)
    fl = st.floating
    lifted = 0
    for _ in range(30):
        q = st.random_configuration(rng, 0.4)
        v = rng.normal(size=st.nv)
        res = im(q, v)
        foot = fl.frame_placement(res.q, st.swing_foot).translation
        pin.forwardKinematics(fl.model, fl.data, res.q, res.v_plus)
        vel = pin.getFrameVelocity(
            fl.model, fl.data, fl.frame_id(st.swing_foot), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        rows = 3 if st.contact == "point" else 6
        # perfectly inelastic: the striking foot stops (3.65)
        assert np.allclose(vel.vector[:rows] if rows == 6 else vel.linear, 0.0, atol=1e-10)
        assert res.energy_loss >= -1e-12 * abs(res.energy_minus)
        # the support swap gives a consistent state in the new stance model
        q_back, v_back = im.new_stance.to_floating(res.q_new, res.v_new)
        assert v_back is not None
        assert np.allclose(
            im.new_stance.total_energy(res.q_new, res.v_new),
            res.energy_plus
            - fl.potential_energy(res.q)
            + im.new_stance.potential_energy(res.q_new),
            rtol=1e-10,
        )
        if res.old_foot_lifts:
            lifted += 1
            assert res.old_foot_vertical_velocity >= 0.0
            assert np.all(res.impulse_old == 0.0)
            # only the striking foot's impulse acts: about that foot the angular momentum
            # changes by the impulse's moment (zero for a point foot) (3.51)
            before = fl.angular_momentum_about(res.q, res.v_minus, foot)
            after = fl.angular_momentum_about(res.q, res.v_plus, foot)
            moment = res.impulse_new[3:] if rows == 6 else np.zeros(3)
            scale = max(np.abs(before).max(), 1e-12)
            assert np.max(np.abs(after - before - moment)) / scale < RTOL_MOMENTUM
            m = fl.total_mass
            _, vc0 = fl.com(res.q, res.v_minus)  # type: ignore[misc]
            _, vc1 = fl.com(res.q, res.v_plus)  # type: ignore[misc]
            assert np.allclose(m * (vc1 - vc0), res.impulse_new[:3], rtol=1e-9, atol=1e-9)
        else:
            pin.forwardKinematics(fl.model, fl.data, res.q, res.v_plus)
            old = pin.getFrameVelocity(
                fl.model, fl.data, fl.frame_id(st.foot), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            assert np.allclose(old.linear, 0.0, atol=1e-9)
    assert lifted > 0


def test_stance_model_equals_contact_constrained_free_flyer() -> None:
    for r in check_stance_vs_contact(n=20):
        assert r.passed, f"{r.model}: {r.error:.2e}"


def test_rotto_check_cli_passes(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["check", "--states", "10"]) == 0
    out = capsys.readouterr().out
    assert "comparisons hold" in out and "FAIL" not in out
