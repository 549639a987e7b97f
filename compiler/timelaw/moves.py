"""Jerk-limited rest-to-rest joint moves with Ruckig: the approach to q_init and the retract to a home pose.

Ruckig computes a time-optimal, jerk-limited, time-synchronised move under the joint velocity limits and the move's
acceleration and jerk limits (the community version, offline: never its intermediate waypoints, which need a
network service); at the output samples the move then holds the acceleration limits exactly and the jerk limits
(a difference quotient of a law within a bound is within it). Ruckig knows nothing of torques or obstacles, so the
move is sampled and checked afterwards: collisions at every sample, the torques by inverse dynamics, and their
rates between samples against the torque-rate limits (where they exceed them, the move's jerk and acceleration
limits are lowered by the excess and Ruckig runs again), and the speeds towards the people against their
separation bounds at the move's own times (where one is over, the whole move is slowed down in time by the
excess and run again).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from ruckig import InputParameter, Result, Ruckig
from ruckig import Trajectory as RuckigTrajectory

from tcmpc.constants import DEG
from tcmpc.task import model as tm
from tcmpc.trajectory import TrajectoryPart

from .reference import TimeLawInfeasible
from .sampling import periods
from .separation import RATIO_CAP, separation_ratios

#: Where a move's torques change faster than a torque-rate limit between two samples, its jerk limits are lowered
#: by the excess (times this safety factor) and its acceleration limits by the square root of that, at most this
#: many times.
RATE_TRIES, RATE_SAFETY = 8, 0.97
#: Where a move goes faster towards a person than its separation allows (`separation.separation_ratios`, at the
#: move's own times), it is slowed down in time by the excess (times RATE_SAFETY) and run again, at most this many
#: times.
SEPARATION_TRIES = 4


def _ruckig_move(
    q_from: np.ndarray,
    q_to: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    jerk: np.ndarray,
    period: float,
    label: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ruckig's move sampled every `period` [s] to a whole period: times [s], q [rad], q-dot, q-ddot (nq columns).

    Raises:
        TimeLawInfeasible: Ruckig fails.
    """
    n = len(q_from)
    otg = Ruckig(n)
    inp = InputParameter(n)
    inp.current_position = list(map(float, q_from))
    inp.current_velocity = [0.0] * n
    inp.current_acceleration = [0.0] * n
    inp.target_position = list(map(float, q_to))
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = list(map(float, velocity))
    inp.max_acceleration = list(map(float, acceleration))
    inp.max_jerk = list(map(float, jerk))
    trajectory = RuckigTrajectory(n)
    try:
        result = otg.calculate(inp, trajectory)
    except ValueError as error:  # a code the binding's Result does not name (e.g. a duration out of its range)
        raise TimeLawInfeasible(f"the {label} move could not be computed (Ruckig: {error})") from None
    if result not in (Result.Working, Result.Finished):
        raise TimeLawInfeasible(f"the {label} move could not be computed (Ruckig: {result})")
    duration = float(trajectory.duration)
    steps = max(1, periods(duration, period))
    times = np.arange(steps + 1) * period
    q = np.empty((steps + 1, n))
    qd = np.empty((steps + 1, n))
    qdd = np.empty((steps + 1, n))
    for k, t in enumerate(times):
        p, v, a = trajectory.at_time(min(float(t), duration))
        q[k], qd[k], qdd[k] = p, v, a
    q[-1], qd[-1], qdd[-1] = q_to, 0.0, 0.0
    return times, q, qd, qdd


def _rate_limited_move(
    robot, q_from: np.ndarray, q_to: np.ndarray, limits: tuple[np.ndarray, ...], period: float, label: str
) -> tuple[np.ndarray, ...]:
    """Ruckig's move under `limits` (velocity, acceleration, jerk, torque rate), its jerk and acceleration limits
    lowered until its torques change within the torque-rate limits: times [s], q [rad], q-dot, q-ddot (active
    joints), and the full model's q, v, a and torques.

    Raises:
        TimeLawInfeasible: Ruckig fails, or the torques still change too fast after RATE_TRIES.
    """
    velocity, acceleration, jerk, torque_rate = limits
    model, fdata = robot.full_model, robot.full_model.createData()
    for _ in range(RATE_TRIES):
        times, q, qd, qdd = _ruckig_move(q_from, q_to, velocity, acceleration, jerk, period, label)
        qf, vf, af = robot.q_full(q), robot.v_full(qd), robot.v_full(qdd)
        tau = np.array([pin.rnea(model, fdata, qf[k], vf[k], af[k]) for k in range(len(times))])
        ratio = float(np.max(np.abs(np.diff(tau, axis=0)) / period / torque_rate))
        if ratio <= 1.0:
            return times, q, qf, vf, af, tau
        jerk, acceleration = jerk * RATE_SAFETY / ratio, acceleration * np.sqrt(RATE_SAFETY / ratio)
    raise TimeLawInfeasible(
        f"the {label} move changes its torques {ratio:.3g} times faster than the torque-rate limits allow; "
        f"lower task.{label}.acceleration or .jerk"
    )


