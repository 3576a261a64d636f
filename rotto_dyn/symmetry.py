"""The mirror map of a robot: inferred from its joints' names and axes, and verified.

Joint names are paired by the first naming rule of :data:`MIRROR_RULES` that pairs every
joint whose name carries a side (``left_/right_``, ``l_/r_``, ``L/R``, ``FL/FR``, ``_l/_r``,
``LEFT/RIGHT``, ...); joints without one mirror to themselves. A pair's sign comes from the
joints' axes in the world at rest (a rotation's axis is a pseudo-vector: its mirror image is
``-M axis``), reversed for a joint that joins the mirror links the other way round (the
compass's hip). The map is verified at seeded random configurations on the robot's two stance
models: the mirrored configuration must put both feet at their mirror placements and every
free joint's frame at its partner's mirror position, to :data:`MIRROR_TOL`; how symmetric the
masses are is measured and reported (real robots' files are not exactly).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from rotto_dyn.errors import MirrorError, SpecError
from rotto_dyn.spec import Contact, RobotSpec

if TYPE_CHECKING:
    from rotto_dyn.model import RobotModel
    from rotto_dyn.stance import StanceModel

#: mirror images must agree this well [m, and rotation-matrix entries]: URDF files print five
#: or six decimals, so a symmetric robot's numbers can miss by 10 microns (Unitree's G1 does);
#: a wrong pair or sign moves a link by centimetres
MIRROR_TOL = 1e-4
#: mirrored joint axes must agree to this (|cos| of the angle between them, from 1)
AXIS_MIRROR_TOL = 1e-9
#: configurations the mirror map is verified at, and their seed
MIRROR_SAMPLES = 3
MIRROR_SEED = 20261224
#: the reflection of the world in its x-z plane
REFLECT = np.diag([1.0, -1.0, 1.0])

#: naming rules of a left/right pair: (label, the left name's pattern, the right name's
#: pattern, the left token, the right token); a rule maps a name that one pattern matches to
#: the name with the other token in its place
MIRROR_RULES: tuple[tuple[str, str, str, str, str], ...] = (
    ("left/right", r"(?<![A-Za-z])left(?![a-z])", r"(?<![A-Za-z])right(?![a-z])", "left", "right"),
    ("Left/Right", r"(?<![A-Za-z])Left(?![a-z])", r"(?<![A-Za-z])Right(?![a-z])", "Left", "Right"),
    (
        "LEFT/RIGHT",
        r"(?<![A-Za-z])LEFT(?![A-Za-z])",
        r"(?<![A-Za-z])RIGHT(?![A-Za-z])",
        "LEFT",
        "RIGHT",
    ),
    ("l_/r_", r"^l_", r"^r_", "l_", "r_"),
    ("L/R prefix", r"^L(?=[A-Z_])", r"^R(?=[A-Z_])", "L", "R"),
    ("FL/FR", r"^FL(?=[_A-Z])", r"^FR(?=[_A-Z])", "FL", "FR"),
    ("_l/_r", r"_l(?=$|_)", r"_r(?=$|_)", "_l", "_r"),
    ("_L/_R", r"_L(?=$|_)", r"_R(?=$|_)", "_L", "_R"),
    ("l/r prefix", r"^l(?=[A-Z])", r"^r(?=[A-Z])", "l", "r"),
)


@dataclass(frozen=True)
class _Rule:
    label: str
    left: re.Pattern[str]
    right: re.Pattern[str]
    left_token: str
    right_token: str

    def other(self, name: str) -> str | None:
        """The name's mirror under this rule, None if the name carries no side."""
        if self.left.search(name):
            return self.left.sub(self.right_token, name, count=1)
        if self.right.search(name):
            return self.right.sub(self.left_token, name, count=1)
        return None


def _rules() -> list[_Rule]:
    return [
        _Rule(label, re.compile(lp), re.compile(rp), lt, rt)
        for label, lp, rp, lt, rt in MIRROR_RULES
    ]


