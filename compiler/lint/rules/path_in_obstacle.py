"""TC305 path-in-obstacle: the tool tip's path passes through an obstacle or closer to it than the clearance.

Path points at most PATH_CHECK_STEP apart are checked against every static obstacle (moving obstacles are the
planner's: whether they are in the way depends on the timing). The tip must keep `scene.clearance`, except from
the obstacle of a contact surface: on a contact segment it touches that obstacle, and on the free segments right
before and after the contact it may come down to touching it, never into it.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import SURFACE_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "TC305"


def allowed_distances(context: LintContext, segment: int) -> dict[str, float]:
    """The smallest distance [m] the tip may have from each static obstacle on a segment (absent: not checked)."""
    scene, task = context.scene, context.task
    assert scene is not None, "called by check() on a usable scene"
    path = task.task.path
    # People's parts are TC220's, with their own clearance.
    out = {o.name: scene.clearance for o in scene.obstacles if not o.moving and o.clearance is None}
    contact = path[segment].contact
    if contact is not None and contact in scene.surfaces:
        out.pop(scene.surfaces[contact].obstacle, None)
        return out
    for neighbour in (segment - 1, segment + 1):
        if 0 <= neighbour < len(path):
            name = path[neighbour].contact
            if name is not None and name in scene.surfaces and scene.surfaces[name].obstacle in out:
                out[scene.surfaces[name].obstacle] = -SURFACE_TOLERANCE
    return out


def check(context: LintContext) -> Iterator[Finding]:
    scene, path = context.scene, context.path
    if scene is None or path is None:
        return
    segments = context.task.task.path
    for i, segment in enumerate(segments):
        nearby = [segments[k].contact for k in (i - 1, i, i + 1) if 0 <= k < len(segments)]
        if any(name is not None and name not in scene.surfaces for name in nearby):
            continue  # an unknown surface (TC204): which obstacle may be touched is unknown
        s, points = context.checked_points[i]
        for name, allowed in allowed_distances(context, i).items():
            distance = scene.obstacle(name).signed_distance(points)
            worst = int(np.argmin(distance))
            if distance[worst] >= allowed:
                continue
            at = ", ".join(f"{x:.4f}" for x in points[worst])
            if distance[worst] < 0:
                message = f"segment {i + 1} passes through obstacle {name!r} ({-distance[worst] * 1000:.1f} mm deep"
            else:
                message = (
                    f"segment {i + 1} comes within {distance[worst] * 1000:.1f} mm of obstacle {name!r} "
                    f"(clearance {scene.clearance * 1000:g} mm"
                )
            yield Finding(
                CODE,
                ("task", "path", i, segment.kind),
                f"{message} at s = {s[worst]:.4f} m, [{at}])",
                "move the path away from the obstacle",
            )
