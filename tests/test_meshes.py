"""Collision meshes: found through package:// and relative paths, checked by the planner (coal, convex hulls) and by
the certificate (its own reading of the files, python-fcl BVHs), and self-collision pairs with an SRDF."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from tcmpc.errors import RobotModelError
from tcmpc.model.collision import CollisionWorld
from tcmpc.model.robot import body_labels, load_robot, self_collision_pairs
from tcmpc.model.scene import build_scene
from tcmpc.task import model as tm
from tcmpc.task.loader import parse_task
from tcmpc.verify.clearance import Clearance

_INERTIAL = '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'


def _link(name: str, mesh: str) -> str:
    return (
        f'<link name="{name}"><collision><origin xyz="0 0 0.15"/><geometry><mesh filename="{mesh}"/></geometry>'
        f"</collision>{_INERTIAL}</link>"
    )


def _joint(name: str, parent: str, child: str, z: float, axis: str) -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 {z}"/><axis xyz="{axis}"/><limit lower="-3" upper="3" velocity="2" effort="50"/></joint>'
    )


def mesh_arm(root: Path, third: str = "package://mypkg/meshes/link.dae") -> Path:
    """A three-link arm in root/mypkg: each link a 0.1 x 0.1 x 0.3 m box mesh above its joint, the first an STL
    named by package://, the second an OBJ by a relative path, the third `third` (a DAE by default)."""
    meshes, urdf_dir = root / "mypkg" / "meshes", root / "mypkg" / "urdf"
    meshes.mkdir(parents=True)
    urdf_dir.mkdir()
    box = trimesh.creation.box((0.1, 0.1, 0.3))
    for suffix in ("stl", "obj", "dae"):
        box.export(meshes / f"link.{suffix}")
    urdf = urdf_dir / "arm.urdf"
    urdf.write_text(
        '<robot name="arm"><link name="base"/>'
        + _joint("j1", "base", "l1", 0.1, "0 0 1")
        + _link("l1", "package://mypkg/meshes/link.stl")
        + _joint("j2", "l1", "l2", 0.3, "0 1 0")
        + _link("l2", "../meshes/link.obj")
        + _joint("j3", "l2", "l3", 0.3, "0 1 0")
        + _link("l3", third)
        + "</robot>"
    )
    return urdf


def _task(folder: Path, robot: str) -> tm.Task:
    text = f"""
tcmpc: 1
robot: {robot}
scene:
  clearance: 0.01
  obstacles:
    - {{name: post, box: [0.1, 0.1, 0.1], pose: {{xyz: [0.15, 0, 0.32]}}}}
task:
  start: [0.0, 0.0, 1.0]
  path:
    - line: {{to: [0.0, 0.1, 1.0]}}
"""
    task, diagnostics = parse_task(text, str(folder / "task.yaml"))
    assert task is not None, diagnostics
    return task


@pytest.fixture
def arm_task(tmp_path):
    mesh_arm(tmp_path / "packages")
    return _task(tmp_path, "{urdf: packages/mypkg/urdf/arm.urdf, package_path: [packages]}")


def _checkers(task: tm.Task):
    robot = load_robot(task.robot, Path(task.source.directory))
    scene = build_scene(task.scene)
    return robot, CollisionWorld(robot, scene, task), Clearance(robot, scene, task)


def test_the_planner_and_the_certificate_both_see_a_mesh_link_touch_an_obstacle(arm_task):
    robot, world, clearance = _checkers(arm_task)
    assert clearance.triangles == 3 * 12
    # Bent by 90 deg at j2, the second link lies along +x from x = 0 to 0.3 at z = 0.4 +- 0.05: 2 cm into the post
    # (z up to 0.37, x from 0.1 to 0.2), which is 5 cm from the first link. Upright, every link is 5 cm from it.
    bent, upright = np.radians([0.0, 90.0, -90.0]), np.zeros(3)
    assert world.first_collision(bent, 0) == "l2 / post"
    margin, pair = clearance.worst(bent, 0.0, 0)
    assert pair == "l2 / post" and margin <= -0.01
    assert world.first_collision(upright, 0) is None
    assert clearance.worst(upright, 0.0, 0)[0] == pytest.approx(0.05 - 0.01, abs=1e-6)


def test_the_certificate_checks_the_triangles_and_the_planner_their_hull(tmp_path):
    # An L-shaped mesh: its hull fills the corner, where the post stands; only the certificate sees it is clear.
    root = tmp_path / "packages"
    mesh_arm(root)
    corner = trimesh.util.concatenate(
        [
            trimesh.creation.box((0.1, 0.1, 0.3), trimesh.transformations.translation_matrix((0, 0, 0))),
            trimesh.creation.box((0.3, 0.1, 0.1), trimesh.transformations.translation_matrix((0.1, 0, 0.1))),
        ]
    )
    corner.export(root / "mypkg" / "meshes" / "link.stl")
    # The first link (z 0.1 to 0.4) with its arm along +x at z = 0.35 +- 0.05, x up to 0.25; a 4 cm post in the
    # corner at x = 0.16, z = 0.22 is clear of both boxes (by 9 cm and 6 cm) but partly inside their hull.
    task = _task(tmp_path, "{urdf: packages/mypkg/urdf/arm.urdf, package_path: [packages]}")
    task = _with_post(task, (0.16, 0.0, 0.22), 0.04)
    robot, world, clearance = _checkers(task)
    q = np.zeros(3)
    assert world.first_collision(q, 0) == "l1 / post"
    margin, pair = clearance.worst(q, 0.0, 0)
    assert pair == "l1 / post" and margin == pytest.approx(0.06 - 0.01, abs=1e-6)


