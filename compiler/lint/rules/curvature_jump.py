"""TC307 curvature-jump (a warning): the path's curvature jumps at a junction crossed at speed.

Where an arc meets a line tangentially, y_d'' jumps by the change of the curvature vector, so q-ddot jumps and the
torques step by about M(q) J+ (y_d''(s+) - y_d''(s-)) s-dot^2: no law bounds the torque rate there except by
slowing down until the step fits into one output period. The rule solves the inverse kinematics of the junction
(seeded from q_init) and reports the fastest crossing whose torque step over one period (1 / output.rate) stays
within the torque-rate limits the task sets (`robot.limits.joints.<J>.torque_rate`: the limits the certificate
checks; a built-in model's own figures are assumptions, see docs/task-format.md), when a speed bound on the two
segments (`speed.max` or `speed.target`) does not already keep the crossing slower. It is a warning: the plan is
still built (the time law does not slow down there by itself; the tool crosses at the speed the task's bounds
allow). Fix it with a `speed: {max: V}` on the segments around the junction, a spline between them, or a stop.

Warns (with `robot.limits.joints: {A2: {torque_rate: 1000}}`: a quarter circle of 0.25 m radius meeting a line,
crossed as fast as the limits allow):
    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}
    - line: {to: [0.70, 0.20, 0.50]}
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.ik import track_points

CODE = "TC307"
#: Curvature vector jumps smaller than this are round-off [1/m].
CURVATURE_TOLERANCE = 1e-6
_RESTARTS = 4


def _jump(context: LintContext, index: int) -> np.ndarray:
    """y_d''(s+) - y_d''(s-) at the junction after segment `index` [1/m]."""
    path = context.path
    assert path is not None
    before, after = path.segments[index], path.segments[index + 1]
    return after.evaluate(np.array([0.0]))[2][0] - before.evaluate(np.array([before.length]))[2][0]


def _crossing_bound(context: LintContext, index: int) -> float:
    """The fastest the task's speed bounds let the tool cross the junction after segment `index` [m/s]."""
    bounds = []
    for seg in context.task.task.path[index : index + 2]:
        if seg.speed is not None:
            bounds.append(seg.speed.target if seg.speed.target is not None else seg.speed.max)
    return min((b for b in bounds if b is not None), default=np.inf)


def set_torque_rates(context: LintContext) -> np.ndarray:
    """The torque-rate limits the task sets, per joint of the full model [Nm/s] (inf where it sets none)."""
    robot = context.robot
    assert robot is not None
    names = list(robot.joint_names)
    out = np.full(len(names), np.inf)
    for joint, given in context.task.robot.limits.joints.items():
        if given.torque_rate is not None and joint in names:
            out[names.index(joint)] = given.torque_rate
    return out


def allowed_speed(context: LintContext, q: np.ndarray, jump: np.ndarray) -> tuple[float, str]:
    """The fastest crossing [m/s] whose torque step M J+ jump s-dot^2 over one output period stays within every
    joint's torque-rate limit at the active-joint configuration q, and the joint that sets it."""
    robot = context.robot
    assert robot is not None
    model, data = robot.full_model, robot.full_model.createData()
    qf = robot.q_full(q)
    J = pin.computeFrameJacobian(model, data, qf, robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    active = robot.active_index
    qdd = np.zeros(model.nv)
    qdd[active] = np.linalg.pinv(J[:, active]) @ jump
    step = np.abs(pin.crba(model, data, qf) @ qdd)  # per (m/s)^2 [Nm s^2/m^2]
    allowed = np.sqrt(set_torque_rates(context) / context.task.output.rate / np.maximum(step, 1e-300))
    j = int(np.argmin(allowed))
    return float(allowed[j]), robot.joint_names[j]


def check(context: LintContext) -> Iterator[Finding]:
    robot, path = context.robot, context.path
    if robot is None or path is None or context.junctions is None:
        return
    if not np.isfinite(set_torque_rates(context)).any():
        return
    crossed = [j for j in context.junctions if not j.stop and not j.corner]
    jumps = [(j, _jump(context, j.index)) for j in crossed]
    jumps = [(j, d) for j, d in jumps if np.linalg.norm(d) > CURVATURE_TOLERANCE]
    if not jumps:
        return
    solutions, _ = track_points(
        robot, np.array([j.point for j, _ in jumps]), context.q_init, np.random.default_rng(0), _RESTARTS
    )
    for (j, jump), q in zip(jumps, solutions):
        if q is None:
            continue  # TC303 reports an unreachable point
        speed, joint = allowed_speed(context, q, jump)
        if _crossing_bound(context, j.index) <= speed:
            continue
        yield Finding(
            CODE,
            ("task", "path", j.index + 1),
            f"the path's curvature jumps by {np.linalg.norm(jump):.3g} 1/m at the start of segment {j.index + 2} "
            f"(s = {j.s:.4f} m), crossed at speed: the torques step there by about M J+ dy'' s-dot^2, within "
            f"{joint}'s torque-rate limit over one period at {context.task.output.rate:g} Hz only below "
            f"{speed:.3g} m/s",
            f"add `speed: {{max: {speed:.2g}}}` to segments {j.index + 1} and {j.index + 2}, put a spline between "
            f"them, or add `stop: true` to segment {j.index + 1}",
        )
