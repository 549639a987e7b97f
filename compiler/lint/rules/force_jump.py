"""TC403 force-jump: the desired force jumps at a junction inside a contact that is crossed at nonzero speed.

Two consecutive segments on the same surface: the force at the end of the first must equal the force at the start
of the second (within FORCE_JUMP_TOLERANCE, 1e-6 N), or the robot must stop between them. Transitions between
free space and contact are HM001's.
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.constants import FORCE_JUMP_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "TC403"


def check(context: LintContext) -> Iterator[Finding]:
    if context.junctions is None:
        return
    for j in context.junctions:
        if j.transition is None and j.contact_in is not None and not j.stop:
            jump = abs(j.force_out - j.force_in)
            if jump > FORCE_JUMP_TOLERANCE:
                yield Finding(
                    CODE,
                    ("task", "path", j.index + 1, "force"),
                    f"the force jumps from {j.force_in:g} N to {j.force_out:g} N at the start of segment "
                    f"{j.index + 2} (s = {j.s:.4f} m), crossed at speed",
                    f"make the forces meet, or add `stop: true` to segment {j.index + 1}",
                )
