"""TC203 motion-time-order: the waypoint times of a moving obstacle are not strictly increasing.

Fails:
    motion: [{t: 0, xyz: [0.5, -0.5, 0.6]}, {t: 0, xyz: [0.5, 0.5, 0.6]}]
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC203"


def check(context: LintContext) -> Iterator[Finding]:
    for i, obstacle in enumerate(context.task.scene.obstacles):
        if not obstacle.motion:
            continue
        for k in range(1, len(obstacle.motion)):
            before, t = obstacle.motion[k - 1].t, obstacle.motion[k].t
            if t <= before:
                yield Finding(
                    CODE,
                    ("scene", "obstacles", i, "motion", k, "t"),
                    f"waypoint time {t:g} s of {obstacle.name!r} is not after the one before it ({before:g} s)",
                    "list the waypoints in strictly increasing time",
                )
