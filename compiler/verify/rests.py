"""The rests inside an exported trajectory, read from its joint velocities alone.

A rest is a run of samples at which every joint stands still (|q-dot| within REST_VELOCITY), or where a force is
built up or released with the tip not sliding (`pressing`: the references then move only into the compliant
surface, as the certificate's rest check allows); the runs that hold
the first or the last sample are the plan's ends, not rests inside it. The time law says which of these the task
asks for and why the others are there; this count is the certificate's own, from the exported columns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.trajectory import Trajectory

from .tolerances import REST_VELOCITY


@dataclass(frozen=True)
class Rest:
    """A run of samples at rest: from `start` to `end` [s], at path parameter `s` [m]."""

    start: float
    end: float
    s: float

    def as_dict(self) -> dict:
        return {"start": self.start, "end": self.end, "s": self.s}


def rests_inside(trajectory: Trajectory, pressing: np.ndarray | None = None) -> tuple[Rest, ...]:
    """Every rest between the trajectory's first and last samples, in order; `pressing`, shape (n,), marks the
    samples pressing in place that count as still (`contact.pressing_in_place`)."""
    tr = trajectory
    still = np.abs(tr.qd).max(axis=1) <= REST_VELOCITY if len(tr) else np.zeros(0, dtype=bool)
    if pressing is not None:
        still = still | pressing
    edges = np.flatnonzero(np.diff(still.astype(int)))
    starts = [0, *(edges + 1)]
    out = []
    for a, b in zip(starts, [*(edges + 1), len(tr)]):
        if still[a] and a > 0 and b < len(tr):
            out.append(Rest(float(tr.t[a]), float(tr.t[b - 1]), float(tr.s[a])))
    return tuple(out)
