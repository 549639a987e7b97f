"""Check: the exported torques are the inverse dynamics of the exported q, q-dot, q-ddot and contact force."""

from __future__ import annotations

import numpy as np

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import TORQUE_CONSISTENCY
from .worst import exceeds, worst_index

NAME = "exported torques equal inverse dynamics"


def check_torque_consistency(ctx: CheckContext) -> CheckResult:
    """worst: the largest |exported - recomputed| torque [Nm]."""
    tr, names = ctx.trajectory, ctx.robot.joint_names
    mismatch = np.abs(ctx.torque - tr.tau)
    k, j = worst_index(mismatch)
    failures = []
    if exceeds(mismatch[k, j], TORQUE_CONSISTENCY):
        failures.append(
            Failure(
                "exported torque differs from inverse dynamics",
                tr.t[k],
                tr.s[k],
                names[j],
                float(tr.tau[k, j]),
                float(ctx.torque[k, j]),
                " Nm",
            )
        )
    where = Where(float(tr.t[k]), float(tr.s[k]), names[j])
    return CheckResult(NAME, float(mismatch[k, j]), where, TORQUE_CONSISTENCY, " Nm", tuple(failures))
