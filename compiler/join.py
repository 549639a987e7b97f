"""The join stage: the time law's parts, in order, become one trajectory sampled on one period.

Every part starts where the one before it ends, both at rest on the same sample, so the repeated sample is dropped;
times run from 0 in whole periods, each sample keeps the index of its part (`phase`), and the tool tip is the
forward kinematics of the joined configurations.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from tcmpc.model.robot import Robot
from tcmpc.timelaw.law import TimedTask
from tcmpc.trajectory import Trajectory, TrajectoryPart

#: The part's columns that are copied into the trajectory as they are (time, phase and tip are the join's own).
_COLUMNS = ("s", "q", "qd", "qdd", "tau", "tip_d", "force", "segment", "rest")


def join(timed: TimedTask, robot: Robot) -> Trajectory:
    """The trajectory of a timed task: its parts joined on its output period, the tip from the robot's model."""
    q = _joined_q(timed.parts)
    return join_parts(timed.parts, robot.joint_names, timed.rate, tip_positions(robot, q))


def _joined_q(parts: Sequence[TrajectoryPart]) -> np.ndarray:
    return np.concatenate([p.q if i == 0 else p.q[1:] for i, p in enumerate(parts)])


def tip_positions(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The tool tip in the world frame [m] at every full-model configuration q (shape (n, joints)): shape (n, 3)."""
    model = robot.full_model
    data = model.createData()
    tip = np.empty((len(q), 3))
    for k, qf in enumerate(q):
        pin.forwardKinematics(model, data, qf)
        tip[k] = pin.updateFramePlacement(model, data, robot.full_tip_frame).translation
    return tip


def join_parts(
    parts: Sequence[TrajectoryPart], joint_names: tuple[str, ...], rate: float, tip: np.ndarray
) -> Trajectory:
    """Concatenate parts sampled on the same period 1/rate [s]; each part's first sample repeats the previous
    part's last (both at rest), so it is dropped. `tip` [m] is given for the joined samples, shape (n, 3)."""
    period = 1.0 / rate
    columns: dict[str, list[np.ndarray]] = {k: [] for k in _COLUMNS}
    times, phase = [], []
    offset = 0
    for index, part in enumerate(parts):
        start = 0 if index == 0 else 1
        n = len(part.t)
        steps = np.arange(start, n) + offset
        times.append(steps * period)
        phase.append(np.full(n - start, index))
        for k in _COLUMNS:
            columns[k].append(getattr(part, k)[start:])
        offset += n - 1
    arrays = {k: np.concatenate(v) for k, v in columns.items()}
    return Trajectory(
        joint_names,
        rate,
        np.concatenate(times),
        arrays["s"],
        arrays["q"],
        arrays["qd"],
        arrays["qdd"],
        arrays["tau"],
        tip,
        arrays["tip_d"],
        arrays["force"],
        arrays["segment"].astype(int),
        np.concatenate(phase),
        tuple(p.label for p in parts),
        arrays["rest"].astype(bool),
    )
