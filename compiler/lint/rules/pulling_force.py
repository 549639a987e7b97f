"""TC402 pulling-force: a negative desired force; the tool can only press on a surface.

Fails:
    force: {normal: -5, ramp: 0.05}
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC402"


def check(context: LintContext) -> Iterator[Finding]:
    for i, segment in enumerate(context.task.task.path):
        force = segment.force
        if force is None:
            continue
        if force.normal is not None and force.normal < 0:
            yield Finding(
                CODE,
                ("task", "path", i, "force", "normal"),
                f"force {force.normal:g} N is negative: the tool can only press",
                "give a force >= 0",
            )
        for k, (_, value) in enumerate(force.profile or ()):
            if value < 0:
                yield Finding(
                    CODE,
                    ("task", "path", i, "force", "profile", k, 1),
                    f"force {value:g} N is negative: the tool can only press",
                    "give forces >= 0",
                )
