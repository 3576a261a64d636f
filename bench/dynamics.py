"""Cost of rotto's dynamics over the bare Pinocchio calls it wraps.

What is compared, model by model (ROTTO pelvis-rooted free flyer, 30 DOF; ROTTO rooted at
its left sole with the 14-DOF set of the ballistic ladder; the planar five-link biped
rooted at its left foot, 5 DOF):

* ``rnea``, ``aba``, ``crba``: the :class:`~rotto_dyn.multibody.MultiBody` method
  (``robot.rnea(q, v, a)``) against ``pin.rnea(model, data, q, v, a)`` on the *same*
  ``pin.Model`` and ``pin.Data`` with the same inputs;
* ``impact`` (stance models only; the free-flyer model has no impact map):
  :meth:`rotto_dyn.impact.ImpactMap.__call__` against :class:`RawImpact`, the same
  computation written with raw ``pin`` and ``numpy`` calls on the same models and data
  (the stance -> free-flyer conversion, the foot Jacobians, ``impulseDynamics`` with the
  swing foot alone, the least-norm double-support impulse from ``computeMinverse`` and a
  pseudo-inverse of ``J M^-1 J^T``, two ``computeMechanicalEnergy``, the conversion into
  the new stance model) but without rotto's input checks, error handling and result
  object. Before timing, each pair's outputs are checked bit-identical, so both sides do
  the same work; if ``ImpactMap`` changes, the check fails until :class:`RawImpact`
  follows it.

Inputs are ``STATES`` random states from a seeded generator, cycled. Timing follows
``timeit``: the garbage collector is off, each measurement is ``n`` calls in a loop, and
the raw and rotto measurements of an operation are interleaved over several rounds (their
order alternating) so that both see the same load of a shared, noisy machine; the figure
kept for each is the minimum time per call over the rounds. Ratios (rotto / raw) are
therefore measured in the same run, seconds apart, and only they should be compared
between machines. The goal is a ratio <= :data:`GOAL` for every operation.

Usage::

    python bench/dynamics.py            # full run (about half a minute)
    python bench/dynamics.py --quick    # smoke test (a few seconds)
    python bench/dynamics.py --json results.json
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TypeVar

import numpy as np
import pinocchio as pin

# Run as a script, this file's folder comes first on sys.path, and bench/ballistic.py would
# shadow the ``ballistic`` package: drop the folder before importing the packages.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or os.curdir).resolve() != _HERE]

from ballistic.dofsets import stage_stance  # noqa: E402
from rotto_dyn.impact import ImpactMap, ImpactResult  # noqa: E402
from rotto_dyn.model import load_model  # noqa: E402
from rotto_dyn.multibody import Array, MultiBody  # noqa: E402
from rotto_dyn.stance import StanceModel  # noqa: E402

#: Target for every ratio rotto / raw.
GOAL = 1.1
#: Number of distinct random states, cycled through by the timing loops.
STATES = 20
SEED = 20240607

State = tuple[Array, Array, Array]
Loop = Callable[[int], float]
T = TypeVar("T")


@dataclass(frozen=True)
class Mode:
    rounds: int
    """Interleaved rounds; the minimum over them is kept."""
    target_s: float
    """Duration aimed at for one measurement (``n`` calls) when choosing ``n``."""


FULL = Mode(rounds=25, target_s=0.03)
QUICK = Mode(rounds=3, target_s=0.01)


@dataclass(frozen=True)
class Row:
    model: str
    op: str
    nv: int
    calls: int
    """Calls per measurement."""
    raw_us: float
    rotto_us: float

    @property
    def ratio(self) -> float:
        return self.rotto_us / self.raw_us


# ---------------------------------------------------------------------------- inputs
def random_states(mb: MultiBody, rng: np.random.Generator, count: int = STATES) -> list[State]:
    """``count`` states ``(q, v, w)``: ``w`` is the acceleration for RNEA, the torque for ABA."""
    return [
        (mb.random_configuration(rng), rng.normal(size=mb.nv), rng.normal(size=mb.nv))
        for _ in range(count)
    ]


def impact_states(
    stance: StanceModel, rng: np.random.Generator, count: int = STATES
) -> list[tuple[Array, Array]]:
    """Stance states with moderate joint angles, so that the impact is well defined."""
    return [
        (stance.random_configuration(rng, scale=0.5), rng.normal(size=stance.nv))
        for _ in range(count)
    ]


def cycled(states: Sequence[T], n: int) -> list[T]:
    """``n`` items taken from ``states`` in turn."""
    return [states[i % len(states)] for i in range(n)]


# ---------------------------------------------------------------------------- raw impact
class RawImpact:
    """:class:`~rotto_dyn.impact.ImpactMap` written with bare ``pin`` calls.

    Same models, data, converters and order of calls as rotto; it returns the values of
    the :class:`~rotto_dyn.impact.ImpactResult` fields as a tuple, in :data:`RAW_FIELDS`
    order.
    """

    def __init__(self, stance: StanceModel, new_stance: StanceModel) -> None:
        fl = stance.floating
        self.st_model, self.st_data = stance.model, stance.data
        self.model, self.data = fl.model, fl.data
        self.to_ff = stance._to_ff
        self.from_ff = new_stance._from_ff
        self.root_fid = stance.model.getFrameId(fl.root_link)
        self.fid_new = fl.model.getFrameId(stance.swing_foot)
        self.fid_old = fl.model.getFrameId(stance.foot)
        self.rows = 3 if stance.contact == "point" else 6
        self.lower = np.tril_indices(fl.nv, -1)
        self.axis = new_stance.axis
        if new_stance.pivot is None:
            self.pivot_q: int | None = None
            self.pivot_v = 0
        else:
            jid = new_stance.model.getJointId(new_stance.pivot)
            self.pivot_q = int(new_stance.model.idx_qs[jid])
            self.pivot_v = int(new_stance.model.idx_vs[jid])

    def __call__(self, q: Array, v: Array) -> tuple[object, ...]:
        LOCAL, LWA = pin.ReferenceFrame.LOCAL, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        sm, sd, model, data, rows = self.st_model, self.st_data, self.model, self.data, self.rows
        # stance -> free flyer
        q_ff = self.to_ff.convertConfigurationVector(q)
        pin.forwardKinematics(sm, sd, q, v)
        pin.updateFramePlacements(sm, sd)
        q_ff[:7] = pin.SE3ToXYZQUAT(sd.oMf[self.root_fid])
        v_ff = self.to_ff.convertTangentVector(q, v)
        v_ff[:6] = pin.getFrameVelocity(sm, sd, self.root_fid, LOCAL).vector
        # impact
        pin.computeJointJacobians(model, data, q_ff)
        pin.updateFramePlacements(model, data)
        J_new = pin.getFrameJacobian(model, data, self.fid_new, LWA)[:rows].copy()
        J_old = pin.getFrameJacobian(model, data, self.fid_old, LWA)[:rows].copy()
        e_minus = pin.computeMechanicalEnergy(model, data, q_ff, v_ff)
        v_single = pin.impulseDynamics(model, data, q_ff, v_ff, J_new, 0.0).copy()
        imp_single = data.impulse_c.copy()
        # both feet: least-norm impulse (the contacts may be redundant), as rotto does
        J = np.vstack([J_new, J_old])
        Minv = pin.computeMinverse(model, data, q_ff)
        Minv[self.lower] = Minv.T[self.lower]
        MinvJt = Minv @ J.T
        w, U = np.linalg.eigh(J @ MinvJt)
        keep = w > 1e-10 * w[-1]
        imp_double = -U[:, keep] @ ((U[:, keep].T @ (J @ v_ff)) / w[keep])
        v_double = v_ff + MinvJt @ imp_double
        old_vz = float(J_old[2] @ v_single)
        lifts = old_vz >= 0.0
        if lifts:
            v_plus, imp_new, imp_old = v_single, imp_single, np.zeros(rows)
        else:
            v_plus, imp_new, imp_old = v_double, imp_double[:rows], imp_double[rows:]
        e_plus = pin.computeMechanicalEnergy(model, data, q_ff, v_plus)
        # free flyer -> new stance
        q_new = self.from_ff.convertConfigurationVector(q_ff)
        pin.forwardKinematics(model, data, q_ff, v_plus)
        foot = pin.updateFramePlacement(model, data, self.fid_new).copy()
        v_new = self.from_ff.convertTangentVector(q_ff, v_plus)
        if self.pivot_q is not None:
            q_new[self.pivot_q] = pin.log3(foot.rotation) @ self.axis
            omega = pin.getFrameVelocity(model, data, self.fid_new, LWA).angular
            v_new[self.pivot_v] = omega @ self.axis
        tilt = math.acos(max(-1.0, min(1.0, float(foot.rotation[2, 2]))))
        old_imp_z = imp_double[rows + 2]
        return (
            q_ff,
            v_ff,
            v_plus,
            imp_new,
            imp_old,
            lifts,
            old_imp_z,
            old_vz,
            (old_imp_z < 0.0) == lifts,
            e_minus,
            e_plus,
            q_new,
            v_new,
            foot,
            tilt,
        )


#: The :class:`~rotto_dyn.impact.ImpactResult` fields that :meth:`RawImpact.__call__`
#: returns, in its order.
RAW_FIELDS = (
    "q",
    "v_minus",
    "v_plus",
    "impulse_new",
    "impulse_old",
    "old_foot_lifts",
    "old_vertical_impulse_double_support",
    "old_foot_vertical_velocity",
    "consistent",
    "energy_minus",
    "energy_plus",
    "q_new",
    "v_new",
    "new_foot_placement",
    "new_foot_tilt",
)


def _same(a: object, b: object) -> bool:
    if isinstance(a, pin.SE3):
        return isinstance(b, pin.SE3) and bool(np.array_equal(a.homogeneous, b.homogeneous))
    return bool(np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float)))


def check_impact(rotto: ImpactMap, raw: RawImpact, states: Sequence[tuple[Array, Array]]) -> None:
    """Both sides give bit-identical results on every state (else they differ in work)."""
    fields = set(ImpactResult.__dataclass_fields__)
    if fields != set(RAW_FIELDS):
        raise AssertionError(
            f"ImpactResult fields {sorted(fields ^ set(RAW_FIELDS))} differ from RawImpact's; "
            "update RawImpact to do what rotto_dyn/impact.py does"
        )
    for q, v in states:
        got, want = rotto(q, v), raw(q, v)
        for name, w in zip(RAW_FIELDS, want, strict=True):
            if not _same(getattr(got, name), w):
                raise AssertionError(
                    f"{rotto.stance.name}: RawImpact differs from ImpactMap in {name}; "
                    "update RawImpact to do what rotto_dyn/impact.py does"
                )


def check_ops(mb: MultiBody, states: Sequence[State]) -> None:
    """rotto's ``rnea``, ``aba``, ``crba`` return exactly what ``pin``'s do."""
    m, d = mb.model, mb.data
    for q, v, w in states:
        pairs = (
            ("rnea", mb.rnea(q, v, w).copy(), pin.rnea(m, d, q, v, w).copy()),
            ("aba", mb.aba(q, v, w).copy(), pin.aba(m, d, q, v, w).copy()),
            ("crba", mb.crba(q).copy(), pin.crba(m, d, q).copy()),
        )
        for name, mine, ref in pairs:
            if not np.array_equal(mine, ref):
                raise AssertionError(f"{mb.name}: rotto {name} differs from pin.{name}")


# ---------------------------------------------------------------------------- timing loops
# Each loop makes n calls on cycled inputs and returns the elapsed seconds. Raw and rotto
# loops have the same shape (one attribute lookup per call on each side, no pre-bound
# methods), so the loop's own cost is the same on both sides.
def op_loops(mb: MultiBody, op: str, states: Sequence[State]) -> tuple[Loop, Loop]:
    """(raw, rotto) loops for ``op`` in ``rnea``, ``aba``, ``crba``."""
    model, data = mb.model, mb.data
    timer = time.perf_counter

    def raw(n: int) -> float:
        inputs = cycled(states, n)
        t0 = timer()
        if op == "rnea":
            for q, v, a in inputs:
                pin.rnea(model, data, q, v, a)
        elif op == "aba":
            for q, v, tau in inputs:
                pin.aba(model, data, q, v, tau)
        else:
            for q, _, _ in inputs:
                pin.crba(model, data, q)
        return timer() - t0

    def rotto(n: int) -> float:
        inputs = cycled(states, n)
        t0 = timer()
        if op == "rnea":
            for q, v, a in inputs:
                mb.rnea(q, v, a)
        elif op == "aba":
            for q, v, tau in inputs:
                mb.aba(q, v, tau)
        else:
            for q, _, _ in inputs:
                mb.crba(q)
        return timer() - t0

    return raw, rotto


def impact_loops(stance: StanceModel, states: Sequence[tuple[Array, Array]]) -> tuple[Loop, Loop]:
    rotto_map = ImpactMap(stance, ground_tol=None)  # random states: the map as a formula
    raw_map = RawImpact(stance, rotto_map.new_stance)
    check_impact(rotto_map, raw_map, states)
    timer = time.perf_counter

    def raw(n: int) -> float:
        inputs = cycled(states, n)
        t0 = timer()
        for q, v in inputs:
            raw_map(q, v)
        return timer() - t0

    def rotto(n: int) -> float:
        inputs = cycled(states, n)
        t0 = timer()
        for q, v in inputs:
            rotto_map(q, v)
        return timer() - t0

    return raw, rotto


def calls_for(loop: Loop, target_s: float) -> int:
    """``timeit.autorange``: the smallest n in 1, 2, 5, 10, 20, ... taking >= target_s."""
    n = 1
    while True:
        for k in (1, 2, 5):
            if loop(n * k) >= target_s:
                return n * k
        n *= 10


@contextmanager
def gc_disabled() -> Iterator[None]:
    """As ``timeit``: collect once, then no garbage collection while timing."""
    was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def measure(raw: Loop, rotto: Loop, mode: Mode) -> tuple[int, float, float]:
    """(calls, raw s/call, rotto s/call): minimum over interleaved rounds."""
    raw(STATES)  # warm up both sides (first-call allocations, caches)
    rotto(STATES)
    n = calls_for(raw, mode.target_s)
    best_raw = best_rotto = float("inf")
    for r in range(mode.rounds):
        pair = (raw, rotto) if r % 2 == 0 else (rotto, raw)
        times = [loop(n) for loop in pair]
        t_raw, t_rotto = times if r % 2 == 0 else times[::-1]
        best_raw, best_rotto = min(best_raw, t_raw / n), min(best_rotto, t_rotto / n)
    return n, best_raw, best_rotto


# ---------------------------------------------------------------------------- run
def run(mode: Mode, log: Callable[[str], None] = print) -> list[Row]:
    rng = np.random.default_rng(SEED)
    rotto = load_model("rotto")
    models: list[tuple[str, MultiBody]] = [
        ("rotto free-flyer", rotto),
        ("rotto left stance 14-DOF", stage_stance(rotto, "left", 14)),
        ("five_link left stance", load_model("five_link").stance("left")),
    ]
    rows: list[Row] = []
    for label, mb in models:
        states = random_states(mb, rng)
        check_ops(mb, states)
        jobs: list[tuple[str, tuple[Loop, Loop]]] = [
            (op, op_loops(mb, op, states)) for op in ("rnea", "aba", "crba")
        ]
        if isinstance(mb, StanceModel):
            jobs.append(("impact", impact_loops(mb, impact_states(mb, rng))))
        for op, (raw, rot) in jobs:
            with gc_disabled():
                n, t_raw, t_rotto = measure(raw, rot, mode)
            row = Row(label, op, mb.nv, n, t_raw * 1e6, t_rotto * 1e6)
            rows.append(row)
            log(format_row(row))
    return rows


HEADER = f"| {'model':<26} | {'op':<6} | {'nv':>2} | {'raw µs':>8} | {'rotto µs':>8} | ratio |"
RULE = f"|{'-' * 28}|{'-' * 8}|{'-' * 4}|{'-' * 9}:|{'-' * 9}:|------:|"


def format_row(row: Row) -> str:
    return (
        f"| {row.model:<26} | {row.op:<6} | {row.nv:>2} | {row.raw_us:>8.3f} | "
        f"{row.rotto_us:>8.3f} | {row.ratio:5.3f} |"
    )


def environment() -> dict[str, object]:
    return {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "nproc": os.cpu_count(),
        "machine": platform.machine(),
        "platform": platform.platform(),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="few, short rounds: a smoke test, not a measurement"
    )
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write results here")
    args = parser.parse_args(argv)
    mode = QUICK if args.quick else FULL
    env = environment()
    print(
        f"rotto dynamics vs raw pin: python {env['python']}, pinocchio {env['pinocchio']}, "
        f"{env['nproc']} CPUs, {'quick' if args.quick else 'full'} mode "
        f"({mode.rounds} interleaved rounds, min per call)"
    )
    print(f"goal: ratio rotto/raw <= {GOAL}")
    print(HEADER)
    print(RULE)
    rows = run(mode)
    worst = max(rows, key=lambda r: r.ratio)
    over = [f"{r.model} {r.op}" for r in rows if r.ratio > GOAL]
    verdict = "goal met" if not over else f"goal NOT met for: {', '.join(over)}"
    print(f"max ratio {worst.ratio:.3f} ({worst.model}, {worst.op}); {verdict}")
    if args.json:
        payload = {
            "environment": env,
            "mode": {"quick": args.quick, **asdict(mode)},
            "goal": GOAL,
            "results": [{**asdict(r), "ratio": r.ratio} for r in rows],
            "max_ratio": worst.ratio,
            "goal_met": not over,
        }
        args.json.write_text(json.dumps(payload, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
