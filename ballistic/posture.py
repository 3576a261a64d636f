"""Boundary postures of a step for any biped: both feet on the ground, a given step length.

The thesis's ROTTO postures are set by link angles (:func:`ballistic.ladder.bent_knee_posture`);
a robot the thesis does not know gets its boundary posture from its sagittal joints by
Newton's method on their forward kinematics (:func:`boundary_posture`), with the roll and
yaw joints at zero. The posture:

* puts the swing foot on the ground, ``step_length`` behind the stance foot (it swings
  forward to ``step_length`` ahead: the end configuration is the legs-swapped mirror image,
  :func:`rotto_dyn.mirror.leg_swapped`), flat when the foot is flat;
* holds the root link (pelvis) at ``height`` times its height standing straight (unless the
  swing ankle is locked: below), pitched forward by ``bending``;
* gives the two legs' last pitch joints the same lean (the same value, or its mirror image's
  with the mirror map's sign): both ankles of flat feet (both
  shanks lean alike, so the swing ankle, locked during the step, holds the swing sole flat
  at both ends), both knees of point feet (the knees bend the same way, not one forward and
  one back). When the swing ankle is locked (a ladder stage's model, its value found by the
  posture of the first step), the stance ankle takes the locked value and the height follows
  from the step length, as the thesis's ROTTO postures keep the shanks' lean and change the
  thighs' spread.

These are as many conditions as a leg of hip, knee and ankle pitch (or hip and knee on a
point foot) has unknowns; other joint counts solve in the least-squares sense and are
checked: a posture whose conditions are not met to :data:`POSTURE_TOL` is refused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rotto_dyn.errors import RottoError
from rotto_dyn.multibody import Array
from rotto_dyn.stance import LIMIT_TOL, StanceModel

#: how well [m, rad] the posture's conditions must hold
POSTURE_TOL = 1e-10
#: Newton iterations before giving up
MAX_ITERATIONS = 60


class PostureError(RottoError):
    """No boundary posture with the asked step length, height and bending."""


def _pitch(R: Array) -> float:
    return float(math.atan2(R[0, 2], R[2, 2]))


def _conditions(
    stance: StanceModel,
    q: Array,
    step_length: float,
    height: float,
    bending: float,
    last: tuple[str, str],
    flat: bool,
) -> Array:
    """The residuals of the posture's conditions (module docstring)."""
    swing = stance.swing_foot_placement(q)
    root = stance.frame_placement(q, stance.floating.root_link)
    r = [swing.translation[0] + step_length, swing.translation[2]]
    if flat:
        r.append(_pitch(swing.rotation))
    jm = stance.joint_map()
    a, b = last
    if b in jm:
        other = jm[b][1] * stance.joint_value(q, b)
    else:  # the swing ankle locked: the stance ankle takes its value, the height follows
        other = stance.floating.locked[b]
    # the same lean on both legs: the mirror image's value (a robot whose right joints turn
    # the other way round, as Romeo's, has the mirror sign -1)
    mirror = stance.floating.spec.mirror or {}
    sign = mirror[a][1] if a in mirror and mirror[a][0] == b else 1.0
    r.append(jm[a][1] * stance.joint_value(q, a) - sign * other)
    r.append(_pitch(root.rotation) - bending)
    if b in jm:
        r.append(root.translation[2] - height)
    return np.array(r)


def last_pitch_joints(stance: StanceModel) -> tuple[str, str]:
    """The free pitch joints nearest each foot: (stance leg's, swing leg's)."""
    from rotto_dyn.joints import joint_kind, leg_joints

    robot = stance.floating
    out = []
    full = robot.full()
    for side in (stance.side, stance.swing_side):
        pitch = [
            j
            for j in leg_joints(full, full.foot_frame(side))
            if (j in stance.joint_names or j in robot.locked) and joint_kind(full, j) == "pitch"
        ]
        if side == stance.side or stance.contact != "flat":
            pitch = [j for j in pitch if j in stance.joint_names]
        if not pitch:
            raise PostureError(f"{robot.name}: the {side} leg has no free pitch joint")
        out.append(pitch[-1])
    return out[0], out[1]


def standing_height(stance: StanceModel) -> float:
    """Height [m] of the root link above the stance foot with every joint at zero."""
    return float(stance.frame_placement(stance.neutral(), stance.floating.root_link).translation[2])


