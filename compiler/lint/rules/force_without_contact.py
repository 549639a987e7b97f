"""TC401 force-without-contact: a `force` on a segment without `contact` (there is nothing to press on)."""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC401"


def check(context: LintContext) -> Iterator[Finding]:
    for i, segment in enumerate(context.task.task.path):
        if segment.force is not None and segment.contact is None:
            yield Finding(
                CODE,
                ("task", "path", i, "force"),
                f"segment {i + 1} has a force but no contact surface",
                "add `contact: <surface>` to the segment, or remove the force",
                key=True,
            )
