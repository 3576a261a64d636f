"""Generate every bundled URDF from the one parameter file ``urdf/parameters.toml``.

Run ``rotto urdf`` after editing the parameter file; ``--check`` exits 1
when a committed URDF differs from what the parameters give (the test suite runs it).

Conventions of the generated files: x forward, y to the robot's left, z up; sagittal
models swing about +y (a positive angle moves a hanging link's lower end to -x), frontal
models about +x. Each link's ``<inertial>`` sits at its centre of mass with the inertia
about that point.

The files load in yourdfpy, Pinocchio and MuJoCo alike. MuJoCo is the strict one: it
rejects a body a movable joint carries unless its mass and all three principal moments
exceed ``mjMINVAL = 1e-15`` (and, as physics demands, the moments satisfy the triangle
inequality). :meth:`Robot.xml` (:mod:`rotto_dyn.urdf_builder`) enforces that rule, which the
generator meets in two ways:

* Rods get the inertia of the cylinder they are drawn as, radius > 0. Where a thesis gives
  a rod's transverse inertia (the double pendulums, (3.17) and (3.31)), that value stays and
  only the moment about the rod's own axis, ``m r^2 / 2``, becomes positive: every joint of
  a planar model turns about +y, perpendicular to the rod, so the angular velocity has no
  component along the rod and that moment never enters the dynamics. The analytic models of
  ``rotto check`` therefore still describe the URDF exactly.
* Links the thesis leaves without mass (the housings between serial joints, the
  variable-length pendulum's rod) and the pendulum's point mass get :data:`TINY_MASS` and
  :data:`TINY_INERTIA`; their docstrings bound the change of the dynamics.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

from rotto_dyn.params import ParameterSet, parameters, urdf_dir
from rotto_dyn.urdf_builder import (
    BLUE,
    DARK,
    GREY,
    RED,
    TINY_INERTIA,
    TINY_MASS,
    TINY_MOMENTS,
    X_AXIS,
    Y_AXIS,
    Z_AXIS,
    Axis,
    Joint,
    Link,
    Rgba,
    Robot,
    Vec,
    Visual,
    box_inertia,
    cylinder_inertia,
    joint_chain,
    mass_visual,
    rod_visual,
    urdf_float,
)

__all__ = [
    "GENERATORS",
    "TINY_INERTIA",
    "TINY_MASS",
    "TINY_MOMENTS",
    "Axis",
    "Joint",
    "Link",
    "Robot",
    "Vec",
    "Visual",
    "box_inertia",
    "compass",
    "compass_gait",
    "cylinder_inertia",
    "double_pendulum",
    "five_link",
    "five_mass",
    "frontal",
    "generate",
    "joint_chain",
    "mass_visual",
    "planar_biped",
    "rimless_wheel",
    "rod_visual",
    "rotto",
    "simplest_walker",
    "vlp",
    "vlp_experimental",
    "write_all",
]


# ----------------------------------------------------------------------------- models
def vlp(p: ParameterSet) -> Robot:
    r = Robot("vlp", p.title + ". q = [phi (about +y), l (distance of the mass from O)]")
    r.link("support", visuals=[Visual("box", (0.05, 0.05, 0.02), rgba=DARK)])
    # the thesis's massless rod and point mass, as MuJoCo can load them (see TINY_INERTIA)
    r.link(
        "rod",
        mass=TINY_MASS,
        inertia=TINY_MOMENTS,
        visuals=[rod_visual(p["l_max"], GREY, radius=0.006)],
    )
    m = p["mass"]
    r.link("bob", mass=m, inertia=TINY_MOMENTS, visuals=[mass_visual((0, 0, 0), m, RED)])
    r.joint("swing", "revolute", "support", "rod", axis=(0, 1, 0))
    r.joint("slide", "prismatic", "rod", "bob", axis=(0, 0, -1), lower=p["l_min"], upper=p["l_max"])
    return r


def vlp_experimental(p: ParameterSet) -> Robot:
    r = Robot(
        "vlp_experimental",
        p.title + ". q = [phi, l (displacement of mass 2 towards O)], (2.47)-(2.49)",
    )
    l1, l2 = p["l1"], p["l2"]
    r.link("support", visuals=[Visual("box", (0.05, 0.05, 0.02), rgba=DARK)])
    # (2.48): centres of mass lie -cg_y above the end of their link, cg_x ahead of it.
    c1 = (p["cg1_x"], 0.0, -l1 - p["cg1_y"])
    r.link(
        "link_1",
        mass=p["m1"],
        com=c1,
        inertia=(p["J1"], p["J1"], p["J1"] / 10),
        visuals=[rod_visual(l1 + l2, GREY), mass_visual(c1, p["m1"], BLUE)],
    )
    c2 = (p["cg2_x"], 0.0, -p["cg2_y"])
    r.link(
        "mass_2",
        mass=p["m2"],
        com=c2,
        inertia=(p["J2"], p["J2"], p["J2"] / 10),
        visuals=[mass_visual(c2, p["m2"], RED)],
    )
    r.joint("joint_O", "revolute", "support", "link_1", axis=(0, 1, 0))
    r.joint(
        "slide",
        "prismatic",
        "link_1",
        "mass_2",
        xyz=(0, 0, -(l1 + l2)),
        axis=(0, 0, 1),
        lower=0.0,
        upper=p["stroke"],
    )
    return r


def double_pendulum(p: ParameterSet, name: str) -> Robot:
    r = Robot(name, p.title + ". q = [phi, alpha] (Fig. 3.1), both about +y")
    l1, l2, rr = p["l1"], p["l2"], p["rod_radius"]
    r.link("support", visuals=[Visual("box", (0.05, 0.05, 0.02), rgba=DARK)])
    c1, c2 = (0.0, 0.0, -p["r1"]), (0.0, 0.0, -p["r2"])
    # the thesis's transverse J; about the rod's own axis (never turned about) the drawn
    # cylinder's m r^2 / 2
    r.link(
        "link_OB",
        mass=p["m1"],
        com=c1,
        inertia=(p["J1"], p["J1"], cylinder_inertia(p["m1"], l1, rr)[2]),
        visuals=[rod_visual(l1, BLUE, radius=rr), mass_visual(c1, p["m1"], BLUE)],
    )
    r.link(
        "link_BD",
        mass=p["m2"],
        com=c2,
        inertia=(p["J2"], p["J2"], cylinder_inertia(p["m2"], l2, rr)[2]),
        visuals=[rod_visual(l2, RED, radius=rr), mass_visual(c2, p["m2"], RED)],
    )
    r.joint("joint_O", "revolute", "support", "link_OB", axis=(0, 1, 0))
    r.joint("joint_B", "revolute", "link_OB", "link_BD", xyz=(0, 0, -l1), axis=(0, 1, 0))
    return r


def frontal(p: ParameterSet) -> Robot:
    r = Robot(
        "frontal",
        p.title + ". Pelvis-rooted at B; stance models pivot about +x at a"
        " foot; the thesis's phi is the lower part's roll, alpha = body_roll + gamma1",
    )
    g0, g1, ob, oc = p["gamma0"], p["gamma1"], p["OB"], p["OC"]
    half, height = ob * math.sin(g1), ob * math.cos(g1)
    m1, m2 = p["m1"], p["m2"]
    # C seen from the right foot O (which the thesis's formulas stand on), then from B.
    com1 = (0.0, -half + oc * math.sin(g0), -height + oc * math.cos(g0))
    i1 = p["I_O"] - m1 * oc**2
    legs = [
        Visual("cylinder", (0.012, height), (0.0, s * half, -height / 2), rgba=BLUE)
        for s in (-1.0, 1.0)
    ]
    r.link(
        "lower_body",
        mass=m1,
        com=com1,
        inertia=(i1, i1, i1 / 10),
        visuals=[
            *legs,
            rod_visual(2 * half, BLUE, axis="y", down=True, radius=0.012),
            rod_visual(2 * half, BLUE, axis="y", down=False, radius=0.012),
            mass_visual(com1, m1, BLUE),
        ],
    )
    bd = p["BD"]
    r.link(
        "upper_body",
        mass=m2,
        com=(0, 0, bd),
        inertia=(p["J2"], p["J2"], p["J2"] / 10),
        visuals=[rod_visual(p["body_length"], RED, down=False), mass_visual((0, 0, bd), m2, RED)],
    )
    r.joint(
        "body_roll",
        "revolute",
        "lower_body",
        "upper_body",
        axis=(1, 0, 0),
        lower=-math.pi / 2,
        upper=math.pi / 2,
    )
    for side, s in (("left", 1.0), ("right", -1.0)):
        r.link(f"{side}_foot")
        r.joint(
            f"{side}_foot_fixed",
            "fixed",
            "lower_body",
            f"{side}_foot",
            xyz=(0.0, s * half, -height),
        )
    return r


def planar_biped(p: ParameterSet, name: str, inertias: Callable[[str], float]) -> Robot:
    """Five links in the x-z plane: torso rooted at the hip O, two legs of thigh and shank."""
    r = Robot(
        name,
        p.title + ". Torso-rooted at the hip; knees and hips pitch about +y;"
        " both legs in the plane y = 0; point feet",
    )
    lt, ls, lo = p["l_thigh"], p["l_shank"], p["l_torso"]
    mt, ms, mo = p["m_thigh"], p["m_shank"], p["m_torso"]
    jo = inertias("torso")
    r.link(
        "torso",
        mass=mo,
        com=(0, 0, lo / 2),
        inertia=(jo, jo, jo / 10),
        visuals=[
            rod_visual(lo, GREY, down=False, radius=0.02),
            mass_visual((0, 0, lo / 2), mo, GREY),
        ],
    )
    for side, rgba in (("left", BLUE), ("right", RED)):
        jt, js = inertias("thigh"), inertias("shank")
        r.link(
            f"{side}_thigh",
            mass=mt,
            com=(0, 0, -lt / 2),
            inertia=(jt, jt, jt / 10),
            visuals=[rod_visual(lt, rgba), mass_visual((0, 0, -lt / 2), mt, rgba)],
        )
        r.link(
            f"{side}_shank",
            mass=ms,
            com=(0, 0, -ls / 2),
            inertia=(js, js, js / 10),
            visuals=[rod_visual(ls, rgba), mass_visual((0, 0, -ls / 2), ms, rgba)],
        )
        r.link(f"{side}_foot")
        r.joint(f"{side}_hip_pitch", "revolute", "torso", f"{side}_thigh")
        r.joint(f"{side}_knee_pitch", "revolute", f"{side}_thigh", f"{side}_shank", xyz=(0, 0, -lt))
        r.joint(f"{side}_foot_fixed", "fixed", f"{side}_shank", f"{side}_foot", xyz=(0, 0, -ls))
    return r


def five_link(p: ParameterSet) -> Robot:
    lengths = {"torso": p["l_torso"], "thigh": p["l_thigh"], "shank": p["l_shank"]}
    masses = {"torso": p["m_torso"], "thigh": p["m_thigh"], "shank": p["m_shank"]}
    return planar_biped(p, "five_link", lambda k: masses[k] * lengths[k] ** 2 / 12.0)


def five_mass(p: ParameterSet) -> Robot:
    return planar_biped(p, "five_mass", lambda k: p[f"J_{k}"])


def compass(p: ParameterSet) -> Robot:
    r = Robot(
        "compass",
        p.title + ". Rooted at the left leg; q = [hip_pitch] about +y;"
        " legs point down from the hip at zero",
    )
    a1, a2 = p["a1"], p["a2"]
    # (4.9): link OB's centre of mass lies cg1_y from B (so -cg1_y below the hip), link
    # BD's lies cg2_y from its end D (so a2 + cg2_y below the hip).
    c1, c2 = (0.0, 0.0, p["cg1_y"]), (0.0, 0.0, -(a2 + p["cg2_y"]))
    r.link(
        "left_leg",
        mass=p["m1"],
        com=c1,
        inertia=(p["I1"], p["I1"], p["I1"] / 10),
        visuals=[rod_visual(a1, BLUE), mass_visual(c1, p["m1"], BLUE)],
    )
    r.link(
        "right_leg",
        mass=p["m2"],
        com=c2,
        inertia=(p["I2"], p["I2"], p["I2"] / 10),
        visuals=[rod_visual(a2, RED), mass_visual(c2, p["m2"], RED)],
    )
    r.joint("hip_pitch", "revolute", "left_leg", "right_leg")
    for side, a in (("left", a1), ("right", a2)):
        r.link(f"{side}_foot")
        r.joint(f"{side}_foot_fixed", "fixed", f"{side}_leg", f"{side}_foot", xyz=(0, 0, -a))
    return r


def rimless_wheel(p: ParameterSet) -> Robot:
    """A point mass at the hub of ``spokes`` massless spokes of length ``leg``.

    Spoke ``k`` points at ``-2 pi k / n`` about +y from straight down (spoke 1 is the next
    to land when the wheel rolls towards +x); its foot frame is turned with it, so every
    foot frame sees the wheel alike and a stance model on spoke 1 has the coordinates of
    one on spoke 0. The feet are spoke 0 ("left") and spoke 1 ("right"); the other spokes
    are drawn only. The hub's principal moments are :data:`TINY_INERTIA` (MuJoCo refuses
    zero): they add 1e-13 kg m^2 to the wheel's ``m l^2`` about a foot.
    """
    n, leg, mass = int(p["spokes"]), p["leg"], p["mass"]
    r = Robot(
        "rimless_wheel",
        p.title + f". {n} spokes; feet: left = spoke_0 (down at zero), right = spoke_1 (ahead)",
    )
    visuals = [mass_visual((0.0, 0.0, 0.0), mass, BLUE)]
    for k in range(n):
        a = -2.0 * math.pi * k / n
        tip = (-leg * math.sin(a) / 2, 0.0, -leg * math.cos(a) / 2)
        visuals.append(Visual("cylinder", (0.01, leg), tip, (0.0, a, 0.0), GREY))
    r.link("hub", mass=mass, inertia=TINY_MOMENTS, visuals=visuals)
    for k in (0, 1):
        a = -2.0 * math.pi * k / n
        r.link(f"spoke_{k}")
        r.joint(
            f"spoke_{k}_fixed",
            "fixed",
            "hub",
            f"spoke_{k}",
            xyz=(-leg * math.sin(a), 0.0, -leg * math.cos(a)),
            rpy=(0.0, a, 0.0),
        )
    return r


def compass_gait(p: ParameterSet) -> Robot:
    """The point-mass compass gait walker: a hip mass and two legs with their mass at a point.

    The hip mass sits on the hip axis, welded to the left leg: a point on the axis moves
    alike whichever leg carries it, so the stance models on either leg have the same
    dynamics in the same coordinates. Point masses get :data:`TINY_INERTIA` about the pitch
    axis (MuJoCo refuses zero; 1e-13 kg m^2 against m b^2 = 1.25 kg m^2) and a moment
    ``out_of_plane`` about the other two axes, which planar motion never excites.
    """
    m, m_hip, a, b = p["m_leg"], p["m_hip"], p["a"], p["b"]
    leg, side = a + b, p["out_of_plane"]
    r = Robot(
        "compass_gait",
        p.title + ". Rooted at the left leg; q = [hip_pitch] about +y; legs down at zero",
    )
    moments = (side, TINY_INERTIA, side)
    # the leg's mass lies b below the hip (a above the foot)
    com = (0.0, 0.0, -b)
    for name, rgba in (("left_leg", BLUE), ("right_leg", RED)):
        r.link(
            name,
            mass=m,
            com=com,
            inertia=moments,
            visuals=[rod_visual(leg, rgba, radius=0.01), mass_visual(com, m, rgba)],
        )
    r.link("hip", mass=m_hip, inertia=moments, visuals=[mass_visual((0, 0, 0), m_hip, DARK)])
    r.joint("hip_fixed", "fixed", "left_leg", "hip")
    r.joint("hip_pitch", "revolute", "left_leg", "right_leg")
    for s in ("left", "right"):
        r.link(f"{s}_foot")
        r.joint(f"{s}_foot_fixed", "fixed", f"{s}_leg", f"{s}_foot", xyz=(0, 0, -leg))
    return r


def simplest_walker(p: ParameterSet) -> Robot:
    """The simplest walker (Garcia et al. 1998): a hip mass ``M``, massless legs of length
    ``leg`` and a point mass ``beta M`` at each foot.

    Built as :func:`compass_gait` is, with the leg masses at the feet: the hip mass sits on
    the hip axis, welded to the left leg, so the stance models on either leg have the same
    dynamics in the same coordinates; the stance foot's mass sits on the pivot, where it
    changes neither the mass matrix nor gravity, and the swing foot's is the ``beta`` of the
    model. Each point mass ``m`` gets ``m gyration^2`` about the two axes planar motion never
    turns about, and a moment about the pitch axis that MuJoCo needs positive:
    :data:`TINY_INERTIA` for the hip and the left foot, twice that for the right foot. Each
    leg with what it carries then has ``2 TINY_INERTIA`` about its own pitch axis, so the two
    stance models agree exactly; the hip's moment alone, carried by the left leg only, would
    make them differ by ``TINY_INERTIA / (beta M l^2)``, 1e-8 at beta = 1e-5, above
    :data:`rotto_dyn.walkers.SYMMETRY_RTOL`. Against the swing foot's ``beta M l^2`` the
    pitch moments change the swing dynamics by ``2 TINY_INERTIA / (beta M l^2)`` (2e-8).
    """
    m_hip, beta, leg, r = p["m_hip"], p["beta"], p["leg"], p["gyration"]
    m = beta * m_hip
    robot = Robot(
        "simplest_walker",
        p.title
        + f". beta = m / M = {urdf_float(beta)}. Rooted at the left leg; q = [hip_pitch] about +y;"
        " legs down at zero",
    )
    foot = (0.0, 0.0, -leg)
    for name, pitch, rgba in (
        ("left_leg", TINY_INERTIA, BLUE),
        ("right_leg", 2.0 * TINY_INERTIA, RED),
    ):
        robot.link(
            name,
            mass=m,
            com=foot,
            inertia=(m * r * r, pitch, m * r * r),
            visuals=[rod_visual(leg, rgba, radius=0.01), mass_visual(foot, m, rgba)],
        )
    robot.link(
        "hip",
        mass=m_hip,
        inertia=(m_hip * r * r, TINY_INERTIA, m_hip * r * r),
        visuals=[mass_visual((0, 0, 0), m_hip, DARK)],
    )
    robot.joint("hip_fixed", "fixed", "left_leg", "hip")
    robot.joint("hip_pitch", "revolute", "left_leg", "right_leg")
    for s in ("left", "right"):
        robot.link(f"{s}_foot")
        robot.joint(f"{s}_foot_fixed", "fixed", f"{s}_leg", f"{s}_foot", xyz=foot)
    return robot


def rotto(p: ParameterSet) -> Robot:
    """ROTTO: 8 heavy links (pelvis, torso, thighs, shanks, feet), light arms and head.

    24 revolute joints: per leg hip yaw/roll/pitch, knee pitch, ankle pitch/roll; torso
    yaw and pitch; per arm shoulder pitch/roll/yaw and elbow pitch; neck yaw and pitch.
    With a free-flyer at the pelvis: 30 DOF (section 5.1).
    """
    r = Robot("rotto", p.title)
    _rotto_trunk(r, p)
    for side, s, rgba in (("left", 1.0, BLUE), ("right", -1.0, RED)):
        _rotto_arm(r, p, side, s, rgba)
        _rotto_leg(r, p, side, s, rgba)
    return r


def _rotto_trunk(r: Robot, p: ParameterSet) -> None:
    """ROTTO's pelvis, torso and head, with the torso's and the neck's joints."""
    g1, ob = p["gamma1"], p["OB"]
    leg = p["l_thigh"] + p["l_shank"]
    # B (the pelvis joint of the frontal model (3.82)) stands OB cos(gamma1) above the sole.
    b_above_hips = ob * math.cos(g1) - leg
    ps, ts, th = p.vector("pelvis_size"), p.vector("torso_size"), p["torso_height"]
    r.link(
        "pelvis",
        mass=p["m_pelvis"],
        com=(0, 0, 0),
        inertia=box_inertia(p["m_pelvis"], ps),
        visuals=[Visual("box", ps, rgba=GREY)],
    )
    tc = (0.0, 0.0, th / 2)
    r.link(
        "torso",
        mass=p["m_torso"],
        com=tc,
        inertia=box_inertia(p["m_torso"], ts),
        visuals=[Visual("box", ts, tc, rgba=GREY)],
    )
    joint_chain(
        r,
        "pelvis",
        "torso",
        [("torso_yaw", Z_AXIS, -1.0, 1.0), ("torso_pitch", Y_AXIS, -0.6, 0.9)],
        xyz=(0, 0, b_above_hips),
    )
    hr, mh = p["head_radius"], p["m_head"]
    jh = 0.4 * mh * hr**2
    r.link(
        "head",
        mass=mh,
        com=(0, 0, hr),
        inertia=(jh, jh, jh),
        visuals=[Visual("sphere", (hr,), (0, 0, hr), rgba=DARK)],
    )
    joint_chain(
        r,
        "torso",
        "head",
        [("neck_yaw", Z_AXIS, -1.2, 1.2), ("neck_pitch", Y_AXIS, -0.6, 0.6)],
        xyz=(0, 0, th + p["neck_height"]),
    )


