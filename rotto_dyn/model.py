"""Robots on Pinocchio: a :class:`RobotModel` is a robot description made a model.

A :class:`RobotModel` owns its :class:`~rotto_dyn.spec.RobotSpec`, the URDF text, the parsed
URDF, a ``pinocchio.graph.ModelGraph`` built from it, the pelvis-rooted ``pin.Model`` (a
free-flyer at the root for robots that stand, the root link fixed to the world for
pendulums), its data and visual geometry, and the joint name <-> index maps. Stance models
(:meth:`RobotModel.stance`) and locked-joint variants (:meth:`RobotModel.locked_variant`) are
built from the same graph, so configurations convert between all of them.

**The model is Pinocchio's.** The pelvis-rooted model has the joints, their order, names,
placements, limits and inertias of ``pin.buildModelFromUrdf`` on the same file (followed by
``pin.buildReducedModel`` for locked joints); every load checks this
(:func:`_check_against_pinocchio`) and raises :class:`~rotto_dyn.errors.URDFError` if it
ever were not so. What the spec adds (joint armature, limit overrides, gravity and slope) is
recorded in the spec, never silent.

:func:`load_robot` turns anything naming a robot (a bundled model, an example-robot-data
robot, a URDF, a spec file, a :class:`RobotSpec`) into a model, with what the spec leaves out
inferred and verified (:mod:`rotto_dyn.infer`).
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from contextlib import redirect_stderr
from dataclasses import replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pinocchio as pin
import yourdfpy

from rotto_dyn.errors import (
    ParameterError,
    RottoError,
    SpecError,
    UnknownJointError,
    UnknownModelError,
    URDFError,
)
from rotto_dyn.infer import BASE_TO_INFER, complete
from rotto_dyn.joints import leg_joints
from rotto_dyn.multibody import MultiBody
from rotto_dyn.params import gravity, parameters_hash, urdf_dir
from rotto_dyn.sources import ERD_PREFIX, erd_names, erd_robot, read_urdf, srdf_posture
from rotto_dyn.spec import SIDES, Contact, LadderStage, RobotSpec, Side
from rotto_dyn.stance import StanceModel
from rotto_dyn.urdf_check import validate_urdf
from rotto_dyn.urdf_graph import (
    graph_from_urdf,
    link_inertia,
    rebuild_inertias,
    set_limits,
    urdf_limits,
)

G = pin.graph

__all__ = ["MODELS", "SIDES", "RobotModel", "Side", "load_model", "load_robot", "model_names"]

_POINT_FEET = {"left": "left_foot", "right": "right_foot"}
_PITCH = Contact("point", pivot=("pitch",), source="given: a planar (sagittal) model")


def _planar(name: str, summary: str, feet: Mapping[str, str] = _POINT_FEET) -> RobotSpec:
    return RobotSpec(
        name,
        f"{name}.urdf",
        "free_flyer",
        feet=dict(feet),  # type: ignore[arg-type]
        contacts={"left": _PITCH, "right": _PITCH},
        summary=summary,
    )


#: ROTTO's ladder (the thesis's, section 5.2.2, and the 15-DOF stage beyond it)
ROTTO_LADDER: tuple[LadderStage, ...] = (
    LadderStage(
        "sagittal",
        (
            "left_ankle_pitch",
            "left_knee_pitch",
            "right_knee_pitch",
            "left_hip_pitch",
            "right_hip_pitch",
        ),
        "planar: stance ankle pitch pivot, both knees, both hip pitches",
    ),
    LadderStage("3d-pelvis-roll", ("left_hip_roll", "right_hip_roll"), "+ both hip rolls"),
    LadderStage("3d-hip-yaw", ("left_hip_yaw", "right_hip_yaw"), "+ both hip yaws"),
    LadderStage("3d-torso-yaw", ("torso_yaw",), "+ torso yaw"),
    LadderStage(
        "3d-arms",
        (
            "left_shoulder_pitch",
            "left_shoulder_roll",
            "right_shoulder_pitch",
            "right_shoulder_roll",
        ),
        "+ shoulder pitch and roll on both arms",
    ),
    LadderStage(
        "3d-ankle-roll",
        ("left_ankle_roll",),
        "+ the stance ankle roll, passive like its pitch (beyond the thesis's 14 DOF: with it "
        "locked the centre of pressure leaves the sole)",
    ),
)


#: Bundled models, by name. Their URDFs are generated from ``urdf/parameters.toml`` and
#: found in :func:`rotto_dyn.params.urdf_dir`; gravity is the parameter file's.
MODELS: dict[str, RobotSpec] = {
    "rotto": RobotSpec(
        "rotto",
        "rotto.urdf",
        "free_flyer",
        feet={"left": "left_sole", "right": "right_sole"},
        ladder=ROTTO_LADDER,
        summary="ROTTO humanoid, 24 revolute joints + free flyer",
    ),
    "vlp": RobotSpec("vlp", "vlp.urdf", summary="variable-length pendulum (2.41)"),
    "vlp_experimental": RobotSpec(
        "vlp_experimental", "vlp_experimental.urdf", summary="two-mass experimental pendulum (2.47)"
    ),
    "double_pendulum": RobotSpec(
        "double_pendulum", "double_pendulum.urdf", summary="double pendulum (3.17)"
    ),
    "double_pendulum_experimental": RobotSpec(
        "double_pendulum_experimental",
        "double_pendulum_experimental.urdf",
        summary="double pendulum (3.31)",
    ),
    "frontal": RobotSpec(
        "frontal",
        "frontal.urdf",
        "free_flyer",
        feet=dict(_POINT_FEET),  # type: ignore[arg-type]
        contacts={
            s: Contact("point", pivot=("roll",), source="given: a frontal-plane model")
            for s in SIDES
        },
        summary="frontal two-link mechanism (3.82)",
    ),
    "five_link": _planar("five_link", "planar five-link biped (section 5.2.1)"),
    "five_mass": _planar("five_mass", "planar five-mass sagittal biped (section 5.3)"),
    "compass": _planar("compass", "two-mass compass (section 5.2.3)"),
    "rimless_wheel": _planar(
        "rimless_wheel",
        "rimless wheel, 8 spokes (reference walker)",
        {"left": "spoke_0", "right": "spoke_1"},
    ),
    "compass_gait": _planar("compass_gait", "point-mass compass gait walker (reference walker)"),
    "simplest_walker": _planar(
        "simplest_walker",
        "simplest walker, hip mass and feet of vanishing mass (reference walker)",
    ),
}


def model_names() -> list[str]:
    return list(MODELS)


def bundled_spec(name: str) -> RobotSpec:
    """The spec of a bundled model, its URDF path and gravity taken from the parameter
    folder in use."""
    spec = MODELS[name]
    path = urdf_dir() / spec.urdf
    if not path.exists():
        raise URDFError(f"bundled URDF {path} is missing; regenerate it: rotto urdf")
    return replace(spec, urdf=str(path), gravity=gravity())


def _parse(text: str | bytes, source: str) -> tuple[yourdfpy.URDF, str, tuple[str, ...]]:
    """The URDF text, validated (:func:`~rotto_dyn.urdf_check.validate_urdf`) before
    yourdfpy parses it, its joint axes normalised; its decoded text and what validation
    noted."""
    checked = validate_urdf(text, source)
    try:
        with redirect_stderr(io.StringIO()):
            urdf = yourdfpy.URDF.load(
                io.BytesIO(checked.text.encode()),
                load_meshes=False,
                build_scene_graph=False,
                build_collision_scene_graph=False,
            )
    except Exception as exc:  # a gap in validate_urdf: still a URDFError, never a traceback
        raise URDFError(f"malformed URDF {source}: {exc}") from None
    for joint in urdf.robot.joints:
        if joint.name in checked.axes:  # pinocchio.graph takes an axis as given
            joint.axis = np.array(checked.axes[joint.name])
    return urdf, checked.text, checked.notes


#: tolerance of the check that rotto's model is Pinocchio's (placements, inertias, limits)
EXACT_TOL = 1e-12


# ---------------------------------------------------------------------------- model
class RobotModel(MultiBody):
    """A robot as described: its spec, URDF, graph, pelvis-rooted model, data, geometry.

    Args:
        spec: the robot description (:class:`~rotto_dyn.spec.RobotSpec`).
        text: the URDF's text, if already at hand (a result file embeds it); else it is read
            from ``spec.urdf``.
        path: where the URDF lives (for its meshes and messages), if known.

    Attributes:
        notes: what validation and the model build accepted though unusual (round-off in an
            inertia, massless links, joints that move no mass), one line each.
    """

    def __init__(
        self,
        spec: RobotSpec,
        text: str | bytes | None = None,
        path: Path | None = None,
        _parsed: tuple[yourdfpy.URDF, str, tuple[str, ...]] | None = None,
    ) -> None:
        self.spec = spec
        if text is None and _parsed is None:
            path, text = read_urdf(spec.urdf, spec.package_dirs)
        self.path: Path | None = Path(path) if path is not None else None
        source = str(self.path or spec.urdf)
        if _parsed is None:
            assert text is not None
            _parsed = _parse(text, source)
        self._parsed = _parsed
        self.urdf, self.urdf_text, urdf_notes = _parsed
        self.slope = spec.slope
        """the ground's inclination [rad]; gravity is tilted by it (:meth:`on_slope`)"""
        self.root_link = next(
            lk.name
            for lk in self.urdf.robot.links
            if lk.name not in {j.child for j in self.urdf.robot.joints}
        )
        self._source = source
        all_joints = [j.name for j in self.urdf.robot.joints if j.type != "fixed"]
        self.all_joint_names = all_joints
        self._check_names(spec, all_joints)
        self.locked: dict[str, float] = dict(spec.locked)
        self._continuous = [j.name for j in self.urdf.robot.joints if j.type == "continuous"]
        self.graph = self._graph(chart=False)
        model, self.build_info = self._build(self.graph)
        self.link_inertias = {lk.name: link_inertia(lk) for lk in self.urdf.robot.links}
        rebuild_inertias(model, self.link_inertias)
        _check_against_pinocchio(model, self.urdf_text, spec, source)
        self.limits = {**urdf_limits(self.urdf), **dict(spec.limits)}
        """joint -> (lower, upper) position limits [rad or m]: the URDF's, or the spec's"""
        set_limits(model, {n: (lo, hi, 1.0) for n, (lo, hi) in self.limits.items()})
        g = spec.gravity
        model.gravity = pin.Motion(
            np.array([g * math.sin(spec.slope), 0.0, -g * math.cos(spec.slope), 0.0, 0.0, 0.0])
        )
        if spec.armature:
            armature = model.armature.copy()
            for name, value in spec.armature.items():
                if model.existJointName(name):
                    armature[model.joints[model.getJointId(name)].idx_v] = value
            model.armature = armature
        model.name = spec.name
        super().__init__(model, spec.name)
        self.notes: list[str] = list(urdf_notes) + _massless_joints(model)
        self._stance_cache: dict[tuple[Any, ...], StanceModel] = {}
        self._full: RobotModel | None = None
        self._chart: tuple[pin.graph.ModelGraph, pin.Model, Any] | None = None

    def _graph(self, chart: bool) -> pin.graph.ModelGraph:
        """The robot's graph: every link a vertex, every joint an edge, the spec's frames
        added, its locked joints locked. ``chart``: continuous joints as revolute joints
        without limits (one angle, not (cos, sin)), for :meth:`chart`."""
        spec = self.spec
        full = graph_from_urdf(self.urdf, self._source, continuous_as_revolute=chart)
        links = {lk.name for lk in self.urdf.robot.links}
        for name, (parent, xyz) in spec.frames.items():
            if parent not in links:
                raise SpecError(
                    f"{spec.name}: frame {name!r} is fixed to {parent!r}, which is not a link "
                    "of the URDF"
                )
            if name in links:
                raise SpecError(f"{spec.name}: frame {name!r} is a link of the URDF already")
            full.addBody(name, pin.Inertia.Zero())
            full.edgeBuilder().withName(f"{name}_fixed").withJointType(
                G.JointFixed()
            ).withSourceVertex(parent).withSourcePose(
                pin.SE3(np.eye(3), np.array(xyz, float))
            ).withTargetVertex(name).withTargetPose(pin.SE3.Identity()).build()
        if not self.locked:
            return full
        names = list(self.locked)
        values = []
        for n in names:
            angle = float(self.locked[n])
            unbounded = n in self._continuous and not chart
            values.append(np.array([math.cos(angle), math.sin(angle)] if unbounded else [angle]))
        return G.lockJoints(full, names, values)

    def _build(self, graph: pin.graph.ModelGraph) -> tuple[pin.Model, Any]:
        """The pelvis-rooted model of ``graph`` and its build info (a free flyer at the root
        link for a robot that stands, else the root link fixed)."""
        if self.spec.base == "free_flyer":
            return G.buildModelWithBuildInfo(
                graph, self.root_link, pin.SE3.Identity(), G.JointFreeFlyer(), "root_joint"
            )
        return G.buildModelWithBuildInfo(graph, self.root_link, pin.SE3.Identity())

    def chart(self) -> tuple[pin.graph.ModelGraph, pin.Model, Any]:
        """The graph, pelvis-rooted model and build info in which every joint has one
        coordinate per degree of freedom: the robot's own when it has no continuous joint,
        else with them revolute (no limit; the same dynamics, an angle instead of (cos, sin)).
        Stance models are built on it; :meth:`to_chart` and :meth:`from_chart` convert."""
        if not self._continuous:
            return self.graph, self.model, self.build_info
        if self._chart is None:
            graph = self._graph(chart=True)
            model, info = self._build(graph)
            rebuild_inertias(model, self.link_inertias)
            model.gravity = self.model.gravity
            model.armature = self.model.armature.copy()
            set_limits(model, {n: (lo, hi, 1.0) for n, (lo, hi) in self.limits.items()})
            self._chart = (graph, model, info)
        return self._chart

    def to_chart(self, q: np.ndarray) -> np.ndarray:
        """A configuration of :attr:`model` in :meth:`chart`'s coordinates."""
        if not self._continuous:
            return q
        chart = self.chart()[1]
        out = pin.neutral(chart)
        for j in range(1, self.model.njoints):
            a, b = self.model.joints[j], chart.joints[j]
            if a.nq == b.nq:
                out[b.idx_q : b.idx_q + b.nq] = q[a.idx_q : a.idx_q + a.nq]
            else:  # (cos, sin) -> angle
                out[b.idx_q] = math.atan2(q[a.idx_q + 1], q[a.idx_q])
        return out

    def from_chart(self, q: np.ndarray) -> np.ndarray:
        """A configuration in :meth:`chart`'s coordinates as one of :attr:`model`."""
        if not self._continuous:
            return q
        chart = self.chart()[1]
        out = pin.neutral(self.model)
        for j in range(1, self.model.njoints):
            a, b = self.model.joints[j], chart.joints[j]
            if a.nq == b.nq:
                out[a.idx_q : a.idx_q + a.nq] = q[b.idx_q : b.idx_q + b.nq]
            else:  # angle -> (cos, sin)
                out[a.idx_q : a.idx_q + 2] = (math.cos(q[b.idx_q]), math.sin(q[b.idx_q]))
        return out

    @staticmethod
    def _check_names(spec: RobotSpec, joints: list[str]) -> None:
        known = set(joints)
        for what, names in (
            ("lock", spec.locked),
            ("limit", spec.limits),
            ("give armature to", spec.armature),
            ("mirror", spec.mirror or {}),
        ):
            for name in names:
                if name not in known:
                    raise UnknownJointError(
                        f"{spec.name}: the spec asks to {what} joint {name!r}, which its URDF "
                        f"does not have; its joints are {joints}"
                    )

    # -------------------------------------------------------------- identity
    @property
    def parameters_hash(self) -> str:
        """Hash of the URDF text (every parameter the model was built from), and of the
        slope when the ground is inclined."""
        if self.slope == 0.0:
            return parameters_hash(self.urdf_text)
        return parameters_hash(f"{self.urdf_text}\n<!-- slope {self.slope!r} rad -->")

    @property
    def is_biped(self) -> bool:
        return self.spec.feet is not None

    @property
    def actuated_joint_names(self) -> list[str]:
        """The URDF's movable joints that are not locked (the root free-flyer excluded)."""
        return [n for n in self.joint_names if n != "root_joint"]

    def foot_frame(self, side: str) -> str:
        if not self.spec.feet:
            raise SpecError(
                f"{self.name} has no feet"
                + (
                    f" ({self.spec.sources['feet']})"
                    if "feet" in self.spec.sources
                    else f": it is a {self.spec.base}-base model"
                )
                + "; name them: --foot left=FRAME --foot right=FRAME, or [feet] in a spec file"
            )
        if side not in self.spec.feet:
            raise RottoError(f"unknown side {side!r}; choose one of {sorted(self.spec.feet)}")
        return self.spec.feet[side]  # type: ignore[index]

    # -------------------------------------------------------------- variants
    def _variant(self, spec: RobotSpec) -> RobotModel:
        return RobotModel(spec, path=self.path, _parsed=self._parsed)

    def full(self) -> RobotModel:
        """The same robot with no joint locked (itself when none is)."""
        if not self.locked:
            return self
        if self._full is None:
            self._full = self._variant(self.spec.with_(locked={}))
        return self._full

    def locked_variant(self, locked: Mapping[str, float]) -> RobotModel:
        """The same robot with joints held fixed at the given values (name -> rad or m)."""
        merged = {**self.locked, **{k: float(v) for k, v in locked.items()}}
        return self._variant(self.spec.with_(locked=merged))

    def on_slope(self, slope: float) -> RobotModel:
        """The same robot on a ground inclined by ``slope`` [rad], descending along +x.

        The world frame stays the ground's: x along the ground (down the slope for
        ``slope > 0``), z normal to it, the ground the plane z = 0. Gravity is tilted
        instead, ``g (sin slope, 0, -cos slope)``, so the guards (a foot's height z), the
        impact map and the stance models keep their form, and every energy (Pinocchio's
        ``V = -m g . c``) is measured in the tilted field: walking down the slope lowers it.

        Raises:
            ParameterError: a slope that is not finite or not within (-pi/2, pi/2).
        """
        slope = float(slope)
        if not math.isfinite(slope) or abs(slope) >= math.pi / 2:
            raise ParameterError(
                f"slope = {slope!r} rad: a ground's inclination must be finite and within "
                "(-pi/2, pi/2)"
            )
        return self._variant(self.spec.with_(slope=slope))

    def stance(
        self,
        side: Side,
        lock: Mapping[str, float] | None = None,
        pivot: Sequence[str] | None = None,
    ) -> StanceModel:
        """The robot rooted at its ``side`` foot, the foot fixed to the ground.

        Args:
            side: ``"left"`` or ``"right"``, the stance foot.
            lock: joints to hold fixed (name -> value [rad or m]), on top of this model's
                locks (:func:`ballistic.dofsets.stage_stance` locks all but a ladder stage's).
            pivot: for a point foot, the pivot axes (default: the spec's contact's), a
                ladder stage may free fewer.
        """
        locks = {k: float(v) for k, v in (lock or {}).items()}
        axes = None if pivot is None else tuple(pivot)
        key = (side, tuple(sorted(locks.items())), axes)
        if key not in self._stance_cache:
            base = self.locked_variant(locks) if locks else self
            self._stance_cache[key] = StanceModel(base, side, axes)
        return self._stance_cache[key]

    def joint_vector(self, values: Mapping[str, float], default: float = 0.0) -> np.ndarray:
        """A configuration from joint values by name (free-flyer at identity)."""
        q = self.neutral()
        for name, val in values.items():
            self.set_joint(q, name, val)
        for name in self.actuated_joint_names:
            if name not in values:
                self.set_joint(q, name, default)
        return q


