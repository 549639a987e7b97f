"""One subproblem set up for planning: the leaves, the integration grid and everything sampled on it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tcmpc.model.collision import CollisionWorld
from tcmpc.model.forces import ForceProfile
from tcmpc.model.paths import Path
from tcmpc.model.robot import Robot
from tcmpc.model.scene import Scene
from tcmpc.model.split import Subproblem
from tcmpc.task import model as tm


@dataclass(frozen=True)
class Problem:
    """A subproblem ready for a planner.

    The N leaves L_k sit at `leaves` [m]; `grid` holds every integration step between them (at most
    `options.step` apart, each leaf interval divided evenly, so that `grid[leaf_index[k]] == leaves[k]`).
    `y`, `dy`, `ddy` are y_d, y_d', y_d'' on the grid (shape (n, 3)), `force` f_d [N] (world frame, shape (n, 3)),
    `segment` the segment index of each grid interval's start. Limits are per grid point, with the segments'
    `limits` scales applied: `velocity_limit` (active joints, [rad/s]) and `torque_limit` (every joint, [Nm]).
    """

    task: tm.Task
    robot: Robot
    scene: Scene
    world: CollisionWorld
    path: Path
    forces: ForceProfile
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


def build_problem(
    task: tm.Task,
    robot: Robot,
    scene: Scene,
    world: CollisionWorld,
    path: Path,
    forces: ForceProfile,
    subproblem: Subproblem,
    q_start: np.ndarray,
    t_start: float = 0.0,
    options: tm.PlannerOptions | None = None,
) -> Problem:
    """Set up a subproblem: N leaves equispaced in s over its range, the step grid, the path and force samples."""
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
    force = forces(grid, segment)
    limits = robot.full_limits
    velocity = np.tile(robot.limits.velocity, (len(grid), 1))
    torque = np.tile(limits.torque, (len(grid), 1))
    for k, seg in enumerate(task.task.path):
        if seg.limits is not None:
            mask = segment == k
            velocity[mask] *= seg.limits.velocity_scale
            torque[mask] *= seg.limits.torque_scale
    return Problem(
        task,
        robot,
        scene,
        world,
        path,
        forces,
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
