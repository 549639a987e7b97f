"""TC203 motion-time-order: the waypoint times of a moving obstacle or person are not strictly increasing.

Fails:
    motion: [{t: 0, xyz: [0.5, -0.5, 0.6]}, {t: 0, xyz: [0.5, 0.5, 0.6]}]
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC203"


def check(context: LintContext) -> Iterator[Finding]:
    scene = context.task.scene
    movers = [("obstacles", i, o.name, o.motion) for i, o in enumerate(scene.obstacles)]
    movers += [("humans", i, h.name, h.motion) for i, h in enumerate(scene.humans)]
    for kind, i, name, motion in movers:
        if not motion:
            continue
        for k in range(1, len(motion)):
            before, t = motion[k - 1].t, motion[k].t
            if t <= before:
                yield Finding(
                    CODE,
                    ("scene", kind, i, "motion", k, "t"),
                    f"waypoint time {t:g} s of {name!r} is not after the one before it ({before:g} s)",
                    "list the waypoints in strictly increasing time",
                )
