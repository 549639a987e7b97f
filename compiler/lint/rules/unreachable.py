"""TC303 unreachable: a path point the robot cannot reach.

A reachability test on the fitted robot (base pose, frozen joints, tool tip and joint limits) whose work does not
grow with the path's length. First a quick test of every checked path point (at most PATH_CHECK_STEP, 5 mm, apart,
at most MAX_PATH_CHECK_POINTS in all) against the ball the arm can reach (its first joint's origin, the sum of its
link lengths to the tip). Then inverse kinematics of the tip position at MAX_IK_POINTS (200) of them spread evenly
along the path, each seeded from the previous solution and, where that fails, from RESTARTS (8) seeded random
configurations, MAX_IK_ITERATIONS IK iterations in all; the points left when they are spent are the planner's to
find.
Collisions are not considered here (TC305 checks the path against the obstacles; the planner the whole arm). The
first unreachable point is reported.

Fails (the LWR-IV reaches about 1.2 m from its shoulder):
    - line: {to: [-1.2, 0.45, 0.50]}
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import MAX_IK_ITERATIONS, MAX_IK_POINTS, POINT_TOLERANCE
from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.ik import reach_ball, track_points
from tcmpc.model.paths import Path

CODE = "TC303"
#: Random starts tried at a point the previous solution does not lead to.
RESTARTS = 8
_HINT = "move the path closer to the robot or move the robot's base"


def _finding(path: Path, s: float, point: np.ndarray, message: str) -> Finding:
    at = ", ".join(f"{x:.4f}" for x in point)
    segment = int(path.segment_index(np.array([s]))[0])
    node = ("task", "start") if s == 0 else ("task", "path", segment)
    return Finding(CODE, node, f"the robot cannot reach [{at}] (s = {s:.4f} m): {message}", _HINT)


def check(context: LintContext) -> Iterator[Finding]:
    robot, path = context.robot, context.path
    if robot is None or path is None:
        return
    # The points the other path rules check, each once (segment ends are shared by neighbours).
    s_all = np.concatenate([s for s, _ in context.checked_points])
    s, first = np.unique(s_all, return_index=True)
    points = np.concatenate([p for _, p in context.checked_points])[first]
    centre, radius = reach_ball(robot)
    distance = np.linalg.norm(points - centre, axis=1)
    beyond = np.flatnonzero(distance > radius + POINT_TOLERANCE)
    if beyond.size:
        k = int(beyond[0])
        yield _finding(
            path,
            float(s[k]),
            points[k],
            f"it is {distance[k]:.3f} m from the arm's first joint, and the arm reaches at most {radius:.3f} m",
        )
        return
    chosen = np.unique(np.linspace(0, len(s) - 1, min(len(s), MAX_IK_POINTS)).round().astype(int))
    solutions, errors = track_points(
        robot, points[chosen], context.q_init, np.random.default_rng(0), RESTARTS, MAX_IK_ITERATIONS
    )
    for k, q in enumerate(solutions):
        if q is None:
            i = int(chosen[k])
            yield _finding(
                path, float(s[i]), points[i], f"the nearest tip position found is {errors[k] * 1000:.1f} mm away"
            )
            return