def _with_post(task: tm.Task, xyz: tuple[float, float, float], size: float) -> tm.Task:
    import dataclasses

    post = dataclasses.replace(task.scene.obstacles[0], box=(size,) * 3, pose=tm.Pose(xyz=xyz))
    return dataclasses.replace(task, scene=dataclasses.replace(task.scene, obstacles=(post,)))


@pytest.mark.parametrize("index", [0, 1, 2])
def test_the_planner_and_the_certificate_read_each_mesh_format_alike(arm_task, index):
    """STL, OBJ and DAE: coal's reading (through Pinocchio) and trimesh's give the same bounding box."""
    from tcmpc.verify.meshes import mesh_shape

    robot = load_robot(arm_task.robot, Path(arm_task.source.directory))
    obj = robot.geometry.geometryObjects[index]
    hull = obj.geometry
    hull.computeLocalAABB()
    assert mesh_shape(obj)[1] == 12
    np.testing.assert_allclose(hull.aabb_local.min_, [-0.05, -0.05, -0.15], atol=1e-6)
    np.testing.assert_allclose(hull.aabb_local.max_, [0.05, 0.05, 0.15], atol=1e-6)


def test_a_mesh_is_found_through_ros_package_path_and_a_missing_one_names_the_fix(tmp_path, monkeypatch):
    urdf = mesh_arm(tmp_path / "packages")
    spec = tm.Robot(urdf=str(urdf))
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    # The folder above the URDF's package is searched by default; elsewhere the mesh is not found.
    moved = tmp_path / "elsewhere" / "arm.urdf"
    moved.parent.mkdir()
    moved.write_text(urdf.read_text())
    with pytest.raises(RobotModelError, match="package://mypkg/meshes/link.stl could not be found.*package_path"):
        load_robot(tm.Robot(urdf=str(moved)), tmp_path)
    assert len(load_robot(spec, tmp_path).geometry.geometryObjects) == 3
    # The relative ../meshes/link.obj, from elsewhere/.
    (tmp_path / "meshes").symlink_to(tmp_path / "packages" / "mypkg" / "meshes")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "packages"))
    assert len(load_robot(tm.Robot(urdf=str(moved)), tmp_path).geometry.geometryObjects) == 3


def test_adjacent_links_and_the_srdf_s_disabled_pairs_are_not_checked(tmp_path, arm_task):
    robot = load_robot(arm_task.robot, tmp_path)
    labels = body_labels(robot)
    assert [(labels[i], labels[j]) for i, j in self_collision_pairs(robot)] == [("l1", "l3")]
    (tmp_path / "arm.srdf").write_text(
        '<robot name="arm"><disable_collisions link1="l3" link2="l1" reason="Never"/></robot>'
    )
    spec = tm.Robot(urdf=arm_task.robot.urdf, package_path=arm_task.robot.package_path, srdf="arm.srdf")
    with_srdf = load_robot(spec, tmp_path)
    assert with_srdf.disabled_collisions == {("l1", "l3")}
    assert self_collision_pairs(with_srdf) == []
    # The certificate's self-collision pairs are the same list.
    scene = build_scene(arm_task.scene)
    assert Clearance(with_srdf, scene, arm_task).self_pairs == []


def test_an_unreadable_srdf_is_a_model_error(tmp_path, arm_task):
    (tmp_path / "bad.srdf").write_text("<robot><disable_collisions link1='a'/>")
    spec = tm.Robot(urdf=arm_task.robot.urdf, package_path=arm_task.robot.package_path, srdf="bad.srdf")
    with pytest.raises(RobotModelError, match="SRDF bad.srdf is unreadable") as caught:
        load_robot(spec, tmp_path)
    assert caught.value.field == "srdf"
    with pytest.raises(RobotModelError, match="SRDF file 'missing.srdf' not found"):
        load_robot(tm.Robot(urdf=arm_task.robot.urdf, srdf="missing.srdf"), tmp_path)


def test_a_self_contained_copy_of_a_urdf_finds_its_meshes_beside_it(arm_task, tmp_path):
    from tcmpc.model.meshes import self_contained_urdf

    robot = load_robot(arm_task.robot, tmp_path)
    text, meshes = self_contained_urdf(Path(robot.urdf), robot.package_dirs)
    assert sorted(meshes) == ["meshes/0-link.stl", "meshes/1-link.obj", "meshes/2-link.dae"]
    copy = tmp_path / "copy"
    (copy / "meshes").mkdir(parents=True)
    (copy / "arm.urdf").write_bytes(text)
    for name, source in meshes.items():
        (copy / name).write_bytes(source.read_bytes())
    moved = load_robot(tm.Robot(urdf=str(copy / "arm.urdf")), tmp_path)
    assert [o.meshPath for o in moved.geometry.geometryObjects] == [str(copy / name) for name in sorted(meshes)]
    for a, b in zip(robot.geometry.geometryObjects, moved.geometry.geometryObjects):
        assert a.geometry.num_points == b.geometry.num_points
        np.testing.assert_array_equal(a.placement.homogeneous, b.placement.homogeneous)


