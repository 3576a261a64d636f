"""The dynamics battery (:mod:`rotto_dyn.battery`): every row holds on bundled models, on
example-robot-data's Bolt and Talos and on a biped with continuous joints (``nq != nv``);
and every row fails on a model or an implementation broken in the way it is meant to catch.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn import battery, mujoco_check
from rotto_dyn.battery import random_configuration, run_battery
from rotto_dyn.check import SEED, CheckResult
from rotto_dyn.errors import ParameterError, URDFError
from rotto_dyn.model import RobotModel, load_model
from rotto_dyn.multibody import Array, MultiBody

BIPED = Path(__file__).parent / "fixtures" / "continuous_biped.urdf"
#: random states per row: enough to meet every joint's range, few enough to keep the module
#: at a few seconds
N_STATES = 4
#: the rows of the battery, in order
QUANTITIES = [
    "M vs plain Pinocchio",
    "RNEA vs plain Pinocchio",
    "RNEA = M a + h",
    "ABA(RNEA(a)) = a",
    "M positive definite: cond(M)",
    "dtau/dq vs central FD",
    "dtau/dv vs central FD",
    "dtau/da vs central FD",
    "dddq/dq vs central FD",
    "dddq/dv vs central FD",
    "dddq/dtau vs central FD",
    "energy conserved, tau = 0 swing",
    "M vs MuJoCo",
    "RNEA vs MuJoCo",
]

try:
    import mujoco  # noqa: F401

    HAVE_MUJOCO = True
except ImportError:
    HAVE_MUJOCO = False


def erd_path(name: str) -> Path:
    from example_robot_data.robots_loader import ROBOTS

    return Path(ROBOTS[name]().df_path)


def from_urdf(path: Path, name: str, free_flyer: bool = True) -> MultiBody:
    """A minimal wrapper: Pinocchio's own URDF parser, no rotto loader."""
    if free_flyer:
        return MultiBody(pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer()), name)
    return MultiBody(pin.buildModelFromUrdf(str(path)), name)


@cache
def robot_and_urdf(key: str) -> tuple[MultiBody, Path | None]:
    if key in ("rotto", "five_link"):
        return load_model(key), None  # a RobotModel knows its URDF
    if key == "bolt":
        return from_urdf(erd_path("bolt"), "bolt"), erd_path("bolt")
    if key == "talos":
        return from_urdf(erd_path("talos"), "talos"), erd_path("talos")
    if key == "continuous_biped":
        return from_urdf(BIPED, key), BIPED
    if key == "continuous_biped_fixed":
        return from_urdf(BIPED, key, free_flyer=False), BIPED
    raise KeyError(key)


def row(results: list[CheckResult], quantity: str) -> CheckResult:
    return next(r for r in results if r.quantity == quantity)


def with_mass(model: pin.Model, joint: str, factor: float) -> pin.Model:
    """A copy of ``model`` with the body of ``joint`` ``factor`` times as heavy (centre of
    mass and rotational inertia scaled alike: still a physical body)."""
    other = pin.Model(model)
    j = other.getJointId(joint)
    body = other.inertias[j]
    other.inertias[j] = pin.Inertia(factor * body.mass, body.lever, factor * body.inertia)
    return other


def biped() -> MultiBody:
    return robot_and_urdf("continuous_biped")[0]


# ------------------------------------------------------------------ every row holds
@pytest.mark.parametrize(
    "key",
    ["rotto", "five_link", "bolt", "talos", "continuous_biped", "continuous_biped_fixed"],
)
def test_every_row_holds(key: str) -> None:
    robot, urdf = robot_and_urdf(key)
    results = run_battery(robot, N_STATES, urdf=urdf)
    assert [r.quantity for r in results] == QUANTITIES
    failed = [r.message for r in results if not r.passed]
    assert not failed, failed
    assert all(r.model == robot.name and r.n >= 1 for r in results if r.tolerance is not None)
    plain_rows = results[:2]
    if isinstance(robot, RobotModel):  # built from a URDF: compared with Pinocchio's parser
        assert all(r.tolerance is not None for r in plain_rows)
    else:
        assert all("skipped" in r.note for r in plain_rows)
    if HAVE_MUJOCO:  # compared, not skipped
        assert all(r.tolerance is not None for r in results[2:])
    else:
        assert all("skipped" in r.note for r in results[-2:])


