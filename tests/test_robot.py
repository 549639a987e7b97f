"""The built-in LWR-IV model and robot loading: physics, kinematics against the DH table, limits, tools, URDFs."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest

from tcmpc.errors import RobotModelError, UnknownJointError
from tcmpc.model.robot import load_robot
from tcmpc.task.model import Base, JointLimit, Robot, RobotLimits, Tool

DH_ALPHA = [math.pi / 2, -math.pi / 2, -math.pi / 2, math.pi / 2, math.pi / 2, -math.pi / 2, 0.0]
DH_D = [0.3105, 0.0, 0.400, 0.0, 0.390, 0.0, 0.078]


def dh_flange(q: np.ndarray) -> np.ndarray:
    """The standard DH chain Rz(theta) Tz(d) Tx(a) Rx(alpha), a = 0, theta = q."""
    T = np.eye(4)
    for theta, d, alpha in zip(q, DH_D, DH_ALPHA):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        T = T @ np.array([[ct, -st * ca, st * sa, 0.0], [st, ct * ca, -ct * sa, 0.0], [0.0, sa, ca, d], [0, 0, 0, 1]])
    return T


def random_q(robot, rng, n):
    return rng.uniform(robot.limits.lower, robot.limits.upper, size=(n, robot.nq))


def test_joint_names_and_limits(lwr_full):
    assert lwr_full.joint_names == ("A1", "A2", "E1", "A3", "A4", "A5", "A6")
    limits = lwr_full.full_limits
    np.testing.assert_allclose(np.degrees(limits.upper), [170, 120, 170, 120, 170, 120, 170])
    np.testing.assert_allclose(np.degrees(limits.lower), [-170, -120, -170, -120, -170, -120, -170])
    np.testing.assert_allclose(np.degrees(limits.velocity), [110, 110, 128, 128, 204, 184, 184])
    np.testing.assert_allclose(limits.torque, [176, 176, 100, 100, 100, 38, 38])


def test_flange_height_at_zero(lwr_full):
    data = lwr_full.model.createData()
    pin.framesForwardKinematics(lwr_full.model, data, np.zeros(7))
    flange = data.oMf[lwr_full.model.getFrameId("flange")]
    np.testing.assert_allclose(flange.translation, [0, 0, 1.1785], atol=1e-15)


def test_forward_kinematics_matches_the_dh_table(lwr_full):
    model = lwr_full.model
    data = model.createData()
    flange = model.getFrameId("flange")
    for q in random_q(lwr_full, np.random.default_rng(1), 200):
        pin.framesForwardKinematics(model, data, q)
        T = dh_flange(q)
        assert np.abs(data.oMf[flange].translation - T[:3, 3]).max() < 1e-12
        assert np.abs(data.oMf[flange].rotation - T[:3, :3]).max() < 1e-12


def test_tip_jacobian_matches_finite_differences(lwr):
    from tcmpc.model.kinematics import Kinematics

    kin = Kinematics(lwr)
    h = 1e-6
    for q in random_q(lwr, np.random.default_rng(2), 20):
        _, J = kin.tip_jacobian(q)
        numeric = np.column_stack(
            [(lwr.tip_position(q + h * e) - lwr.tip_position(q - h * e)) / (2 * h) for e in np.eye(lwr.nq)]
        )
        assert np.abs(J - numeric).max() < 1e-8


def test_pseudoinverse_is_a_right_inverse_with_the_smallest_singular_value(lwr):
    from tcmpc.model.kinematics import Kinematics

    kin = Kinematics(lwr)
    for q in random_q(lwr, np.random.default_rng(3), 200):
        _, J = kin.tip_jacobian(q)
        J_pinv, sigma_min = kin.pseudoinverse(J)
        sigma = np.linalg.svd(J, compute_uv=False)
        assert abs(sigma_min - sigma[-1]) <= 1e-9 * sigma[0]
        if sigma_min > 1e-6:
            assert np.abs(J @ J_pinv - np.eye(3)).max() < 1e-12 / sigma_min**2
            np.testing.assert_allclose(J_pinv, np.linalg.pinv(J), atol=1e-12 / sigma_min**2)


def test_pseudoinverse_of_a_rank_deficient_jacobian_is_zero_and_singular(lwr):
    from tcmpc.model.kinematics import Kinematics

    J = np.zeros((3, lwr.nq))
    J[0, 0], J[1, 1] = 0.5, 0.3
    J_pinv, sigma_min = Kinematics.plain_pseudoinverse(J)
    assert sigma_min < 1e-12 and Kinematics.singular(sigma_min)
    assert not J_pinv.any()


def test_inertias_are_physically_consistent(lwr_full):
    model = lwr_full.full_model
    total = 0.0
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        assert inertia.mass > 0
        moments = np.linalg.eigvalsh(inertia.inertia)
        assert np.all(moments > 0), model.names[j]
        for a, b, c in itertools.permutations(moments):
            assert a + b >= c - 1e-12, model.names[j]
        total += inertia.mass
    base = pin.buildModelFromUrdf(lwr_full.urdf)  # the base link's mass is attached to the universe
    assert 15.0 < total + 3.6 < 17.0
    assert base.nq == 7


def test_stretched_arm_first_moment_is_plausible(lwr_full):
    """Gravity torque on A2 with the arm horizontal: 33-43 Nm for public LWR models (first moment 3.4-4.4 kg m)."""
    q = np.zeros(7)
    q[1] = math.pi / 2
    g = pin.computeGeneralizedGravity(lwr_full.full_model, lwr_full.full_model.createData(), q)
    assert 33.0 < abs(g[1]) < 44.0


def test_collision_model_uses_capsules(lwr_full):
    import coal

    shapes = [type(o.geometry) for o in lwr_full.geometry.geometryObjects]
    assert shapes.count(coal.Capsule) == 5  # links 1-5, each written as a cylinder capped by two spheres
    assert len(shapes) == 8


def test_self_collision_free_candle_and_folded_poses():
    from tcmpc.model.collision import CollisionWorld
    from tcmpc.model.scene import build_scene
    from tcmpc.task.model import Cylinder, LineSegment, PathTask, Scene, Segment, Task, ToolShape

    spec = Robot(model="kuka_lwr4", tool=Tool(tip=(0, 0, 0.1), shape=ToolShape(cylinder=Cylinder(0.01, 0.1))))
    robot = load_robot(spec)
    task = Task(
        version=1, robot=spec, task=PathTask(start=(0, 0, 1), path=(Segment(line=LineSegment(to=(0, 0, 1.1))),))
    )
    world = CollisionWorld(robot, build_scene(Scene()), task)
    assert world.first_collision(np.zeros(7), 0) is None
    assert world.first_collision(np.radians([-132, 118, -163, 118, -69, -9, 15]), 0) == "base_link / link_5"
    assert world.first_collision(np.radians([-128, 41, 50, 28, -40, 119, 163]), 0) == "link_5 / tool"


def test_frozen_joints_give_a_reduced_model(lwr):
    assert lwr.active_joints == ("A1", "A2", "E1", "A3", "A4", "A5")
    assert lwr.nq == 6 and lwr.full_model.nq == 7
    q = np.radians([10, -20, 30, 40, -50, 60])
    np.testing.assert_allclose(lwr.q_full(q), np.append(q, 0.0))


def test_tool_tip_and_base_pose(lwr_full):
    spec = Robot(model="kuka_lwr4", base=Base(xyz=(1.0, 2.0, 0.5), rpy=(0.0, 0.0, 90.0)), tool=Tool(tip=(0, 0, 0.1)))
    moved = load_robot(spec)
    q = np.radians([10, -20, 30, 40, -50, 60, 0])
    local = load_robot(Robot(model="kuka_lwr4", tool=Tool(tip=(0, 0, 0.1)))).tip_position(q)
    R = pin.rpy.rpyToMatrix(0, 0, math.pi / 2)
    np.testing.assert_allclose(moved.tip_position(q), R @ local + [1.0, 2.0, 0.5], atol=1e-12)
    flange = dh_flange(q)
    np.testing.assert_allclose(local, flange[:3, 3] + flange[:3, :3] @ [0, 0, 0.1], atol=1e-12)


def test_limit_overrides_and_scales():
    spec = Robot(
        model="kuka_lwr4",
        limits=RobotLimits(
            velocity_scale=0.5, torque_scale=0.8, joints={"A2": JointLimit(torque=150.0, position=(-90.0, 45.0))}
        ),
    )
    robot = load_robot(spec)
    np.testing.assert_allclose(robot.full_limits.torque, [176 * 0.8, 150, 80, 80, 80, 38 * 0.8, 38 * 0.8])
    np.testing.assert_allclose(np.degrees(robot.full_limits.velocity[0]), 55)
    np.testing.assert_allclose(np.degrees([robot.limits.lower[1], robot.limits.upper[1]]), [-90, 45])


def test_unknown_joint_and_model():
    with pytest.raises(UnknownJointError) as info:
        load_robot(Robot(model="kuka_lwr4", frozen={"A7": 0.0}))
    assert info.value.joint == "A7" and "A6" in info.value.available
    with pytest.raises(RobotModelError):
        load_robot(Robot(model="kuka_lwr5"))
    with pytest.raises(RobotModelError, match="tool frame"):
        load_robot(Robot(model="kuka_lwr4", tool=Tool(frame="gripper")))


def test_user_urdf_loads_the_same_way(tmp_path, lwr_full):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(open(lwr_full.urdf).read())
    robot = load_robot(Robot(urdf="arm.urdf", tool=Tool(frame="flange", tip=(0, 0, 0.1)), frozen={"A6": 0.0}), tmp_path)
    assert robot.active_joints == ("A1", "A2", "E1", "A3", "A4", "A5")
    q = np.radians([10, -20, 30, 40, -50, 60])
    flange = dh_flange(np.append(q, 0.0))
    np.testing.assert_allclose(robot.tip_position(q), flange[:3, 3] + flange[:3, :3] @ [0, 0, 0.1], atol=1e-12)


def test_unreadable_urdf_is_reported_without_noise(tmp_path, capfd):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>")
    with pytest.raises(RobotModelError, match="unreadable"):
        load_robot(Robot(urdf="bad.urdf"), tmp_path)
    assert capfd.readouterr().err == ""
    with pytest.raises(RobotModelError, match="not found"):
        load_robot(Robot(urdf="missing.urdf"), tmp_path)
