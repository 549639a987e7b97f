"""The checks every planned sample goes through: joint limits, collision along the motion, holding torque."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np

from tcmpc.constants import CONTACT_PENETRATION
from tcmpc.model.collision import DISTANCE_TOLERANCE
from tcmpc.model.robot import Robot

from .budget import CHECK_EVERY, NEVER, Deadline
from .problem import Problem
from .tilt import TiltKeeper

#: any() and all() of a boolean array as the ufunc reductions that ndarray.any and .all run, without their Python
#: wrapper (a third of their cost on the planner's small arrays, checked several times per step).
any_true = np.logical_or.reduce
all_true = np.logical_and.reduce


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


#: How many checked configurations keep their spare distances for motions that start there (the tree's vertices
#: and the samples a refinement checks again): the oldest is forgotten first.
SPARE_MEMORY = 4096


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
        self._spares: OrderedDict[tuple[int, float, bytes], np.ndarray] = OrderedDict()
        self._last_motion: tuple[int, float, float, bytes, bytes] | None = None
        self._last_rejection: Rejection | None = None
        self.tilt = TiltKeeper(problem.robot, problem.task, problem.scene)
        times = [t for o in problem.scene.obstacles for t in o.waypoint_times]
        self.motion_start, self.motion_end = (min(times), max(times)) if times else (0.0, 0.0)

    def joint_limit(self, q: np.ndarray, segment: int, s: float) -> Rejection | None:
        outside = (q < self.lower) | (q > self.upper)
        if any_true(outside):
            k = int(np.argmax(outside))
            return Rejection("joint limit", self.names[k], segment, s)
        return None

    def collision(
        self, q_from: np.ndarray, q_to: np.ndarray, t_from: float, t_to: float, segment: int, s: float
    ) -> Rejection | None:
        """Check the motion from q_from to q_to (linear in between) at times t_from..t_to; q_from is assumed free.

        Conservative advancement: a distance query gives each pair's spare distance, and each pair's distance changes
        by at most its motion bound times the joint step (plus the obstacle's speed times the time step), so the
        next query waits until some pair can have used its spare distance up (plus the `slack` that every queried
        configuration keeps). q_to itself keeps the slack too (it passes `configuration` as before, and the time
        law's checks of the planned states). The spare distances at q_to carry over to a motion that starts there (the
        last SPARE_MEMORY checked ends are remembered, so extensions from any recent tree vertex start without a
        query), and the motion checked last is not checked again (a refinement checks each step from both ends).
        """
        at_from, at_to = q_from.tobytes(), q_to.tobytes()
        motion = (segment, t_from, t_to, at_from, at_to)
        if motion == self._last_motion:
            return None if self._last_rejection is None else replace(self._last_rejection, s=s)
        rejection = self._advance(q_from, q_to, t_from, t_to, segment, s, (at_from, at_to))
        self._last_motion, self._last_rejection = motion, rejection
        return rejection

    def _advance(
        self,
        q_from: np.ndarray,
        q_to: np.ndarray,
        t_from: float,
        t_to: float,
        segment: int,
        s: float,
        at: tuple[bytes, bytes],
    ) -> Rejection | None:
        """`collision` by conservative advancement (`at`: q_from's and q_to's bytes, the memory's keys)."""
        world = self.world
        rejection = self.tool_tilt(q_to, segment, s) or self.tool_at_contact(q_to, segment, t_to, s)
        if rejection is not None:
            return rejection
        profile = world.distance_profile(segment)
        spare = self._spares.get(self._key(at[0], t_from, segment))
        if spare is None:
            spare = np.maximum(world.free_distances(q_from, segment, t_from, self.data), 0.0)
            self._remember(at[0], t_from, segment, spare)
        rate = profile.motion @ np.abs(q_to - q_from)
        if self.moving and min(t_to, self.motion_end) > max(t_from, self.motion_start):
            # Obstacles only move between their first and last waypoints.
            rate = rate + profile.moving * (self.max_obstacle_speed * abs(t_to - t_from))
        slack = world.slack + DISTANCE_TOLERANCE
        a, queries = 0.0, 0
        while True:
            left = spare - rate * (1.0 - a)
            if all_true(left >= slack):
                self._remember(at[1], t_to, segment, left)
                return None
            moving = rate > 0.0
            a = min(1.0, a + float(np.min((spare[moving] + slack) / rate[moving])))
            queries += 1
            if queries % CHECK_EVERY == 0:
                self.deadline.check()
            free = world.free_distances(q_from + a * (q_to - q_from), segment, t_from + a * (t_to - t_from), self.data)
            if any_true(free < slack):
                return Rejection("collision", profile.labels[int(np.argmin(free))], segment, s)
            if a >= 1.0:
                self._remember(at[1], t_to, segment, free)
                return None
            spare = free

    def _key(self, q: bytes, t: float, segment: int) -> tuple[int, float, bytes]:
        # Equal bytes are equal values (and hashing them is cheap); the time only matters while obstacles move.
        return (segment, t if self.moving else 0.0, q)

    def _remember(self, q: bytes, t: float, segment: int, spare: np.ndarray) -> None:
        """Keep the spare distances at a checked configuration for the motions that will start there."""
        spares = self._spares
        if len(spares) >= SPARE_MEMORY:
            # An OrderedDict forgets its oldest in O(1); a dict's first key is found past every slot deleted before.
            spares.popitem(last=False)
        spares[self._key(q, t, segment)] = spare

    def tool_tilt(self, q: np.ndarray, segment: int, s: float) -> Rejection | None:
        """The tool's axis at q within its segment's `tool_axis.max_tilt`."""
        if not self.tilt.active:
            return None
        excess = self.tilt.excess(q, segment)
        if excess is None:
            return None
        return Rejection("tool tilt", "tool axis", segment, s, f"{np.degrees(excess[0]):.1f} deg")

    def tool_at_contact(self, q: np.ndarray, segment: int, t: float, s: float) -> Rejection | None:
        """The tool at q no deeper than CONTACT_PENETRATION in the obstacle of the surface it may touch on `segment`
        (the conservative advancement leaves that pair out: the tip is on the surface, nothing is spare)."""
        depth = self.world.contact_penetration(q, segment, t, self.data)
        if depth > CONTACT_PENETRATION:
            return Rejection("collision", "tool rim in the contact obstacle", segment, s, f"{depth * 1e3:.2f} mm deep")
        return None

    def configuration(self, q: np.ndarray, segment: int, t: float, s: float) -> Rejection | None:
        """Check one configuration alone (joint limits, tool tilt and collision)."""
        rejection = self.joint_limit(q, segment, s) or self.tool_tilt(q, segment, s)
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
