"""3-D sole contact (rotto_dyn.contact3d): the spatial floating model and the ground's law,
checked against a free-flyer model, conservation, a static balance and Coulomb sliding."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import model

from rotto_dyn.compliant import Ground
from rotto_dyn.contact3d import BASE, ContactError, SoleContact, sole_points, spatial_floating
from rotto_dyn.errors import RottoError
from rotto_dyn.hybrid import Mode, SimulationSettings, simulate
from rotto_dyn.params import gravity, parameters

FEET = {"left": "left_sole", "right": "right_sole"}
#: the spatial model's potential energy equals the free-flyer model's (round-off)
RTOL_MODEL = 1e-10
#: the kinetic energies agree to the central difference's error in the twist (O(h) from
#: the frame it is taken in)
RTOL_TWIST = 1e-5
#: an elastic, frictionless ground conserves robot + ground energy to the integrator's
#: accuracy
RTOL_ELASTIC = 1e-6
#: a damped ground settles a standing body to its static balance within this [m]
TOL_STATIC = 1e-6
#: Coulomb sliding: the distance to rest ``v^2 / (2 mu g)`` within this fraction (the
#: regularised friction's viscous grip acts below a few mm/s)
RTOL_SLIDE = 0.03


@pytest.fixture(scope="module")
def rigid():  # type: ignore[no-untyped-def]
    """ROTTO with every joint locked straight: one rigid body on its two soles."""
    robot = model("rotto")
    return spatial_floating(robot.locked_variant({j: 0.0 for j in robot.all_joint_names}))


def _standing(body, height: float = 0.0) -> np.ndarray:  # type: ignore[no-untyped-def]
    q = np.zeros(body.nq)
    q[2] = -body.frame_placement(q, "left_sole").translation[2] + height
    return q


def test_spatial_model_moves_as_the_free_flyer_model(rng) -> None:  # type: ignore[no-untyped-def]
    robot = model("rotto")
    body = spatial_floating(robot)
    assert body.joint_names[:6] == list(BASE) and body.nv == 6 + 24
    assert body.total_mass == pytest.approx(robot.total_mass)
    fid_s = body.frame_id(robot.root_link)
    for _ in range(3):
        q = rng.uniform(-0.5, 0.5, body.nq)
        v = rng.uniform(-1.0, 1.0, body.nv)
        place = body.frame_placement(q, robot.root_link)
        qf = np.concatenate([place.translation, pin.Quaternion(place.rotation).coeffs(), q[6:]])
        h = 1e-6
        ends = []
        for sign in (-1.0, 1.0):
            pin.framesForwardKinematics(body.model, body.data, q + sign * h * v)
            ends.append(body.data.oMf[fid_s].copy())
        # the free flyer's velocity is the root's twist in its own frame
        vf = np.concatenate([pin.log6(ends[0].actInv(ends[1])).vector / (2 * h), v[6:]])
        assert body.potential_energy(q) == pytest.approx(robot.potential_energy(qf), rel=RTOL_MODEL)
        assert body.kinetic_energy(q, v) == pytest.approx(
            robot.kinetic_energy(qf, vf), rel=RTOL_TWIST
        )
        assert np.allclose(body.com(q), robot.com(qf), atol=1e-12)


def test_sole_points_are_the_foot_box_corners() -> None:
    p = parameters("rotto")
    pts = sole_points()
    assert pts.shape == (4, 3)
    assert pts[:, 0].min() == pytest.approx(p["foot_forward"] - p["foot_length"] / 2)
    assert pts[:, 0].max() == pytest.approx(p["foot_forward"] + p["foot_length"] / 2)
    assert np.ptp(pts[:, 1]) == pytest.approx(p["foot_width"])
    assert sole_points(3, 5).shape == (15, 3)
    with pytest.raises(ContactError, match="2 by 2"):
        sole_points(1, 2)


def _run(
    body, ground: Ground, q0, v0, t_end: float, tol: float = 1e-10, method: str = "RK45", **kw
):  # type: ignore[no-untyped-def]
    contact = SoleContact(body, FEET, ground, **kw)
    log = simulate(
        {"g": Mode("g", body, external=contact)},
        "g",
        q0,
        v0,
        t_end,
        settings=SimulationSettings(rtol=tol, atol=tol, dt_log=1e-3, method=method),
    )
    assert log.status == "completed", log.message
    return contact, log


def _stored(contact, log) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Robot and ground energy along a log [J]."""
    return log.energy + np.array([contact.elastic_energy(q) for q in log.q])


def _pressed(contact, log) -> np.ndarray:  # type: ignore[no-untyped-def]
    """How many sole points press into the ground, sample by sample."""
    return np.array(
        [
            sum(int(f.touching.sum()) for f in contact.feet(q, v).values())
            for q, v in zip(log.q, log.v, strict=True)
        ]
    )


