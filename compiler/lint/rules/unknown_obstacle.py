"""TC204 unknown-obstacle: a surface names an obstacle that does not exist, or a segment an unknown surface.

Fails:
    surfaces: [{name: board, obstacle: whitebord, point: [0.7, 0, 0.5], normal: [-1, 0, 0]}]
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC204"


def _hint(name: str, known: list[str], kind: str) -> str:
    close = difflib.get_close_matches(name, known, n=1)
    if close:
        return f"did you mean {close[0]!r}?"
    return f"known {kind}: {', '.join(known)}" if known else f"the scene defines no {kind}"


def check_scene(context: LintContext) -> Iterator[Finding]:
    scene = context.task.scene
    obstacles = [o.name for o in scene.obstacles]
    for i, surface in enumerate(scene.surfaces):
        if surface.obstacle not in obstacles:
            yield Finding(
                CODE,
                ("scene", "surfaces", i, "obstacle"),
                f"surface {surface.name!r} is on obstacle {surface.obstacle!r}, which does not exist",
                _hint(surface.obstacle, obstacles, "obstacles"),
            )
        else:
            owner = scene.obstacles[obstacles.index(surface.obstacle)]
            if owner.motion:
                yield Finding(
                    CODE,
                    ("scene", "surfaces", i, "obstacle"),
                    f"surface {surface.name!r} is on the moving obstacle {surface.obstacle!r}; contact "
                    "surfaces must be on static obstacles",
                )


def check(context: LintContext) -> Iterator[Finding]:
    yield from check_scene(context)
    surfaces = [s.name for s in context.task.scene.surfaces]
    for i, segment in enumerate(context.task.task.path):
        if segment.contact is not None and segment.contact not in surfaces:
            yield Finding(
                CODE,
                ("task", "path", i, "contact"),
                f"segment {i + 1} is in contact with surface {segment.contact!r}, which does not exist",
                _hint(segment.contact, surfaces, "surfaces"),
            )
