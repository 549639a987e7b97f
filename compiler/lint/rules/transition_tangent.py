"""HM002 transition-tangent: the path is not tangent to the surface at a transition crossed at nonzero speed.

Huang and McClamroch's second condition: where contact is made or broken at speed, the path tangent must lie in the
surface's tangent plane, |t . n| <= TRANSITION_TANGENT_TOLERANCE (1e-3, 0.057 deg), on both sides. A path that
meets the surface at an angle is a nonsmooth transition: it is allowed with `stop: true` on the segment that ends
there.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

from tcmpc.constants import TRANSITION_TANGENT_TOLERANCE
from tcmpc.lint.context import Finding, LintContext

CODE = "HM002"


def check(context: LintContext) -> Iterator[Finding]:
    if context.junctions is None:
        return
    for j in context.junctions:
        if j.transition is None or j.stop or j.tangent_offset <= TRANSITION_TANGENT_TOLERANCE:
            continue
        angle = math.degrees(math.asin(min(1.0, j.tangent_offset)))
        surface = j.contact_out if j.transition == "make" else j.contact_in
        yield Finding(
            CODE,
            ("task", "path", j.index),
            f"the path meets surface {surface!r} at {angle:.3g} deg to its plane at the end of segment "
            f"{j.index + 1} (contact {j.transition}, s = {j.s:.4f} m), crossed at speed",
            f"add `stop: true` to segment {j.index + 1} (a nonsmooth transition), or make the path tangent "
            "to the surface there",
        )
