"""The checks every planned sample goes through: joint limits, collision along the motion, holding torque."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tcmpc.model.robot import Robot

from .budget import CHECK_EVERY, NEVER, Deadline
from .problem import Problem


@dataclass(frozen=True)
class Rejection:
    """Why an extension was discarded: cause ("collision", "joint limit", ...), what (pair, joint), where."""

    cause: str
    subject: str
    segment: int
    s: float
    detail: str = ""

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.cause, self.subject, self.segment)


def robot_reach(robot: Robot) -> float:
    """An upper bound of the distance from any joint axis to any point of the robot's bodies [m]."""
    model = robot.model
    length = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(2, model.njoints))
    tip = float(np.linalg.norm(model.frames[robot.tip_frame].placement.translation))
    return length + tip + 0.2


class SampleChecker:
    """Checks samples of one problem; keeps the Pinocchio data it needs, and the deadline every loop that checks a
    motion looks at (`deadline.check()` raises `TimeLimitReached` once it has passed)."""

    def __init__(self, problem: Problem, deadline: Deadline = NEVER) -> None:
        self.problem = problem
        self.deadline = deadline
        self.robot = problem.robot
        self.world = problem.world
        self.data = problem.robot.model.createData()
        self.lower = problem.robot.limits.lower
        self.upper = problem.robot.limits.upper
        self.names = problem.robot.limits.names
        self.reach = robot_reach(problem.robot)
        self.resolution = problem.world.resolution
        self.moving = problem.scene.moving
        self.max_obstacle_speed = max((o.max_speed(o.bounding_radius()) for o in problem.scene.obstacles), default=0.0)
        times = [t for o in problem.scene.obstacles for t in o.waypoint_times]
        self.motion_start, self.motion_end = (min(times), max(times)) if times else (0.0, 0.0)

    def joint_limit(self, q: np.ndarray, segment: int, s: float) -> Rejection | None:
        below, above = q < self.lower, q > self.upper
        if below.any() or above.any():
            k = int(np.argmax(below | above))
            return Rejection("joint limit", self.names[k], segment, s)
        return None

    def collision(
        self, q_from: np.ndarray, q_to: np.ndarray, t_from: float, t_to: float, segment: int, s: float
    ) -> Rejection | None:
        """Check the motion from q_from to q_to (linear in between) at times t_from..t_to; q_from is assumed free."""
        displacement = self.reach * float(np.abs(q_to - q_from).sum())
        if self.moving:
            # Obstacles only move between their first and last waypoints.
            moving = max(0.0, min(t_to, self.motion_end) - max(t_from, self.motion_start))
            displacement += self.max_obstacle_speed * moving
        n = max(1, int(math.ceil(displacement / self.resolution)))
        for i in range(1, n + 1):
            if i % CHECK_EVERY == 0:
                self.deadline.check()
            a = i / n
            q = q_from + a * (q_to - q_from)
            hit = self.world.first_collision(q, segment, t_from + a * (t_to - t_from), self.data)
            if hit is not None:
                return Rejection("collision", hit, segment, s)
        return None

    def configuration(self, q: np.ndarray, segment: int, t: float, s: float) -> Rejection | None:
        """Check one configuration alone (joint limits and collision)."""
        rejection = self.joint_limit(q, segment, s)
        if rejection is not None:
            return rejection
        hit = self.world.first_collision(q, segment, t, self.data)
        return Rejection("collision", hit, segment, s) if hit is not None else None

    def holding_torque(self, tau: np.ndarray, limit: np.ndarray, segment: int, s: float) -> Rejection | None:
        """|g + J^T f_d| within the torque limits (so that some slow enough timing exists)."""
        over = np.abs(tau) > limit
        if over.any():
            k = int(np.argmax(np.abs(tau) / limit))
            return Rejection(
                "holding torque",
                self.robot.joint_names[k],
                segment,
                s,
                f"|g + J^T f_d| = {abs(tau[k]):.1f} Nm > {limit[k]:.1f} Nm",
            )
        return None
