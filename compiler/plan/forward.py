"""Forward only: a found branch without its runs back along the path.

A tree may reach the goal through a backward motion: it goes on to leaf a, backs down to an earlier leaf and
comes forwards again, through a part of the path it has done (a wipe going back over what it has wiped). Backward
motions help the search (they reconfigure the arm where going on fails); the executed plan must not run them.
Every such loop is cut on a leaf c it crosses both ways: the branch runs forwards to its first visit of c, then
reconfigures there at rest (a self-motion, by null-space feedback, checked like any planned motion) to the
configuration of its last visit of c before it reaches the loop's peak again, and goes on from there. The leaves
from the peak down are tried in turn; the refinement after this one (`shortcut`) then tries to spread the
reconfiguration along the path ahead, as it does with every self-motion at rest.
"""

from __future__ import annotations

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .checks import Rejection, SampleChecker
from .motion import loop_closure
from .problem import Problem
from .result import PlannedPath
from .stops import NO_MOTION

#: Two samples' s closer than this are on the same leaf [m].
SAME_S = 1e-12


def forward_only(
    problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath
) -> tuple[PlannedPath, Rejection | None]:
    """The path with every run back along it cut out (s never decreases), or the path as far as it could be cut
    and the rejection of the last cut tried (every leaf of a loop failed)."""
    while True:
        back = np.flatnonzero(np.diff(path.s) < -NO_MOTION)
        if not len(back):
            return path, None
        cut = _cut_loop(problem, kin, checker, path, int(back[0]))
        if isinstance(cut, Rejection):
            return path, cut
        path = cut


def _cut_loop(
    problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath, p: int
) -> PlannedPath | Rejection:
    """The path with the loop that turns back at sample p cut on one of its leaves."""
    s = path.s
    peak = float(s[p])
    after = np.flatnonzero((np.arange(len(s)) > p) & (s >= peak - SAME_S))
    if not len(after):
        # The branch never comes back to where it turned (it cannot end so: the goal is the last leaf).
        return Rejection("no return", "", int(problem.segment[-1]), peak)
    r = int(after[0])
    low = float(s[p : r + 1].min())
    last: Rejection | None = None
    for leaf in np.flatnonzero((problem.leaves >= low - SAME_S) & (problem.leaves <= peak + SAME_S))[::-1]:
        c = float(problem.leaves[leaf])
        first_pass = np.flatnonzero(np.abs(s[: p + 1] - c) <= SAME_S)
        second_pass = np.flatnonzero(np.abs(s[p : r + 1] - c) <= SAME_S)
        if not len(first_pass) or not len(second_pass):
            continue
        i1, i2 = int(first_pass[-1]), p + int(second_pass[-1])
        joined = _closed(problem, kin, checker, path, i1, i2, int(leaf))
        if not isinstance(joined, Rejection):
            return joined
        last = joined
    return last if last is not None else Rejection("no leaf to cut on", "", int(problem.segment[-1]), peak)


def _closed(
    problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath, i1: int, i2: int, leaf: int
) -> PlannedPath | Rejection:
    """Samples 0..i1, a self-motion on `leaf` from q[i1] to q[i2] [rad] at rest, samples i2.. (the times after i1
    shifted back by the loop's duration less the self-motion's)."""
    closure = loop_closure(problem, kin, checker, path.q[i1], path.q[i2], leaf)
    if isinstance(closure, Rejection):
        return closure
    n = len(closure.q)
    t0, t2 = float(path.t[i1]), float(path.t[i2])
    g = int(problem.leaf_index[leaf])
    steps = (np.abs(np.diff(closure.q, axis=0)) / problem.velocity_limit[g]).max(axis=1)
    if problem.scene.moving:
        # The rest of the branch was checked against the obstacles at its own times: the self-motion takes the
        # loop's time span, and is checked at those times (its own checks saw the obstacles where they start).
        times = t0 + (t2 - t0) * np.concatenate([[0.0], np.cumsum(steps)]) / max(float(steps.sum()), 1e-12)
        segment = int(problem.segment[min(g, len(problem.segment) - 1)])
        for k in range(1, n):
            rejection = checker.collision(closure.q[k - 1], closure.q[k], times[k - 1], times[k], segment, closure.s[0])
            if rejection is not None:
                return rejection
        shift = 0.0
    else:
        # The time law re-times the path: the self-motion takes the planner's timing at the joint velocity limits.
        times = t0 + np.concatenate([[0.0], np.cumsum(steps)])
        shift = float(times[-1]) - t2
    rest_mid = np.zeros(n - 2, dtype=bool)
    return PlannedPath(
        np.concatenate([path.s[: i1 + 1], closure.s[1:-1], path.s[i2:]]),
        np.concatenate([path.q[: i1 + 1], closure.q[1:-1], path.q[i2:]]),
        np.concatenate([path.t[: i1 + 1], times[1:-1], path.t[i2:] + shift]),
        np.concatenate([path.rest[: i1 + 1] | _last(i1 + 1), rest_mid, path.rest[i2:] | _first(len(path) - i2)]),
    )


def _last(n: int) -> np.ndarray:
    flags = np.zeros(n, dtype=bool)
    flags[-1] = True
    return flags


def _first(n: int) -> np.ndarray:
    flags = np.zeros(n, dtype=bool)
    flags[0] = True
    return flags
