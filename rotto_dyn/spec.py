"""The robot description: what a URDF does not say about how a robot walks.

A :class:`RobotSpec` names the URDF (a path, a ``package://`` URL resolved against package
folders, or an ``example-robot-data`` robot), the base (fixed or floating), the two feet and
each foot's :class:`Contact` (a flat sole's outline, or a point foot and the axes its stance
pivot turns about), the mirror map (each joint's mirror joint and sign), gravity and the
ground's slope, joint-limit overrides, joints to lock, joint armature and the stages of the
DOF ladder. Every layer takes one; bundled models are specs like any other
(:mod:`rotto_dyn.bundled`); :func:`rotto_dyn.load_robot` fills in what a spec leaves out and
checks it numerically (:mod:`rotto_dyn.infer`).

On disk a spec is a TOML file (:meth:`RobotSpec.to_toml`, :meth:`RobotSpec.from_toml`). Angles
are radians, lengths metres, as everywhere in rotto; a relative URDF path in a spec file is
relative to the file's folder.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np

from rotto_dyn.errors import SpecError

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")
Base = Literal["fixed", "free_flyer"]
#: the axes a point foot's stance pivot may turn about: pitch about the world's y (the
#: sagittal plane's normal), roll about x (forward), yaw about z (up)
PIVOT_AXES: dict[str, tuple[float, float, float]] = {
    "pitch": (0.0, 1.0, 0.0),
    "roll": (1.0, 0.0, 0.0),
    "yaw": (0.0, 0.0, 1.0),
}
#: the format of a spec file, and the version this module writes
SPEC_FORMAT = "rotto.robot"
SPEC_VERSION = 1


@dataclass(frozen=True)
class Contact:
    """How one foot touches the ground.

    A ``flat`` foot rests on a sole: a convex polygon in its foot frame's x-y plane, whose
    z = 0 plane is the ground when the foot is flat on it; its stance model welds the sole
    to the ground. A ``point`` foot touches at its foot frame's origin; its stance model
    turns about it on a pivot with the axes :attr:`pivot` (a planar model's one axis; a point
    foot in 3-D pivots about two or three, and the moments about the axes it does not turn
    about are what a real point foot cannot carry: :mod:`ballistic.feasibility` reports them).
    """

    kind: Literal["flat", "point"]
    sole: tuple[tuple[float, float], ...] = ()
    """flat feet: the sole's corners [m] in the foot frame, counter-clockwise seen from above"""
    pivot: tuple[str, ...] = ()
    """point feet: the stance pivot's axes, names of :data:`PIVOT_AXES`, in the order the
    pivot's coordinates take them"""
    source: str = "given"
    """how the contact was found (``given``, or the geometry it was inferred from)"""

    def __post_init__(self) -> None:
        if self.kind not in ("flat", "point"):
            raise SpecError(f"contact kind {self.kind!r}: a foot is 'flat' or 'point'")
        if self.kind == "flat":
            if self.pivot:
                raise SpecError("a flat foot has no pivot axes (its sole is welded to the ground)")
            _check_polygon(self.sole)
        else:
            if self.sole:
                raise SpecError("a point foot has no sole polygon; use kind = 'flat' for a sole")
            if not self.pivot:
                raise SpecError(
                    f"a point foot needs its pivot axes, some of {list(PIVOT_AXES)} "
                    "(e.g. ['pitch'] for a planar model, ['pitch', 'roll', 'yaw'] in 3-D)"
                )
            for axis in self.pivot:
                if axis not in PIVOT_AXES:
                    raise SpecError(f"pivot axis {axis!r}: choose among {list(PIVOT_AXES)}")
            if len(set(self.pivot)) != len(self.pivot):
                raise SpecError(f"pivot axes {list(self.pivot)} name an axis twice")

    @property
    def polygon(self) -> np.ndarray:
        """The sole as a (k, 2) array [m] (empty for a point foot)."""
        return np.array(self.sole, dtype=float).reshape(-1, 2)


