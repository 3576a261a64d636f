"""Pinocchio against the independent references: the comparisons behind ``rotto check``.

Each comparison draws seeded random states, evaluates the rotto model and the analytic
model of :mod:`rotto_dyn.analytic.lagrangian`, and reports the largest error of each quantity
relative to the largest magnitude of the reference (so 1e-9 means nine digits).
The tests in ``tests/`` call the same functions with the same tolerances.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from rotto_dyn import analytic as an
from rotto_dyn.impact import ImpactMap
from rotto_dyn.model import load_model
from rotto_dyn.multibody import Array, MultiBody
from rotto_dyn.params import parameters

#: relative tolerance of every analytic-vs-Pinocchio dynamics comparison
RTOL_DYNAMICS = 1e-9
#: relative tolerance of the impact map against the matrix form of (3.60)-(3.71)
RTOL_IMPACT = 1e-9
#: number of random states per comparison
N_STATES = 100
SEED = 20261212


@dataclass(frozen=True)
class CheckResult:
    model: str
    quantity: str
    error: float
    """largest error relative to the reference's largest magnitude"""
    tolerance: float | None
    """None for an informational row (a thesis formula we report, not assert)"""
    n: int
    note: str = ""
    wall_s: float = 0.0
    extras: dict[str, object] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return self.tolerance is None or self.error <= self.tolerance

    @property
    def converged(self) -> bool:
        """The result convention's flag: the comparison holds (an informational row
        always does: it asserts nothing)."""
        return self.passed

    @property
    def status(self) -> str:
        return "info" if self.tolerance is None else ("ok" if self.passed else "FAIL")

    @property
    def message(self) -> str:
        tol = "not asserted" if self.tolerance is None else f"tolerance {self.tolerance:.0e}"
        return f"{self.model} {self.quantity}: relative error {self.error:.2e}, {tol}"

    def as_dict(self) -> dict[str, object]:
        return {**asdict(self), "passed": self.passed}


def relative_error(got: ArrayLike, want: ArrayLike) -> float:
    got, want = np.asarray(got, float), np.asarray(want, float)
    scale = max(float(np.max(np.abs(want))), 1e-300)
    return float(np.max(np.abs(got - want))) / scale


def compared(
    robot: MultiBody,
    quantity: str,
    got: list[Array],
    want: list[Array],
    tolerance: float,
    note: str,
    t0: float,
) -> CheckResult:
    """A row comparing ``got`` with the reference ``want`` over all states, relative to the
    reference's largest magnitude (a non-finite value anywhere is an infinite error);
    ``t0``, :func:`time.perf_counter` when the comparison started."""
    g = np.concatenate([np.ravel(x) for x in got])
    w = np.concatenate([np.ravel(x) for x in want])
    finite = bool(np.all(np.isfinite(g)) and np.all(np.isfinite(w)))
    err = relative_error(g, w) if finite else math.inf
    if not finite:
        note = f"{note}; non-finite values" if note else "non-finite values"
    return CheckResult(
        robot.name, quantity, err, tolerance, len(got), note, time.perf_counter() - t0
    )


@dataclass
class Pairing:
    """A rotto model, its analytic reference and the map between their coordinates.

    ``q_an = S q + offset``; velocities and accelerations map by ``S``, torques by
    ``S^T`` (virtual work).
    """

    name: str
    body: MultiBody
    ref: an.AnalyticModel
    S: Array
    offset: Array
    sample: Callable[[np.random.Generator], Array]
    note: str = ""


def planar_absolute_map(stance: MultiBody, links: list[str]) -> Array:
    """S such that the absolute angles of ``links`` = S q for a planar stance model:
    a link's absolute angle is the sum of the joint coordinates on its path from the
    root (all joints turn about the same axis; reversed joints already carry the sign).
    """
    model = stance.model
    S = np.zeros((len(links), stance.nv))
    for row, link in enumerate(links):
        j = model.frames[stance.frame_id(link)].parentJoint
        while j > 0:
            S[row, model.joints[j].idx_v] = 1.0
            j = model.parents[j]
    return S


def _uniform(low: Array, high: Array) -> Callable[[np.random.Generator], Array]:
    return lambda rng: rng.uniform(low, high)


def pairings() -> Iterator[Pairing]:
    """Every thesis model (and example-robot-data's double pendulum) with its reference."""
    yield from _pendulum_pairings()
    yield from _walker_pairings()


