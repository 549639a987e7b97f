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
from .contact import pressing_in_place
from .contact_depth import NAME as CONTACT_DEPTH
from .contact_depth import check_contact_depth
from .context import CheckContext, check_context
from .continuity import check_continuity
from .frozen_joints import check_frozen_joints
from .jerk import check_jerk
from .joint_limits import check_joint_limits
from .rest import check_rest
from .rests import Rest, rests_inside
from .result import CertificateUnsupported, CheckResult, Failure
from .separation import NAME as SEPARATION
from .separation import check_separation
from .task_error import NAME as TASK_ERROR
from .task_error import check_task_error
from .tilt_bound import check_tilt_bound, largest_tilts
from .tolerances import CLOSURE_TOLERANCE, TASK_ERROR_TOLERANCE
from .tool_speed import check_tool_speed
from .tool_tilt import tool_tilt
from .torque import check_torque
from .torque_consistency import check_torque_consistency
from .torque_rate import NAME as TORQUE_RATE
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
    check_tool_speed,
    check_clearance,
    check_separation,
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
    #: Per segment with a tool-axis bound or a contact, the tool axis's largest tilt from its direction [deg].
    tool_tilt_by_segment: tuple[dict, ...] = field(default=())
    results: tuple[CheckResult, ...] = field(default=(), compare=False)
    #: Per obstacle, the smallest margin above the clearance required [m] and the robot body nearest it.
    clearance_by_obstacle: dict[str, Extreme] = field(default_factory=dict)
    #: The largest |torque rate| / limit over the joints the task limits it on (None where it limits none).
    torque_rate_ratio_max: Extreme | None = None
    #: The tool's largest tilt from its contact surface's inward normal on contact segments [rad] (None: no contact).
    tool_tilt_max: Extreme | None = None
    #: The tool's deepest reach into its contact surface's obstacle beyond the pressed-in surface [m] (None: no
    #: contact or no tool body).
    contact_depth_max: Extreme | None = None
    #: The rests inside the trajectory (between its first and last samples), from the joint velocities.
    rests: tuple[Rest, ...] = ()
    #: Per person: the smallest distance to the robot [m], the smallest margin d - S_p [m] and where it is.
    people: dict[str, dict] = field(default_factory=dict)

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
        out["clearance_by_obstacle"] = {k: v.as_dict() for k, v in self.clearance_by_obstacle.items()}
        out["torque_rate_ratio_max"] = (
            None if self.torque_rate_ratio_max is None else self.torque_rate_ratio_max.as_dict()
        )
        out["tool_tilt_max"] = None if self.tool_tilt_max is None else self.tool_tilt_max.as_dict()
        out["contact_depth_max"] = None if self.contact_depth_max is None else self.contact_depth_max.as_dict()
        out["rests"] = [r.as_dict() for r in self.rests]
        if self.people:
            out["people"] = self.people
        if self.tool_tilt_by_segment:
            out["tool_tilt_by_segment"] = [dict(d) for d in self.tool_tilt_by_segment]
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


def _largest(result: CheckResult | None) -> Extreme | None:
    return None if result is None else Extreme(result.worst, result.where.time, result.where.s, result.where.subject)


def _largest_tilt(ctx: CheckContext) -> Extreme | None:
    tilt = tool_tilt(ctx.robot, ctx.scene, ctx.task, ctx.trajectory)
    if np.all(np.isnan(tilt)):
        return None
    k = int(np.nanargmax(tilt))
    tr = ctx.trajectory
    return Extreme(float(tilt[k]), float(tr.t[k]), float(tr.s[k]), ctx.task.task.path[int(tr.segment[k])].contact or "")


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
        {name: Extreme(value, where.time, where.s, where.subject) for name, value, where in clearance.by_subject},
        _largest(by_check.get(TORQUE_RATE)),
        _largest_tilt(ctx),
        _largest(by_check.get(CONTACT_DEPTH)),
        rests_inside(trajectory, pressing_in_place(ctx.robot, trajectory)),
        dict(by_check[SEPARATION].details) if SEPARATION in by_check else {},
    )


def _Clearance(cell: Workcell) -> Clearance:
    """The python-fcl clearance of a workcell's robot and scene (the planner's tests check its paths with it)."""
    return Clearance(cell.robot, cell.scene, cell.task)
