"""The tool's axis and its tilt: the tool frame's z axis (from the flange towards the tip) against a direction.

A segment's `tool_axis: {max_tilt, direction}` bounds the angle between the tool's axis and `direction` (on a
contact segment by default the surface's inward normal: the tool points into the surface). `axis_bounds` reads
them per segment; `tilt_and_gradient` gives the tilt at q and its gradient, which the planners use to keep and to
reduce the tilt through the null space; `solve_axis_ik` puts the tip on a point with the axis along a direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tcmpc.constants import DEG, IK_TOLERANCE
from tcmpc.task import model as tm

from .robot import Robot
from .scene import Scene

_DAMPING = 1e-6
_MAX_STEP = 0.3  # [rad] per iteration, as the position IK
#: Below this sine of the tilt [-] the tilt's gradient is taken as zero (it is not defined at 0).
_SMALL_SINE = 1e-9


@dataclass(frozen=True)
class AxisBound:
    """The direction the tool's axis points to (unit, world frame) and the largest tilt from it [rad]."""

    direction: np.ndarray
    max_tilt: float


def axis_bound(segment: tm.Segment, scene: Scene) -> AxisBound | None:
    """The segment's bound on the tool's axis, None when it has none (or a free one without a direction, which lint
    reports)."""
    spec = segment.tool_axis
    if spec is None:
        return None
    if spec.direction is not None:
        direction = np.asarray(spec.direction, dtype=float)
    elif segment.contact is not None and segment.contact in scene.surfaces:
        direction = -scene.surfaces[segment.contact].normal
    else:
        return None
    norm = float(np.linalg.norm(direction))
    if not norm > 0:
        return None
    return AxisBound(direction / norm, spec.max_tilt * DEG)


def preferred_axis(segment: tm.Segment, scene: Scene) -> np.ndarray | None:
    """The direction a start configuration points the tool's axis to on `segment` (unit): its bound's, else on a
    contact segment into the surface (a tool tilted on it would dig in), else None (any)."""
    bound = axis_bound(segment, scene)
    if bound is not None:
        return bound.direction
    if segment.contact is not None and segment.contact in scene.surfaces:
        return np.asarray(-scene.surfaces[segment.contact].normal, dtype=float)
    return None


def axis_bounds(task: tm.Task, scene: Scene) -> tuple[AxisBound | None, ...]:
    """`axis_bound` of every segment of the path, in order."""
    return tuple(axis_bound(seg, scene) for seg in task.task.path)


def tool_axis(robot: Robot, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """The tool frame's z axis in the world frame at active configuration q (unit)."""
    pin.forwardKinematics(robot.model, data, q)
    return np.array(pin.updateFramePlacement(robot.model, data, robot.tip_frame).rotation[:, 2])


def tilt(axis: np.ndarray, direction: np.ndarray) -> float:
    """The angle between a unit axis and a unit direction [rad]."""
    return math.acos(min(1.0, max(-1.0, float(axis @ direction))))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (numpy's cross costs ten times more on one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def tilt_and_gradient(robot: Robot, data: pin.Data, q: np.ndarray, direction: np.ndarray) -> tuple[float, np.ndarray]:
    """The tilt of the tool's axis from `direction` at q [rad] and its gradient d(tilt)/dq [rad/rad], shape (nq,).

    The axis z turns at omega x z for an angular velocity omega = J_w q', so d(cos tilt)/dq = (z x d) . J_w.
    """
    J = pin.computeFrameJacobian(robot.model, data, q, robot.tip_frame, pin.LOCAL_WORLD_ALIGNED)
    z = np.array(data.oMf[robot.tip_frame].rotation[:, 2])
    angle = tilt(z, direction)
    sine = math.sin(angle)
    if sine < _SMALL_SINE:
        return angle, np.zeros(robot.model.nv)
    gradient: np.ndarray = -(_cross(z, direction) @ J[3:]) / sine
    return angle, gradient


def _turn(z: np.ndarray, direction: np.ndarray, angle: float) -> np.ndarray:
    """The rotation vector that turns the unit z onto the unit direction (any perpendicular axis when opposite)."""
    axis = _cross(z, direction)
    norm = float(np.linalg.norm(axis))
    if norm < _SMALL_SINE:
        if angle < np.pi / 2:
            return np.zeros(3)
        axis = _cross(z, np.eye(3)[int(np.argmin(np.abs(z)))])
        norm = float(np.linalg.norm(axis))
    return np.asarray(axis * (angle / norm))


def solve_axis_ik(
    robot: Robot,
    target: np.ndarray,
    direction: np.ndarray,
    q0: np.ndarray,
    data: pin.Data | None = None,
    max_iterations: int = 200,
) -> tuple[np.ndarray, float, float]:
    """Move the tip to `target` [m] with the tool's axis along the unit `direction`, from q0, inside the joint limits
    (damped least squares on the tip error and z x direction).

    Returns the configuration reached, its tip error [m] and its tilt from `direction` [rad].
    """
    data = data if data is not None else robot.model.createData()
    lower, upper = robot.limits.lower, robot.limits.upper
    q = np.clip(np.asarray(q0, dtype=float), lower, upper)
    error = np.inf
    for _ in range(max_iterations):
        J = pin.computeFrameJacobian(robot.model, data, q, robot.tip_frame, pin.LOCAL_WORLD_ALIGNED)
        M = data.oMf[robot.tip_frame]
        e_position = target - M.translation
        z = M.rotation[:, 2]
        error, angle = float(np.linalg.norm(e_position)), tilt(z, direction)
        if error <= IK_TOLERANCE and angle <= IK_TOLERANCE:
            break
        e = np.concatenate([e_position, _turn(z, direction, angle)])
        dq = J.T @ np.linalg.solve(J @ J.T + _DAMPING * np.eye(6), e)
        step = float(np.max(np.abs(dq)))
        if not np.isfinite(step):
            break
        if step > _MAX_STEP:
            dq *= _MAX_STEP / step
        q = np.clip(q + dq, lower, upper)
    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMf[robot.tip_frame]
    return q, float(np.linalg.norm(target - M.translation)), tilt(M.rotation[:, 2], direction)
