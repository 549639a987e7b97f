"""Check: every joint within its position limits at every sample."""

from __future__ import annotations

import numpy as np

from .context import CheckContext
from .limits import limits_on_segment
from .result import CheckResult, Failure, Where
from .tolerances import LIMIT_TOLERANCE
from .worst import worst_index

NAME = "joint position limits"


def check_joint_limits(ctx: CheckContext) -> CheckResult:
    """worst: the largest excess of q beyond a position limit [rad] (negative: the smallest distance to one)."""
    tr, names = ctx.trajectory, ctx.robot.joint_names
    limits = limits_on_segment(ctx.task, ctx.robot, -1)
    lower, upper = limits.lower, limits.upper
    below, above = ~(tr.q >= lower - LIMIT_TOLERANCE), tr.q > upper + LIMIT_TOLERANCE
    failures = []
    for k, j in np.argwhere(below | above)[:1]:
        limit = lower[j] if below[k, j] else upper[j]
        failures.append(Failure("joint limit", tr.t[k], tr.s[k], names[j], tr.q[k, j], limit, " rad"))
    excess = np.maximum(lower - tr.q, tr.q - upper)
    k, j = worst_index(excess)
    where = Where(float(tr.t[k]), float(tr.s[k]), names[j])
    return CheckResult(NAME, float(excess[k, j]), where, LIMIT_TOLERANCE, " rad", tuple(failures))