def _move_part(cell, label: str, times: np.ndarray, arrays: tuple[np.ndarray, ...], s: float) -> TrajectoryPart:
    """The move's samples as a part at rest at its ends, at path position s [m] (full q, v, a and torques)."""
    qf, vf, af, tau = arrays
    n = len(times)
    rest = np.zeros(n, dtype=bool)
    rest[0] = rest[-1] = True
    position = np.tile(cell.path(s), (n, 1))
    return TrajectoryPart(
        label, times, np.full(n, s), qf, vf, af, tau, position, np.zeros((n, 3)), np.full(n, -1), rest
    )


def joint_move(
    cell,
    q_from: np.ndarray,
    q_to: np.ndarray,
    move: tm.Move,
    period: float,
    label: str,
    *,
    s: float,
    segment: int,
    t_offset: float = 0.0,
) -> TrajectoryPart:
    """A rest-to-rest move between two active-joint configurations [rad], sampled every `period` [s], starting at
    absolute time `t_offset` [s] (where the moving obstacles and people are then).

    Raises:
        TimeLawInfeasible: Ruckig fails, the move hits an obstacle, exceeds a torque limit, or cannot be slowed
            down to keep the people's separation.
    """
    robot = cell.robot
    # The move's own limits, never beyond the robot's, less the time law's margins (as `PathLimits.time_law_rates`).
    velocity = robot.limits.velocity * (1.0 - cell.task.time_law.velocity_margin)
    acceleration, jerk, torque_rate = cell.limits.with_margins(
        robot.limits.acceleration, robot.limits.jerk, robot.full_limits.torque_rate
    )
    acceleration = np.minimum(move.acceleration * DEG, acceleration)
    jerk = np.minimum(move.jerk * DEG, jerk)
    for _ in range(SEPARATION_TRIES):
        times, q, *arrays = _rate_limited_move(
            robot, q_from, q_to, (velocity, acceleration, jerk, torque_rate), period, label
        )
        part = _move_part(cell, label, times, tuple(arrays), s)
        ratio = float(np.max(separation_ratios(cell, part, t_offset)))
        if ratio <= 1.0:
            break
        if ratio >= RATIO_CAP:
            raise TimeLawInfeasible(
                f"the {label} move comes within a person's protective separation distance, where no speed is safe; "
                "choose another home configuration or move the person"
            )
        # The same move slowed down in time by 1 / c: every speed towards a person scales with c.
        c = RATE_SAFETY / ratio
        velocity, acceleration, jerk = velocity * c, acceleration * c**2, jerk * c**3
    else:
        raise TimeLawInfeasible(
            f"the {label} move still goes {ratio:.3g} times faster towards a person than its separation allows "
            f"after {SEPARATION_TRIES} slower tries; choose another home configuration or move the person"
        )
    data = robot.model.createData()
    for k in range(len(times)):
        hit = cell.world.first_collision(q[k], segment, t_offset + float(times[k]), data)
        if hit is not None:
            raise TimeLawInfeasible(
                f"the {label} move collides ({hit}) at t = {times[k]:.3f} s; choose another home configuration"
            )
    limit, tau = robot.full_limits.torque, part.tau
    over = np.abs(tau) > limit
    if over.any():
        k, j = np.argwhere(over)[0]
        raise TimeLawInfeasible(
            f"the {label} move needs {abs(tau[k, j]):.1f} Nm on {robot.joint_names[j]} (limit "
            f"{limit[j]:.1f} Nm); lower task.{label}.acceleration or .jerk",
            joint=robot.joint_names[j],
        )
    return part
