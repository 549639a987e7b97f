"""A holonomic mobile base under the arm: its joints in front of the arm's, its limits, its footprint, the weighted
redundancy resolution, and lint's reachability with the base."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tcmpc.errors import RobotModelError
from tcmpc.lint.driver import lint_text
from tcmpc.model.kinematics import Kinematics
from tcmpc.model.mobile import BASE_JOINTS
from tcmpc.model.robot import body_labels, load_robot, model_joint_names, self_collision_pairs
from tcmpc.task import model as tm

MOBILE = tm.MobileBase(kind="holonomic", x=(-0.5, 0.5), y=(-2.0, 2.0), yaw=(-90.0, 90.0), weight=4.0)
MOUNT = (0.1, 0.0, 0.4)


def mobile_lwr(mobile: tm.MobileBase = MOBILE) -> tm.Robot:
    return tm.Robot(model="kuka_lwr4", base=tm.Base(xyz=MOUNT, mobile=mobile), tool=tm.Tool(tip=(0, 0, 0.1)))


def test_the_base_joints_come_first_with_their_limits():
    robot = load_robot(mobile_lwr())
    assert robot.joint_names[:3] == BASE_JOINTS and robot.joint_names[3:] == ("A1", "A2", "E1", "A3", "A4", "A5", "A6")
    assert model_joint_names(mobile_lwr()) == list(robot.joint_names)
    assert list(robot.revolute[:3]) == [False, False, True]
    np.testing.assert_allclose(robot.limits.lower[:3], [-0.5, -2.0, -np.pi / 2])
    np.testing.assert_allclose(robot.limits.upper[:3], [0.5, 2.0, np.pi / 2])
    np.testing.assert_allclose(robot.limits.velocity[:3], [MOBILE.velocity, MOBILE.velocity, np.radians(45.0)])
    np.testing.assert_allclose(robot.limits.acceleration[:3], [1.0, 1.0, np.radians(90.0)])
    np.testing.assert_allclose(robot.limits.torque[:3], [MOBILE.force, MOBILE.force, MOBILE.torque])
    # The arm's own limits are unchanged behind them.
    fixed = load_robot(tm.Robot(model="kuka_lwr4", tool=tm.Tool(tip=(0, 0, 0.1))))
    np.testing.assert_array_equal(robot.limits.velocity[3:], fixed.limits.velocity)
    np.testing.assert_array_equal(robot.limits.acceleration[3:], fixed.limits.acceleration)


def test_the_arm_rides_on_the_base():
    robot = load_robot(mobile_lwr())
    fixed = load_robot(tm.Robot(model="kuka_lwr4", base=tm.Base(xyz=MOUNT), tool=tm.Tool(tip=(0, 0, 0.1))))
    rng = np.random.default_rng(3)
    for _ in range(10):
        arm = rng.uniform(fixed.limits.lower, fixed.limits.upper)
        x, y, yaw = rng.uniform(robot.limits.lower[:3], robot.limits.upper[:3])
        moved = pin.SE3(pin.utils.rpyToMatrix(0, 0, yaw), np.array([x, y, 0.0]))
        np.testing.assert_allclose(
            robot.tip_position(np.concatenate([[x, y, yaw], arm])), moved.act(fixed.tip_position(arm)), atol=1e-12
        )
    # The base's mass and the arm's are carried by the x drive: a pure x acceleration of 1 m/s^2 at rest takes
    # their sum in newtons (no gravity along x).
    data = robot.full_model.createData()
    a = np.zeros(robot.full_model.nv)
    a[0] = 1.0
    tau = pin.rnea(robot.full_model, data, pin.neutral(robot.full_model), np.zeros_like(a), a)
    arm_mass = sum(inertia.mass for inertia in fixed.full_model.inertias)
    assert tau[0] == pytest.approx(MOBILE.mass + arm_mass, rel=1e-6)


def test_the_footprint_is_a_collision_body_checked_against_the_arm():
    robot = load_robot(mobile_lwr())
    labels = body_labels(robot)
    footprint = labels.index("mobile_base")
    box = robot.geometry.geometryObjects[footprint].geometry
    np.testing.assert_allclose(2 * box.halfSide, MOBILE.footprint)
    assert robot.geometry.geometryObjects[footprint].parentJoint == robot.model.getJointId("base_yaw")
    pairs = {(labels[i], labels[j]) for i, j in self_collision_pairs(robot)}
    # The arm's first link turns on A1, the base's neighbour: not checked; its forearm is.
    assert ("mobile_base", "link_1") not in pairs and ("mobile_base", "link_4") in pairs


def test_the_base_weight_shares_the_motion_in_the_redundancy_resolution():
    light = load_robot(mobile_lwr(tm.MobileBase(kind="holonomic", x=(-0.5, 0.5), y=(-2, 2), weight=1.0)))
    heavy = load_robot(mobile_lwr(MOBILE))
    q = np.concatenate([[0.0, 0.0, 0.0], np.radians([10, 40, 0, -60, 0, 50, 0])])
    task_velocity = np.array([0.0, 0.3, 0.0])
    moves = []
    for robot in (light, heavy):
        kin = Kinematics(robot)
        J = kin.tip_jacobian(q)[1]
        J_pinv, _ = kin.pseudoinverse(J)
        qd = J_pinv @ task_velocity
        np.testing.assert_allclose(J @ qd, task_velocity, atol=1e-12)
        moves.append(np.linalg.norm(qd[:2]) / np.linalg.norm(qd[3:]))
    # Weighted 4 times, the base takes a smaller share of the motion than weighted 1.
    assert moves[1] < moves[0]
    # Without a mobile base the pseudoinverse is the plain one.
    fixed = load_robot(tm.Robot(model="kuka_lwr4"))
    J = Kinematics(fixed).tip_jacobian(np.radians([10, 40, 0, -60, 0, 50, 0]))[1]
    np.testing.assert_array_equal(Kinematics(fixed).pseudoinverse(J)[0], Kinematics.plain_pseudoinverse(J)[0])


def test_an_empty_base_range_is_a_model_error():
    with pytest.raises(RobotModelError, match=r"robot.base.mobile.y: the lower end must be below"):
        load_robot(mobile_lwr(tm.MobileBase(kind="holonomic", x=(-1, 1), y=(1, 1))))


def _task(path: str) -> str:
    return f"""tcmpc: 1
