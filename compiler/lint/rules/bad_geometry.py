"""TC201 bad-geometry: a shape with a non-positive size, or a zero normal.

Checks obstacles, the tool's shape, surface normals and the directions a path segment gives (arc and circle
normals, a spline's end tangent).

Fails:
    - name: lamp
      cylinder: {radius: 0, length: 0.5}
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.lint.context import Finding, LintContext

CODE = "TC201"


def _sizes(shape_owner, path: tuple) -> Iterator[Finding]:
    if getattr(shape_owner, "box", None) is not None:
        for k, extent in enumerate(shape_owner.box):
            if extent <= 0:
                yield Finding(CODE, path + ("box", k), f"box extent {extent:g} m is not positive")
    for kind in ("cylinder", "sphere", "capsule"):
        shape = getattr(shape_owner, kind, None)
        if shape is None:
            continue
        if shape.radius <= 0:
            yield Finding(CODE, path + (kind, "radius"), f"{kind} radius {shape.radius:g} m is not positive")
        length = getattr(shape, "length", None)
        if length is not None and (length < 0 or (length == 0 and kind == "cylinder")):
            yield Finding(CODE, path + (kind, "length"), f"{kind} length {length:g} m is not positive")


def check_scene(context: LintContext) -> Iterator[Finding]:
    scene = context.task.scene
    for i, obstacle in enumerate(scene.obstacles):
        yield from _sizes(obstacle, ("scene", "obstacles", i))
    for i, surface in enumerate(scene.surfaces):
        if np.linalg.norm(surface.normal) == 0:
            yield Finding(
                CODE,
                ("scene", "surfaces", i, "normal"),
                f"surface {surface.name!r} has a zero normal",
                "give the outward normal of the surface",
            )


def check(context: LintContext) -> Iterator[Finding]:
    yield from check_scene(context)
    shape = context.task.robot.tool.shape
    if shape is not None:
        yield from _sizes(shape, ("robot", "tool", "shape"))
    if context.path is None and context.path_error is not None and context.path_error.code == CODE:
        e = context.path_error
        kind = context.task.task.path[e.segment].kind
        yield Finding(CODE, ("task", "path", e.segment, kind, e.field), e.reason, e.hint)
