"""Check: the robot is at rest at the start, at the end and at every stop between subproblems (at a stop where a
force is built up or released, it stands still on the path while its reference moves into the compliant surface)."""

from __future__ import annotations

import math

import numpy as np

from .contact import pressing_in_place
from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import REST_VELOCITY
from .worst import exceeds

NAME = "rest at the ends and at every stop"


def check_rest(ctx: CheckContext) -> CheckResult:
    """worst: the largest |q-dot| at the start and the end [rad/s]; a stop with no sample at rest on it fails with
    an infinite worst value."""
    tr, names = ctx.trajectory, ctx.robot.joint_names
    n = len(tr)
    failures = []
    worst, where = -math.inf, Where(0.0, 0.0)
    for k, what in ((0, "start"), (n - 1, "end")):
        speed = np.abs(tr.qd[k])
        j = int(np.argmax(np.where(np.isnan(speed), np.inf, speed)))
        if exceeds(speed[j], REST_VELOCITY):
            failures.append(
                Failure(f"rest at the {what}", tr.t[k], tr.s[k], names[j], abs(tr.qd[k, j]), REST_VELOCITY, " rad/s")
            )
        if not speed[j] <= worst:
            worst, where = float(speed[j]), Where(float(tr.t[k]), float(tr.s[k]), names[j])
    # Building up or releasing a force at a stop moves the reference into the compliant surface: at rest on the path.
    still = (np.abs(tr.qd).max(axis=1) <= REST_VELOCITY) | pressing_in_place(ctx.robot, tr)
    for sub in ctx.subproblems[:-1]:
        at = np.flatnonzero(np.isclose(tr.s, sub.s_end, atol=1e-9, rtol=0.0) & still)
        if not len(at):
            failures.append(Failure("rest at a stop", 0.0, sub.s_end, "robot", math.nan, 0.0))
            worst, where = math.inf, Where(math.nan, sub.s_end, "robot")
    return CheckResult(NAME, worst, where, REST_VELOCITY, " rad/s", tuple(failures))