def test_plain_pinocchio_row_fails_on_an_altered_model() -> None:
    """A model whose thigh is 1 % heavier than its URDF says (altered after the load, as an
    inertia rewritten by a consumer would be) fails the rows against Pinocchio's parser."""
    from rotto_dyn.model import load_robot

    robot = load_robot("five_link")
    j = robot.model.getJointId("left_hip_pitch")
    Y = robot.model.inertias[j]
    robot.model.inertias[j] = pin.Inertia(1.01 * Y.mass, Y.lever, Y.inertia)
    results = run_battery(robot, N_STATES)
    rows = {r.quantity: r for r in results}
    assert not rows["M vs plain Pinocchio"].passed and not rows["RNEA vs plain Pinocchio"].passed
    assert rows["RNEA = M a + h"].passed  # the model is consistent, only not Pinocchio's


def test_every_row_holds_on_an_ill_conditioned_robot() -> None:
    """The biped with feet a million times lighter (``cond(M)`` about 1e10): ABA is
    differentiated at ``tau = RNEA(q, v, a)``, so its central differences keep their digits
    (at a random torque, ``M^-1 tau`` on the light feet swamps them: errors near 1e-4, a
    false failure)."""
    model = with_mass(with_mass(biped().model, "left_ankle", 1e-6), "right_ankle", 1e-6)
    results = run_battery(MultiBody(model, "light feet"), N_STATES)
    assert not [r.message for r in results if not r.passed]
    assert row(results, "M positive definite: cond(M)").error > 1e9


def test_the_biped_fixture_has_every_joint_kind() -> None:
    """The fixture exercises what it claims: continuous joints (nq = 2, nv = 1), unaligned
    axes, a free flyer."""
    kinds = {j.shortname() for j in biped().model.joints[1:]}
    assert kinds == {
        "JointModelFreeFlyer",
        "JointModelRUBY",
        "JointModelRevoluteUnboundedUnaligned",
        "JointModelRY",
        "JointModelRevoluteUnaligned",
        "JointModelRX",
    }
    assert biped().nq == biped().nv + 3  # quaternion + two (cos, sin) pairs


def test_random_configurations_are_valid_and_seeded() -> None:
    model = biped().model
    draws = [random_configuration(model, np.random.default_rng(SEED)) for _ in range(2)]
    np.testing.assert_array_equal(draws[0], draws[1])
    rng = np.random.default_rng(SEED)
    angles = []
    for _ in range(200):
        q = random_configuration(model, rng)
        assert np.linalg.norm(q[3:7]) == pytest.approx(1.0, abs=1e-14)
        assert np.all(np.abs(q[:3]) <= battery.FREE_FLYER_BOX)
        for name in ("left_hip", "right_hip"):
            iq = model.idx_qs[model.getJointId(name)]
            assert np.hypot(*q[iq : iq + 2]) == pytest.approx(1.0, abs=1e-14)
            angles.append(np.arctan2(q[iq + 1], q[iq]))
        for name in ("left_knee", "left_ankle", "right_knee", "right_ankle"):
            iq = model.idx_qs[model.getJointId(name)]
            assert model.lowerPositionLimit[iq] <= q[iq] <= model.upperPositionLimit[iq]
    assert min(angles) < -3.0 and max(angles) > 3.0  # the whole circle, not a limit range


