"""URDF text written from Python: links, joints and visuals (:class:`Robot` and its parts),
the inertias of the shapes links are drawn as, and serial joint chains.

:meth:`Robot.xml` enforces MuJoCo's rule for a moving body (the strictest of the loaders: a
positive mass and principal moments that satisfy the triangle inequality); a link the model
leaves massless gets :data:`TINY_MASS` and :data:`TINY_MOMENTS`. The bundled models are built
with these in :mod:`rotto_dyn.urdfgen`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from rotto_dyn.errors import URDFError

Vec = Sequence[float]
Rgba = tuple[float, float, float, float]

GREY = (0.6, 0.6, 0.65, 1.0)
BLUE = (0.25, 0.45, 0.85, 1.0)
RED = (0.85, 0.3, 0.25, 1.0)
DARK = (0.2, 0.2, 0.2, 1.0)

#: Mass [kg] of a link that the thesis leaves massless although a movable joint carries it
#: (a joint housing, the variable-length pendulum's rod): MuJoCo rejects a moving body
#: without mass. A housing's centre of mass is the point where the joints of its chain meet,
#: fixed in the heavy parent link, so it acts as 1e-10 kg added to that link at that point:
#: ROTTO's 12 housings add 1.2e-9 kg to its 21.8 kg (6e-11 relative, in weight as in the
#: free-flyer's block of the mass matrix). The pendulum's rod has its centre of mass at the
#: pivot O, where mass changes neither the mass matrix nor gravity.
TINY_MASS = 1e-10
#: Principal moments [kg m^2] of those links and of the variable-length pendulum's point
#: mass: a uniform ball of :data:`TINY_MASS` and radius 5 cm (0.4 m r^2), 100 times MuJoCo's
#: lower bound. Each such body changes an entry of the joint-space mass matrix by at most
#: ``TINY_MASS d^2 + TINY_INERTIA``, d the distance of its centre of mass from a joint axis
#: above it (d < 2 m in every bundled model), so by < 5e-10 kg m^2; in the variable-length
#: pendulum the rod and the point mass add 2e-13 kg m^2 to ``M[phi, phi] = m l^2 >= 0.125``
#: (1.6e-12 relative, far below the 1e-9 of ``rotto check``).
TINY_INERTIA = 1e-13
TINY_MOMENTS = (TINY_INERTIA, TINY_INERTIA, TINY_INERTIA)


def urdf_float(x: float) -> str:
    """Number formatting that is stable across platforms (so --check is byte-exact)."""
    s = repr(float(x))  # shortest text that reads back to the same double
    s = s[:-2] if s.endswith(".0") else s
    return "0" if s == "-0" else s


def _v(xs: Vec) -> str:
    return " ".join(urdf_float(x) for x in xs)


@dataclass
class Visual:
    kind: str  # box | cylinder | sphere
    size: tuple[float, ...]  # box: (x, y, z); cylinder: (radius, length); sphere: (radius,)
    xyz: Vec = (0.0, 0.0, 0.0)
    rpy: Vec = (0.0, 0.0, 0.0)
    rgba: Rgba = GREY

    def xml(self) -> str:
        if self.kind == "box":
            geom = f'<box size="{_v(self.size)}"/>'
        elif self.kind == "cylinder":
            radius, length = urdf_float(self.size[0]), urdf_float(self.size[1])
            geom = f'<cylinder radius="{radius}" length="{length}"/>'
        else:
            geom = f'<sphere radius="{urdf_float(self.size[0])}"/>'
        return (
            f'    <visual>\n      <origin xyz="{_v(self.xyz)}" rpy="{_v(self.rpy)}"/>\n'
            f"      <geometry>{geom}</geometry>\n"
            f'      <material name="c{_v(self.rgba).replace(" ", "_")}">'
            f'<color rgba="{_v(self.rgba)}"/></material>\n    </visual>\n'
        )


@dataclass
class Link:
    name: str
    mass: float = 0.0
    com: Vec = (0.0, 0.0, 0.0)
    inertia: Vec = (0.0, 0.0, 0.0)  # principal moments about the CoM along x, y, z
    visuals: list[Visual] = field(default_factory=list)

    def xml(self) -> str:
        out = f'  <link name="{self.name}">\n'
        if self.mass > 0.0:
            ixx, iyy, izz = self.inertia
            out += (
                f'    <inertial>\n      <origin xyz="{_v(self.com)}" rpy="0 0 0"/>\n'
                f'      <mass value="{urdf_float(self.mass)}"/>\n'
                f'      <inertia ixx="{urdf_float(ixx)}" ixy="0" ixz="0"'
                f' iyy="{urdf_float(iyy)}" iyz="0"'
                f' izz="{urdf_float(izz)}"/>\n    </inertial>\n'
            )
        for vis in self.visuals:
            out += vis.xml()
        return out + "  </link>\n"


@dataclass
class Joint:
    name: str
    kind: str  # revolute | prismatic | fixed
    parent: str
    child: str
    xyz: Vec = (0.0, 0.0, 0.0)
    axis: Vec = (0.0, 1.0, 0.0)
    lower: float = -math.pi
    upper: float = math.pi
    effort: float = 100.0
    velocity: float = 20.0
    rpy: Vec = (0.0, 0.0, 0.0)

    def xml(self) -> str:
        out = (
            f'  <joint name="{self.name}" type="{self.kind}">\n'
            f'    <parent link="{self.parent}"/>\n    <child link="{self.child}"/>\n'
            f'    <origin xyz="{_v(self.xyz)}" rpy="{_v(self.rpy)}"/>\n'
        )
        if self.kind != "fixed":
            out += (
                f'    <axis xyz="{_v(self.axis)}"/>\n'
                f'    <limit lower="{urdf_float(self.lower)}" upper="{urdf_float(self.upper)}"'
                f' effort="{urdf_float(self.effort)}" velocity="{urdf_float(self.velocity)}"/>\n'
            )
        return out + "  </joint>\n"


@dataclass
class Robot:
    name: str
    comment: str
    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)

    def link(self, *args: object, **kw: object) -> Link:
        lk = Link(*args, **kw)  # type: ignore[arg-type]
        self.links.append(lk)
        return lk

    def joint(self, *args: object, **kw: object) -> Joint:
        jt = Joint(*args, **kw)  # type: ignore[arg-type]
        self.joints.append(jt)
        return jt

    def check_loadable(self) -> None:
        """Raise :class:`URDFError` unless every link a movable joint carries has a positive
        mass and positive principal moments satisfying the triangle inequality (MuJoCo's
        conditions for a moving body; Pinocchio and yourdfpy accept any)."""
        links = {lk.name: lk for lk in self.links}
        for jt in self.joints:
            if jt.kind == "fixed":
                continue
            lk = links[jt.child]
            a, b, c = lk.inertia
            if lk.mass <= 0.0 or min(a, b, c) <= 0.0 or max(a, b, c) > (a + b + c) / 2:
                raise URDFError(
                    f"{self.name}: link {lk.name!r} (moved by joint {jt.name!r}) has mass "
                    f"{lk.mass} kg and principal moments {tuple(lk.inertia)} kg m^2; give it a "
                    "positive mass and positive moments of which none exceeds the sum of the "
                    "other two (a massless link gets TINY_MASS and TINY_MOMENTS)"
                )

    def xml(self) -> str:
        self.check_loadable()
        head = (
            '<?xml version="1.0"?>\n'
            "<!-- GENERATED by rotto_dyn/urdfgen.py from urdf/parameters.toml: do not edit.\n"
            f"     {self.comment} -->\n"
            f'<robot name="{self.name}">\n'
        )
        return (
            head
            + "".join(lk.xml() for lk in self.links)
            + "".join(jt.xml() for jt in self.joints)
            + "</robot>\n"
        )


# ----------------------------------------------------------------------------- shapes
def cylinder_inertia(mass: float, length: float, radius: float) -> tuple[float, float, float]:
    """Uniform solid cylinder along z: m (3 r^2 + l^2) / 12 about x and y, m r^2 / 2 about z."""
    j = mass * (3.0 * radius**2 + length**2) / 12.0
    return (j, j, mass * radius**2 / 2.0)


def box_inertia(mass: float, size: Vec) -> tuple[float, float, float]:
    x, y, z = size
    return (
        mass * (y * y + z * z) / 12.0,
        mass * (x * x + z * z) / 12.0,
        mass * (x * x + y * y) / 12.0,
    )


def rod_visual(
    length: float,
    rgba: Rgba,
    down: bool = True,
    radius: float = 0.015,
    axis: str = "z",
) -> Visual:
    """A cylinder from a link's origin along -z (down) or +z, or along +-y."""
    s = -1.0 if down else 1.0
    if axis == "y":
        return Visual(
            "cylinder", (radius, length), (0.0, s * length / 2, 0.0), (math.pi / 2, 0.0, 0.0), rgba
        )
    return Visual("cylinder", (radius, length), (0.0, 0.0, s * length / 2), rgba=rgba)


