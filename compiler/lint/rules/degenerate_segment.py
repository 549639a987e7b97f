"""TC301 degenerate-segment: a segment the path cannot be built from.

A zero-length segment, an arc whose end is not on the circle through its start, an arc whose start, centre and
end are collinear without a `normal` to say which way it turns, a circle or arc normal not perpendicular to its
plane, a spline that repeats a point.

Fails (the start is 0.25 m from the centre, the end 0.30 m):
    - arc: {to: [0.75, -0.05, 0.5], center: [0.45, -0.05, 0.5]}
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC301"


def check(context: LintContext) -> Iterator[Finding]:
    if context.path is not None or context.path_error is None or context.path_error.code != CODE:
        return
    e = context.path_error
    kind = context.task.task.path[e.segment].kind
    yield Finding(
        CODE, ("task", "path", e.segment, kind, e.field), f"segment {e.segment + 1} ({kind}): {e.reason}", e.hint
    )