def _rotto_arm(r: Robot, p: ParameterSet, side: str, s: float, rgba: Rgba) -> None:
    """One of ROTTO's arms (``s``: +1 on the left, -1 on the right): its upper arm and
    forearm, with the shoulder's and the elbow's joints."""
    ua, fa, mu, mf = p["l_upper_arm"], p["l_forearm"], p["m_upper_arm"], p["m_forearm"]
    rua, rfa = p["r_upper_arm"], p["r_forearm"]
    r.link(
        f"{side}_upper_arm",
        mass=mu,
        com=(0, 0, -ua / 2),
        inertia=cylinder_inertia(mu, ua, rua),
        visuals=[rod_visual(ua, rgba, radius=rua)],
    )
    r.link(
        f"{side}_forearm",
        mass=mf,
        com=(0, 0, -fa / 2),
        inertia=cylinder_inertia(mf, fa, rfa),
        visuals=[rod_visual(fa, rgba, radius=rfa)],
    )
    joint_chain(
        r,
        "torso",
        f"{side}_upper_arm",
        [
            (f"{side}_shoulder_pitch", Y_AXIS, -3.0, 3.0),
            (f"{side}_shoulder_roll", X_AXIS, -1.5, 1.5),
            (f"{side}_shoulder_yaw", Z_AXIS, -1.5, 1.5),
        ],
        xyz=(0, s * p["shoulder_half_width"], p["torso_height"]),
    )
    joint_chain(
        r,
        f"{side}_upper_arm",
        f"{side}_forearm",
        [(f"{side}_elbow_pitch", Y_AXIS, -2.5, 0.0)],
        xyz=(0, 0, -ua),
    )


