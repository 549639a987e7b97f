"""One subproblem set up for planning: the leaves, the integration grid and everything sampled on it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tcmpc.model.collision import CollisionWorld
from tcmpc.model.forces import ForceProfile
from tcmpc.model.limits import PathLimits
from tcmpc.model.paths import Path
from tcmpc.model.robot import Robot
from tcmpc.model.scene import Scene
from tcmpc.model.split import Subproblem
from tcmpc.model.workcell import Workcell
from tcmpc.task import model as tm


@dataclass(frozen=True)
class Problem:
    """A subproblem ready for a planner.

    The task's world (robot, scene, collision world, path, forces, limits) is the workcell's, read through
    properties. The N leaves L_k sit at `leaves` [m]; `grid` holds every integration step between them (at most
    `options.step` apart, each leaf interval divided evenly, so that `grid[leaf_index[k]] == leaves[k]`).
    `y`, `dy`, `ddy` are y_d, y_d', y_d'' on the grid (shape (n, 3)), `force` f_d [N] (world frame, shape (n, 3)),
    `segment` the segment index of each grid interval's start. Limits are per grid point, read from the task's
    `PathLimits` (the segments' scales applied): `velocity_limit` (active joints, [rad/s], shape (n, nq)) and
    `torque_limit` (every joint, [Nm], shape (n, nv)).
    """

    cell: Workcell
    subproblem: Subproblem
    options: tm.PlannerOptions
    leaves: np.ndarray
    grid: np.ndarray
    leaf_index: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    ddy: np.ndarray
    force: np.ndarray
    segment: np.ndarray
    velocity_limit: np.ndarray
    torque_limit: np.ndarray
    q_start: np.ndarray
    t_start: float

    @property
    def n_leaves(self) -> int:
        return len(self.leaves)

    @property
    def task(self) -> tm.Task:
        return self.cell.task

    @property
    def robot(self) -> Robot:
        return self.cell.robot

    @property
    def scene(self) -> Scene:
        return self.cell.scene

    @property
    def world(self) -> CollisionWorld:
        return self.cell.world

    @property
    def path(self) -> Path:
        return self.cell.path

    @property
    def forces(self) -> ForceProfile:
        return self.cell.forces

    @property
    def limits(self) -> PathLimits:
        return self.cell.limits


def build_problem(
    cell: Workcell,
    subproblem: Subproblem,
    q_start: np.ndarray,
    t_start: float = 0.0,
    options: tm.PlannerOptions | None = None,
) -> Problem:
    """Set up a subproblem: N leaves equispaced in s over its range, the step grid, the path and force samples.

    `q_start` [rad] and `t_start` [s] are where and when the subproblem starts; `options` replace the task's
    planner options.
    """
    task, path = cell.task, cell.path
    options = options or task.planner
    n = options.samples
    leaves = np.linspace(subproblem.s_start, subproblem.s_end, n)
    spacing = (subproblem.s_end - subproblem.s_start) / (n - 1)
    steps = max(1, int(math.ceil(spacing / options.step - 1e-9)))
    grid = np.linspace(subproblem.s_start, subproblem.s_end, (n - 1) * steps + 1)
    grid[::steps] = leaves
    leaf_index = np.arange(n) * steps
    y, dy, ddy = path.evaluate(grid)
    segment = path.segment_index(grid)
    # A grid point on a junction belongs to the segment that starts there; the last point to the last segment.
    segment = np.minimum(segment, subproblem.last)
    force = cell.forces(grid, segment)
    velocity, torque = cell.limits.along(segment)
    return Problem(
        cell,
        subproblem,
        options,
        leaves,
        grid,
        leaf_index,
        y,
        dy,
        ddy,
        force,
        segment,
        velocity,
        torque,
        np.asarray(q_start, dtype=float),
        float(t_start),
    )