def _massless_joints(model: pin.Model) -> list[str]:
    """Notes on the joints that move no mass: their column of M(q) is zero, so M is singular
    and forward dynamics (ABA) undefined until they are locked."""
    moved = [pin.Inertia.Zero() for _ in range(model.njoints)]
    for j in range(model.njoints - 1, 0, -1):
        moved[j] = moved[j] + model.inertias[j]
        parent = model.parents[j]
        if parent > 0:
            moved[parent] = moved[parent] + model.jointPlacements[j].act(moved[j])
    out = []
    for j in range(1, model.njoints):
        Y = moved[j]
        if model.joints[j].nv and Y.mass == 0.0 and not np.any(Y.inertia):
            out.append(
                f"joint {model.names[j]!r} moves no mass: M(q) is singular and forward "
                "dynamics undefined with it free; lock it (locked in the spec, --lock)"
            )
    return out


def _check_against_pinocchio(model: pin.Model, text: str, spec: RobotSpec, source: str) -> None:
    """Raise if ``model`` is not the model Pinocchio's own URDF parser makes of ``text``
    (joints, order, types, placements, inertias; locked joints reduced as by
    ``pin.buildReducedModel``)."""
    root = pin.JointModelFreeFlyer() if spec.base == "free_flyer" else None
    try:
        with redirect_stderr(io.StringIO()):
            ref = (
                pin.buildModelFromXML(text, root)
                if root is not None
                else pin.buildModelFromXML(text)
            )
    except Exception as exc:  # Pinocchio refuses what validation let through: say so
        raise URDFError(f"{source}: Pinocchio's URDF parser refuses the file: {exc}") from None
    if spec.locked:
        q = pin.neutral(ref)
        ids = []
        for name, value in spec.locked.items():
            jid = ref.getJointId(name)
            jm = ref.joints[jid]
            q[jm.idx_q : jm.idx_q + jm.nq] = (
                [math.cos(value), math.sin(value)] if jm.nq == 2 else [value]
            )
            ids.append(jid)
        ref = pin.buildReducedModel(ref, ids, q)
    problems = []
    if list(ref.names) != list(model.names):
        problems.append(
            f"joint order {list(ref.names)[1:6]}... against {list(model.names)[1:6]}..."
        )
    else:
        for j in range(1, ref.njoints):
            if ref.joints[j].shortname() != model.joints[j].shortname():
                problems.append(f"joint {ref.names[j]!r} is {model.joints[j].shortname()}")
            if ref.parents[j] != model.parents[j]:
                problems.append(f"joint {ref.names[j]!r} has another parent")
            dM = np.max(
                np.abs(ref.jointPlacements[j].homogeneous - model.jointPlacements[j].homogeneous)
            )
            dI = np.max(
                np.abs(
                    ref.inertias[j].toDynamicParameters() - model.inertias[j].toDynamicParameters()
                )
            )
            scale = max(1.0, float(np.max(np.abs(ref.inertias[j].toDynamicParameters()))))
            if dM > EXACT_TOL or dI > EXACT_TOL * scale:
                problems.append(
                    f"joint {ref.names[j]!r}: placement differs by {dM:.2g}, inertia by {dI:.2g}"
                )
    if problems:
        raise URDFError(
            f"{source}: rotto's model differs from Pinocchio's URDF parser's "
            f"({'; '.join(problems[:3])}); this is a bug in rotto: please report it with the URDF"
        )


