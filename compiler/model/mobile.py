"""A holonomic mobile base under an arm: three joints in front of the arm's, and the base's footprint.

The base frame stands on the floor (z = 0) at (base_x, base_y), turned by base_yaw about z; the arm's mount is
`robot.base` (xyz, rpy) in that frame. The joints are a prismatic x, a prismatic y and a revolute z joint, in that
order, so that the planners and the time law treat them like the arm's (null space, self-motions, limits, torques:
the base's drive forces [N] and torque [Nm]). The footprint is a box on the floor under the base frame, a collision
body that moves with the base; a floor itself is not an obstacle to give (the footprint stands on it).
Differential-drive (non-holonomic) bases are not modelled.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from tcmpc.constants import DEG
from tcmpc.errors import RobotModelError
from tcmpc.task import model as tm

BASE_JOINTS = ("base_x", "base_y", "base_yaw")
BASE_FRAME = "mobile_base"
FOOTPRINT = "base footprint"


def _range(values: tuple[float, float], name: str) -> tuple[np.ndarray, np.ndarray]:
    lower, upper = values
    if not lower < upper:
        raise RobotModelError(f"robot.base.mobile.{name}: the lower end must be below the upper end", field="base")
    return np.array([lower]), np.array([upper])


def mount_on_base(
    arm: pin.Model, geometry: pin.GeometryModel, mobile: tm.MobileBase, mount: pin.SE3
) -> tuple[pin.Model, pin.GeometryModel]:
    """The arm (model and collision geometry) mounted at `mount` on a mobile base: base_x, base_y, base_yaw, then
    the arm's joints.

    Raises:
        RobotModelError: a range of the base is empty (TC101).
    """
    base = pin.Model()
    base.name = "mobile_base"
    effort, speed = np.array([mobile.force]), np.array([mobile.velocity])
    parent, parent_frame = 0, 0
    for name, joint, (lower, upper), limit, velocity in (
        (BASE_JOINTS[0], pin.JointModelPX(), _range(mobile.x, "x"), effort, speed),
        (BASE_JOINTS[1], pin.JointModelPY(), _range(mobile.y, "y"), effort, speed),
        (
            BASE_JOINTS[2],
            pin.JointModelRZ(),
            _range((mobile.yaw[0] * DEG, mobile.yaw[1] * DEG), "yaw"),
            np.array([mobile.torque]),
            np.array([mobile.yaw_velocity * DEG]),
        ),
    ):
        parent = base.addJoint(parent, joint, pin.SE3.Identity(), name, limit, velocity, lower, upper)
        parent_frame = base.addJointFrame(parent, parent_frame)
    length, width, height = mobile.footprint
    # The base's mass as a solid box of its footprint; a tiny inertia on the x and y carriages keeps every body
    # physically consistent.
    for joint in (1, 2):
        base.appendBodyToJoint(joint, pin.Inertia(1e-6, np.zeros(3), np.eye(3) * 1e-9), pin.SE3.Identity())
    box = pin.Inertia.FromBox(max(mobile.mass, 1e-6), length, width, height)
    base.appendBodyToJoint(3, box, pin.SE3(np.eye(3), np.array([0.0, 0.0, height / 2])))
    frame = base.addBodyFrame(BASE_FRAME, 3, pin.SE3.Identity(), parent_frame)
    base_geometry = pin.GeometryModel()
    base_geometry.addGeometryObject(
        pin.GeometryObject(
            FOOTPRINT,
            3,
            frame,
            pin.SE3(np.eye(3), np.array([0.0, 0.0, height / 2])),
            coal.Box(length, width, height),
        )
    )
    model, combined = pin.appendModel(base, arm, base_geometry, geometry, frame, mount)
    # appendModel pairs the base's bodies with the arm's; tcmpc lists the pairs it checks itself.
    combined.removeAllCollisionPairs()
    return model, combined


def base_rate_limits(mobile: tm.MobileBase) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The base joints' acceleration [m/s^2, rad/s^2], jerk and torque-rate limits (inf: none given)."""
    acceleration = np.array([mobile.acceleration, mobile.acceleration, mobile.yaw_acceleration * DEG])
    return acceleration, np.full(3, np.inf), np.full(3, np.inf)
