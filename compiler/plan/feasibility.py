"""Quick necessary conditions checked before a tree is grown: can the robot hold the task's forces at all?

Standing still on the path at s needs |g(q) + J^T(q) f_d(s)| <= tau_M for some configuration q on the leaf of s.
Where a segment presses a force (or lowers its torque limits), inverse kinematics from seeded random starts gives
configurations on the leaf of its hardest points; if none of them can hold the force, no trajectory can pass
there slowly, and none fast either. The planner then reports the joint and the segment at once instead of
growing a tree that cannot get through.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.constants import IK_TOLERANCE
from tcmpc.model.ik import random_configurations, solve_position_ik
from tcmpc.model.kinematics import Kinematics

from .problem import Problem

#: IK starts tried per point.
TRIES = 24


@dataclass(frozen=True)
class HoldingInfeasible:
    """No configuration found at s can hold the force: the joint closest to making it and by how much."""

    segment: int
    s: float
    joint: str
    torque: float
    limit: float

    @property
    def message(self) -> str:
        return (
            f"infeasible: holding the task at s = {self.s:.4f} m (segment {self.segment + 1}) needs "
            f"{self.torque:.1f} Nm on {self.joint}, above its limit {self.limit:.1f} Nm, in every posture tried "
            f"(|g + J^T f_d| over {TRIES} inverse-kinematics solutions)"
        )


def _points(problem: Problem) -> list[int]:
    """Grid indices to check: on each segment with a force or lowered torque limits, its hardest point and middle."""
    out: list[int] = []
    nominal = problem.robot.full_limits.torque
    for segment in np.unique(problem.segment):
        idx = np.flatnonzero(problem.segment == segment)
        force = np.linalg.norm(problem.force[idx], axis=1)
        lowered = np.any(problem.torque_limit[idx] < nominal)
        if force.max() > 0 or lowered:
            out += sorted({int(idx[np.argmax(force)]), int(idx[len(idx) // 2])})
    return out


def check_holding(problem: Problem, rng: np.random.Generator) -> HoldingInfeasible | None:
    """None if some configuration can hold the task at each hard point, else what blocks it."""
    robot = problem.robot
    kin = Kinematics(robot)
    data = robot.model.createData()
    for g in _points(problem):
        limit = problem.torque_limit[g]
        best_ratio, best = np.inf, None
        for guess in np.vstack([problem.q_start, random_configurations(robot, rng, TRIES - 1)]):
            q, error = solve_position_ik(robot, problem.y[g], guess, data)
            if error > IK_TOLERANCE:
                continue
            tau = kin.holding_torques(q, problem.force[g])
            ratio = np.abs(tau) / limit
            if ratio.max() <= 1.0:
                best = None
                break
            if ratio.max() < best_ratio:
                j = int(np.argmax(ratio))
                best_ratio, best = ratio.max(), (j, abs(tau[j]), limit[j])
        else:
            if best is not None:
                j, torque, lim = best
                return HoldingInfeasible(
                    int(problem.segment[g]), float(problem.grid[g]), robot.joint_names[j], float(torque), float(lim)
                )
    return None