# ---------------------------------------------------------------------------- loading
def _spec_of(source: str | Path | RobotSpec) -> RobotSpec:
    """The spec a source names: a :class:`RobotSpec`, a bundled model, an example-robot-data
    robot (``talos_legs``, ``bolt`` or ``example-robot-data:NAME``), a ``.toml`` spec file, a
    URDF path or a ``package://`` URL."""
    if isinstance(source, RobotSpec):
        return source
    key = str(source)
    if key in MODELS:
        return bundled_spec(key)
    erd = key[len(ERD_PREFIX) :] if key.startswith(ERD_PREFIX) else key
    if erd in erd_names() and not Path(key).exists():
        return erd_spec(erd)
    path = Path(key)
    # a URDF alone: a floating base if two feet are found, else the root fixed (complete())
    guess = {"sources": {"base": BASE_TO_INFER}, "base": "free_flyer"}
    if key.startswith(("package://", "file://")):
        return RobotSpec(Path(key).stem, key, **guess)  # type: ignore[arg-type]
    if path.suffix == ".toml" and path.is_file():
        return RobotSpec.from_toml(path)
    if path.is_file():
        return RobotSpec(path.stem, str(path), **guess)  # type: ignore[arg-type]
    if path.is_dir():
        raise UnknownModelError(f"{key} is a folder; give a URDF or spec file inside it")
    raise UnknownModelError(
        f"unknown model {key!r}: not a bundled model ({', '.join(MODELS)}), not a robot of "
        "example-robot-data (e.g. talos_legs, bolt; `rotto robot list` lists them) and not an "
        "existing URDF or spec file"
    )


