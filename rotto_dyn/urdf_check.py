"""URDF validation on the raw XML, before yourdfpy or Pinocchio sees the file.

:func:`validate_urdf` reads the text with :mod:`xml.etree` alone and raises a
:class:`~rotto_dyn.errors.URDFError` whose one-line message names the file, the link or joint,
the element and the offending value. A file that passes loads in yourdfpy, in Pinocchio's
URDF parser and in its graph builder (but for round-off noted in
:func:`rotto_dyn.model._parse`), and its joint-space mass matrix is finite at any
configuration of moderate values; ``tests/test_urdf_validation.py`` checks this on
mutated copies of the bundled URDFs. The rules, in the order they are checked:

1. **Text.** UTF-8 (a byte-order mark allowed), well-formed XML, root element ``<robot>``
   with a ``name``.
2. **Tree.** Every ``<link>`` and ``<joint>`` has a non-empty ``name``, unique among the
   links (joints); a joint has a URDF ``type`` and exactly one ``<parent link>`` and one
   ``<child link>``, both naming existing links, as must a ``<mimic joint>``; no link has
   two parent joints; no chain of joints closes on itself; exactly one link (the root) has
   no parent. Elements that URDF allows once (``<inertial>``, ``<origin>``, ``<axis>``,
   ``<limit>``, ...) appear at most once, since each parser would read a different one.
   Every ``<visual>`` and ``<collision>`` has a ``<geometry>`` holding one shape of
   :data:`SHAPES` with its attributes (the viewer builds them).
3. **Numbers.** Every number of an origin (``xyz``, ``rpy``), mass, inertia, axis, limit,
   dynamics, safety controller, calibration, mimic, geometry and colour is a finite decimal
   number, vectors have their length (3, or 4 for ``rgba``); the numbers of origins,
   masses, inertias and geometry are at most :data:`MAX_MAGNITUDE` in magnitude (SI units),
   which keeps every product in the mass matrix finite.
4. **Mass.** An ``<inertial>`` has a ``<mass value>`` and an ``<inertia>`` with all six
   entries. No mass is negative. *Massless links* (no ``<inertial>``, or mass 0) are a
   convention of real robot files (an intermediate link of a two-axis joint, a finger
   housing): accepted, with a note (:attr:`CheckedURDF.notes`) when such a link is moved by
   a joint that is not ``fixed``. Pinocchio keeps such a link's rotational inertia, and so
   does rotto; whether the joints above it still move some mass (a positive definite mass
   matrix) is the model's check (:attr:`rotto_dyn.model.RobotModel.notes`). A point mass
   (positive mass, zero inertia) is accepted.
5. **Inertia.** The moments about the axes (``ixx``, ``iyy``, ``izz``) and the principal
   moments ``I1 <= I2 <= I3`` (eigenvalues of the symmetric matrix, so any rotation of the
   inertial frame) satisfy ``I1 >= 0`` and ``I1 + I2 >= I3`` (no rigid body violates the
   triangle inequality), each up to a tolerance: :data:`INERTIA_RTOL` times ``I3``, and at
   least :data:`INERTIA_ATOL` (round-off of a zero, such as ``ixz = 2.4e-35`` beside zero
   moments, is not a physics error). A violation within the tolerance is noted; beyond it,
   it is an error.
6. **Axes.** The axis of a revolute, continuous, prismatic or planar joint is not zero. A
   non-unit axis is accepted: :attr:`CheckedURDF.axes` holds it normalised, and the caller
   must pass those to Pinocchio (whose graph builder takes an axis as given).
7. **Limits.** A revolute or prismatic joint has a ``<limit>`` with ``effort`` and
   ``velocity`` (Pinocchio's URDF parser refuses it otherwise); ``effort`` and
   ``velocity`` are not negative (they bound a magnitude); wherever both are given,
   ``lower <= upper``.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np

from rotto_dyn.errors import URDFError

#: Largest magnitude [m, rad, kg, kg m^2] of an origin, mass, inertia or geometry number.
#: A robot's numbers are many orders smaller; up to this bound the mass matrix of a chain of
#: n bodies stays below n^3 MAX_MAGNITUDE^3, far from the float overflow at 1.8e308.
MAX_MAGNITUDE = 1e9
#: Tolerance of the inertia checks, relative to the largest principal moment. Exporters
#: print six significant digits, which move a number by up to 5e-6 of it: a flat body's
#: moments (a disc, I1 + I2 = I3) so printed miss the equality by up to 1e-5 of I3.
INERTIA_RTOL = 1e-5
#: Absolute floor [kg m^2] of the inertia tolerance: the moment of 1 mg at 1 mm is 1e-12, so
#: a violation below this is round-off of a zero, not a body's inertia.
INERTIA_ATOL = 1e-12
#: The joint types of the URDF specification.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: Joint types that move along or about their ``<axis>``.
AXIS_JOINTS = ("revolute", "continuous", "prismatic", "planar")
#: Joint types that must carry a ``<limit effort velocity>``.
LIMITED_JOINTS = ("revolute", "prismatic")
#: The shapes of a URDF ``<geometry>`` and the attributes each needs.
SHAPES: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "mesh": ("filename",),
}
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_DEFAULT_AXIS = "1 0 0"

#: tag -> attribute -> (allowed vector lengths, bounded by MAX_MAGNITUDE)
_NUMERIC: dict[str, dict[str, tuple[tuple[int, ...], bool]]] = {
    "origin": {"xyz": ((3,), True), "rpy": ((3,), True)},
    "mass": {"value": ((1,), True)},
    "inertia": {k: ((1,), True) for k in _INERTIA_KEYS},
    "axis": {"xyz": ((3,), False)},
    "limit": {k: ((1,), False) for k in ("lower", "upper", "effort", "velocity")},
    "dynamics": {k: ((1,), False) for k in ("damping", "friction")},
    "safety_controller": {
        k: ((1,), False)
        for k in ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")
    },
    "calibration": {k: ((1,), False) for k in ("rising", "falling", "reference_position")},
    "mimic": {k: ((1,), False) for k in ("multiplier", "offset")},
    "box": {"size": ((3,), True)},
    "cylinder": {"radius": ((1,), True), "length": ((1,), True)},
    "sphere": {"radius": ((1,), True)},
    "mesh": {"scale": ((1, 3), True)},
    "color": {"rgba": ((4,), False)},
}
#: element -> children that URDF allows at most once
_SINGLE: dict[str, tuple[str, ...]] = {
    "link": ("inertial",),
    "inertial": ("origin", "mass", "inertia"),
    "joint": (
        "parent",
        "child",
        "origin",
        "axis",
        "limit",
        "dynamics",
        "mimic",
        "calibration",
        "safety_controller",
    ),
    "visual": ("origin", "geometry", "material"),
    "collision": ("origin", "geometry"),
}
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


@dataclass(frozen=True)
class CheckedURDF:
    """What validation learnt of a URDF that passed it."""

    text: str
    """The decoded file."""
    root_link: str
    """The one link without a parent joint."""
    axes: Mapping[str, tuple[float, float, float]]
    """Joint name -> its unit axis (in the joint frame), for every joint that moves along
    or about one."""
    notes: tuple[str, ...] = ()
    """What was accepted though unusual (round-off in an inertia, a massless link moved by a
    joint), one line each, for the model's report."""


