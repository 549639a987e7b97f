"""TC206 rest-point-blocked: a moving obstacle covers a point where the robot must rest, when no timing avoids it.

The robot stands at the task's start from t = 0, and at its end from its arrival for good. A moving obstacle
within `scene.clearance` of the start at t = 0, or of the end (or of a stop's point) when its motion ends, makes
the task infeasible whatever the planner does.

    scene:
      obstacles:
        - name: part
          sphere: {radius: 0.05}
          motion: [{t: 0, xyz: [0.45, 0.6, 0.5]}, {t: 2, xyz: [0.45, 0.3, 0.5]}]   # it ends on the end point
    task:
      start: [0.45, -0.30, 0.50]
      path: [{line: {to: [0.45, 0.30, 0.50]}}]
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.sweeps import window_text

from .rest_point_swept import blocked, obstacle_node, swept

CODE = "TC206"


def check(context: LintContext) -> Iterator[Finding]:
    for k, rest, first, last in swept(context):
        if not blocked(rest, first, last):
            continue
        name = context.task.scene.obstacles[k].name
        at = ", ".join(f"{x:.4f}" for x in rest.point)
        why = (
            "the robot stands there at t = 0"
            if rest.first and first == 0.0
            else "it stays there after its motion, and the robot must come to rest there"
        )
        yield Finding(
            CODE,
            obstacle_node(k),
            f"moving obstacle {name!r} comes within the clearance of {rest.what} ([{at}]) "
            f"{window_text(first, last)}: {why}, so no timing avoids it",
            "change the obstacle's motion so that it clears the point, or move the point",
        )