def test_elastic_frictionless_ground_conserves_energy(rigid) -> None:  # type: ignore[no-untyped-def]
    """Dropped tilted and spinning from 1 cm on undamped springs without friction: it
    bounces, points land and lift, and nothing is lost."""
    q0 = _standing(rigid, 0.01)
    q0[4], q0[5] = 0.03, -0.05
    v0 = np.zeros(rigid.nv)
    v0[:6] = [0.05, -0.03, 0.0, 0.4, 0.2, -0.3]
    contact, log = _run(rigid, Ground(5e4, 0.0, 0.0, 0.0), q0, v0, 0.5, method="DOP853")
    total = _stored(contact, log)
    assert np.max(np.abs(total - total[0])) / abs(total[0]) < RTOL_ELASTIC
    pressed = _pressed(contact, log)
    assert np.mean(pressed > 0) > 0.3 and np.any(np.diff(pressed) < 0)  # landed, and lifted


def test_damped_ground_settles_to_the_static_balance(rigid) -> None:  # type: ignore[no-untyped-def]
    """At rest the points' mean sink is ``m g / (2 k)`` (each sole carries its ground's
    stiffness ``k``) and the centre of pressure is under the centre of mass."""
    ground = Ground(5e4, 1e4, 2000.0, 0.8)  # damped near critically: it settles in 3 s
    contact, log = _run(rigid, ground, _standing(rigid), np.zeros(rigid.nv), 3.0, tol=1e-9)
    q, v = log.q[-1], log.v[-1]
    feet = contact.feet(q, v).values()
    depth = np.concatenate([-f.points[:, 2] for f in feet])
    weight = rigid.total_mass * gravity()
    assert np.mean(depth) == pytest.approx(weight / (2 * ground.stiffness), abs=TOL_STATIC)
    force = sum(f.force for f in feet)
    # up to the dampers' force of what motion is left
    speed = max(float(np.max(np.abs(f.velocities[:, 2]))) for f in feet)
    assert abs(force[2] - weight) <= ground.damping * speed + 1e-9
    cop = sum(f.force[2] * f.cop for f in feet) / force[2]
    assert np.allclose(cop[:2], np.asarray(rigid.com(q))[:2], atol=TOL_STATIC)
    assert np.max(np.abs(log.v[-1])) < 1e-5


def test_sliding_stops_where_coulomb_friction_says(rigid) -> None:  # type: ignore[no-untyped-def]
    """Launched along the ground at ``v0``, it slides ``v0^2 / (2 mu g)`` and stops, and the
    ground never gives energy back (a damped, slipping ground only dissipates). RK45: the
    switches between sticking and slipping cost LSODA's Jacobians dearly."""
    mu, v0x = 0.05, 0.3
    ground = Ground(5e4, 2000.0, 2000.0, mu)
    q0 = _standing(rigid, -rigid.total_mass * gravity() / (2 * ground.stiffness))
    v0 = np.zeros(rigid.nv)
    v0[0] = v0x
    contact, log = _run(rigid, ground, q0, v0, 0.8, tol=1e-8, method="RK45")
    stop = int(np.argmax(log.v[:, 0] <= 0.0))
    assert stop > 0  # it stopped (then it rocks on its soles, which moves the pelvis back)
    slid = log.q[stop, 0] - q0[0]
    assert slid == pytest.approx(v0x**2 / (2 * mu * gravity()), rel=RTOL_SLIDE)
    total = _stored(contact, log)
    assert np.all(np.diff(total) <= 1e-9 * abs(total[0]))


#: a steady creep's speed against its closed form, relative (the body rocks on in pitch as it
#: creeps, which moves the sole frames a little)
RTOL_CREEP = 0.02


def test_a_slip_speed_bounds_the_creep_under_a_lasting_load(rigid) -> None:  # type: ignore[no-untyped-def]
    """Pushed along x by a lasting force ``F`` far below the friction cap, the body creeps:
    with the surface's grip alone at ``F / (2 c_t)`` (``c_t`` is a foot's); with a slip speed
    ``v_s`` every point grips with ``mu F_n / v_s``, so the soles together with
    ``mu m g / v_s`` and the creep is ``F v_s / (mu m g)``."""
    ground = Ground.surface("wood")
    weight = rigid.total_mass * gravity()
    F, v_s = 0.05 * ground.friction * weight, 5e-3
    q0 = _standing(rigid, -weight / (2 * ground.stiffness))
    speeds = []
    for slip in (None, v_s):
        contact = SoleContact(rigid, FEET, ground, slip_speed=slip)

        def pushed(t: float, q: np.ndarray, v: np.ndarray, c: SoleContact = contact) -> np.ndarray:
            tau = c(t, q, v)
            tau[0] += F  # a force along x through the root's origin
            return tau

        log = simulate(
            {"g": Mode("g", rigid, external=pushed)},
            "g",
            q0,
            np.zeros(rigid.nv),
            2.0,
            settings=SimulationSettings(rtol=1e-9, atol=1e-9, dt_log=1e-3, method="RK45"),
        )
        assert log.status == "completed", log.message
        x = [rigid.frame_placement(log.q[k], "left_sole").translation[0] for k in (1000, -1)]
        speeds.append((x[1] - x[0]) / (log.t[-1] - log.t[1000]))
    assert speeds[0] == pytest.approx(F / (2 * ground.tangential_damping), rel=RTOL_CREEP)
    assert speeds[1] == pytest.approx(F * v_s / (ground.friction * weight), rel=RTOL_CREEP)
    with pytest.raises(ContactError, match="slip speed"):
        SoleContact(rigid, FEET, ground, slip_speed=0.0)