def validate_urdf(text: str | bytes, source: str) -> CheckedURDF:
    """Check a URDF against the rules of this module's docstring.

    Args:
        text: the file's content; bytes are decoded as UTF-8, newlines translated to ``\\n``.
        source: what to call the file in messages (its path).

    Raises:
        URDFError: the first rule the file breaks, naming the element and the value.
    """
    decoded = _decode(text, source)
    root = _xml_root(decoded, source)
    links, joints = _check_tree(root, source)
    for el, where in _numbered_elements(root):
        for attr, (lengths, bounded) in _NUMERIC[el.tag].items():
            if attr in el.attrib:
                _numbers(el, attr, f"{source}: {where}", lengths, bounded)
    parent_joint = {_child(j): j for j in joints.values()}
    notes: list[str] = []
    for name, link in links.items():
        _check_inertial(link, parent_joint.get(name), f"link {name!r}", source, notes)
    axes = {}
    for name, joint in joints.items():
        where = f"{source}: joint {name!r}"
        kind = joint.get("type", "")
        if kind in AXIS_JOINTS:
            axes[name] = _unit_axis(joint, kind, where)
        _check_limit(joint, kind, where)
    (root_link,) = (n for n in links if n not in parent_joint)
    return CheckedURDF(decoded, root_link, axes, tuple(notes))