def _pendulum_pairings() -> Iterator[Pairing]:
    """The pendulums of chapters 2-3 and the frontal mechanism, with their references."""
    vlp_p = parameters("vlp")
    vlp = load_model("vlp")
    yield Pairing(
        "vlp",
        vlp,
        an.VariableLengthPendulum.from_parameters(),
        np.eye(2),
        np.zeros(2),
        _uniform(np.array([-math.pi, vlp_p["l_min"]]), np.array([math.pi, vlp_p["l_max"]])),
        "(2.5)",
    )
    for name in ("double_pendulum", "double_pendulum_experimental"):
        yield Pairing(
            name,
            load_model(name),
            an.TwoLinkPendulum.double_pendulum(name),
            np.eye(2),
            np.zeros(2),
            _uniform(-np.full(2, math.pi), np.full(2, math.pi)),
            "(3.3)-(3.5)",
        )
    erd = erd_double_pendulum_path()
    yield Pairing(
        "example-robot-data double_pendulum",
        load_model(erd),
        an.TwoLinkPendulum.from_planar_urdf(erd, axis=0),
        np.eye(2),
        np.zeros(2),
        _uniform(-np.full(2, math.pi), np.full(2, math.pi)),
        "(3.3)-(3.5) with its own parameters",
    )
    frontal = load_model("frontal").stance("right")
    g1 = parameters("frontal")["gamma1"]
    yield Pairing(
        "frontal (right stance)",
        frontal,
        an.TwoLinkPendulum.frontal(),
        np.eye(2),
        np.array([0.0, g1]),
        _uniform(-np.full(2, 1.0), np.full(2, 1.0)),
        "(3.49)-(3.50); alpha = body_roll + gamma1",
    )


def _walker_pairings() -> Iterator[Pairing]:
    """The sagittal walkers of chapter 4 on either stance foot, in absolute angles."""
    order = ["{st}_shank", "{st}_thigh", "torso", "{sw}_thigh", "{sw}_shank"]
    for name in ("five_link", "five_mass"):
        robot = load_model(name)
        ref = an.five_link(name)
        for side, other in (("left", "right"), ("right", "left")):
            st = robot.stance(side)  # type: ignore[arg-type]
            links = [s.format(st=side, sw=other) for s in order]
            yield Pairing(
                f"{name} ({side} stance)",
                st,
                ref,
                planar_absolute_map(st, links),
                np.zeros(5),
                _uniform(-np.full(5, math.pi), np.full(5, math.pi)),
                "(4.6) in absolute angles",
            )
    comp = load_model("compass")
    ref_c = an.compass()
    for side, other in (("left", "right"), ("right", "left")):
        st = comp.stance(side)  # type: ignore[arg-type]
        yield Pairing(
            f"compass ({side} stance)",
            st,
            ref_c,
            planar_absolute_map(st, [f"{side}_leg", f"{other}_leg"]),
            np.zeros(2),
            _uniform(-np.full(2, math.pi), np.full(2, math.pi)),
            "(4.9) unlinearised",
        )


def erd_double_pendulum_path() -> Path:
    import example_robot_data as erd

    return (
        Path(erd.getModelPath("double_pendulum_description/urdf/double_pendulum.urdf"))
        / "double_pendulum_description/urdf/double_pendulum.urdf"
    )


def compare(pair: Pairing, n: int = N_STATES, seed: int = SEED) -> list[CheckResult]:
    """M, RNEA, ABA, gravity and total energy at ``n`` random states."""
    rng = np.random.default_rng(seed)
    body, ref, S = pair.body, pair.ref, pair.S
    errs: dict[str, list[tuple[Array, Array]]] = {
        k: [] for k in ("M", "rnea", "aba", "gravity", "energy")
    }
    for _ in range(n):
        q = pair.sample(rng)
        v = rng.normal(size=body.nv)
        a = rng.normal(size=body.nv)
        tau = rng.normal(size=body.nv)
        qa, va, aa = S @ q + pair.offset, S @ v, S @ a
        errs["M"].append((body.mass_matrix(q), S.T @ ref.mass_matrix(qa) @ S))
        errs["rnea"].append((body.rnea(q, v, a), S.T @ ref.rnea(qa, va, aa)))
        errs["gravity"].append((body.gravity(q), S.T @ ref.gravity(qa)))
        tau_an = np.linalg.solve(S.T, tau)
        errs["aba"].append((body.aba(q, v, tau), np.linalg.solve(S, ref.aba(qa, va, tau_an))))
        errs["energy"].append(
            (np.array([body.total_energy(q, v)]), np.array([ref.total_energy(qa, va)]))
        )
    out = []
    for key, pairs in errs.items():
        got = np.concatenate([np.ravel(g) for g, _ in pairs])
        want = np.concatenate([np.ravel(w) for _, w in pairs])
        out.append(
            CheckResult(pair.name, key, relative_error(got, want), RTOL_DYNAMICS, n, pair.note)
        )
    return out