def mass_visual(xyz: Vec, mass: float, rgba: Rgba) -> Visual:
    """A sphere at a centre of mass, its radius growing with the cube root of the mass."""
    return Visual("sphere", (0.02 + 0.02 * mass ** (1.0 / 3.0),), xyz, rgba=rgba)


# ----------------------------------------------------------------------------- chains
Axis = tuple[float, float, float]
X_AXIS: Axis = (1.0, 0.0, 0.0)
Y_AXIS: Axis = (0.0, 1.0, 0.0)
Z_AXIS: Axis = (0.0, 0.0, 1.0)


def joint_chain(
    r: Robot,
    parent: str,
    child: str,
    joints: Sequence[tuple[str, Axis, float, float]],
    xyz: Vec = (0.0, 0.0, 0.0),
) -> None:
    """Revolute joints in series from ``parent`` to ``child`` meeting in one point ``xyz``
    (of the parent); the housings between them are links ``<joint>_link`` of
    :data:`TINY_MASS` centred on that point."""
    links = [f"{name}_link" for name, *_ in joints[:-1]]
    for link in links:
        r.link(link, mass=TINY_MASS, inertia=TINY_MOMENTS)
    ends = [parent, *links, child]
    for k, (name, axis, lower, upper) in enumerate(joints):
        r.joint(
            name,
            "revolute",
            ends[k],
            ends[k + 1],
            xyz=xyz if k == 0 else (0, 0, 0),
            axis=axis,
            lower=lower,
            upper=upper,
        )
