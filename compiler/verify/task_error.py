"""Check: the tool tip (forward kinematics of q) is on the reference path at every sample on the path: the desired
path y_d(s), moved into a compliant surface as deep as it returns f_d (f_d / k_s at a steady force), or off it
where the path nears it at zero force (`contact.reference_offset`)."""

from __future__ import annotations

import numpy as np

from .contact import Shares, reference_offset
from .context import CheckContext
from .rates import Rate, set_limits
from .result import CheckResult, Failure, Where
from .tolerances import TASK_ERROR_TOLERANCE
from .worst import exceeds, worst_index

NAME = "task error at every sample"


def margin_shares(ctx: CheckContext) -> Shares:
    """The share of the acceleration, jerk (active joints) and torque-rate limits the task's time law leaves at a
    sample: its `velocity_margin` of the first two, `torque_margin` of the last (inf where unlimited)."""
    law = ctx.task.time_law
    active = ctx.robot.active_index

    def share(rate: Rate, segment: int, margin: float) -> np.ndarray:
        limit = set_limits(ctx, rate, np.array([segment]))[0]
        out: np.ndarray = np.where(np.isfinite(limit), limit * margin, np.inf)
        return out

    def at(k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        segment = int(ctx.trajectory.segment[k])
        return (
            share(Rate.ACCELERATION, segment, law.velocity_margin)[active],
            share(Rate.JERK, segment, law.velocity_margin)[active],
            share(Rate.TORQUE_RATE, segment, law.torque_margin),
        )

    return at


def check_task_error(ctx: CheckContext) -> CheckResult:
    """worst: the largest |k(q) - (y_d(s) + p n_in)| [m], p the surface's depth that returns f_d (samples of the
    approach and retract moves, off the path, count 0)."""
    tr = ctx.trajectory
    on_path = tr.segment >= 0
    path = ctx.path(tr.s)
    reference = path + reference_offset(ctx.task, ctx.robot, tr, path, margin_shares(ctx))
    error = np.where(on_path, np.linalg.norm(ctx.tip - reference, axis=1), 0.0)
    (k,) = worst_index(error)
    failures = []
    if exceeds(error[k], TASK_ERROR_TOLERANCE):
        failures.append(
            Failure("task error |k(q) - y_d(s)|", tr.t[k], tr.s[k], "tip", error[k], TASK_ERROR_TOLERANCE, " m")
        )
    where = Where(float(tr.t[k]), float(tr.s[k]), "tip")
    return CheckResult(NAME, float(error[k]), where, TASK_ERROR_TOLERANCE, " m", tuple(failures))