def erd_spec(name: str) -> RobotSpec:
    """The spec of example-robot-data's robot ``name``: its URDF, a free-flyer base where its
    loader has one; for ``talos_legs``, every joint but the legs' locked at the SRDF's
    reference posture (example-robot-data's loader drops those links' mass instead; rotto
    keeps the URDF's whole mass)."""
    robot = erd_robot(name)
    spec = RobotSpec(
        name,
        str(robot.urdf),
        "free_flyer" if robot.free_flyer else "fixed",
        summary=f"example-robot-data's {name} ({robot.urdf.name})",
    )
    if not robot.legs_only:
        return spec
    model = complete(RobotModel(spec))
    if model.spec.feet is None:
        raise SpecError(f"{name}: cannot find the legs: {model.spec.sources.get('feet')}")
    legs = set(leg_joints(model, model.spec.feet["left"])) | set(
        leg_joints(model, model.spec.feet["right"])
    )
    posture = srdf_posture(robot.srdf, robot.ref_posture) if robot.srdf else {}
    locked = {j: float(posture.get(j, 0.0)) for j in model.actuated_joint_names if j not in legs}
    return spec.with_(
        locked=locked,
        summary=f"example-robot-data's talos_legs: {robot.urdf.name} with the upper body's "
        f"{len(locked)} joints locked at the SRDF's {robot.ref_posture} posture",
        sources={"locked": f"the joints off the legs, at the SRDF's {robot.ref_posture!r} posture"},
    )