def _check_polygon(sole: Sequence[Sequence[float]]) -> None:
    """A sole polygon: at least three finite corners, convex, counter-clockwise, no
    repeated corner, a non-zero area."""
    P = np.asarray(sole, dtype=float)
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 3:
        raise SpecError(
            f"a sole polygon needs at least three (x, y) corners [m], got {np.shape(sole)}"
        )
    if not np.all(np.isfinite(P)):
        raise SpecError(f"sole polygon {P.tolist()} has a non-finite corner")
    E = np.roll(P, -1, axis=0) - P
    if np.any(np.linalg.norm(E, axis=1) == 0.0):
        raise SpecError(f"sole polygon {P.tolist()} repeats a corner")
    turns = E[:, 0] * np.roll(E[:, 1], -1) - E[:, 1] * np.roll(E[:, 0], -1)
    scale = float(np.max(np.linalg.norm(E, axis=1))) ** 2
    if np.any(turns < -1e-12 * scale):
        raise SpecError(
            f"sole polygon {P.tolist()} is not convex and counter-clockwise (a corner turns "
            "right); list the corners of its convex outline counter-clockwise seen from above"
        )
    area = 0.5 * float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))
    if area <= 1e-12:
        raise SpecError(f"sole polygon {P.tolist()} has no area ({area:.3g} m^2)")


@dataclass(frozen=True)
class LadderStage:
    """One stage of the DOF ladder: the joints it frees on top of the stages before it.

    Joints are named for the left foot in stance; for the right one the mirror map gives
    them. :attr:`pivot` are the point-foot pivot axes free from this stage on (empty: the
    previous stage's; a flat foot has none).
    """

    name: str
    joints: tuple[str, ...]
    description: str = ""
    pivot: tuple[str, ...] = ()