def boundary_posture(
    stance: StanceModel,
    step_length: float,
    height: float = 0.95,
    bending: float = 0.0,
    last: tuple[str, str] | None = None,
    guesses: Sequence[Array] = (),
) -> Array:
    """The start posture of a step (module docstring) in ``stance``'s coordinates.

    Args:
        stance: a stance model whose free joints are the sagittal ones (roll and yaw locked),
            for a flat foot with the swing ankle's pitch free.
        step_length: distance [m] the swing foot travels (it starts this far behind).
        height: the root link's height, as a fraction of :func:`standing_height`.
        bending: the root link's forward pitch [rad].
        last: the legs' last pitch joints (stance, swing), whose values are made equal:
            the ankles of flat feet, the knees of point feet; default
            :func:`last_pitch_joints`.
        guesses: starting configurations to try before the built-in ones (knees bent one
            way, then the other).

    Raises:
        PostureError: no start converges to a posture within the joint limits.
    """
    if not (math.isfinite(step_length) and step_length > 0.0):
        raise PostureError(f"step length {step_length!r} m: a step moves the swing foot forward")
    if not 0.0 < height <= 1.0:
        raise PostureError(f"height {height!r}: a fraction of the standing height in (0, 1]")
    h = height * standing_height(stance)
    flat = stance.contact == "flat"
    pair = last or last_pitch_joints(stance)
    starts = list(guesses) + _knee_guesses(stance)
    best: tuple[float, Array] | None = None
    for q0 in starts:
        q = _newton(stance, np.array(q0, float), step_length, h, bending, pair, flat)
        r = float(np.max(np.abs(_conditions(stance, q, step_length, h, bending, pair, flat))))
        if r <= POSTURE_TOL and not _outside_limits(stance, q):
            return q
        if best is None or r < best[0]:
            best = (r, q)
    assert best is not None
    problems = _outside_limits(stance, best[1])
    raise PostureError(
        f"{stance.floating.name}: no posture with both feet on the ground {step_length:g} m "
        f"apart, the pelvis at {height:g} of its standing height and pitched {bending:g} rad "
        f"(best: conditions missed by {best[0]:.3g}"
        + (f"; {'; '.join(problems)}" if problems else "")
        + "); try a shorter step or another height"
    )


def _knee_guesses(stance: StanceModel) -> list[Array]:
    """Starts with every sagittal joint slightly bent, one way then the other."""
    out = []
    for sign in (1.0, -1.0):
        q = stance.neutral()
        for name in stance.joint_names:
            if name == stance.pivot:
                continue
            lo = stance.model.lowerPositionLimit[stance.idx_q(name)]
            hi = stance.model.upperPositionLimit[stance.idx_q(name)]
            value = sign * 0.2
            if np.isfinite(lo) and np.isfinite(hi) and not lo <= value <= hi:
                value = 0.5 * (lo + hi)
            stance.set_joint(q, name, value)
        out.append(q)
    return out


def _outside_limits(stance: StanceModel, q: Array) -> list[str]:
    lo, hi = stance.model.lowerPositionLimit, stance.model.upperPositionLimit
    return [
        f"{n} = {q[stance.idx_q(n)]:.4g} rad outside [{lo[stance.idx_q(n)]:.4g}, "
        f"{hi[stance.idx_q(n)]:.4g}]"
        for n in stance.joint_names
        if not lo[stance.idx_q(n)] - LIMIT_TOL
        <= q[stance.idx_q(n)]
        <= hi[stance.idx_q(n)] + LIMIT_TOL
    ]


def _newton(
    stance: StanceModel,
    q: Array,
    step_length: float,
    h: float,
    bending: float,
    last: tuple[str, str],
    flat: bool,
) -> Array:
    """Damped Gauss-Newton on the conditions (least squares when they outnumber the joints
    or fall short of them), Jacobian by central differences."""
    eps = 1e-7
    for _ in range(MAX_ITERATIONS):
        r = _conditions(stance, q, step_length, h, bending, last, flat)
        if np.max(np.abs(r)) <= 0.1 * POSTURE_TOL:
            break
        J = np.empty((r.size, stance.nq))
        for k in range(stance.nq):
            dq = np.zeros(stance.nq)
            dq[k] = eps
            J[:, k] = (
                _conditions(stance, q + dq, step_length, h, bending, last, flat)
                - _conditions(stance, q - dq, step_length, h, bending, last, flat)
            ) / (2 * eps)
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        scale = min(1.0, 0.5 / max(float(np.max(np.abs(step))), 1e-300))
        q = q + scale * step
    return q
