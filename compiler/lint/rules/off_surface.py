"""TC304 off-surface: a contact segment that does not lie on its surface.

Every point of a contact segment (at most PATH_CHECK_STEP apart) must lie on the surface's plane and on the boundary
of its obstacle, both within SURFACE_TOLERANCE (1e-5 m). The surface itself must be on its obstacle: its point on
the obstacle's boundary and its normal pointing out of it.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import SURFACE_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "TC304"


def check(context: LintContext) -> Iterator[Finding]:
    scene = context.scene
    if scene is None:
        return
    for i, surface in enumerate(context.task.scene.surfaces):
        s = scene.surfaces[surface.name]
        obstacle = scene.obstacle(s.obstacle)
        d = obstacle.signed_distance(s.point)[0]
        outside = obstacle.signed_distance(s.point + 1e-3 * s.normal)[0]
        if abs(d) > SURFACE_TOLERANCE:
            yield Finding(
                CODE,
                ("scene", "surfaces", i, "point"),
                f"surface {s.name!r}'s point is {d:.4g} m from the boundary of {s.obstacle!r}",
                "put the point on a face of the obstacle",
            )
        elif outside <= 0:
            yield Finding(
                CODE,
                ("scene", "surfaces", i, "normal"),
                f"surface {s.name!r}'s normal points into {s.obstacle!r}",
                "the normal points out of the obstacle, away from its material",
            )
    path = context.path
    if path is None:
        return
    for i, segment in enumerate(context.task.task.path):
        if segment.contact is None or segment.contact not in scene.surfaces:
            continue
        surface = scene.surfaces[segment.contact]
        obstacle = scene.obstacle(surface.obstacle)
        s, points = context.checked_points[i]
        plane = np.abs((points - surface.point) @ surface.normal)
        boundary = np.abs(obstacle.signed_distance(points))
        worst = int(np.argmax(np.maximum(plane, boundary)))
        if plane[worst] > SURFACE_TOLERANCE:
            yield Finding(
                CODE,
                ("task", "path", i, segment.kind),
                f"segment {i + 1} leaves the plane of surface {surface.name!r}: {plane[worst]:.4g} m off at "
                f"s = {s[worst]:.4f} m",
                "a contact segment must lie in its surface's plane",
            )
        elif boundary[worst] > SURFACE_TOLERANCE:
            yield Finding(
                CODE,
                ("task", "path", i, segment.kind),
                f"segment {i + 1} leaves surface {surface.name!r} (the face of {obstacle.name!r}): "
                f"{boundary[worst]:.4g} m off at s = {s[worst]:.4f} m",
                "keep the contact segment inside the face of the obstacle",
            )
