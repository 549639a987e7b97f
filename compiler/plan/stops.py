"""Where a planned path stops, and why: the rests the task does not ask for.

The time law times a subproblem's path as pieces between rests: the samples the planner marked at rest, and every
corner where the sampled joint path turns back on itself (`corners`, the same criterion the time law splits at).
A subproblem's own ends are rests the task asks for (its start and end, a `stop: true`); every rest between them
is an added stop. Consecutive rests with no motion between them (a self-motion's ends are two, a wait is a run)
are one stop. A wait for a moving obstacle is a stop too, of kind WAIT.

Each added stop is recorded as an `AddedStop`: where it is, what the robot does there (a reconfiguration at rest,
a wait, a turn of the motion along the path) and what keeps the refinement from removing it (the rejection of the
forward motion that tried to go through it: a collision, a joint limit, a torque ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from tcmpc.model.geometry import turn_cosines

from .checks import Rejection
from .result import PlannedPath

#: Consecutive joint-space steps turning by more than this are a corner or a cusp: the motion must stop there
#: [rad]. The planners' paths are C1 between their rest points (a turn of a few hundredths of a radian per step);
#: this catches a corner the planner did not mark.
CUSP_ANGLE = 0.5
#: Steps shorter than this do not define a direction [rad].
MIN_CUSP_STEP = 1e-6
#: Samples closer than this in joint space and in s are no motion [rad], [m].
NO_MOTION = 1e-7


class StopKind(Enum):
    """What the robot does at an added stop."""

    #: The joints reconfigure in the null space while the tip stands still.
    SELF_MOTION = "reconfiguration at rest"
    #: It stands still while time passes (a moving obstacle goes by).
    WAIT = "wait"
    #: The motion along the path turns back (s decreases after it).
    REVERSAL = "reversal"
    #: The joint path turns a corner (the kind of motion changes, or the joint path has a cusp).
    CORNER = "corner"


class StopCause(Enum):
    """What keeps an added stop in the plan."""

    COLLISION = "collision"
    JOINT_LIMIT = "joint limit"
    SINGULARITY = "singularity"
    HOLDING_TORQUE = "holding torque"
    #: The forward motion through it would turn the joint path too sharply (a kink the time law crawls through).
    SHARP_TURN = "sharp turn"
    #: A moving obstacle is in the way at the time the forward motion would pass.
    MOVING_OBSTACLE = "moving obstacle"
    #: A reconfiguration where the last leaf begins: no stretch of path follows it to spread the motion over (a
    #: cyclic task's joints brought back to their start configuration, at rest, before the end).
    PATH_END = "no path left after it"
    #: The planner's paths are not refined (the method refines nothing).
    NOT_REFINED = "not refined"
    #: The forward motion failed for another reason (see the detail).
    OTHER = "other"


_CAUSES = {
    "collision": StopCause.COLLISION,
    "joint limit": StopCause.JOINT_LIMIT,
    "singularity": StopCause.SINGULARITY,
    "holding torque": StopCause.HOLDING_TORQUE,
    "torque": StopCause.HOLDING_TORQUE,
    "sharp turn": StopCause.SHARP_TURN,
    "path end": StopCause.PATH_END,
}


@dataclass(frozen=True)
class AddedStop:
    """A rest the task does not ask for: subproblem index, s [m] and segment index where the robot stops, what it
    does there, and what blocked the forward motion that tried to replace it (`subject`: the colliding pair, the
    joint; `blocked_at` [m]: the s where it was blocked, NaN when nothing was tried)."""

    subproblem: int
    s: float
    segment: int
    kind: StopKind
    cause: StopCause
    subject: str = ""
    blocked_at: float = float("nan")

    def describe(self) -> str:
        """'reconfiguration at rest at s = 0.412 m (segment 2): collision lamp (link_4) at s = 0.430 m' style."""
        where = f"{self.kind.value} at s = {self.s:.3f} m (segment {self.segment + 1})"
        why = self.cause.value + (f" {self.subject}" if self.subject else "")
        if not np.isnan(self.blocked_at):
            why += f" at s = {self.blocked_at:.3f} m"
        return f"{where}: {why}"


def cause_of(rejection: Rejection | None, moving: bool) -> tuple[StopCause, str, float]:
    """The cause, subject and s [m] of the rejection that kept a stop (NOT_REFINED when none was tried)."""
    if rejection is None:
        return StopCause.NOT_REFINED, "", float("nan")
    cause = _CAUSES.get(rejection.cause, StopCause.OTHER)
    if cause is StopCause.COLLISION and moving:
        cause = StopCause.MOVING_OBSTACLE
    subject = rejection.subject if cause is not StopCause.OTHER else f"{rejection.cause} {rejection.subject}".strip()
    return cause, subject, rejection.s


def corners(q: np.ndarray) -> np.ndarray:
    """Samples where the joint path (shape (n, nq)) turns by more than CUSP_ANGLE: it must stop there."""
    cos, norms = turn_cosines(q)
    flags = np.zeros(len(q), dtype=bool)
    flags[1:-1] = (cos < np.cos(CUSP_ANGLE)) & (norms[:-1] > MIN_CUSP_STEP) & (norms[1:] > MIN_CUSP_STEP)
    return flags


def rest_flags(path: PlannedPath) -> np.ndarray:
    """Every sample where the executed motion is at rest: the planner's rests and the joint path's corners."""
    flags = path.rest | corners(path.q)
    flags[0] = flags[-1] = True
    return flags


def interior_stops(path: PlannedPath) -> list[tuple[int, int]]:
    """The runs of samples (first, last index) at rest, each one stop, between the path's ends: rests at one s
    belong to one run (a self-motion's two ends, a wait, several at one leaf); a run that holds an end of the path
    is that end unless the joints move in it (a reconfiguration at rest before the path starts or after it
    ends is a stop the task does not ask for)."""
    rests = np.flatnonzero(rest_flags(path))
    runs: list[list[int]] = []
    for i in rests:
        if runs and np.abs(np.diff(path.s[runs[-1][1] : i + 1])).max(initial=0.0) <= NO_MOTION:
            runs[-1][1] = int(i)
        else:
            runs.append([int(i), int(i)])
    n = len(path)
    return [(a, b) for a, b in runs if (0 < a and b < n - 1) or _moves(path, a, b)]


def _moves(path: PlannedPath, a: int, b: int) -> bool:
    """The joints move between samples a and b (by more than NO_MOTION)."""
    return bool(np.abs(np.diff(path.q[a : b + 1], axis=0)).max(initial=0.0) > NO_MOTION)


def stop_kind(path: PlannedPath, first: int, last: int) -> StopKind:
    """What the robot does at the stop of samples first..last."""
    if last > first:
        return StopKind.SELF_MOTION if _moves(path, first, last) else StopKind.WAIT
    before = path.s[first] - path.s[max(first - 1, 0)]
    after = path.s[min(last + 1, len(path) - 1)] - path.s[last]
    if before * after < 0.0:
        return StopKind.REVERSAL
    return StopKind.CORNER


def runs_backwards(path: PlannedPath) -> bool:
    """Whether s decreases anywhere along the path."""
    return bool(np.any(np.diff(path.s) < -NO_MOTION))


def added_stops(
    path: PlannedPath,
    subproblem: int,
    segment_of: np.ndarray,
    grid: np.ndarray,
    blocked: dict[float, Rejection],
    moving: bool,
) -> tuple[AddedStop, ...]:
    """The added stops of a subproblem's path, each with what blocked its removal.

    `segment_of` is the segment index of every grid point `grid` [m]; `blocked` maps the s [m] of a stop the
    refinement tried to remove to the rejection that kept it.
    """
    out = []
    for first, last in interior_stops(path):
        s = float(path.s[first])
        g = int(np.clip(np.searchsorted(grid, s - 1e-12), 0, len(segment_of) - 1))
        cause, subject, at = cause_of(blocked.get(s), moving)
        out.append(AddedStop(subproblem, s, int(segment_of[g]), stop_kind(path, first, last), cause, subject, at))
    return tuple(out)
