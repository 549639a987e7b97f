"""HM001 transition-force: a nonzero desired force at a transition point crossed without a stop.

Huang and McClamroch's first condition: where contact is made or broken at speed, the desired force must be zero
(within TRANSITION_FORCE_TOLERANCE, 1e-6 N), else the contact starts or ends with an impact. A ramp (`ramp > 0`)
or a profile that starts and ends at 0 satisfies it; so does a stop at the transition, where the force is built up
or released at rest.

Fails (the force is 10 N from the first millimetre):
    - line: {to: [0.7, 0.2, 0.5]}
      contact: board
      force: {normal: 10}
"""

from __future__ import annotations

from collections.abc import Iterator

from tcmpc.constants import TRANSITION_FORCE_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "HM001"


def check(context: LintContext) -> Iterator[Finding]:
    if context.junctions is None:
        return
    for j in context.junctions:
        if j.transition is None or j.stop or j.force_ok:
            continue
        for side, force, segment in (("end", j.force_in, j.index), ("start", j.force_out, j.index + 1)):
            if force > TRANSITION_FORCE_TOLERANCE:
                yield Finding(
                    CODE,
                    ("task", "path", segment, "force"),
                    f"the desired force is {force:g} N at the {side} of segment {segment + 1}, a transition "
                    f"point (contact {j.transition}, s = {j.s:.4f} m) crossed at speed; it must be 0",
                    f"ramp the force to 0 there (`ramp:` > 0), or add `stop: true` to segment {j.index + 1}",
                )