def _rotto_leg(r: Robot, p: ParameterSet, side: str, s: float, rgba: Rgba) -> None:
    """One of ROTTO's legs (``s``: +1 on the left, -1 on the right): thigh, shank, foot and
    sole frame, with the hip's, the knee's and the ankle's joints."""
    half_hip = p["OB"] * math.sin(p["gamma1"])
    ha, lt, ls = p["ankle_height"], p["l_thigh"], p["l_shank"]
    j_leg = (p["J_leg_roll"], p["J_leg_pitch"], p["J_leg_yaw"])
    mt, ms, mfo = p["m_thigh"], p["m_shank"], p["m_foot"]
    foot_box = (p["foot_length"], p["foot_width"], ha)
    fc = (p["foot_forward"], 0.0, -ha / 2)
    r.link(
        f"{side}_thigh",
        mass=mt,
        com=(0, 0, -lt / 2),
        inertia=j_leg,
        visuals=[rod_visual(lt, rgba, radius=0.035)],
    )
    # section 5.3: the shank's 0.35 m runs from the knee to the ground, CoM mid-way.
    r.link(
        f"{side}_shank",
        mass=ms,
        com=(0, 0, -ls / 2),
        inertia=j_leg,
        visuals=[rod_visual(ls - ha, rgba, radius=0.03)],
    )
    r.link(
        f"{side}_foot",
        mass=mfo,
        com=fc,
        inertia=box_inertia(mfo, foot_box),
        visuals=[Visual("box", foot_box, fc, rgba=DARK)],
    )
    r.link(f"{side}_sole")
    joint_chain(
        r,
        "pelvis",
        f"{side}_thigh",
        [
            (f"{side}_hip_yaw", Z_AXIS, -0.8, 0.8),
            (f"{side}_hip_roll", X_AXIS, -0.6, 0.6),
            (f"{side}_hip_pitch", Y_AXIS, -1.6, 1.0),
        ],
        xyz=(0, s * half_hip, 0),
    )
    joint_chain(
        r,
        f"{side}_thigh",
        f"{side}_shank",
        [(f"{side}_knee_pitch", Y_AXIS, 0.0, 2.2)],
        xyz=(0, 0, -lt),
    )
    joint_chain(
        r,
        f"{side}_shank",
        f"{side}_foot",
        [(f"{side}_ankle_pitch", Y_AXIS, -1.0, 1.0), (f"{side}_ankle_roll", X_AXIS, -0.6, 0.6)],
        xyz=(0, 0, -(ls - ha)),
    )
    r.joint(f"{side}_sole_fixed", "fixed", f"{side}_foot", f"{side}_sole", xyz=(0, 0, -ha))


