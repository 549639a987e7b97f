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
        face = scene.surfaces[surface.name]
        obstacle = scene.obstacle(face.obstacle)
        d = obstacle.signed_distance(face.point)[0]
        outside = obstacle.signed_distance(face.point + 1e-3 * face.normal)[0]
        if abs(d) > SURFACE_TOLERANCE:
            yield Finding(
                CODE,
                ("scene", "surfaces", i, "point"),
                f"surface {face.name!r}'s point is {d:.4g} m from the boundary of {face.obstacle!r}",
                "put the point on a face of the obstacle",
            )
        elif outside <= 0:
            yield Finding(
                CODE,
                ("scene", "surfaces", i, "normal"),
                f"surface {face.name!r}'s normal points into {face.obstacle!r}",
                "the normal points out of the obstacle, away from its material",
            )
    path = context.path
    if path is None:
        return
    for i, segment in enumerate(context.task.task.path):
        if segment.contact is None or segment.contact not in scene.surfaces:
            continue
        contact = scene.surfaces[segment.contact]
        obstacle = scene.obstacle(contact.obstacle)
        s, points = context.checked_points[i]
        plane = np.abs((points - contact.point) @ contact.normal)
        boundary = np.abs(obstacle.signed_distance(points))
        worst = int(np.argmax(np.maximum(plane, boundary)))
        if plane[worst] > SURFACE_TOLERANCE:
            yield Finding(
                CODE,
                ("task", "path", i, segment.kind),
                f"segment {i + 1} leaves the plane of surface {contact.name!r}: {plane[worst]:.4g} m off at "
                f"s = {s[worst]:.4f} m",
                "a contact segment must lie in its surface's plane",
            )
        elif boundary[worst] > SURFACE_TOLERANCE:
            yield Finding(
                CODE,
                ("task", "path", i, segment.kind),
                f"segment {i + 1} leaves surface {contact.name!r} (the face of {obstacle.name!r}): "
                f"{boundary[worst]:.4g} m off at s = {s[worst]:.4f} m",
                "keep the contact segment inside the face of the obstacle",
            )
