"""ROTTO's 3-D dynamics in MuJoCo (:mod:`walking.walkers.spatial.mujoco_engine`) against rotto's
own:
the model and the state mapping, standing, and the frontal rocking of
:mod:`walking.walkers.spatial.frontal` driven by the same controller objects on MuJoCo's contacts.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from conftest import ROCKING_HS, ROCKING_S, ROTTO_ROCKING

from rotto_dyn.hybrid import Guard
from rotto_dyn.params import gravity
from walking.errors import ControllerError
from walking.walkers.spatial.frontal import FrontalLaw, SwingController, SwingRun
from walking.walkers.spatial.robot import LegLoops, Rotto3D

if os.environ.get("CI"):
    import mujoco  # a dev dependency: under CI its absence fails the run
else:
    mujoco = pytest.importorskip("mujoco")

from walking.walkers.spatial.mujoco_engine import CONTROL_STEP, MujocoRotto  # noqa: E402
from walking.walkers.spatial.mujoco_model import TIMESTEP, MujocoEngineError  # noqa: E402

#: the brief's bound on the masses of two models built from the same URDF
RTOL_MASS = 1e-9
#: the state mapping is a few trigonometric operations on numbers of order 1: rounding only
ATOL_ROUNDTRIP = 1e-12
#: central differences of ``mj_integratePos`` over +-DT_FD: truncation O(DT_FD^2) = 1e-12,
#: rounding 1e-16 / DT_FD = 1e-10
DT_FD = 1e-6
ATOL_FD = 1e-7
#: two implementations of the same rigid-body energies from the same URDF: rounding, relative
RTOL_ENERGY = 1e-9
#: random states per check
N_STATES = 20
#: standing: the pelvis's drift after settling [m] (the brief's bound)
DRIFT = 1e-3
#: standing: each sole's share of the weight, off one half by at most this (a few %; the
#: straight, symmetric robot splits it evenly, MuJoCo's soft contacts to 1e-4 N)
SHARE = 0.03
#: rocking: a foot counts as off the ground below this vertical force [N] (the brief's)
LIFT_FORCE = 1.0
#: rocking: each foot off the ground at least this share of the run
LIFT_SHARE = 0.15
#: rocking: at least this many support changes in RUN_S seconds, at HS: the length and set
#: point of rotto's rocking it is set beside (:func:`conftest.rotto_rocking`, shared with
#: tests/test_spatial_frontal.py in one xdist group)
CROSSINGS = 8
RUN_S, HS = ROCKING_S, ROCKING_HS
pytestmark = pytest.mark.xdist_group(ROTTO_ROCKING)
#: MuJoCo's ground is not rotto's (soles sinking 3.7/1.6 mm at heel/toe against 3.0/1.3 mm):
#: the rocking's period and amplitude may differ by this share from rotto's
RTOL_ROCKING = 0.15
#: the last oscillation's mean energy within this share of the set point: the reaching
#: law's integral has not quite converged after 6 s (rotto: 0.9 % below)
RTOL_HS = 0.03
#: a push's centre-of-mass velocity change in MuJoCo against P / m (round-off) [m/s]
PUSH_JUMP = 1e-9


@pytest.fixture(scope="module")
def robot() -> Rotto3D:
    return Rotto3D("wood")  # the ground of :func:`conftest.rotto_rocking`


@pytest.fixture(scope="module")
def engine(robot: Rotto3D) -> MujocoRotto:
    return MujocoRotto(robot)


def random_state(robot: Rotto3D, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Rotto's (q, v): the root anywhere near the origin, any yaw and roll, a pitch away
    from the Euler angles' singularity at 90 deg, the legs within +-1 rad."""
    q = np.zeros(robot.body.nq)
    q[0:3] = rng.normal(size=3)
    q[3] = rng.uniform(-math.pi, math.pi)
    q[4] = rng.uniform(-1.3, 1.3)
    q[5] = rng.uniform(-math.pi, math.pi)
    q[robot.legs] = rng.uniform(-1.0, 1.0, size=len(robot.legs))
    return q, rng.normal(size=robot.body.nv)


# ------------------------------------------------------------------ the model
def test_model_matches_rotto(robot: Rotto3D, engine: MujocoRotto) -> None:
    m = engine.model
    assert engine.mass == pytest.approx(robot.mass, rel=RTOL_MASS)
    assert m.nv == robot.body.nv == 18
    assert m.ngeom == 3  # the ground and the two soles, nothing else
    assert np.allclose(m.opt.gravity, [0.0, 0.0, -gravity()], rtol=0, atol=0)
    for extra in (m.dof_armature, m.dof_damping, m.dof_frictionloss, m.jnt_stiffness):
        assert not extra.any()
    assert not m.jnt_limited.any()


