"""TC303 unreachable: a path point the robot cannot reach.

A real reachability test on the fitted robot (base pose, frozen joints, tool tip and joint limits): inverse
kinematics of the tip position at points at most PATH_CHECK_STEP (5 mm) apart along the path, each seeded from the
previous solution and, where that fails, from 16 seeded random configurations. Collisions are not considered here
(TC305 checks the path against the obstacles; the planner the whole arm). One finding per segment, at its first
unreachable point.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import PATH_CHECK_STEP
from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.ik import track_points

CODE = "TC303"


def check(context: LintContext) -> Iterator[Finding]:
    robot, path = context.robot, context.path
    if robot is None or path is None:
        return
    s = path.sample_points(PATH_CHECK_STEP)
    points = path(s)
    rng = np.random.default_rng(0)
    solutions, errors = track_points(robot, points, context.q_init, rng)
    reported: set[int] = set()
    segment_of = path.segment_index(s)
    for k, q in enumerate(solutions):
        if q is not None:
            continue
        seg = int(segment_of[k])
        if seg in reported:
            continue
        reported.add(seg)
        at = ", ".join(f"{x:.4f}" for x in points[k])
        node = ("task", "start") if k == 0 else ("task", "path", seg)
        yield Finding(
            CODE,
            node,
            f"the robot cannot reach [{at}] (s = {s[k]:.4f} m): the nearest tip position found is "
            f"{errors[k] * 1000:.1f} mm away",
            "move the path closer to the robot or move the robot's base",
        )
