"""The five-link step of section 5.2.1 (Fig. 5.5-5.9) and the thesis's published table.

Our coordinates: the left-stance model of ``five_link`` (pivot, knee, hip, swing hip,
swing knee; relative joint angles) and the absolute link angles
``[torso, stance thigh, swing thigh, stance shank, swing shank]`` (rotation about +y from
the vertical; the stance leg measured upwards from its foot, the swing leg downwards from
the hip), which is the thesis's order ``[psi, alpha1, alpha2, beta1, beta2]`` under the
reading alpha = thighs, beta = shanks, index 1 = stance. With it the thesis's
``q(0) = [0, -12, 12, -12, 12] deg`` is the stance leg leaning back by 12 deg, the swing
leg forward... of the walking direction +x, straight knees.

The thesis does not state its conventions; :data:`CONVENTIONS` lists the readings that map
its boundary pattern ``[0, -a, a, -a, a]`` onto ours (which entries are the stance leg,
which are thighs, and the sign of the angles), and :func:`compare_with_thesis` seeds our
solver with each published velocity under each reading.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ballistic.feasibility import FeasibilityReport, feasibility
from ballistic.flow import ZeroTorqueFlow
from ballistic.problem import BVPResult, StepProblem
from ballistic.shooting import ShootingSettings, solve_lm
from rotto_dyn.check import planar_absolute_map
from rotto_dyn.mirror import leg_swapped
from rotto_dyn.model import load_model
from rotto_dyn.multibody import Array
from rotto_dyn.stance import StanceModel

#: Table of section 5.2.1: T = 0.5 s, q(0) = [0; -12; 12; -12; 12] deg [rad/s]
THESIS_V0 = {
    "symmetric": np.array([2.5141, 0.4460, -4.3407, 1.2731, -2.9552]),
    "knee forward": np.array([2.4080, 0.4835, -4.1299, -1.7022, 5.6827]),
    "knee backward": np.array([2.5729, 0.7076, -5.0528, 4.4603, -10.5426]),
}
THESIS_T = 0.5
THESIS_HALF_ANGLE = math.radians(12.0)

#: our absolute-angle order
ABS_LINKS = ("torso", "stance_thigh", "swing_thigh", "stance_shank", "swing_shank")


@dataclass(frozen=True)
class Convention:
    """A reading of the thesis's vector: ``ours[perm[i]] = sign * thesis[i]``."""

    name: str
    perm: tuple[int, ...]
    sign: float

    def read(self, thesis: Array) -> Array:
        """A vector in the thesis's order, in our absolute-angle order."""
        ours = np.zeros(len(self.perm))
        ours[list(self.perm)] = self.sign * np.asarray(thesis, float)
        return ours


def _conventions() -> list[Convention]:
    out = []
    # thesis slots 1, 3 hold -a, slots 2, 4 hold +a; ours: stance links -a, swing links +a
    # (sign +1) or the mirror image (sign -1: stance +a)
    for sign in (1.0, -1.0):
        minus, plus = ((1, 3), (2, 4)) if sign > 0 else ((2, 4), (1, 3))
        for st_order in itertools.permutations(minus):
            for sw_order in itertools.permutations(plus):
                perm = [0, 0, 0, 0, 0]
                # ours: 1 stance thigh, 3 stance shank, 2 swing thigh, 4 swing shank
                perm[st_order[0]], perm[st_order[1]] = 1, 3
                perm[sw_order[0]], perm[sw_order[1]] = 2, 4
                roles = {1: "stance thigh", 3: "stance shank", 2: "swing thigh", 4: "swing shank"}
                label = ", ".join(
                    f"{'psi a1 a2 b1 b2'.split()[i]}={roles[perm[i]]}" for i in range(1, 5)
                )
                out.append(Convention(f"sign {sign:+.0f}: {label}", tuple(perm), sign))
    return out


#: every reading consistent with the boundary pattern of the table
CONVENTIONS = _conventions()


