"""The built-in models: forward kinematics against their URDFs composed independently, their limits, flanges and
SRDFs, and the diagnostic when the package they come from is missing."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from importlib import metadata

import numpy as np
import pinocchio as pin
import pytest
from conftest import EXAMPLES

from tcmpc.lint.driver import lint_text
from tcmpc.model import robot as robot_module
from tcmpc.model.robot import BUILTINS, FRANKA_RATE_LIMITS, body_labels, load_robot, resolve_model, self_collision_pairs
from tcmpc.task.model import Robot


def _installed(name: str) -> bool:
    try:
        metadata.distribution(name)
    except metadata.PackageNotFoundError:
        return False
    return True


# example-robot-data ships data only (no module to import): the tests that read it skip without it.
requires_robots = pytest.mark.skipif(
    not _installed("example-robot-data"), reason="needs the robots extra (example-robot-data)"
)
ROBOTS = [pytest.param("kuka_lwr4"), pytest.param("franka_panda", marks=requires_robots)]
ROBOTS.append(pytest.param("ur5", marks=requires_robots))


def _rpy(rpy: np.ndarray) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _homogeneous(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation, translation
    return T


def urdf_link_pose(urdf: str, link: str, q: dict[str, float]) -> np.ndarray:
    """The pose of `link` in the URDF's root frame (4x4), composed from the XML's joint origins and axes alone."""
    joints = {j.find("child").get("link"): j for j in ET.parse(urdf).getroot().findall("joint")}
    T = np.eye(4)
    while link in joints:
        joint = joints[link]
        origin = joint.find("origin")
        xyz = np.array((origin.get("xyz") or "0 0 0").split(), dtype=float) if origin is not None else np.zeros(3)
        rpy = np.array((origin.get("rpy") or "0 0 0").split(), dtype=float) if origin is not None else np.zeros(3)
        axis_node = joint.find("axis")
        axis = np.array(axis_node.get("xyz").split(), dtype=float) if axis_node is not None else np.array([1.0, 0, 0])
        motion = np.eye(4)
        value = q.get(joint.get("name"), 0.0)
        if joint.get("type") in ("revolute", "continuous"):
            motion = _homogeneous(_axis_angle(axis, value), np.zeros(3))
        elif joint.get("type") == "prismatic":
            motion = _homogeneous(np.eye(3), axis / np.linalg.norm(axis) * value)
        T = _homogeneous(_rpy(rpy), xyz) @ motion @ T
        link = joint.find("parent").get("link")
    return T


@pytest.mark.parametrize("name", ROBOTS)
def test_forward_kinematics_of_each_built_in_model_matches_its_urdf(name):
    robot = load_robot(Robot(model=name))
    flange = BUILTINS[name].flange
    frame = robot.model.getFrameId(flange)
    data = robot.model.createData()
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        pin.framesForwardKinematics(robot.model, data, q)
        expected = urdf_link_pose(robot.urdf, flange, dict(zip(robot.joint_names, q)))
        np.testing.assert_allclose(data.oMf[frame].homogeneous, expected, atol=1e-12)
        np.testing.assert_allclose(robot.tip_position(q), expected[:3, 3], atol=1e-12)


@requires_robots
def test_the_panda_has_seven_joints_its_urdf_s_limits_and_franka_s_rate_limits():
    panda = load_robot(Robot(model="franka_panda"))
    assert panda.joint_names == tuple(f"panda_joint{k}" for k in range(1, 8))
    joints = {j.get("name"): j.find("limit") for j in ET.parse(panda.urdf).getroot().findall("joint")}
    for k, name in enumerate(panda.joint_names):
        limit = joints[name]
        assert (panda.limits.lower[k], panda.limits.upper[k]) == (float(limit.get("lower")), float(limit.get("upper")))
        assert panda.limits.velocity[k] == float(limit.get("velocity"))
        assert panda.limits.torque[k] == float(limit.get("effort"))
    acceleration, jerk, torque_rate = FRANKA_RATE_LIMITS
    assert list(panda.limits.acceleration) == list(acceleration) and list(panda.limits.jerk) == list(jerk)
    assert list(panda.limits.torque_rate) == list(torque_rate)
    # The hand's fingers are held closed and left out of the model; the hand and fingers are still bodies.
    assert {"panda_hand", "panda_leftfinger[1]"} <= set(body_labels(panda))


@requires_robots
def test_the_ur5_has_six_joints_and_its_flange():
    ur5 = load_robot(Robot(model="ur5"))
    assert ur5.nq == 6 and ur5.joint_names[0] == "shoulder_pan_joint" and ur5.joint_names[-1] == "wrist_3_joint"
    assert ur5.model.existFrame("tool0")
    assert np.isinf(ur5.limits.acceleration).all()


@requires_robots
@pytest.mark.parametrize("name", ["franka_panda", "ur5"])
def test_the_built_in_srdf_s_disabled_pairs_are_not_checked(name, tmp_path):
    robot = load_robot(Robot(model=name))
    assert robot.disabled_collisions
    labels = body_labels(robot)
    for i, j in self_collision_pairs(robot):
        links = tuple(sorted(robot.model.frames[robot.geometry.geometryObjects[k].parentFrame].name for k in (i, j)))
        assert links not in robot.disabled_collisions, (labels[i], labels[j])
    # A task's own SRDF replaces the model's: with one that disables nothing, more pairs are checked.
    (tmp_path / "none.srdf").write_text(f'<robot name="{name}"/>')
    plain = load_robot(Robot(model=name, srdf="none.srdf"), tmp_path)
    assert plain.disabled_collisions == frozenset()
    assert len(self_collision_pairs(plain)) > len(self_collision_pairs(robot))


def test_a_built_in_model_whose_package_is_missing_is_tc101_naming_the_install_command(monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(robot_module.metadata, "distribution", missing)
    with pytest.raises(robot_module.RobotModelError, match=r"pip install 'tcmpc\[robots\]'"):
        resolve_model(Robot(model="franka_panda"), robot_module.Path("."))
    text = "tcmpc: 1\nrobot: {model: franka_panda}\ntask:\n  start: [0.4, 0, 0.4]\n  path:\n    - line: {to: [0.4, 0.1, 0.4]}\n"
    diagnostics = [d for d in lint_text(text, "t.yaml") if d.code == "TC101"]
    assert len(diagnostics) == 1
    assert "pip install 'tcmpc[robots]'" in diagnostics[0].message
    assert diagnostics[0].line == 2
    # The LWR-IV ships with tcmpc and needs no package.
    assert load_robot(Robot(model="kuka_lwr4")).nq == 7


@requires_robots
def test_the_certificate_checks_the_panda_s_link_meshes_as_triangles():
    import fcl

    from tcmpc.model.scene import build_scene
    from tcmpc.task.loader import load_task
    from tcmpc.verify.clearance import Clearance

    task, _ = load_task(EXAMPLES / "panda_wipe.yaml")
    robot = load_robot(task.robot, EXAMPLES)
    clearance = Clearance(robot, build_scene(task.scene), task)
    labels = body_labels(robot)
    meshes = {
        labels[k] for k, (_, _, body) in enumerate(clearance.bodies) if body.getObjectType() == fcl.OBJECT_TYPE.OT_BVH
    }
    assert meshes == {f"panda_link{k}" for k in range(8)} | {"panda_hand"}
    assert clearance.triangles > 1000