@pytest.mark.slow
def test_a_plan_of_a_urdf_with_a_mesh_and_an_srdf_builds_and_its_folder_verifies(tmp_path):
    """The cyclic circle task (the quickest example to plan) on a copy of the LWR-IV whose wrist disc is a mesh,
    with an SRDF: the plan folder carries the URDF, the mesh and the SRDF, and verifies from them alone."""
    from conftest import EXAMPLES, task_variant

    from tcmpc.build import build
    from tcmpc.model.robot import BUILTINS
    from tcmpc.verify.folder import verify_folder

    package = tmp_path / "packages" / "lwr_meshes"
    (package / "meshes").mkdir(parents=True)
    disc_mesh = trimesh.creation.cylinder(radius=0.04, height=0.05, sections=32)
    disc_mesh.export(package / "meshes" / "disc.stl")
    builtin = Path(load_robot(tm.Robot(model="kuka_lwr4")).urdf).read_text()
    disc = '<cylinder radius="0.04" length="0.05"/>'
    assert BUILTINS["kuka_lwr4"].urdf and builtin.count(disc) == 1
    (tmp_path / "lwr.urdf").write_text(builtin.replace(disc, '<mesh filename="package://lwr_meshes/meshes/disc.stl"/>'))
    (tmp_path / "lwr.srdf").write_text(
        '<robot name="lwr"><disable_collisions link1="base_link" link2="link_2" reason="Never"/></robot>'
    )
    task = task_variant(
        EXAMPLES / "cyclic_circle.yaml",
        tmp_path,
        {
            "  model: kuka_lwr4\n": "  urdf: lwr.urdf\n  srdf: lwr.srdf\n  package_path: [packages]\n",
            "  tool:\n": "  tool:\n    frame: flange\n",
            # A time limit the shared test machine does not reach: the mesh's hull costs more than a cylinder.
            "  seed: 0\n": "  seed: 0\n  time_limit: 600\n",
        },
    )
    out = tmp_path / "plan"
    build(task, out)
    manifest = (out / "plan.json").read_text()
    for name in ("robot/lwr.urdf", "robot/meshes/0-disc.stl", "robot/lwr.srdf"):
        assert (out / name).is_file() and f'"{name}"' in manifest
    moved = tmp_path / "moved"
    (out).rename(moved)
    (tmp_path / "packages").rename(tmp_path / "gone")
    certificate, notes = verify_folder(moved)
    assert certificate.passed
    triangles = len(disc_mesh.faces)
    assert notes == [f"the clearance check read the robot's collision meshes itself: {triangles} triangles"]


def test_the_build_cache_key_changes_with_a_mesh_file_and_the_srdf(tmp_path):
    from tcmpc import cache
    from tcmpc.batch import Options

    mesh_arm(tmp_path / "packages")
    (tmp_path / "arm.srdf").write_text('<robot name="arm"/>')
    robot = "{urdf: packages/mypkg/urdf/arm.urdf, package_path: [packages], srdf: arm.srdf}"
    task = tmp_path / "task.yaml"
    task.write_text(f"tcmpc: 1\nrobot: {robot}\ntask:\n  start: [0, 0, 1]\n  path:\n    - line: {{to: [0, 0.1, 1]}}\n")
    key = cache.build_key(task, Options())
    assert key is not None
    obj = tmp_path / "packages" / "mypkg" / "meshes" / "link.obj"
    obj.write_text(obj.read_text() + "\n")
    changed = cache.build_key(task, Options())
    assert changed not in (None, key)
    (tmp_path / "arm.srdf").write_text('<robot name="arm"> </robot>')
    assert cache.build_key(task, Options()) not in (None, key, changed)


def test_lint_reports_a_mesh_that_is_not_found_as_tc101_at_the_urdf(tmp_path):
    from tcmpc.lint.driver import lint_file

    mesh_arm(tmp_path / "packages")
    (tmp_path / "packages" / "mypkg" / "meshes" / "link.stl").unlink()
    task = tmp_path / "task.yaml"
    robot = "{urdf: packages/mypkg/urdf/arm.urdf, package_path: [packages]}"
    task.write_text(f"tcmpc: 1\nrobot: {robot}\ntask:\n  start: [0, 0, 1]\n  path:\n    - line: {{to: [0, 0.1, 1]}}\n")
    _, diagnostics = lint_file(str(task))
    found = [d for d in diagnostics if d.code == "TC101"]
    assert len(found) == 1 and "package://mypkg/meshes/link.stl could not be found" in found[0].message
    assert "robot.package_path" in found[0].message