class FiveLinkStep:
    """The five-link model, its coordinate maps and the step problem of section 5.2.1."""

    def __init__(self, name: str = "five_link") -> None:
        self.stance: StanceModel = load_model(name).stance("left")
        self.S = planar_absolute_map(
            self.stance, ["torso", "left_thigh", "right_thigh", "left_shank", "right_shank"]
        )

    def from_absolute(self, q_abs: Array) -> Array:
        return np.linalg.solve(self.S, q_abs)

    def to_absolute(self, q: Array) -> Array:
        return self.S @ q

    def problem(self, half_angle: float = THESIS_HALF_ANGLE, T: float = THESIS_T) -> StepProblem:
        a = half_angle
        q0 = self.from_absolute(np.array([0.0, -a, a, -a, a]))
        return StepProblem(self.stance, q0, leg_swapped(self.stance, q0), T)

    def end_rates(self, problem: StepProblem, v0: Array) -> tuple[Array, Array]:
        """Absolute link rates at 0 and at T [rad/s] (thesis order). Integrated at 1e-13:
        ``dq(T)/dv(0)`` reaches 1.7e5 here, so the replay itself limits what is seen."""
        flow = ZeroTorqueFlow(self.stance, rtol=1e-13, atol=1e-13)
        xT = flow.integrate(np.concatenate([problem.q0, v0]), problem.T).xT
        return self.to_absolute(v0), self.to_absolute(xT[self.stance.nv :])

    def symmetry_defect(self, problem: StepProblem, v0: Array) -> float:
        """max |absolute link angle| at ``T/2`` [rad]. The model is unchanged by the
        reflection x -> -x (angles change sign) combined with time reversal, so a motion
        through the upright posture at ``T/2`` is time-symmetric: ``q(T - t) = -q(t)``,
        ``v(T - t) = v(t)``. Half a step amplifies errors far less than the whole one
        (``e^(w T/2)`` instead of ``e^(w T)``), so this measures the symmetry finely."""
        flow = ZeroTorqueFlow(self.stance, rtol=1e-13, atol=1e-13)
        xm = flow.integrate(np.concatenate([problem.q0, v0]), 0.5 * problem.T).xT
        return float(np.max(np.abs(self.to_absolute(xm[: self.stance.nv]))))

    def velocity_jump(self, problem: StepProblem, v0: Array) -> float:
        """Velocity jump of the step (Fig. 5.9): max over the links of |rate at T - rate at
        0| [rad/s]. Zero for the symmetric step, which is time-symmetric
        (``q(T - t) = -q(t)`` in absolute angles), so that each link ends the step turning
        as it began; the other branches end with other rates."""
        w0, wT = self.end_rates(problem, v0)
        return float(np.max(np.abs(wT - w0)))


@dataclass
class ThesisComparison:
    branch: str
    convention: str
    seed_abs: Array
    """the thesis's velocities read in our absolute coordinates"""
    result: BVPResult
    solution_abs: Array
    distance: float
    """max |our solution - seed| [rad/s]"""
    velocity_jump: float


def compare_with_thesis(
    step: FiveLinkStep | None = None,
    settings: ShootingSettings | None = None,
    progress: Callable[[ThesisComparison], None] | None = None,
) -> list[ThesisComparison]:
    """Seed our solver with each published initial velocity under each reading; report
    where it converges and how far from the seed (``progress`` is called after each
    solve: there are 24 of them, minutes in all)."""
    step = step or FiveLinkStep()
    s = settings or ShootingSettings(segments=4)
    p = step.problem()
    out = []
    for branch, v_thesis in THESIS_V0.items():
        for conv in CONVENTIONS:
            seed = conv.read(v_thesis)
            res = solve_lm(p, p.pack(step.from_absolute(seed)), s)
            sol = step.to_absolute(res.v0)
            jump = step.velocity_jump(p, res.v0) if res.converged else float("nan")
            out.append(
                ThesisComparison(
                    branch, conv.name, seed, res, sol, float(np.max(np.abs(sol - seed))), jump
                )
            )
            if progress is not None:
                progress(out[-1])
    return out


#: absolute initial link rates of the three branches we find at 12 deg, T = 0.5 s [rad/s]
#: (thesis order). :func:`compare_with_thesis` (4-segment LM) finds them from the thesis's
#: vectors: the symmetric one from its "symmetric" vector under the three sign +1 readings
#: of :data:`CONVENTIONS` other than alpha = thighs, beta = shanks (as continuation in T
#: from the linearised guess does); "knee forward" from its "knee forward" vector read with
#: sign +1, a1 = stance shank, a2 = swing thigh, b1 = stance thigh, b2 = swing shank;
#: "knee backward" from its "symmetric" vector read with sign -1, a1 = swing shank,
#: a2 = stance thigh, b1 = swing thigh, b2 = stance shank. Its "knee backward" vector
#: converges under no reading. The knee branches are each other's image under the model's
#: reflection with time reversal (:meth:`FiveLinkStep.symmetry_defect`): one starts with
#: the link rates the other ends with
OUR_BRANCHES = {
    "symmetric": np.array([-2.6382, 2.6056, 5.9914, 1.5754, -7.6378]),
    "knee backward": np.array([-4.882, 4.744, 16.091, 1.589, -18.079]),
    "knee forward": np.array([-1.866, 2.057, -11.063, 0.895, 21.226]),
}


