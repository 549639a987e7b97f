"""TC330 tool-axis-start: `q_init` tilts the tool's axis beyond the first segment's `tool_axis.max_tilt`.

The planners keep the tool's axis within the bound from the start on; a start beyond it leaves them nothing to
start from. Checked with the robot's forward kinematics: the tool's axis is the tip frame's z axis, the direction
the segment's `direction` or, on a contact segment, the surface's inward normal.

Fails:
    q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]   # tool pointing down
    ...
    - line: {to: [0.70, 0.20, 0.50]}
      tool_axis: {max_tilt: 15, direction: [1, 0, 0]}
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import DEG
from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.tool_axis import axis_bound, tilt, tool_axis

CODE = "TC330"


def check(context: LintContext) -> Iterator[Finding]:
    robot, q, scene = context.robot, context.q_init, context.scene
    path = context.task.task.path
    if robot is None or q is None or scene is None or not path:
        return
    bound = axis_bound(path[0], scene)
    if bound is None:
        return
    angle = tilt(tool_axis(robot, robot.model.createData(), np.asarray(q, dtype=float)), bound.direction)
    if angle > bound.max_tilt:
        yield Finding(
            CODE,
            ("robot", "q_init"),
            f"q_init tilts the tool's axis {angle / DEG:.1f} deg from the first segment's direction "
            f"(tool_axis.max_tilt {bound.max_tilt / DEG:g} deg)",
            "turn the tool towards the direction in q_init (`tcmpc ik` finds one that meets the bound), or leave "
            "q_init out to have it found by inverse kinematics",
        )
