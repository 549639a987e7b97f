"""The joint limits along a task's path: the robot's limits with each segment's scales, and the time law's margins.

Built once from the task (`path_limits`) and read by the planner and the time law wherever they need the limits at
a point of the path; the certificate keeps a reading of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.task import model as tm

from .robot import Robot

#: Fraction of each velocity limit the time laws keep in reserve besides the task's margin: they bound the velocity
#: at grid points only, and between them |q'(lambda)| varies; this absorbs that (the sampled law is checked against
#: the full limits).
GRID_VELOCITY_RESERVE = 1e-3


@dataclass(frozen=True)
class SegmentLimits:
    """The limits on one segment: `velocity` of the active joints [rad/s], shape (nq,); `torque` of every joint of
    the full model (a frozen joint still holds its torque) [Nm], shape (nv,); `acceleration` [rad/s^2] and `jerk`
    [rad/s^3] of the active joints, shape (nq,), and `torque_rate` [Nm/s] of every joint, shape (nv,) (inf where
    there is none)."""

    velocity: np.ndarray
    torque: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    torque_rate: np.ndarray


@dataclass(frozen=True)
class PathLimits:
    """The robot's limits and each segment's scales of them.

    `velocity` [rad/s] (active joints, shape (nq,)) and `torque` [Nm] (every joint, shape (nv,)) are the robot's
    own; `velocity_scale` and `torque_scale` (shape (segments,)) each segment's `limits` (1 where it has none).
    `acceleration` [rad/s^2], `jerk` [rad/s^3] (active joints) and `torque_rate` [Nm/s] (every joint) likewise, with
    their scales in `rate_scales` (shape (segments, 3): acceleration, jerk, torque rate).
    `torque_margin` is the fraction of every torque and torque-rate limit the time law keeps in reserve for
    feedback, `velocity_margin` the fraction of every velocity, acceleration and jerk limit (the certificate checks
    the limits themselves).
    """

    velocity: np.ndarray
    torque: np.ndarray
    velocity_scale: np.ndarray
    torque_scale: np.ndarray
    torque_margin: float
    velocity_margin: float = 0.0
    acceleration: np.ndarray | None = None
    jerk: np.ndarray | None = None
    torque_rate: np.ndarray | None = None
    rate_scales: np.ndarray | None = None

    @property
    def segments(self) -> int:
        return len(self.velocity_scale)

    def _rates(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        nq, nv = len(self.velocity), len(self.torque)
        scales = np.ones((self.segments, 3)) if self.rate_scales is None else self.rate_scales
        return (
            np.full(nq, np.inf) if self.acceleration is None else self.acceleration,
            np.full(nq, np.inf) if self.jerk is None else self.jerk,
            np.full(nv, np.inf) if self.torque_rate is None else self.torque_rate,
            scales,
        )

    def on_segment(self, segment: int) -> SegmentLimits:
        """The limits on segment `segment` (0-based)."""
        acceleration, jerk, torque_rate, scales = self._rates()
        return SegmentLimits(
            self.velocity * self.velocity_scale[segment],
            self.torque * self.torque_scale[segment],
            acceleration * scales[segment, 0],
            jerk * scales[segment, 1],
            torque_rate * scales[segment, 2],
        )

    def along(self, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The velocity [rad/s] and torque [Nm] limits at samples on the given segments: shapes (n, nq), (n, nv)."""
        segments = np.asarray(segments, dtype=int)
        velocity = self.velocity[None, :] * self.velocity_scale[segments][:, None]
        torque = self.torque[None, :] * self.torque_scale[segments][:, None]
        return velocity, torque

    def rates_along(self, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The acceleration [rad/s^2], jerk [rad/s^3] and torque-rate [Nm/s] limits at samples on the given segments:
        shapes (n, nq), (n, nq), (n, nv)."""
        segments = np.asarray(segments, dtype=int)
        acceleration, jerk, torque_rate, scales = self._rates()
        return (
            acceleration[None, :] * scales[segments, 0][:, None],
            jerk[None, :] * scales[segments, 1][:, None],
            torque_rate[None, :] * scales[segments, 2][:, None],
        )

    def time_law_rates(self, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`rates_along` as the time law bounds them: the acceleration and jerk limits less the velocity margin, the
        torque-rate limits less the torque margin. The references a build exports are corrected after the law (the
        compliant surfaces' depth and stand-off, `tcmpc.compliance`), which changes their derivatives a little, and
        feedback needs room on these limits as on the others; the certificate checks the limits themselves."""
        return self.with_margins(*self.rates_along(segments))

    def with_margins(
        self, acceleration: np.ndarray, jerk: np.ndarray, torque_rate: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Acceleration [rad/s^2], jerk [rad/s^3] and torque-rate [Nm/s] limits less the time law's margins (the
        velocity margin on the first two, the torque margin on the last)."""
        kinematic = 1.0 - self.velocity_margin
        return acceleration * kinematic, jerk * kinematic, torque_rate * (1.0 - self.torque_margin)

    def margin_shares(self, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`rates_along` less `time_law_rates`: the share of the acceleration [rad/s^2], jerk [rad/s^3] and torque-rate
        [Nm/s] limits the time law leaves to the export-time corrections of the references (inf where unlimited)."""
        acceleration, jerk, torque_rate = self.rates_along(segments)

        def share(limit: np.ndarray, margin: float) -> np.ndarray:
            out: np.ndarray = np.where(np.isfinite(limit), limit * margin, np.inf)
            return out

        return (
            share(acceleration, self.velocity_margin),
            share(jerk, self.velocity_margin),
            share(torque_rate, self.torque_margin),
        )

    def time_law_torque(self, torque: np.ndarray) -> np.ndarray:
        """Torque limits [Nm] as the time law bounds them: `torque` less the time law's margin."""
        return torque * (1.0 - self.torque_margin)

    def time_law_velocity(self, velocity: np.ndarray) -> np.ndarray:
        """Velocity limits [rad/s] as the time law bounds them: `velocity` less the time law's margin and the reserve
        for the variation between grid points."""
        return velocity * (1.0 - self.velocity_margin) * (1.0 - GRID_VELOCITY_RESERVE)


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
        float(task.time_law.velocity_margin),
        np.array(robot.limits.acceleration, dtype=float),
        np.array(robot.limits.jerk, dtype=float),
        np.array(robot.full_limits.torque_rate, dtype=float),
        np.stack([scales("acceleration_scale"), scales("jerk_scale"), scales("torque_rate_scale")], axis=1),
    )


