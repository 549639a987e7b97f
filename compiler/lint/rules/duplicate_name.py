"""TC202 duplicate-name: two obstacles, or two surfaces, with the same name.

Names identify obstacles in reports and surfaces in `contact:`, so each must be unique among its kind.
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC202"


def check_scene(context: LintContext) -> Iterator[Finding]:
    scene = context.task.scene
    named: tuple[tuple[str, tuple[str, ...]], ...] = (
        ("obstacles", tuple(o.name for o in scene.obstacles)),
        ("surfaces", tuple(s.name for s in scene.surfaces)),
    )
    for kind, names in named:
        first: dict[str, int] = {}
        for i, name in enumerate(names):
            if name in first:
                line = context.task.source.span(("scene", kind, first[name], "name")).line
                yield Finding(
                    CODE,
                    ("scene", kind, i, "name"),
                    f"{kind[:-1]} name {name!r} is already used (line {line})",
                    "give each a unique name",
                )
            else:
                first[name] = i


check = check_scene
