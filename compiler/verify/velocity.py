"""Check: every joint velocity within its limit (the model's, scaled on the sample's segment) at every sample."""

from __future__ import annotations

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import LIMIT_TOLERANCE
from .worst import exceeds, worst_index

NAME = "velocity limits"


def check_velocity(ctx: CheckContext) -> CheckResult:
    """worst: the largest |q-dot| / limit (a ratio; 1 is the limit)."""
    tr, names = ctx.trajectory, ctx.robot.joint_names
    ratio = ctx.velocity_ratio
    k, j = worst_index(ratio)
    failures = []
    if exceeds(ratio[k, j], 1.0 + LIMIT_TOLERANCE):
        failures.append(
            Failure("velocity limit", tr.t[k], tr.s[k], names[j], abs(tr.qd[k, j]), ctx.velocity_limit[k, j], " rad/s")
        )
    where = Where(float(tr.t[k]), float(tr.s[k]), names[j])
    return CheckResult(NAME, float(ratio[k, j]), where, 1.0 + LIMIT_TOLERANCE, "", tuple(failures))
