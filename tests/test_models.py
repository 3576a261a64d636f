"""URDFs, loading, graph-built models, stance models, reduced models, mirror symmetry."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from conftest import model

from ballistic.dofsets import dof_set, stage_dofs, stage_stance
from rotto_dyn import urdfgen
from rotto_dyn.mirror import mirror_matrix
from rotto_dyn.model import MODELS, load_model
from rotto_dyn.params import load_parameters, urdf_dir

#: graph-built vs Pinocchio's URDF parser, conversions, reduced vs full: exact up to
#: rounding, so a tight relative tolerance
RTOL_SAME = 1e-10
N_STATES = 100

BIPEDS = [n for n, s in MODELS.items() if s.feet]


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b))) / max(float(np.max(np.abs(b))), 1e-300)


def test_urdfs_match_parameter_file() -> None:
    assert urdfgen.write_all(check=True) == []


def test_every_parameter_cites_a_source() -> None:
    for name, pset in load_parameters().items():
        for key, p in pset.items():
            assert p.source.strip(), f"[{name}].{key} has no source"
            assert p.assumed or any(ch.isdigit() for ch in p.source), f"[{name}].{key}"


@pytest.mark.parametrize("name", list(MODELS))
def test_urdf_parses_with_yourdfpy_and_pinocchio(name: str) -> None:
    path = urdf_dir() / f"{name}.urdf"
    u = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=False)
    m = pin.buildModelFromUrdf(str(path))
    assert len(u.actuated_joint_names) == m.nv


def test_rotto_has_thirty_dof_and_thesis_masses() -> None:
    r = model("rotto")
    assert (r.nq, r.nv) == (31, 30)
    assert len(r.actuated_joint_names) == 24
    heavy = {
        "pelvis",
        "torso",
        "left_thigh",
        "right_thigh",
        "left_shank",
        "right_shank",
        "left_foot",
        "right_foot",
    }
    masses = {k: v.mass for k, v in r.link_inertias.items() if v.mass > 0}
    assert heavy <= masses.keys()
    for leg in ("left_thigh", "right_thigh", "left_shank", "right_shank"):
        assert masses[leg] == pytest.approx(2.2)  # section 5.3
    legs = {f"{s}_{part}" for s in ("left", "right") for part in ("thigh", "shank", "foot")}
    upper = sum(m for k, m in masses.items() if k not in legs)
    assert upper == pytest.approx(12.0)  # section 5.3, m_4
    # (3.82): OB = 0.714 m and gamma1 = 9.26 deg between the sole point and the pelvis joint
    q = r.neutral()
    sole = r.frame_placement(q, "left_sole").translation
    b = r.frame_placement(q, "torso_yaw_link").translation
    d = b - sole
    assert np.linalg.norm(d[1:]) == pytest.approx(0.714, abs=1e-12)
    assert np.degrees(np.arctan2(-d[1], d[2])) == pytest.approx(9.26, abs=1e-12)


@pytest.mark.parametrize("name", list(MODELS))
def test_graph_model_equals_urdf_parser(name: str, rng: np.random.Generator) -> None:
    r = model(name)
    path = str(r.path)
    ref = (
        pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        if r.spec.base == "free_flyer"
        else pin.buildModelFromUrdf(path)
    )
    ref.gravity = r.model.gravity
    rd = ref.createData()
    # joint order may differ: permutation by name
    perm = [
        r.idx_v(ref.names[j]) if ref.names[j] != "root_joint" else None
        for j in range(1, ref.njoints)
    ]
    for _ in range(20):
        q = r.random_configuration(rng)
        v, a = rng.normal(size=r.nv), rng.normal(size=r.nv)
        qr, vr, ar = np.zeros(ref.nq), np.zeros(ref.nv), np.zeros(ref.nv)
        for j in range(1, ref.njoints):
            jm, src = ref.joints[j], perm[j - 1]
            if src is None:
                qr[:7], vr[:6], ar[:6] = q[:7], v[:6], a[:6]
            else:
                qr[jm.idx_q], vr[jm.idx_v], ar[jm.idx_v] = q[r.idx_q(ref.names[j])], v[src], a[src]
        tau_ref = pin.rnea(ref, rd, qr, vr, ar)
        tau = r.rnea(q, v, a)
        for j in range(1, ref.njoints):
            jm, src = ref.joints[j], perm[j - 1]
            got = tau[:6] if src is None else tau[src : src + 1]
            want = tau_ref[jm.idx_v : jm.idx_v + jm.nv]
            assert np.allclose(got, want, rtol=RTOL_SAME, atol=RTOL_SAME * np.abs(tau_ref).max())
        assert r.total_energy(q, v) == pytest.approx(
            pin.computeMechanicalEnergy(ref, rd, qr, vr), rel=RTOL_SAME
        )


@pytest.mark.parametrize("name", BIPEDS)
@pytest.mark.parametrize("side", ["left", "right"])
def test_stance_conversion_round_trip(name: str, side: str, rng: np.random.Generator) -> None:
    st = model(name).stance(side)  # type: ignore[arg-type]
    fl = st.floating
    for _ in range(20):
        q = st.random_configuration(rng, 0.8)
        v = rng.normal(size=st.nv)
        q_ff, v_ff = st.to_floating(q, v)
        assert v_ff is not None
        # stance foot at the origin, at rest
        foot = fl.frame_placement(q_ff, st.foot)
        assert np.allclose(foot.translation, 0.0, atol=1e-12)
        pin.forwardKinematics(fl.model, fl.data, q_ff, v_ff)
        vel = pin.getFrameVelocity(
            fl.model, fl.data, fl.frame_id(st.foot), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        # a point foot turns about its pivot; a sole is welded
        assert np.allclose(vel.linear, 0.0, atol=1e-12)
        if st.pivot is None:
            assert np.allclose(vel.angular, 0.0, atol=1e-12)
        assert st.total_energy(q, v) == pytest.approx(fl.total_energy(q_ff, v_ff), rel=RTOL_SAME)
        assert np.allclose(st.com(q), fl.com(q_ff), atol=1e-12)
        q2, v2, _ = st.from_floating(q_ff, v_ff)
        assert np.allclose(q2, q, atol=1e-12) and np.allclose(v2, v, atol=1e-12)


def test_dof_ladder_sizes() -> None:
    r = model("rotto")
    for side in ("left", "right"):
        prev: set[str] = set()
        for n in stage_dofs(r):
            st = stage_stance(r, side, n)  # type: ignore[arg-type]
            assert st.nv == n
            assert set(st.joint_names) == set(dof_set(r, n, side))
            assert prev <= set(st.joint_names)
            prev = set(st.joint_names)
    five = stage_stance(r, "left", 5)
    assert set(five.joint_names) == {
        "left_ankle_pitch",
        "left_knee_pitch",
        "right_knee_pitch",
        "left_hip_pitch",
        "right_hip_pitch",
    }


def test_reduced_model_equals_full_with_joints_held(rng: np.random.Generator) -> None:
    r = model("rotto")
    full = r.stance("left")
    reference = {"left_shoulder_yaw": 0.2, "right_elbow_pitch": -0.4, "neck_pitch": 0.1}
    red = stage_stance(r, "left", 14, reference)
    for _ in range(N_STATES // 4):
        q = red.random_configuration(rng, 0.6)
        v, tau = rng.normal(size=red.nv), rng.normal(size=red.nv)
        qf, vf = full.neutral(), np.zeros(full.nv)
        for name, val in reference.items():
            qf[full.idx_q(name)] = val
        idx = [full.idx_v(n) for n in red.joint_names]
        for k, n in enumerate(red.joint_names):
            qf[full.idx_q(n)] = q[red.idx_q(n)]
            vf[idx[k]] = v[red.idx_v(n)]
        M = full.mass_matrix(qf)[np.ix_(idx, idx)]
        h = full.nonlinear_effects(qf, vf)[idx]
        order = [red.idx_v(n) for n in red.joint_names]
        a_ref = np.linalg.solve(M, tau[order] - h)
        assert rel(red.aba(q, v, tau)[order], a_ref) < RTOL_SAME
        assert red.total_energy(q, v) == pytest.approx(full.total_energy(qf, vf), rel=RTOL_SAME)


def test_graph_lock_equals_pin_build_reduced_model(rng: np.random.Generator) -> None:
    r = model("rotto")
    lock = {"left_elbow_pitch": -0.3, "torso_pitch": 0.1, "right_ankle_roll": 0.05}
    graph_locked = r.locked_variant(lock)
    q_ref = r.neutral()
    for n, val in lock.items():
        q_ref[r.idx_q(n)] = val
    pin_reduced = pin.buildReducedModel(r.model, [r.joint_id(n) for n in lock], q_ref)
    pd = pin_reduced.createData()
    for _ in range(20):
        q = graph_locked.random_configuration(rng, 0.6)
        v = rng.normal(size=graph_locked.nv)
        qp, vp = np.zeros(pin_reduced.nq), np.zeros(pin_reduced.nv)
        qp[:7], vp[:6] = q[:7], v[:6]
        for n in graph_locked.actuated_joint_names:
            j = pin_reduced.getJointId(n)
            qp[pin_reduced.idx_qs[j]] = q[graph_locked.idx_q(n)]
            vp[pin_reduced.idx_vs[j]] = v[graph_locked.idx_v(n)]
        assert graph_locked.total_energy(q, v) == pytest.approx(
            pin.computeMechanicalEnergy(pin_reduced, pd, qp, vp), rel=RTOL_SAME
        )


MIRRORED_SIGN = ("roll", "yaw")


def test_rotto_left_and_right_stance_are_mirror_images(rng: np.random.Generator) -> None:
    r = model("rotto")
    left, right = r.stance("left"), r.stance("right")

    def mirror_name(n: str) -> str:
        if n.startswith("left_"):
            return "right_" + n[5:]
        if n.startswith("right_"):
            return "left_" + n[6:]
        return n

    P = np.zeros((right.nv, left.nv))
    for n in left.joint_names:
        sign = -1.0 if n.endswith(MIRRORED_SIGN) else 1.0
        P[right.idx_v(mirror_name(n)), left.idx_v(n)] = sign
    # the one mirror module agrees with this hand-built rule (names and joint axes there)
    np.testing.assert_array_equal(mirror_matrix(left, right), P)
    for _ in range(N_STATES // 4):
        q = left.random_configuration(rng)
        v, a = rng.normal(size=left.nv), rng.normal(size=left.nv)
        qr = P @ q
        assert rel(right.mass_matrix(qr), P @ left.mass_matrix(q) @ P.T) < RTOL_SAME
        assert rel(right.rnea(qr, P @ v, P @ a), P @ left.rnea(q, v, a)) < RTOL_SAME
        assert right.total_energy(qr, P @ v) == pytest.approx(
            left.total_energy(q, v), rel=RTOL_SAME
        )
        cl, cr = left.com(q), right.com(qr)
        assert np.allclose(cr, cl * np.array([1.0, -1.0, 1.0]), atol=1e-12)


def test_load_by_path_fixed_base() -> None:
    r = load_model(urdf_dir() / "double_pendulum.urdf")
    assert r.nv == 2 and r.spec.base == "fixed"
