"""Check (cyclic tasks only): the joints end where they started, so that the cycle can repeat."""

from __future__ import annotations

import numpy as np

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import CLOSURE_TOLERANCE
from .worst import exceeds

NAME = "joint-space closure of the cycle"


def check_closure(ctx: CheckContext) -> CheckResult | None:
    """worst: |q(T) - q(0)| between the last and the first sample on the path [rad]; None for a task that is not
    cyclic (the check does not apply)."""
    if not ctx.task.task.cyclic:
        return None
    tr = ctx.trajectory
    rows = np.flatnonzero(tr.segment >= 0)
    closure = float(np.linalg.norm(tr.q[rows[-1]] - tr.q[rows[0]]))
    where = Where(float(tr.t[rows[-1]]), float(tr.s[rows[-1]]), "joints")
    failures = []
    if exceeds(closure, CLOSURE_TOLERANCE):
        failures.append(
            Failure("cyclic closure |q(T) - q(0)|", where.time, where.s, "joints", closure, CLOSURE_TOLERANCE, " rad")
        )
    return CheckResult(NAME, closure, where, CLOSURE_TOLERANCE, " rad", tuple(failures))