# ---------------------------------------------------------------------------- text
def _decode(text: str | bytes, source: str) -> str:
    if isinstance(text, str):
        return text
    try:  # newlines translated as by Path.read_text, which parameters_hash was given
        return text.decode("utf-8-sig").replace("\r\n", "\n").replace("\r", "\n")
    except UnicodeDecodeError as exc:
        raise URDFError(
            f"{source}: not a URDF: byte {exc.start} (0x{text[exc.start]:02x}) is not UTF-8 "
            "text; give the path of a URDF (XML) file"
        ) from None


def _xml_root(text: str, source: str) -> ElementTree.Element:
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise URDFError(f"{source}: malformed URDF (not well-formed XML): {exc}") from None
    except ValueError as exc:  # an encoding declaration Python cannot honour
        raise URDFError(f"{source}: malformed URDF: {exc}") from None
    if root.tag != "robot":
        raise URDFError(f"{source}: not a URDF: the root element is <{root.tag}>, expected <robot>")
    if not root.get("name"):
        raise URDFError(f"{source}: <robot> has no name attribute; give it name='...'")
    return root


# ---------------------------------------------------------------------------- tree
def _named(root: ElementTree.Element, tag: str, source: str) -> dict[str, ElementTree.Element]:
    elements = root.findall(tag)
    for i, el in enumerate(elements):
        if not el.get("name"):
            raise URDFError(f"{source}: <{tag}> number {i + 1} has no (or an empty) name")
    counts = Counter(el.get("name", "") for el in elements)
    for name, count in counts.items():
        if count > 1:
            raise URDFError(f"{source}: {count} {tag}s are named {name!r}; names must be unique")
    return {el.get("name", ""): el for el in elements}


def _child(joint: ElementTree.Element) -> str:
    return _end(joint, "child")


def _end(joint: ElementTree.Element, end: str) -> str:
    el = joint.find(end)
    return "" if el is None else el.get("link", "")


def _check_tree(
    root: ElementTree.Element, source: str
) -> tuple[dict[str, ElementTree.Element], dict[str, ElementTree.Element]]:
    links = _named(root, "link", source)
    joints = _named(root, "joint", source)
    if not links:
        raise URDFError(f"{source}: <robot> has no <link>")
    for tag, group in (("link", links), ("joint", joints)):
        for name, el in group.items():
            _check_single(el, f"{source}: {tag} {name!r}")
    for name, link_el in links.items():
        for part in ("visual", "collision"):
            for el in link_el.findall(part):
                _check_geometry(el, f"{source}: link {name!r} <{part}>")
    parents: dict[str, list[str]] = {}
    for name, joint in joints.items():
        where = f"{source}: joint {name!r}"
        kind = joint.get("type")
        if kind not in JOINT_TYPES:
            raise URDFError(
                f"{where} has type {kind!r}; URDF joint types are {', '.join(JOINT_TYPES)}"
            )
        for end in ("parent", "child"):
            link = _end(joint, end)
            if not link:
                raise URDFError(f"{where} has no <{end} link='...'>")
            if link not in links:
                raise URDFError(f"{where}: <{end} link={link!r}> names no link of the file")
        parents.setdefault(_child(joint), []).append(name)
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") not in joints:
            raise URDFError(f"{where}: <mimic joint={mimic.get('joint')!r}> names no joint")
    for link, over in parents.items():
        if len(over) > 1:
            raise URDFError(
                f"{source}: link {link!r} has {len(over)} parent joints {over}: a closed "
                "kinematic loop, which rotto does not support (a URDF is a tree, each link has "
                "at most one parent; cut the loop and lock or drop one of its joints)"
            )
    parent_link = {_child(j): _end(j, "parent") for j in joints.values()}
    for start in links:
        chain = [start]
        while chain[-1] in parent_link:
            chain.append(parent_link[chain[-1]])
            if chain[-1] in chain[:-1]:
                loop = chain[chain.index(chain[-1]) :]
                raise URDFError(
                    f"{source}: the joints close a cycle of links {' -> '.join(loop[::-1])}: a "
                    "closed kinematic loop, which rotto does not support (a URDF is a tree)"
                )
    roots = [n for n in links if n not in parent_link]
    if len(roots) != 1:
        raise URDFError(
            f"{source}: expected one root link (a link that is no joint's child), found "
            f"{len(roots)}: {roots}; connect them with joints"
        )
    return links, joints


