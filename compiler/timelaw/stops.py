"""The rests inside a timed task and why each is there: the task asks for it, or the plan adds it.

The time law brings the robot to rest at the start and end of every piece it times; each such rest is recorded
here with its reason, by the stage that makes it. A rest the task asks for is the task's start (after an approach
move), its end (before a retract move), the end of a `stop: true` segment, or a wait for moving obstacles; every
other rest is one the plan adds, between two pieces of one subproblem: a self-motion at rest (the joints move while
s stands still), a reversal along the path, a corner of the joint path (a cusp, or a change of the kind of motion
the planner marked) or a wait of the planner that no moving obstacle needs.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from .geometric import Dwell, JointPath

#: Pieces whose s changes less than this are a self-motion at rest [m].
SELF_MOTION_TRAVEL = 1e-6


class StopReason(enum.Enum):
    """Why the robot is at rest inside the trajectory."""

    TASK_START = "task start"
    TASK_END = "task end"
    STOP = "stop: true"
    WAIT = "wait for a moving obstacle"
    SELF_MOTION = "self-motion at rest"
    REVERSAL = "reversal along the path"
    CORNER = "corner of the joint path"
    PLANNER_DWELL = "planner's wait"

    @property
    def asked(self) -> bool:
        """Whether the task asks for this rest (else the plan adds it)."""
        return self in (StopReason.TASK_START, StopReason.TASK_END, StopReason.STOP, StopReason.WAIT)


@dataclass(frozen=True)
class Stop:
    """A rest inside the trajectory: it begins at `time` [s], at path parameter `s` [m] on `segment` (0-based)."""

    time: float
    s: float
    segment: int
    reason: StopReason

    @property
    def asked(self) -> bool:
        return self.reason.asked

    def as_dict(self) -> dict:
        return {
            "time": self.time,
            "s": self.s,
            "segment": self.segment,
            "reason": self.reason.value,
            "asked": self.asked,
        }


def _travel(piece: JointPath) -> float:
    """How far s goes along the piece [m] (signed)."""
    ends = piece.s(piece.lam[[0, -1]])
    return float(ends[1] - ends[0])


def between_pieces(before: JointPath, after: JointPath, dwell_between: bool) -> StopReason:
    """Why the plan rests between two pieces of one subproblem (no wait of the time law there)."""
    if dwell_between:
        return StopReason.PLANNER_DWELL
    a, b = _travel(before), _travel(after)
    if abs(a) < SELF_MOTION_TRAVEL or abs(b) < SELF_MOTION_TRAVEL:
        return StopReason.SELF_MOTION
    if (a > 0) != (b > 0):
        return StopReason.REVERSAL
    return StopReason.CORNER


def before_piece(pieces: list[JointPath | Dwell], k: int) -> tuple[JointPath | None, bool]:
    """The joint path before piece k in its subproblem (None if k is the first) and whether a dwell lies between."""
    dwell = False
    for piece in reversed(pieces[:k]):
        if isinstance(piece, Dwell):
            dwell = True
        else:
            return piece, dwell
    return None, dwell


def inside(stops: list[Stop], duration: float, period: float) -> tuple[Stop, ...]:
    """The stops strictly between the trajectory's first and last samples (duration [s], period [s])."""
    return tuple(stop for stop in stops if period / 2 < stop.time < duration - period / 2)