def _mirrored(a: pin.SE3, b: pin.SE3) -> float:
    """How far ``b`` is from the mirror image of ``a`` (position [m] and rotation entries)."""
    dp = float(np.max(np.abs(REFLECT @ a.translation - b.translation)))
    dR = float(np.max(np.abs(REFLECT @ a.rotation @ REFLECT - b.rotation)))
    return max(dp, dR)


def _named_pair(a: str, b: str) -> tuple[str, str] | None:
    """(left, right) when a naming rule makes ``a`` and ``b`` a left/right pair."""
    for rule in _rules():
        if rule.left.search(a) and rule.other(a) == b:
            return a, b
        if rule.left.search(b) and rule.other(b) == a:
            return b, a
    return None


def pair_names(
    names: Iterable[str], also: Iterable[str] = ()
) -> tuple[_Rule | None, dict[str, str], str]:
    """The first rule of :data:`MIRROR_RULES` that pairs every one of ``names`` carrying a
    side with another of them (names without one map to themselves), preferring a rule
    that pairs some: the rule, the pairs (of ``names`` and of those of ``also`` whose
    partner exists), its label."""
    names = list(names)
    known = set(names)
    extra = list(also)
    every = known | set(extra)
    fallback = None
    for rule in _rules():
        out: dict[str, str] = {}
        sided = 0
        for n in names:
            other = rule.other(n)
            if other is None:
                out[n] = n
                continue
            if other not in known or other == n:
                break
            sided += 1
            out[n] = other
        else:
            if not all(out[out[n]] == n for n in names):
                continue
            for n in extra:
                other = rule.other(n)
                if other is None:
                    if not any(r.other(n) is not None for r in _rules()):
                        out[n] = n  # a name no rule gives a side: central
                elif other in every and other != n:
                    out[n] = other
            if sided:
                return rule, out, rule.label
            fallback = fallback or (rule, out, "no joint name carries a side")
    if fallback is not None:
        return fallback
    labels = ", ".join(r[0] for r in MIRROR_RULES)
    return None, {}, f"no naming rule ({labels}) pairs the joints"


def _stance_pair(robot: RobotModel) -> tuple[StanceModel, StanceModel]:
    """The robot on its left and right feet (welded flat if its contacts are unknown: the
    mirror map is a matter of kinematics)."""
    from rotto_dyn.stance import StanceModel

    if robot.spec.contacts is None:
        weld = Contact("flat", sole=((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)), source="mirror check")
        robot = robot._variant(robot.spec.with_(contacts={"left": weld, "right": weld}))
    return StanceModel(robot, "left"), StanceModel(robot, "right")


_PIVOT_SIGN = {"pitch": 1.0, "roll": -1.0, "yaw": -1.0}


def _stance_mirror_matrix(
    L: StanceModel, R: StanceModel, mirror: dict[str, tuple[str, float]]
) -> np.ndarray:
    """``P`` with ``v_R = P v_L``: the right-stance velocity mirroring a left-stance one
    (URDF-level signs of ``mirror``, each stance model's joint signs applied; the pivot's
    pitch kept, its roll and yaw reversed)."""
    sL, sR = L.joint_map(), R.joint_map()
    P = np.zeros((R.nv, L.nv))
    for name in L.joint_names:
        if name == L.pivot:
            for k, axis in enumerate(L.pivot_axes):
                P[R._pivot_iv + k, L._pivot_iv + k] = _PIVOT_SIGN[axis]
            continue
        other, s = mirror[name]
        P[R.idx_v(other), L.idx_v(name)] = sL[name][1] * s * sR[other][1]
    return P


