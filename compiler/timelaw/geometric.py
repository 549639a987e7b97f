"""Joint paths q(lambda) from the planner's samples: C2 cubic splines in joint-space arc length.

lambda is the arc length of the sampled joint path [rad] (monotonic even where s stands still, as in a
self-motion), so |q'(lambda)| is close to 1 everywhere: the parametrization time-optimal algorithms behave well
on. The task parameter s(lambda) travels along as a spline through the same samples. Pieces are split at the
planner's rest points (the ends, motion reversals, changes of the kind of motion) and wherever the sampled path
turns back on itself: the robot must stop there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from tcmpc.model.geometry import turn_cosines
from tcmpc.plan.result import PlannedPath

#: Samples closer than this in joint space are merged [rad] (a wait, a repeated vertex, a snap onto a target):
#: a spline through two nearly equal samples turns sharply between them.
MIN_STEP = 1e-7
#: Steps shorter than this do not define a direction (cusp detection) [rad], and pieces shorter than
#: MIN_PIECE_LENGTH between two rests are no motion (their ends coincide to that) [rad].
MIN_CUSP_STEP = 1e-6
MIN_PIECE_LENGTH = 1e-7
#: Consecutive joint-space steps turning by more than this are a corner or a cusp: the motion must stop there
#: [rad]. The planners' paths are C1 between their rest points (a turn of a few hundredths of a radian per step);
#: this catches a corner the planner did not mark.
CUSP_ANGLE = 0.5


@dataclass(frozen=True)
class JointPath:
    """q(lambda) and s(lambda) for lambda in [0, length]; `q` evaluates q, q', q'' (shape (n, nq))."""

    lam: np.ndarray
    q_spline: CubicSpline
    s_spline: CubicSpline
    planned_t: np.ndarray

    @property
    def length(self) -> float:
        return float(self.lam[-1])

    def q(self, lam: np.ndarray, order: int = 0) -> np.ndarray:
        return self.q_spline(lam, order)

    def s(self, lam: np.ndarray) -> np.ndarray:
        return self.s_spline(lam)

    def planned_time(self, lam: np.ndarray) -> np.ndarray:
        """The planner's time at lambda (linear between its samples) [s]."""
        return np.interp(lam, self.lam, self.planned_t)


@dataclass(frozen=True)
class Dwell:
    """A stretch of the planned path without joint motion: the planner waited there from t0 to t1 [s]."""

    q: np.ndarray
    s: float
    t0: float
    t1: float


def _cusps(q: np.ndarray) -> np.ndarray:
    cos, norms = turn_cosines(q)
    flags = np.zeros(len(q), dtype=bool)
    # The direction of a step shorter than MIN_CUSP_STEP is round-off, not a turn of the path.
    flags[1:-1] = (cos < np.cos(CUSP_ANGLE)) & (norms[:-1] > MIN_CUSP_STEP) & (norms[1:] > MIN_CUSP_STEP)
    return flags


def split_pieces(path: PlannedPath) -> list[JointPath | Dwell]:
    """The planned path as joint paths between rest points, and dwells where it stands still."""
    rest = path.rest.copy() | _cusps(path.q)
    rest[0] = rest[-1] = True
    out: list[JointPath | Dwell] = []
    ends = np.flatnonzero(rest)
    for a, b in zip(ends[:-1], ends[1:]):
        q, s, t = path.q[a : b + 1], path.s[a : b + 1], path.t[a : b + 1]
        steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
        keep = np.concatenate([[True], steps > MIN_STEP])
        if keep.sum() < 2:
            if out and isinstance(out[-1], Dwell):
                out[-1] = Dwell(out[-1].q, out[-1].s, out[-1].t0, float(t[-1]))
            elif t[-1] > t[0]:
                out.append(Dwell(q[0].copy(), float(s[0]), float(t[0]), float(t[-1])))
            continue
        if np.sum(steps) < MIN_PIECE_LENGTH:
            continue
        q, s, t = q[keep], s[keep], t[keep]
        if not keep[-1]:  # the dropped tail sample was the rest point: end exactly there
            q[-1], s[-1], t[-1] = path.q[b], path.s[b], path.t[b]
        lam = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
        bc = "not-a-knot" if len(lam) > 3 else "natural"
        out.append(JointPath(lam, CubicSpline(lam, q, bc_type=bc), CubicSpline(lam, s, bc_type=bc), t))
    return out