def test_bad_contacts_are_refused(rigid) -> None:  # type: ignore[no-untyped-def]
    ground = Ground.surface("wood")
    with pytest.raises(ContactError, match="shape"):
        SoleContact(rigid, FEET, ground, points=np.zeros((3, 2)))
    with pytest.raises(ContactError, match="at least one foot"):
        SoleContact(rigid, {}, ground)
    with pytest.raises(RottoError, match="no feet"):
        spatial_floating(model("vlp"))


#: the law's derivatives against its central differences, relative to the largest entry
RTOL_LAW = 1e-6
#: the generalized forces' derivatives (:meth:`SoleContact.derivatives`) against central
#: differences of the forces, relative to the largest entry. By ``q``: the terms of the
#: soles' geometry turning under the force are left out (``|F| r`` against ``k r^2``;
#: measured 1.7e-3 to 3.2e-3 on these states); by ``v``: exact but for the differences'
#: rounding (measured 3e-10)
RTOL_TAU_Q, RTOL_TAU_V = 1e-2, 1e-7


def _law_difference(contact: SoleContact, P: np.ndarray, V: np.ndarray, h: float = 1e-7):  # type: ignore[no-untyped-def]
    """``d f_i / d p_i`` and ``d f_i / d v_i`` by central differences of the law."""
    n = len(P)
    Dp, Dv = np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    for c in range(3):
        e = np.zeros(3)
        e[c] = h
        for D, (X, Y) in ((Dp, (P + e, P - e)), (Dv, (V + e, V - e))):
            args = ((X, V), (Y, V)) if D is Dp else ((P, X), (P, Y))
            D[:, :, c] = (contact._law(*args[0])[0] - contact._law(*args[1])[0]) / (2 * h)
    return Dp, Dv


@pytest.mark.parametrize("slip_speed", [None, 5e-3])
def test_the_contact_law_s_derivatives_are_its_differences(rigid, rng, slip_speed) -> None:  # type: ignore[no-untyped-def]
    """Points off the ground, pressed and sticking, pressed and slipping (seeded), with and
    without a slip speed: every derivative as the law's central differences."""
    contact = SoleContact(rigid, FEET, Ground.surface("wood"), slip_speed=slip_speed)
    P = rng.uniform(-1e-3, 1e-3, (40, 3))
    V = np.concatenate([rng.uniform(-1e-3, 1e-3, (20, 3)), rng.uniform(-0.3, 0.3, (20, 3))])
    F, touching, slipping = contact._law(P, V)
    assert 5 <= int((touching & slipping).sum()) and 5 <= int((touching & ~slipping).sum())
    Dp, Dv = contact.law_derivatives(P, V)
    Ep, Ev = _law_difference(contact, P, V)
    scale = max(np.abs(Ep).max(), np.abs(Ev).max())
    assert np.abs(Dp - Ep).max() < RTOL_LAW * scale
    assert np.abs(Dv - Ev).max() < RTOL_LAW * scale
    assert not Dp[~touching].any() and not Dv[~touching].any()


def test_the_contact_s_generalized_derivatives_match_its_differences(rng) -> None:  # type: ignore[no-untyped-def]
    """ROTTO free on wood, its soles pressed in, tilted and moving (seeded states):
    :meth:`SoleContact.derivatives` as central differences of the generalized forces."""
    body = spatial_floating(model("rotto"))
    contact = SoleContact(body, FEET, Ground.surface("wood"), slip_speed=5e-3)
    h = 1e-7
    for _ in range(3):
        q = 0.01 * rng.standard_normal(body.nq)
        q[2] = 0.0
        v = 0.05 * rng.standard_normal(body.nv)
        q[2] = -min(float(f.points[:, 2].min()) for f in contact.feet(q, v).values()) - 5e-3
        feet = contact.feet(q, v).values()
        assert sum(int(f.touching.sum()) for f in feet) >= 2
        assert any(f.slipping.any() for f in feet)
        dq, dv = contact.derivatives(0.0, q, v)
        Eq, Ev = np.zeros_like(dq), np.zeros_like(dv)
        for j in range(body.nv):
            e = np.zeros(body.nv)
            e[j] = h
            Eq[:, j] = (contact(0.0, q + e, v) - contact(0.0, q - e, v)) / (2 * h)
            Ev[:, j] = (contact(0.0, q, v + e) - contact(0.0, q, v - e)) / (2 * h)
        assert np.abs(dq - Eq).max() < RTOL_TAU_Q * np.abs(Eq).max()
        assert np.abs(dv - Ev).max() < RTOL_TAU_V * np.abs(Ev).max()