def _mirror_q(L: StanceModel, R: StanceModel, P: np.ndarray, qL: np.ndarray) -> np.ndarray:
    """The right-stance configuration ``P qL`` (one-value joints, in angles)."""
    qR = R.neutral()
    if L.pivot is not None:
        qR[R._pivot_q] = P[R._pivot_v, L._pivot_v] @ qL[L._pivot_q]
    by_v = {R.idx_v(n): n for n in R.joint_names}
    for name in L.joint_names:
        if name == L.pivot:
            continue
        col = L.idx_v(name)
        row = int(np.flatnonzero(P[:, col])[0])
        R.set_joint(qR, by_v[row], P[row, col] * L.joint_value(qL, name))
    return qR


@dataclass(frozen=True)
class _Mirror:
    """What the mirror check compares: frames paired by name (their origins), the feet
    (their whole placements), and, to tell a sign apart where no origin moves, the paired
    links' whole placements."""

    L: StanceModel
    R: StanceModel
    origins: dict[str, str]
    feet: dict[str, str]
    links: dict[str, str]

    def error(self, P: np.ndarray, qL: np.ndarray, whole_links: bool = False) -> tuple[float, str]:
        """How far the right-stance ``P qL`` is from the mirror image of the left-stance
        ``qL`` [m, and rotation entries for whole placements], and where."""
        qR = _mirror_q(self.L, self.R, P, qL)
        pl = _frames(self.L, qL)
        pr = _frames(self.R, qR)
        worst, where = 0.0, ""
        for a, b in self.origins.items():
            err = float(np.max(np.abs(REFLECT @ pl[a].translation - pr[b].translation)))
            if err > worst:
                worst, where = err, f"the origins of {a!r} and {b!r}"
        for a, b in self.feet.items():
            err = _mirrored(pl[a], pr[b])
            if err > worst:
                worst, where = err, f"the placements of {a!r} and {b!r}"
        if whole_links:  # how each link turned from its neutral placement, mirrored
            l0, r0 = _frames(self.L, self.L.neutral()), _frames(self.R, self.R.neutral())
            pl, pr = _frames(self.L, qL), _frames(self.R, qR)
            for a, b in self.links.items():
                turn_a = pl[a].rotation @ l0[a].rotation.T
                turn_b = pr[b].rotation @ r0[b].rotation.T
                err = float(np.max(np.abs(REFLECT @ turn_a @ REFLECT - turn_b)))
                if err > worst:
                    worst, where = err, f"the turns of {a!r} and {b!r}"
        return worst, where


def _frames(st: StanceModel, q: np.ndarray) -> dict[str, pin.SE3]:
    pin.framesForwardKinematics(st.model, st.data, q)
    return {f.name: st.data.oMf[i] for i, f in enumerate(st.model.frames)}


def _mirror_check(robot: RobotModel, spec: RobotSpec, pairs: dict[str, str]) -> _Mirror:
    L, R = _stance_pair(robot)
    names = {f.name for f in L.model.frames} & {f.name for f in R.model.frames}
    # the joints the spec leaves free, and the feet: what a step's mirror image is made of.
    # The rest (sensors, grippers, what the spec locks) may well be asymmetric on a real
    # robot; how far its masses are from symmetric is reported (_dynamic_asymmetry)
    free = [j for j in robot.actuated_joint_names if j not in spec.locked]
    origins = {a: pairs[a] for a in free if a in names and pairs.get(a) in names}
    assert spec.feet is not None
    feet = {spec.feet["right"]: spec.feet["left"], spec.feet["left"]: spec.feet["right"]}
    child = {j.name: j.child for j in robot.urdf.robot.joints}
    links = {child[a]: pairs[child[a]] for a in free if pairs.get(child[a]) in names}
    return _Mirror(L, R, origins, feet, links)


