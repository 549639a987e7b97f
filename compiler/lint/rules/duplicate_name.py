"""TC202 duplicate-name: two obstacles, or two surfaces, with the same name.

Names identify obstacles in reports and surfaces in `contact:`, so each must be unique among its kind.
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC202"


def check_scene(context: LintContext) -> Iterator[Finding]:
    scene = context.task.scene
    for kind, items in (("obstacles", scene.obstacles), ("surfaces", scene.surfaces)):
        first: dict[str, int] = {}
        for i, item in enumerate(items):
            if item.name in first:
                line = context.task.source.span(("scene", kind, first[item.name], "name")).line
                yield Finding(
                    CODE,
                    ("scene", kind, i, "name"),
                    f"{kind[:-1]} name {item.name!r} is already used (line {line})",
                    "give each a unique name",
                )
            else:
                first[item.name] = i


check = check_scene
