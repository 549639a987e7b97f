"""The certificate: an independent re-check of a sampled trajectory against every requirement of its task.

It shares nothing with the planner but the robot model and the task's own geometry (path, forces, scene): torques
are recomputed by inverse dynamics with the contact force, the tip by forward kinematics, clearances by
python-fcl (not the planner's coal checker), each at every sample. Each requirement is one check of CHECKS, a
function of the shared CheckContext returning a CheckResult; the certificate collects their failures and the
figures that go into plan.json. A failure names the requirement, the time and s, the joint or the obstacle, and by
how much.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory

from .acceleration import check_acceleration
from .clearance import NAME as CLEARANCE
from .clearance import Clearance, check_clearance
from .closure import NAME as CLOSURE
from .closure import check_closure
from .contact_depth import check_contact_depth
from .context import CheckContext, check_context
from .continuity import check_continuity
from .frozen_joints import check_frozen_joints
from .jerk import check_jerk
from .joint_limits import check_joint_limits
from .rest import check_rest
from .result import CertificateUnsupported, CheckResult, Failure
from .task_error import NAME as TASK_ERROR
from .task_error import check_task_error
from .tilt_bound import check_tilt_bound, largest_tilts
from .tolerances import CLOSURE_TOLERANCE, TASK_ERROR_TOLERANCE
from .torque import check_torque
from .torque_consistency import check_torque_consistency
from .torque_rate import check_torque_rate
from .transition_force import check_transition_force
from .velocity import check_velocity

__all__ = [
    "CHECKS",
    "CLOSURE_TOLERANCE",
    "Certificate",
    "CertificateUnsupported",
    "CheckResult",
    "Extreme",
    "Failure",
    "TASK_ERROR_TOLERANCE",
    "certify",
    "run_checks",
]

Check = Callable[[CheckContext], "CheckResult | None"]

#: The checks, in the order of plan.json's list (a check returns None where it does not apply to the task).
CHECKS: tuple[Check, ...] = (
    check_joint_limits,
    check_frozen_joints,
    check_velocity,
    check_torque,
    check_acceleration,
    check_jerk,
    check_torque_rate,
    check_torque_consistency,
    check_task_error,
    check_clearance,
    check_contact_depth,
    check_tilt_bound,
    check_rest,
    check_transition_force,
    check_closure,
    check_continuity,
)


@dataclass(frozen=True)
class Extreme:
    """The worst value of a figure and where it occurs."""

    value: float
    time: float
    s: float
    subject: str = ""

    def as_dict(self) -> dict:
        out = {"value": float(self.value), "time": float(self.time), "s": float(self.s)}
        if self.subject:
            out["subject"] = self.subject
        return out


@dataclass(frozen=True)
class Certificate:
    """The outcome of the re-check: passed, the failures, and the figures."""

    failures: tuple[Failure, ...]
    duration: float
    task_error_max: Extreme
    clearance_min: Extreme
    torque_ratio_max: dict
    velocity_ratio_max: dict
    closure: float | None = None
    checks: tuple[str, ...] = field(default=())
    tool_tilt_max: tuple[dict, ...] = field(default=())
    results: tuple[CheckResult, ...] = field(default=(), compare=False)

    @property
    def passed(self) -> bool:
        return not self.failures

    def as_dict(self) -> dict:
        out = {
            "passed": self.passed,
            "duration": self.duration,
            "task_error_max": self.task_error_max.as_dict(),
            "clearance_min": self.clearance_min.as_dict(),
            "torque_ratio_max": {k: v.as_dict() for k, v in self.torque_ratio_max.items()},
            "velocity_ratio_max": {k: v.as_dict() for k, v in self.velocity_ratio_max.items()},
            "checks": list(self.checks),
            "failures": [f.message for f in self.failures],
        }
        if self.closure is not None:
            out["closure"] = self.closure
        if self.tool_tilt_max:
            out["tool_tilt_max"] = [dict(d) for d in self.tool_tilt_max]
        return out


def run_checks(ctx: CheckContext, checks: tuple[Check, ...] = CHECKS) -> tuple[CheckResult, ...]:
    """The results of the checks that apply to the context's task, in order."""
    return tuple(r for r in (check(ctx) for check in checks) if r is not None)


def _per_joint(ctx: CheckContext, ratio: np.ndarray) -> dict[str, Extreme]:
    tr = ctx.trajectory
    out = {}
    for j, name in enumerate(ctx.robot.joint_names):
        k = int(np.argmax(ratio[:, j]))
        out[name] = Extreme(float(ratio[k, j]), float(tr.t[k]), float(tr.s[k]))
    return out


def certify(cell: Workcell, trajectory: Trajectory) -> Certificate:
    """Re-check every requirement of the task at every sample of the trajectory."""
    ctx = check_context(cell, trajectory)
    results = run_checks(ctx)
    by_check = {r.name: r for r in results}
    task_error, clearance, closure = by_check[TASK_ERROR], by_check[CLEARANCE], by_check.get(CLOSURE)
    return Certificate(
        tuple(f for r in results for f in r.failures),
        trajectory.duration,
        Extreme(task_error.worst, task_error.where.time, task_error.where.s),
        Extreme(clearance.worst, clearance.where.time, clearance.where.s, clearance.where.subject),
        _per_joint(ctx, ctx.torque_ratio),
        _per_joint(ctx, ctx.velocity_ratio),
        closure.worst if closure is not None else None,
        tuple(r.name for r in results),
        tuple(largest_tilts(ctx)),
        results,
    )


def _Clearance(cell: Workcell) -> Clearance:
    """The python-fcl clearance of a workcell's robot and scene (the planner's tests check its paths with it)."""
    return Clearance(cell.robot, cell.scene, cell.task)