def load_robot(source: str | Path | RobotSpec, **changes: Any) -> RobotModel:
    """A robot from whatever names it, with what its spec leaves out inferred and checked.

    Args:
        source: a bundled model name, an example-robot-data robot, a URDF path or
            ``package://`` URL, a ``.toml`` spec file, or a :class:`RobotSpec`.
        **changes: spec fields to set before inference (``base``, ``feet``, ``slope``,
            ``locked``, ``package_dirs``, ...).

    Returns:
        The model; ``robot.spec`` is complete (feet, contacts, mirror map, ladder, each
        with ``spec.sources`` saying how it was found), ``robot.notes`` lists what was
        accepted though unusual.

    Raises:
        UnknownModelError: nothing of that name.
        URDFError: the URDF is not usable.
        SpecError: the spec does not match its URDF (a wrong foot frame, a mirror map that
            does not mirror, a sole that is not under its foot).
    """
    spec = _spec_of(source)
    if "base" in changes and spec.sources.get("base") == BASE_TO_INFER:
        changes.setdefault("sources", {k: v for k, v in spec.sources.items() if k != "base"})
    if "feet" in changes:  # other feet: their contacts and the ladder are found again
        changes.setdefault("contacts", None)
        changes.setdefault("ladder", ())
        sources = {k: v for k, v in spec.sources.items() if k not in ("feet", "contacts", "ladder")}
        changes.setdefault("sources", sources)
    if changes:
        spec = spec.with_(**changes)
    return complete(RobotModel(spec))


def load_model(
    name_or_path: str | Path,
    base: Literal["fixed", "free_flyer"] | None = None,
    feet: Mapping[str, str] | None = None,
    slope: float = 0.0,
) -> RobotModel:
    """Load a robot by name or path (:func:`load_robot` with the common settings).

    Args:
        name_or_path: a bundled model, an example-robot-data robot, a URDF or spec file.
        base: ``fixed`` or ``free_flyer`` (a URDF path's default: inferred).
        feet: side -> ground-contact frame, which makes it a biped.
        slope: the ground's inclination [rad] (:meth:`RobotModel.on_slope`).

    Raises:
        UnknownModelError: neither a bundled name nor an existing file.
        URDFError: the file is not a usable URDF.
    """
    changes: dict[str, Any] = {}
    if base is not None:
        changes["base"] = base
    if feet is not None:
        changes["feet"] = dict(feet)
        changes.setdefault("base", "free_flyer")
    if slope:
        changes["slope"] = float(slope)
    return load_robot(name_or_path, **changes)


def deg(values: Sequence[float]) -> np.ndarray:
    """Degrees -> radians (user-interface helper)."""
    return np.array([math.radians(x) for x in values])