def test_same_seed_same_rows_and_progress_reported() -> None:
    calls: list[tuple[int, int, str]] = []
    robot = biped()
    first = run_battery(robot, 2, seed=7, urdf=BIPED, progress=lambda *c: calls.append(c))
    second = run_battery(robot, 2, seed=7, urdf=BIPED)
    assert [r.error for r in first] == [r.error for r in second]
    assert [c[:2] for c in calls] == [(k, 7) for k in range(1, 8)]
    assert all(c[2].startswith("continuous_biped: ") for c in calls)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"states": 0}, "states = 0"),
        ({"states": 2.5}, "states = 2.5"),
        ({"swings": 0}, "swings = 0"),
        ({"swing_time": -1.0}, "swing_time = -1.0"),
        ({"swing_time": float("nan")}, "swing_time = nan"),
    ],
)
def test_bad_arguments_say_what_to_give(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        run_battery(biped(), **kwargs)  # type: ignore[arg-type]


def test_a_robot_without_joints_is_refused() -> None:
    with pytest.raises(ParameterError, match="no degree of freedom"):
        run_battery(MultiBody(pin.Model(), "empty"))


# ------------------------------------------------------------------ every row can fail
class Mutant(MultiBody):
    """The biped with one of its dynamics methods replaced (each test names the mutation)."""

    def __init__(self, model: pin.Model, name: str, **methods: Callable[..., Array]) -> None:
        super().__init__(model, name)
        self._methods = methods

    def nonlinear_effects(self, q: Array, v: Array) -> Array:
        f = self._methods.get("nonlinear_effects")
        return f(self, q, v) if f else super().nonlinear_effects(q, v)

    def aba(self, q: Array, v: Array, tau: Array) -> Array:
        f = self._methods.get("aba")
        return f(self, q, v, tau) if f else super().aba(q, v, tau)


def mutant(**methods: Callable[..., Array]) -> Mutant:
    return Mutant(biped().model, "mutant", **methods)


def failing(results: list[CheckResult]) -> set[str]:
    return {r.quantity for r in results if not r.passed}


def test_rnea_row_fails_when_h_drops_the_velocity_terms() -> None:
    """Mutation: ``h(q, v)`` without its Coriolis and centrifugal part (``nonLinearEffects``
    replaced by the gravity torque alone)."""
    robot = mutant(nonlinear_effects=lambda self, q, v: self.gravity(q))
    res = battery.check_rnea_decomposition(robot, sample(robot))
    assert not res.passed and res.error > 1e-3


def test_aba_row_fails_when_aba_uses_a_heavier_thigh() -> None:
    """Mutation: one inertia perturbed on one side: ABA runs on a copy of the model whose
    left thigh is 1 % heavier than RNEA's."""
    heavy = with_mass(biped().model, "left_hip", 1.01)
    data = heavy.createData()
    robot = mutant(aba=lambda self, q, v, tau: pin.aba(heavy, data, q, v, tau))
    res = battery.check_aba_inverts_rnea(robot, sample(robot))
    assert not res.passed and res.error > 1e-4


def test_spd_row_fails_on_a_massless_foot_and_names_its_joint() -> None:
    """Mutation: the left foot's mass and inertia zeroed, so the left ankle moves no mass and
    ``M`` is singular (a zero row and column)."""
    model = pin.Model(biped().model)
    model.inertias[model.getJointId("left_ankle")] = pin.Inertia.Zero()
    robot = MultiBody(model, "massless foot")
    res = battery.check_mass_matrix_spd(robot, sample(robot))
    assert not res.passed
    assert "'left_ankle'" in res.note


def test_spd_row_fails_on_an_asymmetric_mass_matrix() -> None:
    """Mutation: ``mass_matrix`` that returns CRBA's raw upper triangle (forgetting to
    mirror it)."""

    class Upper(MultiBody):
        def mass_matrix(self, q: Array) -> Array:
            return np.triu(self.crba(q))

    robot = Upper(biped().model, "upper triangle")
    res = battery.check_mass_matrix_spd(robot, sample(robot))
    assert not res.passed and "not symmetric" in res.note


def flip_largest_column(jacobian: Array) -> Array:
    """The Jacobian with the sign of its largest column flipped (a sign slip in one
    partial derivative)."""
    out = np.array(jacobian)
    k = int(np.argmax(np.linalg.norm(out, axis=0)))
    out[:, k] *= -1.0
    return out


@pytest.mark.parametrize(
    ("function", "index", "quantity"),
    [
        ("computeRNEADerivatives", 0, "dtau/dq vs central FD"),
        ("computeRNEADerivatives", 1, "dtau/dv vs central FD"),
        ("computeRNEADerivatives", 2, "dtau/da vs central FD"),
        ("computeABADerivatives", 0, "dddq/dq vs central FD"),
        ("computeABADerivatives", 1, "dddq/dv vs central FD"),
        ("computeABADerivatives", 2, "dddq/dtau vs central FD"),
    ],
)
def test_derivative_rows_fail_on_a_wrong_derivative(
    monkeypatch: pytest.MonkeyPatch, function: str, index: int, quantity: str
) -> None:
    """Mutation: Pinocchio's analytic derivative with the sign of one column (one partial
    derivative) flipped; only that row fails."""
    original = getattr(pin, function)

    def wrong(*args: object) -> tuple[Array, ...]:
        parts = [np.array(x) for x in original(*args)]
        parts[index] = flip_largest_column(parts[index])
        return tuple(parts)

    monkeypatch.setattr(pin, function, wrong)
    robot = biped()
    results = battery.check_derivatives(robot, sample(robot))
    assert failing(results) == {quantity}
    assert row(results, quantity).error > 0.1


def test_derivative_rows_fail_when_fd_ignores_the_manifold(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Mutation: the configuration perturbed by plain addition ``q + h e_i`` in the first
    ``nv`` coordinates of ``q`` instead of ``pin.integrate`` (meaningless for quaternions and
    (cos, sin) pairs): the q-derivative rows catch it."""
    monkeypatch.setattr(pin, "integrate", lambda model, q, dq: q + np.resize(dq, q.shape))
    results = battery.check_derivatives(biped(), sample(biped()))
    assert failing(results) == {"dtau/dq vs central FD", "dddq/dq vs central FD"}


def test_energy_row_fails_when_aba_drops_the_coriolis_forces() -> None:
    """Mutation: ABA without the Coriolis and centrifugal forces (``ABA(q, 0, tau)``), which
    do no work in the true dynamics and are missing here."""
    robot = mutant(aba=lambda self, q, v, tau: MultiBody.aba(self, q, np.zeros_like(v), tau))
    res = battery.check_energy(robot, sample(robot)[:1])
    assert not res.passed and res.error > 1e-4


def test_energy_row_fails_when_the_dynamics_blow_up() -> None:
    """Mutation: ABA returning NaN (a singular solve): the swing fails, the row with it."""
    robot = mutant(aba=lambda self, q, v, tau: np.full_like(v, np.nan))
    res = battery.check_energy(robot, sample(robot)[:1])
    assert not res.passed and res.error == np.inf and "swing failed" in res.note


def test_energy_row_fails_on_a_heavier_thigh_in_the_dynamics() -> None:
    """Mutation: the swing integrates ABA of a model whose left thigh is 1 % heavier than the
    one its energy is measured on."""
    heavy = with_mass(biped().model, "left_hip", 1.01)
    data = heavy.createData()
    robot = mutant(aba=lambda self, q, v, tau: pin.aba(heavy, data, q, v, tau))
    res = battery.check_energy(robot, sample(robot)[:1])
    assert not res.passed and res.error > 1e-5


@pytest.mark.skipif(not HAVE_MUJOCO, reason="mujoco is not installed")
def test_mujoco_rows_fail_on_a_model_that_is_not_its_urdf() -> None:
    """Mutation: the Pinocchio model's left thigh 1 % heavier than the URDF MuJoCo reads.
    The model is consistent with itself, so rows 1-5 hold and only MuJoCo sees it."""
    robot = MultiBody(with_mass(biped().model, "left_hip", 1.01), "heavy thigh")
    results = run_battery(robot, 2, urdf=BIPED)
    assert failing(results) == {"M vs MuJoCo", "RNEA vs MuJoCo"}
    assert min(r.error for r in results[-2:]) > 1e-4


@pytest.mark.skipif(not HAVE_MUJOCO, reason="mujoco is not installed")
def test_mujoco_rows_compare_a_locked_joint_and_fail_at_the_wrong_value() -> None:
    """A model with the right knee locked at 0.3 rad (``pin.buildReducedModel``) against the
    full URDF in MuJoCo, the knee held at the robot's ``locked`` value. Mutation: the lock
    value MuJoCo is told differs from the one the model was reduced at."""
    full = pin.buildModelFromUrdf(str(BIPED), pin.JointModelFreeFlyer())
    q_lock = pin.neutral(full)
    q_lock[full.idx_qs[full.getJointId("right_knee")]] = 0.3
    reduced = pin.buildReducedModel(full, [full.getJointId("right_knee")], q_lock)

    class Locked(MultiBody):
        locked = {"right_knee": 0.3}

    robot = Locked(reduced, "locked knee")
    results = mujoco_check.check_mujoco(robot, sample(robot), BIPED)
    assert all(r.passed and r.tolerance is not None for r in results), results
    assert "1 locked joints held in MuJoCo" in results[0].note
    Locked.locked = {"right_knee": 0.0}
    assert failing(mujoco_check.check_mujoco(robot, sample(robot), BIPED)) == {
        "M vs MuJoCo",
        "RNEA vs MuJoCo",
    }


@pytest.mark.skipif(not HAVE_MUJOCO, reason="mujoco is not installed")
def test_mujoco_export_says_what_it_changed(tmp_path: Path) -> None:
    """A massless link on a revolute joint with a moving child: MuJoCo's compiler refuses it,
    the export gives it a tiny mass and says so; Talos's URDF damping and friction are
    zeroed and said."""
    text = BIPED.read_text()
    # the left shank loses its mass: the knee still carries the ankle's foot
    start = text.index('<link name="left_shank">')
    end = text.index("</link>", start)
    path = tmp_path / "massless_shank.urdf"
    path.write_text(text[:start] + '<link name="left_shank">' + text[end:])
    robot = from_urdf(path, "massless shank")
    results = mujoco_check.check_mujoco(robot, sample(robot), path)
    assert all(r.passed for r in results), results
    assert "massless moving links given 1e-12 kg: left_shank" in results[0].note
    talos, urdf = robot_and_urdf("talos")
    note = mujoco_check.check_mujoco(talos, sample(talos)[:1], urdf)[0].note
    assert "damping of 20 MuJoCo joints zeroed" in note
    assert "friction loss of 20 MuJoCo joints zeroed" in note


@pytest.mark.skipif(not HAVE_MUJOCO, reason="mujoco is not installed")
def test_a_callers_mujoco_factory_is_used_and_checked() -> None:
    """The CLI layer may build MuJoCo's model itself (``mujoco_model_factory``). Mutation:
    the factory's model has the left thigh's body 1 % heavier than the URDF's."""
    robot = biped()

    def exact() -> object:
        return mujoco_check.mujoco_from_urdf(BIPED, robot.model)[0]

    def heavy() -> object:
        m = mujoco_check.mujoco_from_urdf(BIPED, robot.model)[0]
        m.body_mass[m.body("left_thigh").id] *= 1.01
        return m

    good = mujoco_check.check_mujoco(robot, sample(robot), mujoco_model_factory=exact)
    assert all(r.passed and r.tolerance is not None for r in good)
    assert "from the caller's factory" in good[0].note
    bad = mujoco_check.check_mujoco(robot, sample(robot), mujoco_model_factory=heavy)
    assert failing(bad) == {"M vs MuJoCo", "RNEA vs MuJoCo"}


def test_mujoco_rows_skip_without_mujoco_or_urdf(monkeypatch: pytest.MonkeyPatch) -> None:
    """Skipped (informational, passing, with a note saying why), never failed."""
    robot = biped()
    no_urdf = mujoco_check.check_mujoco(robot, sample(robot))
    assert all(r.tolerance is None and r.passed for r in no_urdf)
    assert "pass urdf=" in no_urdf[0].note
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    absent = mujoco_check.check_mujoco(robot, sample(robot), BIPED)
    assert all(r.tolerance is None and r.passed for r in absent)
    assert "mujoco is not installed" in absent[0].note


def test_mujoco_export_refuses_a_file_it_cannot_read(tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(URDFError, match="cannot read URDF"):
        mujoco_check.mujoco_from_urdf(bad, biped().model)


def sample(robot: MultiBody, n: int = 3) -> list[battery.State]:
    rng = np.random.default_rng(SEED)
    return [battery.random_state(robot, rng) for _ in range(n)]
