"""Whether the segments' speed targets can be held: before the law, where holding a target exactly exceeds a
limit; after it, whether the sampled law holds each within `speed.HOLD_BAND` over `speed.HELD_FRACTION` of its
segment. Either failure names the segment, s and the limit that stops it (`SpeedTargetUnreachable`, exit 3).
"""

from __future__ import annotations

import numpy as np

from tcmpc.model.limits import PathLimits
from tcmpc.model.robot import Robot
from tcmpc.task import model as tm
from tcmpc.trajectory import TrajectoryPart

from .coefficients import PathDynamics
from .reference import TimeLawInfeasible
from .speed import HELD_FRACTION, HOLD_BAND, binding_limit, held_targets, speed_limits, tip_speeds

#: Below this tip speed per unit of lambda-dot [m/rad] a joint path moves in the null space: the tip stands still
#: (lambda is the joint-space arc length, |q'| = 1), and no target applies there.
SELF_MOTION_GAIN = 1e-6


class SpeedTargetUnreachable(TimeLawInfeasible):
    """A segment's speed target cannot be held within the limits: where [m] and which limit stops it."""

    def __init__(self, message: str, *, segment: int, s: float, limit: str) -> None:
        self.segment = segment
        self.limit = limit
        super().__init__(message, s=s)


def check_target_profile(
    task: tm.Task,
    robot: Robot,
    limits: PathLimits,
    dynamics: PathDynamics,
    segments: np.ndarray,
    s: np.ndarray,
    q: np.ndarray,
) -> None:
    """Raise where holding a segment's target exactly (the tip at the target speed, lambda-dot = target / |J q'|)
    would exceed a velocity or torque limit as the time law bounds them, at the grid points of one joint path
    (`dynamics`, on segments `segments` at s [m], active-joint q).

    Raises:
        SpeedTargetUnreachable: the first such grid point, with the limit it exceeds.
    """
    for k, target in speed_limits(task).targets:
        on = np.flatnonzero(segments == k)
        if len(on) < 2:
            continue
        gain = tip_speeds(robot, robot.q_full(q[on]), robot.v_full(dynamics.q_prime[on]))
        if np.all(gain <= SELF_MOTION_GAIN):
            continue  # a motion in the null space: the tip stands still, there is no speed to hold
        x = (target / np.maximum(gain, SELF_MOTION_GAIN)) ** 2
        u = 0.5 * np.gradient(x, dynamics.lam[on])
        tau = dynamics.A[on] * u[:, None] + dynamics.B[on] * x[:, None] + dynamics.C[on]
        torque_ratio = np.abs(tau) / dynamics.tau_max[on]
        velocity, _ = limits.along(segments[on])
        velocity_ratio = np.abs(dynamics.q_prime[on]) * np.sqrt(x)[:, None] / limits.time_law_velocity(velocity)
        worst = np.maximum(torque_ratio.max(axis=1), velocity_ratio.max(axis=1))
        over = np.flatnonzero((worst > 1.0) & (gain > SELF_MOTION_GAIN))
        if len(over):
            i = int(over[0])
            name, _ = binding_limit(velocity_ratio[i], torque_ratio[i], robot.joint_names, robot.active_index)
            where = float(s[on[i]])
            raise SpeedTargetUnreachable(
                f"speed target {target:.2f} m/s cannot be held on segment {k + 1} at s = {where:.2f} m: {name} "
                f"(lower the target or raise the segment's limits)",
                segment=k,
                s=where,
                limit=name,
            )


def check_targets_held(task: tm.Task, robot: Robot, limits: PathLimits, parts: tuple[TrajectoryPart, ...]) -> None:
    """Raise where the sampled law holds a target over less than HELD_FRACTION of its segment, naming the stretch
    where it falls short the most and the limit closest to binding there (the velocity and torque limits as the
    time law bounds them).

    Raises:
        SpeedTargetUnreachable: the first target held too little.
    """
    if not speed_limits(task).targets:
        return
    first = [0 if i == 0 else 1 for i in range(len(parts))]
    s, segment, q, qd, tau = (
        np.concatenate([getattr(p, name)[k:] for p, k in zip(parts, first)])
        for name in ("s", "segment", "q", "qd", "tau")
    )
    for held in held_targets(task, robot, s, segment, q, qd):
        if held.fraction >= HELD_FRACTION:
            continue
        a, b = held.short_rows
        velocity, torque = limits.along(segment[a : b + 1])
        velocity_ratio = np.abs(qd[a : b + 1][:, robot.active_index]) / limits.time_law_velocity(velocity)
        torque_ratio = np.abs(tau[a : b + 1]) / limits.time_law_torque(torque)
        k = int(np.argmax(np.maximum(velocity_ratio.max(axis=1), torque_ratio.max(axis=1))))
        name, ratio = binding_limit(velocity_ratio[k], torque_ratio[k], robot.joint_names, robot.active_index)
        speed = float(tip_speeds(robot, q[a + k : a + k + 1], qd[a + k : a + k + 1])[0])
        raise SpeedTargetUnreachable(
            f"speed target {held.target:.2f} m/s cannot be held on segment {held.segment + 1}: held within "
            f"{100 * HOLD_BAND:g} % over {100 * held.fraction:.0f} % of its length (at least "
            f"{100 * HELD_FRACTION:g} %); from s = {s[a]:.2f} to {s[b]:.2f} m it is not, at s = {s[a + k]:.2f} m "
            f"{speed:.3f} m/s with {name} at {100 * ratio:.0f} % of the time law's limit (lower the target, lengthen "
            f"the segment or the free segments around it, or raise the limits)",
            segment=held.segment,
            s=float(s[a + k]),
            limit=name,
        )
