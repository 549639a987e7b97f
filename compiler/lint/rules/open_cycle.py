"""TC306 open-cycle: `cyclic: true` but the path does not end where it starts."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import POINT_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "TC306"


def check(context: LintContext) -> Iterator[Finding]:
    if not context.task.task.cyclic or context.path is None:
        return
    gap = float(np.linalg.norm(context.path.segments[-1].end - np.asarray(context.task.task.start)))
    if gap > POINT_TOLERANCE:
        end = ", ".join(f"{x:.4f}" for x in context.path.segments[-1].end)
        yield Finding(
            CODE,
            ("task", "cyclic"),
            f"the task is cyclic but its path ends at [{end}], {gap:.4g} m from task.start",
            "end the last segment at task.start, or remove `cyclic: true`",
        )