def _check_single(el: ElementTree.Element, where: str) -> None:
    """No child that URDF allows once appears twice, in ``el`` or the elements it holds."""
    for tag in _SINGLE.get(el.tag, ()):
        count = len(el.findall(tag))
        if count > 1:
            raise URDFError(f"{where}: <{el.tag}> has {count} <{tag}> elements; URDF allows one")
    for child in el:
        if child.tag in _SINGLE:
            _check_single(child, f"{where} <{el.tag}>")


def _check_geometry(el: ElementTree.Element, where: str) -> None:
    geometry = el.find("geometry")
    if geometry is None:
        raise URDFError(f"{where} has no <geometry>")
    shapes = [child.tag for child in geometry]
    if len(shapes) != 1 or shapes[0] not in SHAPES:
        raise URDFError(
            f"{where} <geometry> holds {shapes or 'nothing'}; it holds one of {', '.join(SHAPES)}"
        )
    shape = geometry[0]
    missing = [k for k in SHAPES[shape.tag] if k not in shape.attrib]
    if missing:
        raise URDFError(f"{where} <geometry><{shape.tag}> lacks {' and '.join(missing)}")


# ---------------------------------------------------------------------------- numbers
def _numbered_elements(root: ElementTree.Element) -> Iterator[tuple[ElementTree.Element, str]]:
    """Every element of a link, joint or material that holds numbers, with a description
    of where it is (``link 'thigh' <inertial><origin>``)."""
    for tag in ("link", "joint", "material"):
        for top in root.findall(tag):
            yield from _walk(top, f"{tag} {top.get('name')!r} ")


def _walk(el: ElementTree.Element, trail: str) -> Iterator[tuple[ElementTree.Element, str]]:
    for child in el:
        here = f"{trail}<{child.tag}>"
        if child.tag in _NUMERIC:
            yield child, here
        yield from _walk(child, here)


def _numbers(
    el: ElementTree.Element,
    attr: str,
    where: str,
    lengths: tuple[int, ...] = (1,),
    bounded: bool = False,
) -> list[float]:
    """The numbers of attribute ``attr`` of ``el``, checked to be finite decimal numbers of
    one of the given counts (and at most :data:`MAX_MAGNITUDE` if ``bounded``)."""
    raw = el.get(attr, "")
    here = f"{where} {attr}={raw!r}"
    tokens = raw.split()
    if len(tokens) not in lengths:
        want = " or ".join(str(n) for n in lengths)
        raise URDFError(f"{here}: expected {want} number(s), found {len(tokens)}")
    values = []
    for token in tokens:
        if not _DECIMAL.fullmatch(token):
            hint = (
                "; expand xacro files first (xacro in.urdf.xacro > out.urdf)" if "$" in raw else ""
            )
            word = token.lstrip("+-").lower() in ("nan", "inf", "infinity")
            kind = "a finite number" if word else "a number"
            raise URDFError(f"{here}: {token!r} is not {kind}{hint}")
        x = float(token)
        if not math.isfinite(x):
            raise URDFError(f"{here}: {token!r} overflows to {x}; it is not a finite number")
        if bounded and abs(x) > MAX_MAGNITUDE:
            raise URDFError(
                f"{here}: {token} exceeds {MAX_MAGNITUDE:g} in magnitude (SI units m, rad, kg, "
                "kg m^2); check the units"
            )
        values.append(x)
    return values


# ---------------------------------------------------------------------------- mass
def _check_inertial(
    link: ElementTree.Element,
    parent: ElementTree.Element | None,
    name: str,
    source: str,
    notes: list[str],
) -> None:
    where = f"{source}: {name}"
    inertial = link.find("inertial")
    mass = 0.0
    if inertial is not None:
        mass_el = inertial.find("mass")
        inertia_el = inertial.find("inertia")
        if mass_el is None or "value" not in mass_el.attrib:
            raise URDFError(f"{where} <inertial> has no <mass value='...'>")
        if inertia_el is None:
            raise URDFError(f"{where} <inertial> has no <inertia>; a point mass has six 0 entries")
        missing = [k for k in _INERTIA_KEYS if k not in inertia_el.attrib]
        if missing:
            raise URDFError(f"{where} <inertia> lacks {', '.join(missing)}")
        (mass,) = _numbers(mass_el, "value", f"{where} <mass>")
        if mass < 0.0:
            raise URDFError(f"{where} <mass value='{mass_el.get('value')}'>: mass is negative")
        entries = {k: _numbers(inertia_el, k, where)[0] for k in _INERTIA_KEYS}
        _check_inertia(entries, where, name, notes)
    if mass > 0.0 or parent is None or parent.get("type") == "fixed":
        return
    notes.append(
        f"{name} is moved by {parent.get('type')} joint {parent.get('name')!r} and has "
        f"{'mass 0' if inertial is not None else 'no <inertial>'} (kept as the URDF says)"
    )