def test_state_mapping_round_trips(
    robot: Rotto3D, engine: MujocoRotto, rng: np.random.Generator
) -> None:
    d = mujoco.MjData(engine.model)
    for _ in range(N_STATES):
        q, v = random_state(robot, rng)
        engine.from_rotto(q, v, d)
        q2, v2 = engine.to_rotto(d)
        assert np.abs(q2 - q).max() < ATOL_ROUNDTRIP
        assert np.abs(v2 - v).max() < ATOL_ROUNDTRIP
        # and from MuJoCo's side: any quaternion (up to its sign), any velocity
        qpos, qvel = d.qpos.copy(), rng.normal(size=engine.model.nv)
        quat = rng.normal(size=4)
        qpos[3:7] = quat / np.linalg.norm(quat)
        d.qpos[:], d.qvel[:] = qpos, qvel
        engine.from_rotto(*engine.to_rotto(d), d)
        sign = np.sign(d.qpos[3:7] @ qpos[3:7])
        assert np.abs(d.qpos[3:7] * sign - qpos[3:7]).max() < ATOL_ROUNDTRIP
        assert np.abs(np.delete(d.qpos - qpos, range(3, 7))).max() < ATOL_ROUNDTRIP
        assert np.abs(d.qvel - qvel).max() < ATOL_ROUNDTRIP


def test_velocity_mapping_follows_mujocos_free_joint(
    robot: Rotto3D, engine: MujocoRotto, rng: np.random.Generator
) -> None:
    """Rotto's ``v`` is the rate of its ``q``: MuJoCo's own integration of ``qvel`` over
    +-DT_FD, mapped back, differentiates to ``v`` (this fixes which frame MuJoCo's free
    joint angular velocity is in)."""
    m = engine.model
    for _ in range(N_STATES):
        q, v = random_state(robot, rng)
        d = mujoco.MjData(m)
        engine.from_rotto(q, v, d)
        ends = []
        for sign in (1.0, -1.0):
            qpos = d.qpos.copy()
            mujoco.mj_integratePos(m, qpos, d.qvel, sign * DT_FD)
            other = mujoco.MjData(m)
            other.qpos[:] = qpos
            ends.append(engine.to_rotto(other, yaw_near=q[3])[0])
        assert np.abs((ends[0] - ends[1]) / (2 * DT_FD) - v).max() < ATOL_FD


def test_energies_match_pinocchio(
    robot: Rotto3D, engine: MujocoRotto, rng: np.random.Generator
) -> None:
    V_prev = None
    for _ in range(N_STATES):
        q, v = random_state(robot, rng)
        T, V = engine.energies(q, v)
        assert T == pytest.approx(robot.body.kinetic_energy(q, v), rel=RTOL_ENERGY)
        V_ours = robot.body.potential_energy(q)
        if V_prev is not None:
            assert V - V_prev[0] == pytest.approx(V_ours - V_prev[1], rel=RTOL_ENERGY)
        V_prev = (V, V_ours)


def test_both_engines_carry_the_rotors_armature(robot: Rotto3D, rng: np.random.Generator) -> None:
    """``Rotto3D(armature=I_a)`` gives each leg motor a rotor: on both engines the kinetic
    energy is the armature-free robot's plus ``I_a v_j^2 / 2`` over the leg joints (MuJoCo's
    from its own mass matrix, rotto's from Pinocchio's)."""
    rotors = Rotto3D("wood", armature=0.05)
    theirs = MujocoRotto(rotors)
    for _ in range(N_STATES):
        q, v = random_state(robot, rng)
        extra = 0.5 * 0.05 * float(np.sum(v[robot.legs] ** 2))
        bare = robot.body.kinetic_energy(q, v)
        assert rotors.body.kinetic_energy(q, v) == pytest.approx(bare + extra, rel=RTOL_ENERGY)
        assert theirs.energies(q, v)[0] == pytest.approx(bare + extra, rel=RTOL_ENERGY)