def check_frontal_impact(n: int = N_STATES, seed: int = SEED) -> list[CheckResult]:
    """Impact map (``pin.impulseDynamics``) vs the matrix form of (3.60)-(3.71), and the
    printed closed form (3.72)-(3.73) beside it (informational)."""
    rng = np.random.default_rng(seed)
    st = load_model("frontal").stance("right")
    im = ImpactMap(st)
    prm = an.FrontalImpactParameters.from_parameters()
    g1 = prm.gamma1
    got, want, thesis, imp_got, imp_want = [], [], [], [], []
    for _ in range(n):
        qb = rng.uniform(-0.5, 0.5)
        # the left foot F comes down: B moves towards it (phi decreasing)
        dphi, dalpha = -rng.uniform(0.05, 1.0), rng.normal()
        res = im(np.array([0.0, qb]), np.array([dphi, dalpha]))
        ref_phi, ref_alpha, ref_imp = an.frontal_impact_reference(prm, qb, dphi, dalpha)
        th_phi, th_alpha = an.frontal_impact_thesis(prm, qb + 0.0 * g1, dphi, dalpha)
        got.append(res.v_new)
        want.append([ref_phi, ref_alpha])
        thesis.append([th_phi, th_alpha])
        imp_got.append(res.impulse_new[1:])
        imp_want.append(ref_imp)
    return [
        CheckResult(
            "frontal impact",
            "velocities after impact",
            relative_error(got, want),
            RTOL_IMPACT,
            n,
            "impulseDynamics vs (3.60)-(3.71) in matrix form",
        ),
        CheckResult(
            "frontal impact",
            "impulse at the striking foot",
            relative_error(imp_got, imp_want),
            RTOL_IMPACT,
            n,
            "(3.66)-(3.68)",
        ),
        CheckResult(
            "frontal impact",
            "printed closed form (3.72)-(3.73)",
            relative_error(thesis, want),
            None,
            n,
            "the thesis's printed closed form, transcribed literally, disagrees with the exact "
            "map of its own (3.60)-(3.71) that impulseDynamics matches: reported, not asserted",
        ),
    ]


def check_stance_vs_contact(n: int = 20, seed: int = SEED) -> list[CheckResult]:
    """A stance model's ABA vs the free-flyer model with its stance foot held by a contact
    constraint (``pin.constraintDynamics``): 6-D for ROTTO's sole, 3-D for point feet."""
    rng = np.random.default_rng(seed)
    out = []
    for name, side in (
        ("rotto", "left"),
        ("rotto", "right"),
        ("five_link", "left"),
        ("frontal", "right"),
    ):
        robot = load_model(name)
        st = robot.stance(side)  # type: ignore[arg-type]
        ctype = pin.ContactType.CONTACT_6D if st.contact == "flat" else pin.ContactType.CONTACT_3D
        fid = robot.frame_id(st.foot)
        frame = robot.model.frames[fid]
        cm = pin.RigidConstraintModel(
            ctype, robot.model, frame.parentJoint, frame.placement, pin.ReferenceFrame.LOCAL
        )
        cms = pin.StdVec_RigidConstraintModel()
        cms.append(cm)
        cds = pin.StdVec_RigidConstraintData()
        cds.append(cm.createData())
        pin.initConstraintDynamics(robot.model, robot.data, cms, cds)
        prox = pin.ProximalSettings(1e-14, 1e-12, 1)
        got, want = [], []
        jmap = st.joint_map()
        for _ in range(n):
            q = st.random_configuration(rng, 0.6)
            v = rng.normal(size=st.nv) * 0.5
            tau = rng.normal(size=st.nv)
            a_stance = st.aba(q, v, tau)
            q_ff, v_ff = st.to_floating(q, v)
            tau_ff = np.zeros(robot.nv)
            for jn, (target, sign) in jmap.items():
                tau_ff[robot.idx_v(target)] = sign * tau[st.idx_v(jn)]
            if st.pivot is not None:
                # the pivot torque acts between the ground and the stance foot's link:
                # with the foot held it is the torque of the contact, absent from the FF
                # model, so compare with zero pivot torque
                tau[st.idx_v(st.pivot)] = 0.0
                a_stance = st.aba(q, v, tau)
            a_ff = pin.constraintDynamics(
                robot.model, robot.data, q_ff, v_ff, tau_ff, cms, cds, prox
            )
            for jn, (target, sign) in jmap.items():
                got.append(a_stance[st.idx_v(jn)])
                want.append(sign * a_ff[robot.idx_v(target)])
        out.append(
            CheckResult(
                f"{name} ({side} stance)",
                "ABA vs constraintDynamics",
                relative_error(got, want),
                1e-8,
                n,
                "6-D sole contact" if st.contact == "flat" else "3-D point contact",
            )
        )
    return out


def run_all(
    n: int = N_STATES, progress: Callable[[int, int, str], None] | None = None
) -> list[CheckResult]:
    """Every comparison; ``progress(done, total, what)`` after each group."""
    results: list[CheckResult] = []
    pairs = list(pairings())
    total = len(pairs) + 2
    for k, pair in enumerate(pairs, 1):
        results += compare(pair, n)
        if progress is not None:
            progress(k, total, pair.name)
    results += check_frontal_impact(n)
    if progress is not None:
        progress(total - 1, total, "frontal impact")
    results += check_stance_vs_contact()
    if progress is not None:
        progress(total, total, "stance models vs contact-constrained free flyers")
    return results
