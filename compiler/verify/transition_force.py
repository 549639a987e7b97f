"""Check: no desired force where contact is made or broken at speed (between segments of different contact, without
a stop between them)."""

from __future__ import annotations

import numpy as np

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import TRANSITION_FORCE
from .worst import exceeds

NAME = "no desired force where contact is made or broken at speed"


def check_transition_force(ctx: CheckContext) -> CheckResult:
    """worst: the largest desired force |f_d| at such a transition point [N], interpolated in s from the samples
    on either side (0 when the path has no such transition)."""
    tr, segments = ctx.trajectory, ctx.task.task.path
    failures = []
    worst, where = 0.0, Where(0.0, 0.0, "desired force")
    for j in range(len(segments) - 1):
        seg_in, seg_out = segments[j], segments[j + 1]
        if seg_in.contact == seg_out.contact or seg_in.stop:
            continue
        s_j = float(ctx.path.offsets[j + 1])
        crossing = np.flatnonzero((tr.segment[:-1] == j) & (tr.segment[1:] == j + 1))
        for k in crossing:
            force = np.linalg.norm(tr.force[k : k + 2], axis=1)
            ds = tr.s[k + 1] - tr.s[k]
            at = force[0] + (force[1] - force[0]) * ((s_j - tr.s[k]) / ds if ds else 0.0)
            if exceeds(at, TRANSITION_FORCE):
                failures.append(
                    Failure("force at a transition point", tr.t[k], s_j, "desired force", at, TRANSITION_FORCE, " N")
                )
            if not at <= worst:
                worst, where = float(at), Where(float(tr.t[k]), s_j, "desired force")
    return CheckResult(NAME, worst, where, TRANSITION_FORCE, " N", tuple(failures))
