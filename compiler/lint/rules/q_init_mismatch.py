"""TC104 q-init-mismatch: `q_init` does not put the tool tip at `task.start` (more than 1 mm off).

Checked with the robot's forward kinematics (base pose, frozen joints and tool tip included).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import Q_INIT_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "TC104"


def check(context: LintContext) -> Iterator[Finding]:
    robot, q = context.robot, context.q_init
    if robot is None or q is None:
        return
    tip = robot.tip_position(q)
    start = np.asarray(context.task.task.start, dtype=float)
    error = float(np.linalg.norm(tip - start))
    if error > Q_INIT_TOLERANCE:
        at = ", ".join(f"{x:.4f}" for x in tip)
        yield Finding(
            CODE,
            ("robot", "q_init"),
            f"q_init puts the tool tip at [{at}], {error * 1000:.1f} mm from "
            f"task.start (at most {Q_INIT_TOLERANCE * 1000:g} mm)",
            "correct q_init or task.start, or leave q_init out to have it found by inverse kinematics",
        )
