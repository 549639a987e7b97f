"""TC201 bad-geometry: a shape with a size below MIN_SIZE (1e-6 m), or a zero normal (shorter than 1e-9).

Checks obstacles, people's capsules, the tool's shape, surface normals and the directions a path segment gives
(arc and circle normals, a spline's end tangent, a tool axis's direction).

Fails:
    - name: lamp
      cylinder: {radius: 0, length: 0.5}
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import MIN_DIRECTION_NORM, MIN_SIZE
from tcmpc.lint.context import Finding, LintContext

CODE = "TC201"


def _too_small(what: str, size: float) -> str:
    if size <= 0:
        return f"{what} {size:g} m is not positive"
    return f"{what} {size:g} m is below the smallest size a shape may have, {MIN_SIZE:g} m"


def _sizes(shape_owner: object, path: tuple[str | int, ...]) -> Iterator[Finding]:
    box = getattr(shape_owner, "box", None)
    if box is not None:
        for k, extent in enumerate(box):
            if extent < MIN_SIZE:
                yield Finding(CODE, path + ("box", k), _too_small("box extent", extent))
    for kind in ("cylinder", "sphere", "capsule"):
        shape = getattr(shape_owner, kind, None)
        if shape is None:
            continue
        if shape.radius < MIN_SIZE:
            yield Finding(CODE, path + (kind, "radius"), _too_small(f"{kind} radius", shape.radius))
        length = getattr(shape, "length", None)
        # A capsule of length 0 is a sphere; a cylinder needs a length.
        if length is not None and (length < 0 or (kind == "cylinder" and length < MIN_SIZE)):
            yield Finding(CODE, path + (kind, "length"), _too_small(f"{kind} length", length))


def check_scene(context: LintContext) -> Iterator[Finding]:
    scene = context.task.scene
    for i, obstacle in enumerate(scene.obstacles):
        yield from _sizes(obstacle, ("scene", "obstacles", i))
    for i, human in enumerate(scene.humans):
        for k, part in enumerate(human.parts or ()):
            if part.radius < MIN_SIZE:
                yield Finding(
                    CODE, ("scene", "humans", i, "parts", k, "radius"), _too_small("capsule radius", part.radius)
                )
    for i, surface in enumerate(scene.surfaces):
        if np.linalg.norm(surface.normal) < MIN_DIRECTION_NORM:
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
    for i, segment in enumerate(context.task.task.path):
        axis = segment.tool_axis
        if axis is not None and axis.direction is not None and np.linalg.norm(axis.direction) < MIN_DIRECTION_NORM:
            yield Finding(
                CODE,
                ("task", "path", i, "tool_axis", "direction"),
                f"segment {i + 1}'s tool_axis has a zero direction",
                "give the direction the tool's axis points to",
            )
    if context.path is None and context.path_error is not None and context.path_error.code == CODE:
        e = context.path_error
        kind = context.task.task.path[e.segment].kind
        yield Finding(CODE, ("task", "path", e.segment, kind, e.field), e.reason, e.hint)
