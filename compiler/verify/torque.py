"""Check: every joint torque within its limit at every sample, the exported torque and the one recomputed by RNEA
with the contact force alike (the larger of the two counts)."""

from __future__ import annotations

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import LIMIT_TOLERANCE
from .worst import exceeds, worst_index

NAME = "torque limits (recomputed by RNEA with the contact force)"


def check_torque(ctx: CheckContext) -> CheckResult:
    """worst: the largest |torque| / limit (a ratio; 1 is the limit)."""
    tr, names = ctx.trajectory, ctx.robot.joint_names
    ratio = ctx.torque_ratio
    k, j = worst_index(ratio)
    failures = []
    if exceeds(ratio[k, j], 1.0 + LIMIT_TOLERANCE):
        value = max(abs(tr.tau[k, j]), abs(ctx.torque[k, j]))
        failures.append(Failure("torque limit", tr.t[k], tr.s[k], names[j], value, ctx.torque_limit[k, j], " Nm"))
    where = Where(float(tr.t[k]), float(tr.s[k]), names[j])
    return CheckResult(NAME, float(ratio[k, j]), where, 1.0 + LIMIT_TOLERANCE, "", tuple(failures))
