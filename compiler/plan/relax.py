"""Relaxing a found first-order path: smoothing its joint path in the null space, on the leaves.

A first-order branch turns wherever its residual input changed; the time law must then slow down where the
joint path curves sharply (the torques' curvature term). Between the branch's rest points, each sample moves a
little towards the midpoint of its neighbours, along the null space only (so the tip stays on the path), and is
corrected back onto its leaf; a move that breaks a check (collision, joint limit, singularity, holding torque) is
not made. The rest points and the s of every sample stay.
"""

from __future__ import annotations

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .budget import CHECK_EVERY
from .checks import SampleChecker
from .motion import check_step, evaluate, project
from .problem import Problem
from .result import PlannedPath

#: Sweeps over the path, and the fraction of the way to the neighbours' midpoint each takes.
SWEEPS = 6
STEP = 0.7


def relax(problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath) -> PlannedPath:
    """The path with its joint path smoothed between rest points (moving obstacles are checked at its times)."""
    q = path.q.copy()
    grid_of = np.clip(np.searchsorted(problem.grid, path.s - 1e-12), 0, len(problem.grid) - 1)
    movable = ~path.rest.copy()
    movable[0] = movable[-1] = False
    index = np.flatnonzero(movable)
    if len(index) == 0:
        return path
    for _ in range(SWEEPS):
        target = 0.5 * (q[index - 1] + q[index + 1]) - q[index]
        moved = q.copy()
        states = {}
        for i, (k, delta) in enumerate(zip(index, target)):
            if i % CHECK_EVERY == 0:
                checker.deadline.check()
            g = int(grid_of[k])
            state = evaluate(kin, q[k])
            null = delta - state.J_pinv @ (state.J @ delta)
            states[k] = project(kin, q[k] + STEP * null, problem.y[g])
            moved[k] = states[k].q
        ok = np.ones(len(q), dtype=bool)
        for i, k in enumerate(index):
            if i % CHECK_EVERY == 0:
                checker.deadline.check()
            g = int(grid_of[k])
            segment = int(problem.segment[g])
            s = float(problem.grid[g])
            t_before, t_at, t_after = path.t[k - 1], path.t[k], path.t[k + 1]
            if check_step(problem, kin, checker, moved[k - 1], states[k], g, t_before, t_at, segment, s) is not None:
                ok[k] = False
                continue
            # the step to the next sample must be free too
            if checker.collision(moved[k], moved[k + 1], t_at, t_after, segment, s) is not None:
                ok[k] = False
        q = np.where(ok[:, None], moved, q)
    return PlannedPath(path.s.copy(), q, path.t.copy(), path.rest.copy())
