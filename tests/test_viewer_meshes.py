"""The viewer draws any URDF's visuals, meshes included, from the URDF text alone; a mesh
it cannot find or read becomes its link's equivalent box, with a warning."""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
import pytest

from rotto_dyn.model import RobotModel, load_robot
from rotto_dyn.sources import erd_share
from rotto_dyn.spec import RobotSpec
from walking.viz import viewer
from walking.viz.motion import Motion
from walking.viz.viewer import ROBOT, MeshWarning, Scene, build_scene, export_html

#: placements come from one forward-kinematics pass each; they agree to rounding [m]
POS_TOL = 1e-9
#: mesh vertices travel as float32 (a relative 6e-8) [m]
VERTEX_TOL = 1e-6
#: an exported still of Talos stays well below the ~30 MB a browser page can bear [bytes]
TALOS_HTML_LIMIT = 10_000_000
#: the robots with mesh visuals, and a part to check each at a random configuration
MESH_ROBOTS = {"talos": "leg_left_6_link_0", "bolt": "FR_LOWER_LEG_0"}


# ------------------------------------------------------------------ helpers
def still(robot: RobotModel, q: np.ndarray) -> Motion:
    return Motion(robot, np.zeros(1), q[None])


def robot_objects(scene: Scene) -> dict[str, dict[str, Any]]:
    """Part name -> the ``set_object`` command's object (a lowered Meshcat mesh)."""
    out = {}
    for c in scene.commands:
        if c["type"] == "set_object" and c["path"].startswith(ROBOT + "/"):
            name, tail = c["path"][len(ROBOT) + 1 :].split("/")
            assert tail == "shape"
            out[name] = c["object"]
    return out


def transform(scene: Scene, path: str) -> np.ndarray:
    """The 4x4 matrix of the (last) ``set_transform`` of ``path``."""
    (*_, cmd) = [c for c in scene.commands if c["type"] == "set_transform" and c["path"] == path]
    return np.array(cmd["matrix"]).reshape(4, 4).T  # Meshcat's column-major order


def drawn(scene: Scene, name: str) -> np.ndarray:
    """World placement of the shape drawn for part ``name``: the part's placement, then the
    shape's own under it."""
    return transform(scene, f"{ROBOT}/{name}") @ transform(scene, f"{ROBOT}/{name}/shape")