# ------------------------------------------------------------------ standing
def test_standing_holds_still_on_both_soles(robot: Rotto3D, engine: MujocoRotto) -> None:
    ref = robot.posture()
    loops = LegLoops(lambda t, q, v: ref, robot.legs, robot.body.nv, robot.gains)
    log = engine.run(loops, 5.0)
    assert log.status == "completed", log.message
    drift = np.linalg.norm(log.q[:, 0:3] - log.q[0, 0:3], axis=1).max()
    share = log.extras["normal"] / (robot.mass * gravity())
    print(
        f"\nMuJoCo standing: {log.wall_s / log.duration:.2f} s wall per simulated s, "
        f"drift {drift * 1e3:.4f} mm, sole shares {share.mean(axis=0)}"
    )
    assert drift < DRIFT
    assert np.abs(share - 0.5).max() < SHARE


# ------------------------------------------------------------------ frontal rocking
def test_frontal_rocking_in_mujoco(
    robot: Rotto3D, engine: MujocoRotto, rotto_rocking: SwingRun
) -> None:
    def Hs(t: float) -> float:
        return HS

    ctrl = SwingController(robot, FrontalLaw(robot.energy, Hs, "reaching"), robot.bent())
    q0, v0 = engine.standing(robot.bent())
    log = engine.run(ctrl, RUN_S, q0, v0, z0=ctrl.law.start(0.0, robot.energy(q0, v0)))
    assert log.status == "completed", log.message
    normal = log.extras["normal"]
    run = SwingRun(log, Hs, log.energy, log.q[:, 5].copy(), log.v[:, 5].copy(), normal)
    crossings = run.crossings()
    periods = np.diff(crossings[::2])
    ends, means = run.cycle_means()
    lift = run.lift_times(LIFT_FORCE) / log.duration
    late = log.t > log.t[-1] - 2.0
    amplitude = math.degrees(float(np.abs(run.phi[late]).max()))
    print(
        f"\nMuJoCo rocking: {log.wall_s / log.duration:.2f} s wall per simulated s, "
        f"{len(crossings)} support changes, periods {np.round(periods, 3)} s, "
        f"amplitude {amplitude:.2f} deg (last 2 s), cycle means {np.round(means, 3)} J, "
        f"feet off {np.round(lift, 3)}"
    )
    assert len(crossings) >= CROSSINGS
    assert (lift >= LIFT_SHARE).all()
    assert not (normal < LIFT_FORCE).all(axis=1).any()  # never both feet off at once
    assert means[-1] == pytest.approx(HS, rel=RTOL_HS)
    assert not robot.outside_limits(log.q)
    # rotto's own rocking: the same law and set point on its compliant wood
    ours = rotto_rocking
    ours_late = ours.t > ours.t[-1] - 2.0
    ours_periods = np.diff(ours.crossings()[::2])
    ours_amplitude = math.degrees(float(np.abs(ours.phi[ours_late]).max()))
    print(f"rotto rocking: periods {np.round(ours_periods, 3)} s, amplitude {ours_amplitude:.2f}")
    assert periods[-3:].mean() == pytest.approx(ours_periods[-3:].mean(), rel=RTOL_ROCKING)
    assert amplitude == pytest.approx(ours_amplitude, rel=RTOL_ROCKING)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("step", [0.0, -5e-5, math.nan, math.inf])
def test_bad_timestep_raises(robot: Rotto3D, step: float) -> None:
    assert issubclass(MujocoEngineError, ControllerError)
    with pytest.raises(ControllerError, match="time step"):
        MujocoRotto(robot, timestep=step)


