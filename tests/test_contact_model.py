"""The contact-model interface (:class:`rotto_dyn.contact.ContactModel`): the grounds are
contact models, and a toy one written from the interface alone runs in the simulator, gets
its derivatives differenced, and feeds the implicit integrator's Jacobian."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import under_both_jacobians

from rotto_dyn import CompliantGround, ContactModel, Ground, SoleContact, planar_floating
from rotto_dyn.contact3d import spatial_floating
from rotto_dyn.hybrid import Mode, flow_jacobian
from rotto_dyn.model import load_model

#: the differenced derivatives of a linear law against its gains, relative (forward
#: differences on a linear law: rounding, measured 1e-8)
RTOL_LINEAR = 1e-6
#: the same run under the two Jacobians [rad]: one flow, one error control at 1e-10
ATOL_SAME_RUN = 1e-8


class Spring(ContactModel):
    """A toy contact: a linear spring and damper on every coordinate of ``body``, pulling
    it to ``q = 0`` (the interface's two required methods only)."""

    def __init__(self, body, k: float, c: float) -> None:  # type: ignore[no-untyped-def]
        self.body, self.k, self.c = body, k, c
        self.calls = 0

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        self.calls += 1
        return -self.k * np.asarray(q) - self.c * np.asarray(v)

    def elastic_energy(self, q: np.ndarray) -> float:
        return 0.5 * self.k * float(np.dot(q, q))


def test_the_grounds_are_contact_models() -> None:
    wood = Ground.surface("wood")
    frontal = planar_floating(load_model("frontal"), "frontal")
    assert isinstance(CompliantGround(frontal, ["left_foot"], wood, "frontal"), ContactModel)
    rotto = spatial_floating(load_model("rotto"))
    assert isinstance(SoleContact(rotto, {"left": "left_sole"}, wood), ContactModel)
    with pytest.raises(TypeError):
        ContactModel()  # type: ignore[abstract]


def test_a_toy_contact_is_differenced_and_feeds_the_integrator(rng) -> None:  # type: ignore[no-untyped-def]
    """The toy spring's derivatives by the interface's differences are its gains; the flow's
    Jacobian takes them (the spring called there); the double pendulum on the stiff spring,
    about its hanging rest ``q = 0``, moves under BDF with the model's Jacobian as under
    scipy's differences, on fewer right-hand sides."""
    body = load_model("double_pendulum")
    spring = Spring(body, k=5e4, c=50.0)
    q, v = rng.uniform(-0.5, 0.5, 2), rng.uniform(-1.0, 1.0, 2)
    dq, dv = spring.derivatives(0.0, q, v)
    np.testing.assert_allclose(dq, -spring.k * np.eye(2), rtol=RTOL_LINEAR, atol=1e-3)
    np.testing.assert_allclose(dv, -spring.c * np.eye(2), rtol=RTOL_LINEAR, atol=1e-6)
    mode = Mode("m", body, external=spring)
    before = spring.calls
    jac = flow_jacobian(mode)(0.0, np.concatenate([q, v]))
    assert spring.calls > before and np.isfinite(jac).all()
    differences, model = under_both_jacobians(mode, np.array([0.02, -0.01]), 0.5, 1e-10)
    np.testing.assert_allclose(model.q, differences.q, atol=ATOL_SAME_RUN)
    assert model.rhs_evals < differences.rhs_evals