#: model name -> (parameter set, generator)
GENERATORS: dict[str, tuple[str, Callable[[ParameterSet], Robot]]] = {
    "vlp": ("vlp", vlp),
    "vlp_experimental": ("vlp_experimental", vlp_experimental),
    "double_pendulum": ("double_pendulum", lambda p: double_pendulum(p, "double_pendulum")),
    "double_pendulum_experimental": (
        "double_pendulum_experimental",
        lambda p: double_pendulum(p, "double_pendulum_experimental"),
    ),
    "frontal": ("frontal", frontal),
    "five_link": ("five_link", five_link),
    "five_mass": ("five_mass", five_mass),
    "compass": ("compass", compass),
    "rimless_wheel": ("rimless_wheel", rimless_wheel),
    "compass_gait": ("compass_gait", compass_gait),
    "simplest_walker": ("simplest_walker", simplest_walker),
    "rotto": ("rotto", rotto),
}


def generate(name: str) -> str:
    """URDF text of one bundled model, from the parameter file."""
    pset, gen = GENERATORS[name]
    return gen(parameters(pset)).xml()


def write_all(folder: Path | None = None, check: bool = False) -> list[str]:
    """Write (or, with `check`, compare) every URDF; returns the names that differ."""
    folder = folder or urdf_dir()
    stale = []
    for name in GENERATORS:
        text = generate(name)
        path = folder / f"{name}.urdf"
        old = path.read_text() if path.exists() else None
        if old != text:
            stale.append(name)
            if not check:
                tmp = path.with_suffix(".urdf.tmp")
                tmp.write_text(text)
                tmp.replace(path)
    return stale