def _check_inertia(entries: Mapping[str, float], where: str, name: str, notes: list[str]) -> None:
    e = entries
    matrix = np.array(
        [
            [e["ixx"], e["ixy"], e["ixz"]],
            [e["ixy"], e["iyy"], e["iyz"]],
            [e["ixz"], e["iyz"], e["izz"]],
        ]
    )
    values = ", ".join(f"{k}={e[k]:g}" for k in _INERTIA_KEYS)
    scale = float(np.abs(matrix).max())
    if scale == 0.0:  # a point mass
        return
    i1, i2, i3 = scale * np.linalg.eigvalsh(matrix / scale)
    tol = max(INERTIA_RTOL * max(abs(i3), abs(i1)), INERTIA_ATOL)
    moments = f"principal moments ({i1:.6g}, {i2:.6g}, {i3:.6g}) kg m^2"
    key = min(("ixx", "iyy", "izz"), key=lambda k: e[k])
    problems = []
    if e[key] < 0.0:
        problems.append((-e[key], f"{key} is negative; a moment of inertia is >= 0"))
    if i1 < 0.0:
        problems.append((-i1, "a principal moment is negative"))
    if i1 + i2 < i3:
        problems.append(
            (i3 - i1 - i2, "the largest exceeds the sum of the other two, which no rigid body does")
        )
    for by, what in problems:
        if by > tol:
            raise URDFError(f"{where} <inertia> {values}: {moments}: {what}")
        notes.append(
            f"{name}: inertia {values}: {what} by {by:.2g} kg m^2, within the round-off "
            f"tolerance {tol:.2g} (kept as the URDF says)"
        )


# ---------------------------------------------------------------------------- joints
def _unit_axis(joint: ElementTree.Element, kind: str, where: str) -> tuple[float, float, float]:
    axis_el = joint.find("axis")
    if axis_el is None:
        axis_el = ElementTree.Element("axis", xyz=_DEFAULT_AXIS)
    axis = np.array(_numbers(axis_el, "xyz", f"{where} <axis>", (3,)))
    scale = float(np.abs(axis).max())
    if scale == 0.0:
        raise URDFError(
            f"{where} <axis xyz={axis_el.get('xyz')!r}>: a {kind} joint needs a non-zero axis"
        )
    axis /= scale  # no underflow or overflow in the norm
    x, y, z = (float(c) for c in axis / np.linalg.norm(axis))
    return x, y, z


def _check_limit(joint: ElementTree.Element, kind: str, where: str) -> None:
    limit = joint.find("limit")
    if limit is None:
        if kind in LIMITED_JOINTS:
            raise URDFError(f"{where}: a {kind} joint needs <limit lower upper effort velocity>")
        return
    if kind in LIMITED_JOINTS:
        missing = [k for k in ("effort", "velocity") if k not in limit.attrib]
        if missing:
            raise URDFError(f"{where} <limit> lacks {' and '.join(missing)}")
    for key in ("effort", "velocity"):
        if key in limit.attrib and _numbers(limit, key, where)[0] < 0.0:
            raise URDFError(
                f"{where} <limit {key}={limit.get(key)!r}>: {key} is negative; it is the "
                "largest magnitude allowed"
            )
    if "lower" in limit.attrib and "upper" in limit.attrib:
        (lower,) = _numbers(limit, "lower", where)
        (upper,) = _numbers(limit, "upper", where)
        if lower > upper:
            raise URDFError(
                f"{where} <limit lower={limit.get('lower')!r} upper={limit.get('upper')!r}>: "
                "lower exceeds upper"
            )
