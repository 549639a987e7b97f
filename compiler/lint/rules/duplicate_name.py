"""TC202 duplicate-name: two obstacles, or two surfaces, with the same name; a person named like an obstacle or
another person; two parts of one person with the same name.

Names identify obstacles in reports and surfaces in `contact:`, so each must be unique among its kind; a person's
parts are reported as `person/part`, among the obstacles.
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
    yield from _people(context)


def _people(context: LintContext) -> Iterator[Finding]:
    scene = context.task.scene
    taken: dict[str, tuple[str | int, ...]] = {
        o.name: ("scene", "obstacles", i, "name") for i, o in enumerate(scene.obstacles)
    }
    for i, human in enumerate(scene.humans):
        where = ("scene", "humans", i, "name")
        if human.name in taken:
            line = context.task.source.span(taken[human.name]).line
            yield Finding(
                CODE, where, f"person name {human.name!r} is already used (line {line})", "give each a unique name"
            )
        else:
            taken[human.name] = where
        parts: dict[str, int] = {}
        for k, part in enumerate(human.parts or ()):
            if part.name in parts:
                yield Finding(
                    CODE,
                    ("scene", "humans", i, "parts", k, "name"),
                    f"part name {part.name!r} of {human.name!r} is already used",
                    "give each part of a person a unique name",
                )
            parts.setdefault(part.name, k)


check = check_scene