def _finite_or_none(values: np.ndarray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in values]


def limits_record(task: tm.Task, robot: Robot) -> dict[str, object]:
    """Every limit a plan is computed and checked under, for plan.json: per joint of the full model (in model
    order) its position range [rad or m], velocity [rad/s or m/s], torque [Nm or N], acceleration [rad/s^2], jerk
    [rad/s^3] and torque rate [Nm/s] (None where there is none), after the task's overrides and robot-wide scales;
    `certified`: the rates the certificate checks on each joint (those it has a limit of); per path segment its scales;
    and the time law's margins."""
    limits = robot.full_limits
    joints = {}
    for j, name in enumerate(limits.names):
        joints[name] = {
            "position": [float(limits.lower[j]), float(limits.upper[j])],
            "velocity": float(limits.velocity[j]),
            "torque": float(limits.torque[j]),
            "acceleration": _finite_or_none(limits.acceleration[j : j + 1])[0],
            "jerk": _finite_or_none(limits.jerk[j : j + 1])[0],
            "torque_rate": _finite_or_none(limits.torque_rate[j : j + 1])[0],
            "certified": [k for k in ("acceleration", "jerk", "torque_rate") if np.isfinite(getattr(limits, k)[j])],
        }
    keys = ("velocity_scale", "torque_scale", "acceleration_scale", "jerk_scale", "torque_rate_scale")
    segments = [
        {k: 1.0 if seg.limits is None else float(getattr(seg.limits, k)) for k in keys} for seg in task.task.path
    ]
    margins = {"velocity": task.time_law.velocity_margin, "torque": task.time_law.torque_margin}
    return {"joints": joints, "segments": segments, "margins": margins}
