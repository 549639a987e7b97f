"""Check: the frozen joints hold their value exactly at every sample."""

from __future__ import annotations

import numpy as np

from .context import CheckContext
from .result import CheckResult, Failure, Where

NAME = "frozen joints held"


def check_frozen_joints(ctx: CheckContext) -> CheckResult:
    """worst: the largest |q - q_frozen| of a frozen joint [rad] (0 on a robot without frozen joints)."""
    tr, robot = ctx.trajectory, ctx.robot
    names = robot.joint_names
    frozen = np.setdiff1d(np.arange(len(names)), robot.active_index)
    if not len(frozen):
        return CheckResult(NAME, 0.0, Where(0.0, 0.0), 0.0, " rad")
    held = robot.frozen_q[frozen]
    moved = tr.q[:, frozen] != held
    failures = []
    if np.any(moved):
        k, j = np.argwhere(moved)[0]
        failures.append(
            Failure("frozen joint moves", tr.t[k], tr.s[k], names[frozen[j]], tr.q[k, frozen[j]], held[j], " rad")
        )
    gap = np.abs(tr.q[:, frozen] - held)
    gap = np.where(np.isnan(gap), np.inf, gap)
    k, j = np.unravel_index(int(np.argmax(gap)), gap.shape)
    where = Where(float(tr.t[k]), float(tr.s[k]), names[frozen[j]])
    return CheckResult(NAME, float(gap[k, j]), where, 0.0, " rad", tuple(failures))
