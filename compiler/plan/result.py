"""What a planner returns: a status, the joint path when one was found, and statistics."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .checks import Rejection


class PlanStatus(str, Enum):
    """How a planning run ended; only EXACT carries a path."""

    EXACT = "exact solution"
    TIMEOUT = "time limit reached"
    EXHAUSTED = "iteration limit reached"
    INVALID_START = "invalid start"
    INFEASIBLE = "infeasible"


@dataclass(frozen=True)
class PlannedPath:
    """A joint path along the task path, as dense samples.

    `s` [m] and `q` [rad] (shape (n, nq)) at every integration step, in order; `t` [s] the planner's timing (the
    time of each sample in configuration-time or state-time space); `rest` marks samples where the motion must be
    at rest (the ends, and every cusp where the planned motion reverses or changes kind). The dynamic planner also
    fills `sdot` [m/s], `sddot` [m/s^2], `qd` [rad/s], `qdd` [rad/s^2] and `tau` [Nm, every joint of the full model].
    """

    s: np.ndarray
    q: np.ndarray
    t: np.ndarray
    rest: np.ndarray
    sdot: np.ndarray | None = None
    sddot: np.ndarray | None = None
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    tau: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.s)


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planning run on one subproblem."""

    status: PlanStatus
    method: str
    seed: int
    path: PlannedPath | None
    vertices: int
    edges_tried: int
    leaves: int
    furthest_leaf: int
    planning_time: float
    rejections: Counter = field(default_factory=Counter)
    message: str = ""
    #: The dynamic planner's state-time branch (s-dot, q-dot, torques along its own timing). It is `path` itself
    #: unless the path's stops were shortcut afterwards by a first-order motion (static scenes), whose timing the
    #: time law sets.
    state_time: PlannedPath | None = None
    #: Per person of the scene, the smallest distance of any robot body from it along the path found [m].
    separation: dict[str, float] = field(default_factory=dict)
    #: For each stop of `path` the refinement tried to remove (by its s [m]), the rejection that kept it.
    blocked: dict[float, Rejection] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.EXACT

    def top_rejections(self, n: int = 3) -> list[tuple[tuple[str, str, int], int]]:
        """The most frequent (cause, subject, segment) of rejected extensions."""
        return self.rejections.most_common(n)


def describe_rejections(rejections: Counter, n: int = 3) -> str:
    """'collision with lamp (link_4) x812, torque of A2 on segment 2 x44' style summary."""
    parts = []
    for (cause, subject, segment), count in rejections.most_common(n):
        where = f" on segment {segment + 1}" if segment >= 0 else ""
        parts.append(f"{cause} {subject}{where} ({count}x)".replace("  ", " "))
    return ", ".join(parts) if parts else "none"