def _dynamic_asymmetry(m: _Mirror, P: np.ndarray) -> str:
    """How far the robot's masses are from mirror-symmetric at its neutral configuration
    (real robots' files are not exactly): the centre of mass off the sagittal plane [m] and
    the mass matrix's mirror mismatch (relative)."""
    qL = m.L.neutral()
    qR = _mirror_q(m.L, m.R, P, qL)
    dc = float(np.max(np.abs(REFLECT @ np.asarray(m.L.com(qL)) - np.asarray(m.R.com(qR)))))
    ML, MR = m.L.mass_matrix(qL), m.R.mass_matrix(qR)
    dM = float(np.max(np.abs(P @ ML @ P.T - MR))) / max(float(np.max(np.abs(ML))), 1e-300)
    return f"the masses mirror to {dc:.2g} m (centre of mass) and {dM:.2g} (M, relative)"


def find_mirror(
    robot: RobotModel, spec: RobotSpec
) -> tuple[dict[str, tuple[str, float]] | None, str]:
    """The mirror map of ``robot`` (all joints free), inferred from the joint names with
    measured signs and verified (module docstring); None and the reason when there is none."""
    joints = robot.actuated_joint_names
    others = [lk.name for lk in robot.urdf.robot.links] + [
        j.name for j in robot.urdf.robot.joints if j.type == "fixed"
    ]
    rule, pairs, label = pair_names(joints, others)
    if rule is None:
        return None, label + "; give the map in the spec ([mirror] pairs)"
    m = _mirror_check(robot, spec, pairs)
    L, R = m.L, m.R
    qL0 = L.neutral()
    trial = {a: (pairs[a], 1.0) for a in joints}
    worst, where = m.error(_stance_mirror_matrix(L, R, trial), qL0)
    if worst > MIRROR_TOL:
        return None, (
            f"the robot is not mirror-symmetric at its neutral configuration ({where} are "
            f"{worst:.3g} m from mirror images); give the map in the spec if it is"
        )
    mirror: dict[str, tuple[str, float]] = {}
    for a in joints:
        b = pairs[a]
        sign, why = _axis_sign(robot, a, b)
        if sign is not None:
            sign *= _direction(robot, a, b, pairs)
        if sign is None:
            if a in spec.locked and b in spec.locked:
                continue  # held fixed: a step's mirror image does not move it
            return None, f"names paired by rule {label}, but {why}; give the map in the spec"
        mirror[a], mirror[b] = (b, sign), (a, sign)
    try:
        how = verify_mirror(robot, spec, mirror, m)
    except SpecError as exc:
        return None, f"names paired by rule {label}, but {exc}"
    return mirror, f"names paired by rule {label}, signs from the joint axes; {how}"


def _direction(robot: RobotModel, a: str, b: str, pairs: dict[str, str]) -> float:
    """-1 when the mirror joint ``b`` joins the mirror links of ``a`` the other way round
    (the compass's hip, from the left leg to the right one, is its own mirror reversed),
    else +1."""
    ends = {j.name: (j.parent, j.child) for j in robot.urdf.robot.joints}
    (pa, ca), (pb, cb) = ends[a], ends[b]
    if pairs.get(pa) == cb and pairs.get(ca) == pb and pairs.get(pa) != pb:
        return -1.0
    return 1.0


def _axis_sign(robot: RobotModel, a: str, b: str) -> tuple[float | None, str]:
    """The sign with which joint ``b`` mirrors joint ``a``, from their axes in the world at
    the neutral configuration: a rotation's axis is a pseudo-vector (its mirror image is
    ``-M axis``), a translation's a vector (``M axis``); None unless ``b``'s axis is that of
    ``a``'s mirror image, up to its sign."""
    axes = []
    kinds = []
    pin.computeJointJacobians(robot.model, robot.data, robot.neutral())
    for name in (a, b):
        jid = robot.joint_id(name)
        jm = robot.model.joints[jid]
        col = pin.getJointJacobian(
            robot.model, robot.data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, jm.idx_v]
        rotates = np.linalg.norm(col[3:]) > 0.0
        axis = col[3:] if rotates else col[:3]
        axes.append(axis / np.linalg.norm(axis))
        kinds.append(rotates)
    if kinds[0] != kinds[1]:
        return None, f"{a!r} and {b!r} are not both revolute or both prismatic"
    image = (-1.0 if kinds[0] else 1.0) * (REFLECT @ axes[0])
    dot = float(image @ axes[1])
    if abs(abs(dot) - 1.0) > AXIS_MIRROR_TOL:
        return None, (
            f"the axis of {b!r} {np.round(axes[1], 4).tolist()} is not the mirror image of "
            f"{a!r}'s {np.round(axes[0], 4).tolist()}"
        )
    return (1.0 if dot > 0 else -1.0), ""


