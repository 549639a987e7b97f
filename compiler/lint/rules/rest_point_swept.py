"""TC205 rest-point-swept: a moving obstacle passes over a point where the robot rests, during a time window.

The robot stands still at the task's start (from t = 0 until it sets off), at its end (from its arrival on) and at
the end of every `stop: true` segment. A moving obstacle that comes within `scene.clearance` of one of those
points while it moves leaves the planner a narrow choice: be gone before it comes, or arrive after it has left.
When no timing does that, the planner searches to its time limit before it fails; this warning names the
obstacle, the point and the window. (TC206 is the error for a window no timing can avoid.)

    scene:
      obstacles:
        - name: part
          sphere: {radius: 0.05}
          motion: [{t: 0, xyz: [0.45, 0.6, 0.5]}, {t: 2, xyz: [0.45, 0.0, 0.5]}]
    task:
      start: [0.45, -0.30, 0.50]
      path: [{line: {to: [0.45, 0.30, 0.50]}}]   # the part crosses the end point at t = 1
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.sweeps import covering_windows, motion_ordered, window_text
from tcmpc.task.sourcemap import NodePath

CODE = "TC205"


@dataclass(frozen=True)
class RestPoint:
    """A point of the path where the robot rests [m], what it is, and whether the robot is there from t = 0
    (`first`) or from some time on for good (`last`)."""

    what: str
    point: np.ndarray
    first: bool = False
    last: bool = False


def rest_points(context: LintContext) -> list[RestPoint]:
    """The task's start, the end of each `stop: true` segment but the last, and the task's end."""
    path, segments = context.path, context.task.task.path
    assert path is not None, "called on a path that builds"
    points = [RestPoint("the task's start", np.asarray(context.task.task.start, dtype=float), first=True)]
    for i, segment in enumerate(segments[:-1]):
        if segment.stop:
            points.append(RestPoint(f"the stop at the end of segment {i + 1}", path.segments[i].end))
    points.append(RestPoint("the task's end", path.segments[-1].end, last=True))
    return points


def blocked(rest: RestPoint, first: float, last: float) -> bool:
    """Whether no timing avoids the window: the point is covered at t = 0 where the robot starts, for good where
    it ends, or for all time."""
    return (first == 0.0 and math.isinf(last)) or (rest.first and first == 0.0) or (rest.last and math.isinf(last))


def swept(context: LintContext) -> Iterator[tuple[int, RestPoint, float, float]]:
    """(obstacle index, rest point, window) for every moving obstacle within the clearance of a rest point."""
    scene = context.scene
    if scene is None or context.path is None:
        return
    for k, obstacle in enumerate(scene.obstacles):
        if not obstacle.moving or not motion_ordered(obstacle):
            continue  # static obstacles near the path are TC305's, disordered motions TC203's
        for rest in rest_points(context):
            for first, last in covering_windows(obstacle, rest.point, scene.clearance):
                yield k, rest, first, last


def obstacle_node(k: int) -> NodePath:
    return ("scene", "obstacles", k, "motion")


def check(context: LintContext) -> Iterator[Finding]:
    for k, rest, first, last in swept(context):
        if blocked(rest, first, last):
            continue  # TC206
        name = context.task.scene.obstacles[k].name
        at = ", ".join(f"{x:.4f}" for x in rest.point)
        yield Finding(
            CODE,
            obstacle_node(k),
            f"moving obstacle {name!r} comes within the clearance of {rest.what} ([{at}]), where the robot "
            f"rests, {window_text(first, last)}",
            "the robot must not rest there in that window: change the obstacle's motion or move the point",
        )