@dataclass(frozen=True)
class BranchSummary:
    label: str
    v0_abs: Array
    swing_knee_range: tuple[float, float]
    """min and max of the swing knee angle during the step [rad] (positive = the shank
    swings back under the thigh, as a human knee bends)"""
    velocity_jump: float
    symmetry_defect: float
    """:meth:`FiveLinkStep.symmetry_defect` [rad]"""
    min_swing_foot_height: float
    """lowest swing-foot height in the middle 90 % of the step [m]"""


def summarise(
    step: FiveLinkStep, problem: StepProblem, v0: Array, samples: int = 201
) -> BranchSummary:
    """Classify a solution: ``symmetric`` (no velocity jump), else ``knee forward`` when the
    swing knee bends like a human knee, ``knee backward`` when it bends the other way."""
    st = step.stance
    sol = ZeroTorqueFlow(st).integrate(np.concatenate([problem.q0, v0]), problem.T, dense=True).sol
    assert sol is not None
    qs = sol(np.linspace(0.0, problem.T, samples))[: st.nv].T
    knee = qs[:, st.idx_q(f"{st.swing_side}_knee_pitch")]
    heights = np.array([st.swing_foot_placement(q).translation[2] for q in qs])
    cut = samples // 20
    jump = step.velocity_jump(problem, v0)
    sym = step.symmetry_defect(problem, v0)
    lo, hi = float(knee.min()), float(knee.max())
    label = "symmetric" if sym < 1e-6 else ("knee forward" if hi > -lo else "knee backward")
    return BranchSummary(
        label, step.to_absolute(v0), (lo, hi), jump, sym, float(heights[cut:-cut].min())
    )


@dataclass(frozen=True)
class BranchFeasibility:
    """One of the five-link branches of :data:`OUR_BRANCHES`, solved again, with what its
    knees do and its feasibility report."""

    name: str
    """key of :data:`OUR_BRANCHES`"""
    summary: BranchSummary
    knees: str
    """what the swing knee does, in time order: ``flexes forward`` (the shank swings back
    under the thigh, as a human knee bends) or ``hyperextends`` (it bends the other way)"""
    report: FeasibilityReport


def knee_motion(knee: Array, tol: float = 1e-3) -> str:
    """The swing-knee path ``knee`` [rad] (samples in time) in words: the extremes beyond
    ``tol`` of each sign, in the order they occur."""
    lo, hi = int(np.argmin(knee)), int(np.argmax(knee))
    parts = []
    if knee[lo] < -tol:
        parts.append((lo, f"hyperextends to {math.degrees(knee[lo]):.0f} deg"))
    if knee[hi] > tol:
        parts.append((hi, f"flexes forward to {math.degrees(knee[hi]):.0f} deg"))
    if not parts:
        return "stays straight"
    return ", then ".join(text for _, text in sorted(parts))


def branch_feasibility(
    step: FiveLinkStep | None = None, settings: ShootingSettings | None = None
) -> list[BranchFeasibility]:
    """Each branch of :data:`OUR_BRANCHES` solved from its vector, labelled by its knee
    motion and checked by :func:`ballistic.feasibility.feasibility` (section 5.2.1)."""
    from ballistic.gait import Gait

    step = step or FiveLinkStep()
    s = settings or ShootingSettings(segments=4)
    p = step.problem()
    out = []
    for name, v_abs in OUR_BRANCHES.items():
        res = solve_lm(p, p.pack(step.from_absolute(v_abs)), s)
        gait = Gait.from_solution(p, res, name=name.replace(" ", "_"))
        knee = gait.q[:, gait.joint_names.index(f"{step.stance.swing_side}_knee_pitch")]
        out.append(
            BranchFeasibility(
                name, summarise(step, p, res.v0), knee_motion(knee), feasibility(gait)
            )
        )
    return out
