"""The acceleration, jerk and torque-rate limits of the robot, and the certificate's reading of them.

The limits are the robot model's (tcmpc.model.robot.BUILTINS: the manufacturer's for the Panda, assumptions for
the LWR-IV; none for a URDF robot) after the task's `robot.limits` (its scales and `robot.limits.joints.<J>`
values), times the scale of the sample's path segment; not taken from the time law, and without the time law's
margins: the certificate checks the limits themselves. A joint with no such limit is not checked.

The rates are measured from the exported columns: the acceleration is the exported q-ddot itself, the jerk and
the torque rate the finite differences (x[k+1] - x[k]) / (t[k+1] - t[k]) of the exported q-ddot and torque. By the
mean value theorem a difference quotient of a law whose rate stays within a limit never exceeds that limit, so the
only slack sampling needs is round-off: RATE_ROUNDOFF relative to the larger of the two values over the interval.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import LIMIT_TOLERANCE
from .worst import exceeds, worst_index

#: Round-off of a difference of two exported doubles, relative to the larger of them (a few units of 2^-52).
RATE_ROUNDOFF = 8 * np.finfo(float).eps


class Rate(Enum):
    """A limited rate of change: the task's key, its scale's key, the exported column it is measured from and the
    order of the difference taken of it, and its unit."""

    ACCELERATION = ("acceleration", "acceleration_scale", "qdd", 0, " rad/s^2")
    JERK = ("jerk", "jerk_scale", "qdd", 1, " rad/s^3")
    TORQUE_RATE = ("torque_rate", "torque_rate_scale", "tau", 1, " Nm/s")

    @property
    def key(self) -> str:
        return self.value[0]

    @property
    def label(self) -> str:
        return self.key.replace("_", " ")


@dataclass(frozen=True)
class Measured:
    """A rate at every sample or interval: `value`, shape (m, nv), at times `t` and path parameters `s` (m,), with
    its limit there (inf where the robot has none) and the round-off slack on it, both shape (m, nv)."""

    value: np.ndarray
    t: np.ndarray
    s: np.ndarray
    limit: np.ndarray
    slack: np.ndarray


def set_limits(ctx: CheckContext, rate: Rate, segments: np.ndarray) -> np.ndarray:
    """The robot's limits of `rate` at samples on the given segments (-1: off the path), shape (n, nv); inf where
    neither the model nor the task gives one [rad or m per s^2 or s^3, Nm/s or N/s]."""
    key, scale_key = rate.value[0], rate.value[1]
    own = np.asarray(getattr(ctx.robot.full_limits, key), dtype=float)
    path = ctx.task.task.path
    scale = np.array([1.0 if seg.limits is None else getattr(seg.limits, scale_key) for seg in path] + [1.0])
    return own[None, :] * scale[np.asarray(segments, dtype=int)][:, None]


def measure(ctx: CheckContext, rate: Rate) -> Measured:
    """The rate at every sample (acceleration) or every interval between two samples (jerk, torque rate; placed at
    the interval's first sample, under the stricter limit of its two ends)."""
    tr = ctx.trajectory
    column = np.asarray(getattr(tr, rate.value[2]), dtype=float)
    limit = set_limits(ctx, rate, tr.segment)
    if rate.value[3] == 0:
        return Measured(column, tr.t, tr.s, limit, RATE_ROUNDOFF * np.abs(column))
    dt = np.diff(tr.t)
    step = dt > 0
    size = np.maximum(np.abs(column[1:]), np.abs(column[:-1]))[step]
    value = np.diff(column, axis=0)[step] / dt[step][:, None]
    return Measured(
        value,
        tr.t[:-1][step],
        tr.s[:-1][step],
        np.minimum(limit[1:], limit[:-1])[step],
        RATE_ROUNDOFF * size / dt[step][:, None],
    )


def check_rate(ctx: CheckContext, rate: Rate, name: str) -> CheckResult | None:
    """The check of one rate; None where the robot has no limit of it. worst: the largest |rate| / limit."""
    measured = measure(ctx, rate)
    if not np.isfinite(measured.limit).any() or len(measured.value) == 0:
        return None
    bounded = np.isfinite(measured.limit)
    excess = np.where(bounded, np.abs(measured.value) - measured.slack, 0.0)
    ratio = np.where(bounded, np.maximum(excess, 0.0) / np.where(bounded, measured.limit, 1.0), 0.0)
    ratio = np.where(np.isnan(measured.value), np.nan, ratio)
    k, j = worst_index(ratio)
    names = ctx.robot.joint_names
    failures = []
    if exceeds(ratio[k, j], 1.0 + LIMIT_TOLERANCE):
        failures.append(
            Failure(
                f"{rate.label} limit",
                measured.t[k],
                measured.s[k],
                names[j],
                abs(measured.value[k, j]),
                measured.limit[k, j],
                rate.value[4],
            )
        )
    where = Where(float(measured.t[k]), float(measured.s[k]), names[j])
    return CheckResult(name, float(ratio[k, j]), where, 1.0 + LIMIT_TOLERANCE, "", tuple(failures))