@dataclass(frozen=True)
class RobotSpec:
    """A robot as rotto needs it (module docstring); frozen, loadable from TOML."""

    name: str
    urdf: str
    """a URDF path, a ``package://`` URL, or ``example-robot-data:<robot>``"""
    base: Base = "fixed"
    """``fixed``: the root link bolted to the world (pendulums); ``free_flyer``: a robot that
    stands on its feet"""
    package_dirs: tuple[str, ...] = ()
    """folders that hold the packages a ``package://`` URL names"""
    feet: Mapping[Side, str] | None = None
    """side -> the frame that touches the ground (a sole's frame or a point foot)"""
    contacts: Mapping[Side, Contact] | None = None
    mirror: Mapping[str, tuple[str, float]] | None = None
    """joint -> (its mirror joint, sign): the mirror image of a configuration gives the
    mirror joint ``sign`` times the joint's value"""
    gravity: float = 9.81
    """|g| [m/s^2], along -z of the ground"""
    slope: float = 0.0
    """the ground's inclination [rad], descending along +x"""
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    """joint -> (lower, upper) [rad or m], replacing the URDF's"""
    locked: Mapping[str, float] = field(default_factory=dict)
    """joints held fixed, joint -> value [rad or m]"""
    armature: Mapping[str, float] = field(default_factory=dict)
    """joint -> rotor inertia seen at the joint [kg m^2], added to M's diagonal"""
    ladder: tuple[LadderStage, ...] = ()
    frames: Mapping[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)
    """frames the URDF lacks: name -> (the link it is fixed to, its position [m] in that
    link's frame); a sole frame under a foot link whose frame is not on its sole"""
    summary: str = ""
    sources: Mapping[str, str] = field(default_factory=dict)
    """field -> how it was found (``given``, or what it was inferred from); filled by
    :func:`rotto_dyn.load_robot`"""

    def __post_init__(self) -> None:
        if not self.name:
            raise SpecError("a robot spec needs a name")
        if not self.urdf:
            raise SpecError(f"robot {self.name!r}: the spec names no URDF")
        if self.base not in ("fixed", "free_flyer"):
            raise SpecError(f"base {self.base!r}: choose 'fixed' or 'free_flyer'")
        if not (math.isfinite(self.gravity) and self.gravity > 0.0):
            raise SpecError(
                f"gravity {self.gravity!r} m/s^2: give |g| > 0 (it acts along -z of the ground)"
            )
        if not (math.isfinite(self.slope) and abs(self.slope) < math.pi / 2):
            raise SpecError(
                f"slope {self.slope!r} rad: the ground's inclination must be finite and within "
                "(-pi/2, pi/2), else gravity does not press the robot on it"
            )
        if self.feet is not None:
            if set(self.feet) != set(SIDES):
                raise SpecError(
                    f"feet {dict(self.feet)}: a biped names exactly two feet, 'left' and 'right'"
                )
            if self.feet["left"] == self.feet["right"]:
                raise SpecError(f"both feet are the frame {self.feet['left']!r}")
            if self.base != "free_flyer":
                raise SpecError(
                    f"robot {self.name!r} has feet but a fixed base: a robot that stands on its "
                    "feet needs base = 'free_flyer'"
                )
        if self.contacts is not None:
            if self.feet is None or set(self.contacts) != set(SIDES):
                raise SpecError("contacts are given per foot: 'left' and 'right', with the feet")
        for joint, (lo, hi) in self.limits.items():
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise SpecError(f"limits of {joint!r}: ({lo}, {hi}) must be finite, lower <= upper")
        for joint, value in self.locked.items():
            if not math.isfinite(value):
                raise SpecError(f"locked joint {joint!r} at {value!r}: give a finite value")
        for joint, value in self.armature.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise SpecError(
                    f"armature of {joint!r} = {value!r} kg m^2: a rotor inertia is finite and "
                    "not negative"
                )
        for name, (parent, xyz) in self.frames.items():
            if not name or not parent:
                raise SpecError(f"an added frame needs a name and a parent link: {name!r}")
            if len(xyz) != 3 or not all(math.isfinite(x) for x in xyz):
                raise SpecError(f"frame {name!r}: its position {xyz!r} is three finite numbers")
        for joint, (other, sign) in (self.mirror or {}).items():
            if sign not in (1.0, -1.0):
                raise SpecError(f"mirror sign of {joint!r} -> {other!r} is {sign!r}: +1 or -1")
            back = (self.mirror or {}).get(other)
            if back is None or back[0] != joint or back[1] != sign:
                raise SpecError(
                    f"mirror map: {joint!r} -> {other!r} (sign {sign:+g}) but {other!r} -> "
                    f"{back}; a mirror map is its own inverse"
                )

    # ------------------------------------------------------------------ views
    @property
    def is_biped(self) -> bool:
        return self.feet is not None

    @property
    def contact(self) -> Literal["flat", "point"] | None:
        """The feet's contact kind (both feet have the same), None without feet."""
        if self.contacts is None:
            return None
        kinds = {c.kind for c in self.contacts.values()}
        if len(kinds) != 1:
            raise SpecError(f"robot {self.name!r}: one foot is flat and the other a point")
        return kinds.pop()

    def foot_contact(self, side: str) -> Contact:
        """How the ``side`` foot touches the ground.

        Raises:
            SpecError: the spec has none (and why, when inference found none).
        """
        if self.contacts is None or side not in self.contacts:
            why = self.sources.get("contacts", "the spec gives none")
            raise SpecError(
                f"robot {self.name!r}: no contact for its {side} foot ({why}); give it in a "
                "spec file: [feet.left] contact = 'flat' with sole = [[x, y], ...] in the "
                "foot frame, or contact = 'point' with pivot = ['pitch', 'roll', 'yaw']"
            )
        return self.contacts[cast(Side, side)]

    def with_(self, **changes: Any) -> RobotSpec:
        """A copy with fields replaced (and checked again)."""
        return replace(self, **changes)

    # ------------------------------------------------------------------ TOML
    def as_dict(self) -> dict[str, Any]:
        """Plain data (strings, numbers, lists, tables) of the spec, as in its TOML file."""
        out: dict[str, Any] = {
            "format": SPEC_FORMAT,
            "version": SPEC_VERSION,
            "name": self.name,
            "urdf": self.urdf,
            "base": self.base,
            "gravity": self.gravity,
            "slope": self.slope,
        }
        if self.summary:
            out["summary"] = self.summary
        if self.package_dirs:
            out["package_dirs"] = list(self.package_dirs)
        if self.feet is not None:
            feet: dict[str, Any] = {}
            for side in SIDES:
                entry: dict[str, Any] = {"frame": self.feet[side]}
                if self.contacts is not None:
                    c = self.contacts[side]
                    entry["contact"] = c.kind
                    if c.kind == "flat":
                        entry["sole"] = [list(p) for p in c.sole]
                    else:
                        entry["pivot"] = list(c.pivot)
                    entry["contact_source"] = c.source
                feet[side] = entry
            out["feet"] = feet
        if self.mirror is not None:
            out["mirror"] = {
                "pairs": [[j, m, s] for j, (m, s) in sorted(self.mirror.items()) if j <= m]
            }
        for key in ("limits", "locked", "armature"):
            table = getattr(self, key)
            if table:
                out[key] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in table.items()}
        if self.frames:
            out["frames"] = {
                name: {"parent": parent, "xyz": list(xyz)}
                for name, (parent, xyz) in self.frames.items()
            }
        if self.ladder:
            out["ladder"] = [
                {
                    "name": s.name,
                    "joints": list(s.joints),
                    **({"pivot": list(s.pivot)} if s.pivot else {}),
                    **({"description": s.description} if s.description else {}),
                }
                for s in self.ladder
            ]
        if self.sources:
            out["sources"] = dict(self.sources)
        return out

    def to_toml(self) -> str:
        """The spec as a TOML document (:meth:`from_toml` reads it back equal)."""
        import tomlkit

        doc = tomlkit.document()
        doc.add(tomlkit.comment(f"rotto robot description ({SPEC_FORMAT} v{SPEC_VERSION})"))
        doc.add(tomlkit.comment("angles in rad, lengths in m; `rotto robot show` explains it"))
        for key, value in self.as_dict().items():
            doc[key] = value
        return tomlkit.dumps(doc)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "spec") -> RobotSpec:
        """A spec from plain data (a parsed TOML file); ``where`` names it in errors."""
        known = {
            "format", "version", "name", "urdf", "base", "gravity", "slope", "summary",
            "package_dirs", "feet", "mirror", "limits", "locked", "armature", "ladder",
            "frames", "sources",
        }  # fmt: skip
        unknown = sorted(set(data) - known)
        if unknown:
            raise SpecError(f"{where}: unknown keys {unknown}; a spec has {sorted(known)}")
        fmt = data.get("format", SPEC_FORMAT)
        if fmt != SPEC_FORMAT:
            raise SpecError(f"{where}: format {fmt!r} is not a rotto robot spec ({SPEC_FORMAT})")
        version = data.get("version", SPEC_VERSION)
        if not isinstance(version, int) or version > SPEC_VERSION:
            raise SpecError(
                f"{where}: spec version {version!r}; this rotto reads up to {SPEC_VERSION}"
            )
        try:
            feet, contacts = _feet_from(data.get("feet"), where)
            mirror = _mirror_from(data.get("mirror"), where)
            return cls(
                name=_text(data, "name", where),
                urdf=_text(data, "urdf", where),
                base=cast(Base, data.get("base", "free_flyer" if feet else "fixed")),
                package_dirs=tuple(str(p) for p in _list(data, "package_dirs", where)),
                feet=feet,
                contacts=contacts,
                mirror=mirror,
                gravity=_float(data.get("gravity", 9.81), f"{where}: gravity"),
                slope=_float(data.get("slope", 0.0), f"{where}: slope"),
                limits={
                    str(k): _pair(v, f"{where}: limits.{k}")
                    for k, v in _table(data, "limits", where).items()
                },
                locked={
                    str(k): _float(v, f"{where}: locked.{k}")
                    for k, v in _table(data, "locked", where).items()
                },
                armature={
                    str(k): _float(v, f"{where}: armature.{k}")
                    for k, v in _table(data, "armature", where).items()
                },
                ladder=tuple(_stage(s, where) for s in _list(data, "ladder", where)),
                frames={
                    str(k): _frame(v, f"{where}: frames.{k}")
                    for k, v in _table(data, "frames", where).items()
                },
                summary=str(data.get("summary", "")),
                sources={str(k): str(v) for k, v in _table(data, "sources", where).items()},
            )
        except SpecError as exc:
            msg = str(exc)
            raise SpecError(msg if msg.startswith(where) else f"{where}: {msg}") from None

    @classmethod
    def from_toml(cls, path: str | Path) -> RobotSpec:
        """Read a spec file; a relative URDF path or package folder is taken relative to the
        file's folder.

        Raises:
            SpecError: the file cannot be read, is not TOML, or is not a valid spec.
        """
        import tomllib

        p = Path(path)
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except OSError as exc:
            raise SpecError(f"cannot read robot spec {p}: {exc.strerror or exc}") from None
        except UnicodeDecodeError:
            raise SpecError(f"{p}: not a robot spec (not UTF-8 text)") from None
        except tomllib.TOMLDecodeError as exc:
            raise SpecError(f"{p}: not valid TOML: {exc}") from None
        spec = cls.from_dict(data, str(p))
        folder = p.resolve().parent
        urdf = spec.urdf
        if "://" not in urdf and ":" not in urdf.split("/")[0] and not Path(urdf).is_absolute():
            urdf = str(folder / urdf)
        dirs = tuple(str(d if Path(d).is_absolute() else folder / d) for d in spec.package_dirs)
        return replace(spec, urdf=urdf, package_dirs=dirs)


