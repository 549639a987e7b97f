"""The joint limits along a task's path: the robot's limits with each segment's scales, and the time law's margins.

Built once from the task (`path_limits`) and read by the planner and the time law wherever they need the limits at
a point of the path; the certificate keeps a reading of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.task import model as tm

from .robot import Robot

#: Fraction of each velocity limit the time laws keep in reserve: they bound the velocity at grid points only, and
#: between them |q'(lambda)| varies; this absorbs that (the sampled law is checked against the full limits).
VELOCITY_MARGIN = 1e-3


@dataclass(frozen=True)
class SegmentLimits:
    """The limits on one segment: `velocity` of the active joints [rad/s], shape (nq,); `torque` of every joint of
    the full model (a frozen joint still holds its torque) [Nm], shape (nv,)."""

    velocity: np.ndarray
    torque: np.ndarray


@dataclass(frozen=True)
class PathLimits:
    """The robot's limits and each segment's scales of them.

    `velocity` [rad/s] (active joints, shape (nq,)) and `torque` [Nm] (every joint, shape (nv,)) are the robot's
    own; `velocity_scale` and `torque_scale` (shape (segments,)) each segment's `limits` (1 where it has none).
    `torque_margin` is the fraction of every torque limit the time law keeps in reserve, `velocity_margin` the
    fraction of every velocity limit.
    """

    velocity: np.ndarray
    torque: np.ndarray
    velocity_scale: np.ndarray
    torque_scale: np.ndarray
    torque_margin: float
    velocity_margin: float = VELOCITY_MARGIN

    @property
    def segments(self) -> int:
        return len(self.velocity_scale)

    def on_segment(self, segment: int) -> SegmentLimits:
        """The limits on segment `segment` (0-based)."""
        return SegmentLimits(self.velocity * self.velocity_scale[segment], self.torque * self.torque_scale[segment])

    def along(self, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The velocity [rad/s] and torque [Nm] limits at samples on the given segments: shapes (n, nq), (n, nv)."""
        segments = np.asarray(segments, dtype=int)
        velocity = self.velocity[None, :] * self.velocity_scale[segments][:, None]
        torque = self.torque[None, :] * self.torque_scale[segments][:, None]
        return velocity, torque

    def time_law_torque(self, torque: np.ndarray) -> np.ndarray:
        """Torque limits [Nm] as the time law bounds them: `torque` less the time law's margin."""
        return torque * (1.0 - self.torque_margin)


def path_limits(task: tm.Task, robot: Robot) -> PathLimits:
    """The limits along the task's path for `robot`."""

    def scales(attribute: str) -> np.ndarray:
        return np.array([1.0 if seg.limits is None else getattr(seg.limits, attribute) for seg in task.task.path])

    return PathLimits(
        np.array(robot.limits.velocity, dtype=float),
        np.array(robot.full_limits.torque, dtype=float),
        scales("velocity_scale"),
        scales("torque_scale"),
        float(task.time_law.torque_margin),
    )
