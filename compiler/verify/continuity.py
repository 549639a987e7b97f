"""Check: q is the integral of q-dot, and q-dot the integral of q-ddot, between consecutive samples (no jump).

With the acceleration between samples a and b over one period h (it may step there), the trapezoid rule for q is
off by at most h^2 (|a| + |b|) / 8 and q-dot changes by at most h max(|a|, |b|): anything more is a jump. The
acceleration between two samples is bounded by the largest at them and their neighbours (a peak between samples
stays below what the neighbours show, up to CONTINUITY_SLACK).
"""

from __future__ import annotations

import numpy as np

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import CONTINUITY_SLACK, POSITION_CONSISTENCY, VELOCITY_CONSISTENCY
from .worst import exceeds, worst_index

NAME = "continuity of q and q-dot"


def check_continuity(ctx: CheckContext) -> CheckResult:
    """worst: the largest gap over what is allowed there, of q or of q-dot (a ratio; 1 is the allowance)."""
    tr, names = ctx.trajectory, ctx.robot.joint_names
    h = tr.period
    acc = np.abs(tr.qdd)
    padded = np.vstack([acc[:1], acc, acc[-1:]])
    window = np.maximum.reduce([padded[:-3], padded[1:-2], padded[2:-1], padded[3:]])
    gap = np.abs(np.diff(tr.q, axis=0) - 0.5 * h * (tr.qd[1:] + tr.qd[:-1]))
    allowed = CONTINUITY_SLACK * h * h * window / 4 + POSITION_CONSISTENCY
    jump = np.abs(np.diff(tr.qd, axis=0))
    allowed_jump = CONTINUITY_SLACK * h * window + VELOCITY_CONSISTENCY
    failures = []
    worst, where = 0.0, Where(0.0, 0.0)
    for value, limit, what, unit in (
        (gap, allowed, "continuity of q", " rad"),
        (jump, allowed_jump, "continuity of q-dot", " rad/s"),
    ):
        if not value.size:
            continue
        excess = value - limit
        k, j = worst_index(excess)
        if exceeds(excess[k, j], 0.0):
            failures.append(Failure(what, tr.t[k], tr.s[k], names[j], value[k, j], limit[k, j], unit))
        ratio = value / limit
        r = worst_index(ratio)
        if not ratio[r] <= worst:
            worst, where = float(ratio[r]), Where(float(tr.t[r[0]]), float(tr.s[r[0]]), names[r[1]])
    return CheckResult(NAME, worst, where, 1.0, "", tuple(failures))