# ---------------------------------------------------------------------- parsing helpers
def _text(data: Mapping[str, Any], key: str, where: str) -> str:
    value = data.get(key)
    if not isinstance(value, str) or not value:
        raise SpecError(f"{where}: {key} must be a non-empty string, got {value!r}")
    return value


def _float(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"{where} must be a number, got {value!r}")
    return float(value)


def _pair(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SpecError(f"{where} must be [lower, upper], got {value!r}")
    return _float(value[0], where), _float(value[1], where)


def _table(data: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise SpecError(f"{where}: {key} must be a table, got {value!r}")
    return value


def _list(data: Mapping[str, Any], key: str, where: str) -> list[Any]:
    value = data.get(key, [])
    if not isinstance(value, list):
        raise SpecError(f"{where}: {key} must be a list, got {value!r}")
    return value


def _feet_from(raw: Any, where: str) -> tuple[dict[Side, str] | None, dict[Side, Contact] | None]:
    if raw is None:
        return None, None
    if not isinstance(raw, Mapping) or set(raw) != set(SIDES):
        raise SpecError(f"{where}: [feet] needs exactly the tables [feet.left] and [feet.right]")
    feet: dict[Side, str] = {}
    contacts: dict[Side, Contact] = {}
    for side in SIDES:
        entry = raw[side]
        if isinstance(entry, str):
            entry = {"frame": entry}
        if not isinstance(entry, Mapping):
            raise SpecError(f"{where}: feet.{side} must be a table with a frame")
        allowed = {"frame", "contact", "sole", "pivot", "contact_source"}
        extra = sorted(set(entry) - allowed)
        if extra:
            raise SpecError(f"{where}: feet.{side} has unknown keys {extra}; allowed {allowed}")
        feet[side] = _text(entry, "frame", f"{where}: feet.{side}")
        if "contact" in entry:
            kind = entry["contact"]
            sole = tuple(
                _pair(p, f"{where}: feet.{side}.sole corner") for p in entry.get("sole", [])
            )
            pivot = tuple(str(a) for a in entry.get("pivot", []))
            contacts[side] = Contact(kind, sole, pivot, str(entry.get("contact_source", "given")))
    if contacts and len(contacts) != 2:
        raise SpecError(f"{where}: give the contact of both feet or of neither")
    return feet, (contacts or None)


def _mirror_from(raw: Any, where: str) -> dict[str, tuple[str, float]] | None:
    if raw is None:
        return None
    pairs = raw.get("pairs") if isinstance(raw, Mapping) else None
    if not isinstance(pairs, list):
        raise SpecError(f"{where}: [mirror] needs pairs = [[joint, mirror joint, sign], ...]")
    out: dict[str, tuple[str, float]] = {}
    for item in pairs:
        if not (isinstance(item, list) and len(item) == 3):
            raise SpecError(f"{where}: mirror pair {item!r} is not [joint, mirror joint, sign]")
        a, b, s = str(item[0]), str(item[1]), _float(item[2], f"{where}: mirror sign")
        for x, y in ((a, b), (b, a)):
            if x in out and out[x] != (y, s):
                raise SpecError(f"{where}: joint {x!r} is paired twice in the mirror map")
            out[x] = (y, s)
    return out


def _frame(raw: Any, where: str) -> tuple[str, tuple[float, float, float]]:
    if not isinstance(raw, Mapping) or "parent" not in raw:
        raise SpecError(f"{where} must be a table {{parent = LINK, xyz = [x, y, z]}}")
    xyz = raw.get("xyz", [0.0, 0.0, 0.0])
    if not isinstance(xyz, list) or len(xyz) != 3:
        raise SpecError(f"{where}: xyz must be [x, y, z] [m]")
    x, y, z = (_float(v, f"{where}: xyz") for v in xyz)
    return str(raw["parent"]), (x, y, z)


def _stage(raw: Any, where: str) -> LadderStage:
    if not isinstance(raw, Mapping):
        raise SpecError(f"{where}: a ladder stage is a table {{name, joints}}, got {raw!r}")
    joints = raw.get("joints", [])
    if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints):
        raise SpecError(f"{where}: ladder stage {raw.get('name')!r}: joints is a list of names")
    return LadderStage(
        _text(raw, "name", f"{where}: ladder stage"),
        tuple(joints),
        str(raw.get("description", "")),
        tuple(str(a) for a in raw.get("pivot", [])),
    )
