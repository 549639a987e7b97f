"""TC302 corner-needs-stop: a tangent discontinuity at a junction that has no stop.

Passing a corner at nonzero speed needs an infinite acceleration; the robot must stop there. The tangents on both
sides may differ by at most CORNER_ANGLE_TOLERANCE (1e-3 rad).

Fails (a right angle between two lines):
    - line: {to: [0.7, -0.05, 0.5]}
    - line: {to: [0.7, 0.2, 0.5]}
Passes with `stop: true` on the first line.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

from tcmpc.constants import CORNER_ANGLE_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "TC302"


def check(context: LintContext) -> Iterator[Finding]:
    if context.junctions is None:
        return
    path = context.task.task.path
    for j in context.junctions:
        if j.corner and not j.stop:
            at = ", ".join(f"{x:.4f}" for x in j.point)
            yield Finding(
                CODE,
                ("task", "path", j.index),
                f"corner of {math.degrees(j.corner_angle):.3g} deg between segment {j.index + 1} "
                f"({path[j.index].kind}) and segment {j.index + 2} ({path[j.index + 1].kind}) at s = "
                f"{j.s:.4f} m [{at}] without a stop (tolerance {CORNER_ANGLE_TOLERANCE:g} rad)",
                f"add `stop: true` to segment {j.index + 1}, or make segment {j.index + 2} start in the "
                f"direction segment {j.index + 1} ends in",
            )