robot:
  model: kuka_lwr4
  base: {{xyz: [0.1, 0, 0.4], mobile: {{kind: holonomic, x: [-0.5, 0.5], y: [-2, 2], yaw: [-90, 90]}}}}
  tool: {{tip: [0, 0, 0.1]}}
  frozen: {{A6: 0}}
task:
  start: [0.7, -1.4, 0.8]
  path:
    - line: {{to: {path}}}
"""


def test_lint_reaches_along_the_base_and_not_beyond_its_travel():
    # 2.8 m along y is far beyond the arm's reach from any one place, but within the base's travel.
    assert [d.code for d in lint_text(_task("[0.7, 1.4, 0.8]"), "t.yaml") if d.code.startswith("TC3")] == []
    far = [d for d in lint_text(_task("[0.7, 4.0, 0.8]"), "t.yaml") if d.code == "TC303"]
    assert len(far) == 1


def test_lint_names_the_base_joints_for_frozen_and_q_init():
    text = _task("[0.7, 1.4, 0.8]").replace("frozen: {A6: 0}", "frozen: {A6: 0, base_yaw: 0}")
    assert not [d for d in lint_text(text, "t.yaml") if d.code == "TC102"]
    robot = load_robot(
        tm.Robot(model="kuka_lwr4", base=tm.Base(mobile=MOBILE), frozen={"base_yaw": 0.0, "A6": 0.0}),
    )
    assert robot.active_joints[:2] == ("base_x", "base_y") and "base_yaw" not in robot.active_joints


@pytest.mark.slow
def test_the_mobile_example_follows_a_path_longer_than_the_arm_reaches_and_verifies(tmp_path):
    from conftest import EXAMPLES

    from tcmpc.build import build
    from tcmpc.model.ik import reach_ball
    from tcmpc.model.workcell import build_workcell
    from tcmpc.task.loader import load_task
    from tcmpc.verify.folder import verify_folder
    from tcmpc.verify.tolerances import TASK_ERROR_TOLERANCE

    task, _ = load_task(EXAMPLES / "mobile_fetch.yaml")
    cell = build_workcell(task)
    fixed = load_robot(tm.Robot(model="kuka_lwr4", base=tm.Base(xyz=MOUNT), tool=task.robot.tool, frozen={"A6": 0}))
    # Its ends are further apart than any two points the arm reaches from one place.
    assert cell.path.length >= 2.0
    assert np.linalg.norm(cell.path(cell.path.length) - cell.path(0.0)) > 2 * reach_ball(fixed)[1]
    out = tmp_path / "plan"
    build(EXAMPLES / "mobile_fetch.yaml", out)
    certificate, _ = verify_folder(out)
    # Within the certificate's tolerance, and within 1 um, as the fixed-base examples are.
    assert certificate.passed and certificate.task_error_max.value <= min(TASK_ERROR_TOLERANCE, 1e-6)
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert all(f'"{kind}_{joint}"' in header for kind in ("q", "qd") for joint in BASE_JOINTS)