def triangles(obj: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(n, 3)`` and faces ``(m, 3)`` of a lowered triangle mesh."""
    (geometry,) = obj["geometries"]
    assert geometry["type"] == "BufferGeometry"
    data = geometry["data"]
    vertices = np.frombuffer(data["attributes"]["position"]["array"].data, np.float32)
    faces = np.frombuffer(data["index"]["array"].data, np.uint32)
    return vertices.reshape(-1, 3).astype(float), faces.reshape(-1, 3).astype(np.intp)


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume a closed mesh encloses [m^3], positive when its faces wind outwards."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def urdf_visuals(path: Path) -> list[tuple[str, str]]:
    """(link, shape tag) of every ``<visual>`` of a URDF file, read with ElementTree."""
    root = ElementTree.parse(path).getroot()
    return [
        (link.get("name", ""), visual.find("geometry")[0].tag)  # type: ignore[index]
        for link in root.findall("link")
        for visual in link.findall("visual")
    ]


@cache
def pinocchio_reference(path: Path) -> tuple[pin.Model, pin.GeometryModel]:
    """Pinocchio's own model and visual geometry of a URDF file, meshes loaded by it."""
    ref = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    geom = pin.buildGeomFromUrdf(
        ref, str(path), pin.GeometryType.VISUAL, package_dirs=[str(erd_share())]
    )
    return ref, geom


def normalised(value: Any) -> Any:
    """A command with Meshcat's random uuids blanked (they differ from build to build)."""
    if isinstance(value, dict):
        return {k: normalised(v) for k, v in value.items()}
    if isinstance(value, list):
        return [normalised(v) for v in value]
    if isinstance(value, str) and re.fullmatch(r"[0-9a-f-]{36}", value):
        return "uuid"
    return value


# ------------------------------------------------------------------ robots with meshes
@pytest.mark.parametrize("name", list(MESH_ROBOTS))
def test_a_robots_meshes_are_drawn_where_pinocchio_puts_them(
    name: str, rng: np.random.Generator, tmp_path: Path
) -> None:
    """Mutations that fail: drawing a box for a mesh (old viewer); dropping the URDF's
    scale (Talos's right limbs mirror the left's meshes by ``scale="1 -1 1"``); not
    swapping a mirrored mesh's winding (its volume turns negative); a part off by a frame."""
    robot = load_robot(name).full()
    assert robot.path is not None
    q = robot.random_configuration(rng)
    scene = build_scene(still(robot, q))
    objects = robot_objects(scene)
    visuals = urdf_visuals(robot.path)
    assert len(objects) == len(visuals)
    meshes = [k for k, o in objects.items() if o["geometries"][0]["type"] == "BufferGeometry"]
    assert len(meshes) == sum(tag == "mesh" for _, tag in visuals) > 0
    # every mesh has the extent of the mesh Pinocchio (coal) loads, its scale applied
    ref, geom = pinocchio_reference(robot.path)
    for part in meshes:
        ours, _ = triangles(objects[part])
        theirs = np.asarray(geom.geometryObjects[geom.getGeometryId(part)].geometry.vertices())
        np.testing.assert_allclose(ours.min(axis=0), theirs.min(axis=0), atol=VERTEX_TOL)
        np.testing.assert_allclose(ours.max(axis=0), theirs.max(axis=0), atol=VERTEX_TOL)
        np.testing.assert_array_equal(transform(scene, f"{ROBOT}/{part}/shape"), np.eye(4))
    # the part's placement is Pinocchio's, at the same configuration (same joint order)
    assert list(ref.names) == list(robot.model.names)
    data, gdata = ref.createData(), pin.GeometryData(geom)
    pin.forwardKinematics(ref, data, q)
    pin.updateGeometryPlacements(ref, data, geom, gdata)
    part = MESH_ROBOTS[name]
    expected = gdata.oMg[geom.getGeometryId(part)].homogeneous
    np.testing.assert_allclose(drawn(scene, part), expected, atol=POS_TOL)
    assert not np.allclose(
        expected, transform(build_scene(still(robot, robot.neutral())), f"{ROBOT}/{part}")
    )
    if name == "talos":  # left and right legs: one file, mirrored; both volumes outward
        for k in range(1, 7):
            left = signed_volume(*triangles(objects[f"leg_left_{k}_link_0"]))
            right = signed_volume(*triangles(objects[f"leg_right_{k}_link_0"]))
            assert right == pytest.approx(left, rel=1e-4) and left > 0.0
        size = export_html(still(robot, q), tmp_path / "talos.html")
        assert size < TALOS_HTML_LIMIT
    assert not viewer.geometry(robot).warnings


def test_a_robot_rebuilt_from_its_text_alone_draws_the_same_scene() -> None:
    """Mutations that fail: building the geometry from ``robot.path`` (None here: the old
    viewer raised); caching the geometry without where the URDF lives (the text-only robot
    would be handed the file robot's geometry, its meshes found from another folder)."""
    robot = load_robot("talos").full()
    text_only = RobotModel(robot.spec, text=robot.urdf_text)
    assert text_only.path is None and robot.path is not None
    q = robot.neutral()
    q[robot.idx_q("leg_left_4_joint")] = 0.6
    a = build_scene(still(robot, q))
    b = build_scene(still(text_only, q))
    assert viewer.geometry(text_only) is not viewer.geometry(robot)
    assert len(robot_objects(b)) == len(urdf_visuals(robot.path))
    assert [normalised(c) for c in b.commands] == [normalised(c) for c in a.commands]


# ------------------------------------------------------------------ meshes it cannot draw
#: a solid box of these sides [m] and this mass [kg] is the body's inertia: its tensor is
#: written turned by ``_TURN`` [rad, roll-pitch-yaw] in an inertial frame itself turned by
#: ``_RPY`` [rad] and centred at ``_COM`` [m] (in the body's frame)
_SIDES = np.array([0.3, 0.2, 0.1])
_MASS = 2.0
_TURN = (0.4, 0.1, -0.3)
_RPY = (0.3, -0.2, 0.5)
_COM = np.array([0.05, -0.02, 0.1])
#: a tetrahedron, its faces wound outwards (volume +1/6 of the unit cube's corner)
_TETRA_OBJ = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
_TETRA_SCALE = np.array([2.0, -1.0, 1.5])


def _box_inertia() -> np.ndarray:
    """Rotational inertia [kg m^2] about the centre of mass of the solid box, in the
    inertial frame: the box's principal moments ``m (b^2 + c^2) / 12``, turned by ``_TURN``."""
    a, b, c = _SIDES
    principal = _MASS / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    R = pin.rpy.rpyToMatrix(*_TURN)
    return R @ principal @ R.T


def _numbers(values: Any) -> str:
    """A URDF attribute of numbers."""
    return " ".join(repr(float(v)) for v in values)


def _meshy_urdf(folder: Path) -> Path:
    inertia_matrix = _box_inertia()
    (folder / "tetra.obj").write_text(_TETRA_OBJ)
    (folder / "junk.stl").write_text("this is no mesh\n")
    inertia = " ".join(
        f'{k}="{float(inertia_matrix[i, j])!r}"'
        for k, (i, j) in {
            "ixx": (0, 0),
            "ixy": (0, 1),
            "ixz": (0, 2),
            "iyy": (1, 1),
            "iyz": (1, 2),
            "izz": (2, 2),
        }.items()
    )
    arm_inertia = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"'
    path = folder / "meshy.urdf"
    path.write_text(
        f"""<robot name="meshy">
  <link name="body">
    <inertial>
      <origin xyz="{_numbers(_COM)}" rpy="{_numbers(_RPY)}"/>
      <mass value="{_MASS!r}"/>
      <inertia {inertia}/>
    </inertial>
    <visual>
      <origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/>
      <geometry><mesh filename="package://nowhere/x.stl"/></geometry>
    </visual>
  </link>
  <link name="arm">
    <inertial><mass value="0.5"/><inertia {arm_inertia}/></inertial>
    <visual>
      <geometry><mesh filename="tetra.obj" scale="{_numbers(_TETRA_SCALE)}"/></geometry>
    </visual>
    <visual><geometry><mesh filename="junk.stl"/></geometry></visual>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual>
  </link>
  <link name="tag">
    <visual>
      <origin xyz="0.01 0 0"/>
      <geometry><mesh filename="file:///nowhere/tag.dae"/></geometry>
    </visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="body"/><child link="arm"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
  <joint name="tag_mount" type="fixed">
    <parent link="body"/><child link="tag"/><origin xyz="0 0 0.3"/>
  </joint>
</robot>
"""
    )
    return path


def test_meshes_it_cannot_draw_become_boxes_with_a_warning(tmp_path: Path) -> None:
    """Mutations that fail: a side formula off (``I_i`` for ``I_j + I_k - I_i``); the box
    not at the centre of mass, or not along the principal axes, or placed in the visual's
    frame instead of the link's; no warning or no message kept; the massless cube off the
    visual's origin; the URDF's scale or a mirrored mesh's winding dropped."""
    robot = RobotModel(RobotSpec("meshy", str(_meshy_urdf(tmp_path))))
    with pytest.warns(MeshWarning) as caught:
        geometry = viewer.RobotGeometry(robot)
    messages = [str(w.message) for w in caught]
    assert geometry.warnings == messages and len(messages) == 3
    body, junk, tag = messages
    assert "link 'body'" in body and "package://nowhere/x.stl" in body and "nowhere" in body
    assert "link 'arm'" in junk and "junk.stl" in junk and "cannot be read" in junk
    assert "link 'tag'" in tag and "file:///nowhere/tag.dae" in tag and "massless" in tag
    q = robot.neutral()  # the root link is the world frame
    with pytest.warns(MeshWarning):
        scene = build_scene(still(robot, q))
    assert export_html(still(robot, q), tmp_path / "meshy.html") > 0
    objects = robot_objects(scene)
    assert sorted(objects) == ["arm_0", "arm_1", "arm_2", "body_0", "tag_0"]
    # the body's box is the solid box its inertia was written from
    (box,) = objects["body_0"]["geometries"]
    assert box["type"] == "BoxGeometry"
    sides = np.array([box["width"], box["height"], box["depth"]])
    np.testing.assert_allclose(np.sort(sides), np.sort(_SIDES), rtol=1e-9)
    W = drawn(scene, "body_0")
    np.testing.assert_allclose(W[:3, 3], _COM, atol=POS_TOL)
    # the box's edges (whatever their order and sense) in the body's frame
    R = pin.rpy.rpyToMatrix(*_RPY) @ pin.rpy.rpyToMatrix(*_TURN)
    np.testing.assert_allclose(
        W[:3, :3] @ np.diag(sides**2) @ W[:3, :3].T, R @ np.diag(_SIDES**2) @ R.T, atol=1e-12
    )
    # the massless tag: a 2 cm cube at its visual's origin
    (cube,) = objects["tag_0"]["geometries"]
    assert [cube["width"], cube["height"], cube["depth"]] == [0.02] * 3
    np.testing.assert_allclose(
        drawn(scene, "tag_0"),
        pin.SE3(np.eye(3), np.array([0.01, 0, 0.3])).homogeneous,
        atol=POS_TOL,
    )
    # the readable mesh: scaled, its faces still outward although the scale mirrors it
    vertices, faces = triangles(objects["arm_0"])
    corners = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]) * _TETRA_SCALE
    np.testing.assert_allclose(np.sort(vertices, axis=0), np.sort(corners, axis=0), atol=VERTEX_TOL)
    volume = abs(np.prod(_TETRA_SCALE)) * 0.1**3 / 6.0
    assert signed_volume(vertices, faces) == pytest.approx(volume, rel=1e-6)
    # framing: the bounding sphere of the scaled vertices about the part's origin
    (arm,) = [p for p in geometry.parts if p.name == "arm_0"]
    assert arm.radius == pytest.approx(float(np.linalg.norm(corners, axis=1).max()), rel=1e-6)
    assert objects["arm_1"]["geometries"][0]["type"] == "BoxGeometry"
    assert objects["arm_2"]["geometries"][0]["width"] == pytest.approx(0.1)
