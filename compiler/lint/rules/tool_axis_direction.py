"""TC331 tool-axis-direction: a `tool_axis` on a free segment without a `direction`.

On a contact segment the tool's axis is held to the surface's normal by default; a free segment has no surface, so
its bound needs the direction the axis points to.

Fails:
    - line: {to: [0.45, 0.45, 0.50]}
      tool_axis: {max_tilt: 15}
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC331"


def check(context: LintContext) -> Iterator[Finding]:
    for i, segment in enumerate(context.task.task.path):
        axis = segment.tool_axis
        if axis is not None and axis.direction is None and segment.contact is None:
            yield Finding(
                CODE,
                ("task", "path", i, "tool_axis"),
                f"segment {i + 1} bounds the tool's axis but is free: it has no surface normal to hold the axis to",
                "give `tool_axis.direction` (the direction the tool points to, world frame), or drop the bound",
            )