def verify_mirror(
    robot: RobotModel,
    spec: RobotSpec,
    mirror: dict[str, tuple[str, float]],
    check: _Mirror | None = None,
) -> str:
    """Check that ``mirror`` mirrors the robot: at :data:`MIRROR_SAMPLES` seeded random
    left-stance configurations, the right-stance configuration the map gives puts both feet
    at their mirror placements and every frame paired by name at its partner's mirror
    position, to :data:`MIRROR_TOL` m; and report how symmetric the masses are.

    Raises:
        SpecError: the map misses a joint, or what does not mirror and by how much.
    """
    joints = robot.actuated_joint_names
    missing = [j for j in joints if j not in mirror]
    if missing:
        raise SpecError(f"the mirror map does not name the joints {missing}")
    if check is None:
        others = [lk.name for lk in robot.urdf.robot.links] + [
            j.name for j in robot.urdf.robot.joints if j.type == "fixed"
        ]
        rule, pairs, _ = pair_names(joints, others)
        named = pairs if rule is not None else {}
        check = _mirror_check(robot, spec, {**named, **{a: b for a, (b, _) in mirror.items()}})
    L, R = check.L, check.R
    P = _stance_mirror_matrix(L, R, mirror)
    sL = L.joint_map()
    rng = np.random.default_rng(MIRROR_SEED)
    worst, where = 0.0, ""
    for _ in range(MIRROR_SAMPLES):
        qL = L.neutral()
        for name in L.joint_names:
            if name == L.pivot:
                qL[L._pivot_q] = rng.uniform(-0.3, 0.3, len(L.pivot_axes))
                continue
            lo, hi = robot.limits.get(name, (-1.0, 1.0))
            L.set_joint(qL, name, sL[name][1] * float(rng.uniform(max(lo, -1.0), min(hi, 1.0))))
        err, at = check.error(P, qL)
        if err > worst:
            worst, where = err, at
    if worst > MIRROR_TOL:
        raise SpecError(
            f"the mirror map does not mirror the robot: {where} are {worst:.3g} m (or rad) from "
            "mirror images at a random configuration; check the pairs and their signs "
            "([mirror] pairs = [[joint, mirror joint, sign], ...])"
        )
    return (
        f"verified: both feet and {len(check.origins)} frames paired by name mirror to "
        f"{worst:.2g} m at {MIRROR_SAMPLES} random configurations; " + _dynamic_asymmetry(check, P)
    )


def link_partner(robot: RobotModel, link: str) -> str:
    """The mirror link of ``link`` by the naming rule that pairs the robot's joints (the
    link itself when it carries no side)."""
    _, pairs, _ = pair_names(robot.actuated_joint_names, [lk.name for lk in robot.urdf.robot.links])
    return pairs.get(link, link)


def require_mirror(robot: RobotModel) -> dict[str, tuple[str, float]]:
    """The robot's mirror map, or a MirrorError saying why it has none."""
    if robot.spec.mirror is None:
        why = robot.spec.sources.get("mirror", "the spec gives none")
        raise MirrorError(
            f"{robot.name} has no mirror map ({why}); a step's end is the mirror image of its "
            "start, so give the map in a spec file: [mirror] pairs = [[joint, mirror joint, "
            "sign], ...] (`rotto robot init ROBOT -o spec.toml` writes one to edit)"
        )
    return dict(robot.spec.mirror)
