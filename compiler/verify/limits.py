"""The certificate's own reading of the task's limits: the robot model's, scaled on each path segment.

Read from the task here, not taken from the planner or the time law, so that a mistake in their scaling is caught
rather than repeated. The time law's `torque_margin` is a reserve it keeps for itself, not a limit: it is not
applied here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.model.robot import Robot
from tcmpc.task import model as tm


@dataclass(frozen=True)
class SegmentLimits:
    """The limits that hold on one path segment: the model's (after robot.limits) times the segment's scales.

    velocity [rad/s]: the active joints', shape (nq,); torque [Nm]: every joint's of the full model (a frozen joint
    still holds its torque), shape (nv,); full_velocity [rad/s] and lower, upper [rad] (position limits, not
    scaled): every joint's of the full model.
    """

    segment: int
    velocity: np.ndarray
    torque: np.ndarray
    full_velocity: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_scale: float
    torque_scale: float


def limits_on_segment(task: tm.Task, robot: Robot, segment: int) -> SegmentLimits:
    """The limits on path segment `segment` (0-based; -1 for the approach and retract moves, off the path)."""
    limits = robot.full_limits
    path = task.task.path
    scaled = path[segment].limits if 0 <= segment < len(path) else None
    velocity_scale = scaled.velocity_scale if scaled is not None else 1.0
    torque_scale = scaled.torque_scale if scaled is not None else 1.0
    full_velocity = np.array(limits.velocity, dtype=float)
    torque = np.array(limits.torque, dtype=float)
    if scaled is not None:
        full_velocity *= velocity_scale
        torque *= torque_scale
    return SegmentLimits(
        segment,
        full_velocity[robot.active_index],
        torque,
        full_velocity,
        np.array(limits.lower, dtype=float),
        np.array(limits.upper, dtype=float),
        float(velocity_scale),
        float(torque_scale),
    )


def limits_at_samples(task: tm.Task, robot: Robot, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity [rad/s] and torque [Nm] limits at samples on the given segments, each of shape (samples, nq)."""
    n, nq = len(segments), len(robot.full_limits.velocity)
    velocity, torque = np.empty((n, nq)), np.empty((n, nq))
    for segment in np.unique(segments):
        on = limits_on_segment(task, robot, int(segment))
        mask = segments == segment
        velocity[mask] = on.full_velocity
        torque[mask] = on.torque
    return velocity, torque
