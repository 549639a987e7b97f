"""Split a task at every stop into subproblems that start and end at rest."""

from __future__ import annotations

from dataclasses import dataclass

from tcmpc.task import model as tm

from .paths import Path


@dataclass(frozen=True)
class Subproblem:
    """Segments `first`..`last` (0-based, inclusive) of the path, s in [s_start, s_end] [m], at rest at both ends."""

    index: int
    first: int
    last: int
    s_start: float
    s_end: float

    @property
    def segments(self) -> range:
        return range(self.first, self.last + 1)

    @property
    def length(self) -> float:
        return self.s_end - self.s_start


def split(task: tm.Task, path: Path) -> list[Subproblem]:
    """The subproblems of a task: cut after every segment with `stop: true` (the last segment ends at rest anyway)."""
    out: list[Subproblem] = []
    first = 0
    n = len(task.task.path)
    for i, segment in enumerate(task.task.path):
        if segment.stop or i == n - 1:
            out.append(Subproblem(len(out), first, i, float(path.offsets[first]), float(path.offsets[i + 1])))
            first = i + 1
    return out