def test_torque_on_the_base_raises(robot: Rotto3D, engine: MujocoRotto) -> None:
    class Pushing:
        n_states = 0

        def torque(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
            tau = np.zeros(robot.body.nv)
            tau[2] = 1.0
            return tau

        def dz(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
            return np.zeros(0)

    with pytest.raises(MujocoEngineError, match="base"):
        engine.run(Pushing(), 1e-3, q0=engine.standing_start())


class Torques:
    """A controller of fixed leg torques (the base entries zero)."""

    n_states = 0

    def __init__(self, robot: Rotto3D, value: float) -> None:
        self.tau = np.zeros(robot.body.nv)
        self.tau[robot.legs] = value

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        return self.tau

    def dz(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        return np.zeros(0)


def test_limp_robot_falls_and_nan_diverges(robot: Rotto3D, engine: MujocoRotto) -> None:
    fell = engine.run(Torques(robot, 0.0), 3.0, q0=engine.standing_start())
    assert fell.status == "terminated" and "fell" in fell.message
    assert fell.t[-1] < 3.0
    nan = engine.run(Torques(robot, math.nan), 0.01, q0=engine.standing_start())
    assert nan.status == "diverged"


def test_a_guard_without_reset_ends_the_run(robot: Rotto3D, engine: MujocoRotto) -> None:
    ref = robot.posture()
    loops = LegLoops(lambda t, q, v: ref, robot.legs, robot.body.nv, robot.gains)
    timer = Guard("timer", lambda t, q, v, z: 0.005 - t, direction=-1.0)
    log = engine.run(loops, 0.05, q0=engine.standing_start(), guards=(timer,))
    assert log.status == "terminated"
    assert [e.guard for e in log.events] == ["timer"]
    assert log.events[0].t == pytest.approx(0.005, abs=engine.timestep)


def test_a_push_reaches_mujocos_state(robot: Rotto3D, engine: MujocoRotto) -> None:
    """A push's guard (walking.walkers.spatial.mujoco_engine.push_guard) sets its velocity change
    into
    MuJoCo's state, once: against the same run unpushed, the centre of mass's velocity is
    the same up to the push and ``P / m`` faster at its sample (the contact's answer to it
    comes in the steps after: 0.3 mm/s vertical in the next step, measured)."""
    from walking.walkers.spatial.mujoco_engine import push_guard
    from walking.walkers.spatial.walk import RottoWalker
    from walking.walkers.walker import Push

    ref = robot.posture()
    loops = LegLoops(lambda t, q, v: ref, robot.legs, robot.body.nv, robot.gains)
    push = Push(0.02, 2.0, math.radians(90.0))
    walker = RottoWalker.of(robot, 1.5)
    q0 = engine.standing_start()
    runs = [
        engine.run(loops, 0.04, q0=q0, guards=guards, dt_log=engine.timestep)
        for guards in ((push_guard(walker, push),), ())
    ]
    assert all(log.status == "completed" for log in runs)
    assert [e.guard for e in runs[0].events] == ["push0"]
    assert not runs[1].events
    t = runs[0].t
    np.testing.assert_array_equal(t, runs[1].t)
    k = int(np.argmax(t > push.t - engine.timestep / 2))  # the first sample at the push
    vcom = [np.array([robot.body.com(log.q[i], log.v[i])[1] for i in range(k + 1)]) for log in runs]
    change = vcom[0] - vcom[1]
    np.testing.assert_allclose(change[:k], 0.0, atol=PUSH_JUMP)
    np.testing.assert_allclose(change[k], push.vector(float(q0[3])) / robot.mass, atol=PUSH_JUMP)


#: MuJoCo's servos against the same loops' torques held over each step: one law, two
#: sums of the same terms in another order, round-off (measured 2e-16 rad, 9e-14 N m)
ATOL_SERVO, ATOL_SERVO_TAU = 1e-12, 1e-9


def test_mujocos_servos_are_the_leg_loops(robot: Rotto3D) -> None:
    """The leg loops (3.74)-(3.75) run by MuJoCo's position servos, their set points set
    at every step, move the robot as the loops' torques applied by the engine: set points
    swinging the hips (the loops saturating at their limit as they start), 0.3 s."""
    ref = robot.posture()
    hips = [robot.leg_names.index(f"{s}_hip_pitch") for s in ("left", "right")]

    def swinging(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        out = ref.copy()
        out[hips] += 0.1 + 0.2 * math.sin(20.0 * t)
        return out

    servo = LegLoops(swinging, robot.legs, robot.body.nv, robot.gains)

    class Held:  # the same loops, seen by the engine as torques only
        n_states = 0
        torque, dz = servo.torque, servo.dz

    engine = MujocoRotto(robot, control_step=TIMESTEP)
    assert engine.substeps == 1
    q0 = engine.standing_start()
    a, b = (engine.run(c, 0.3, q0=q0, dt_log=1e-3) for c in (servo, Held()))
    assert a.status == b.status == "completed"
    assert np.abs(a.tau).max() == pytest.approx(robot.gains.M_max)
    np.testing.assert_allclose(a.q, b.q, atol=ATOL_SERVO)
    np.testing.assert_allclose(a.tau, b.tau, atol=ATOL_SERVO_TAU)
    coarse = MujocoRotto(robot)
    assert coarse.substeps == round(CONTROL_STEP / coarse.timestep) > 1
    with pytest.raises(MujocoEngineError, match="control step"):
        MujocoRotto(robot, control_step=0.0)
