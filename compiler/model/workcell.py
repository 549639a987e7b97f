"""A task turned into the objects the planning stages work on: robot, scene, collision world, path, forces, limits.

Built once per task, after lint: `build_workcell` assumes a task that lints clean.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np

from tcmpc.constants import IK_TOLERANCE, Q_INIT_TOLERANCE
from tcmpc.errors import TcmpcError
from tcmpc.task.model import Task

from .collision import CollisionWorld
from .forces import ForceProfile
from .ik import initial_configuration, solve_position_ik
from .kinematics import Kinematics
from .limits import PathLimits, path_limits
from .paths import Path, build_path
from .people import people_with
from .robot import Robot, load_robot
from .scene import Scene, build_scene
from .split import Subproblem, split
from .tool_axis import preferred_axis


class NoStartConfiguration(TcmpcError):
    """No collision-free configuration puts the tool tip at task.start (only when q_init is left out)."""


@dataclass(frozen=True)
class Workcell:
    """Everything the planners, the time law and the verifier share about one task."""

    task: Task
    robot: Robot
    scene: Scene
    world: CollisionWorld
    path: Path
    forces: ForceProfile
    subproblems: tuple[Subproblem, ...]
    limits: PathLimits


def build_workcell(task: Task) -> Workcell:
    """The workcell of a task that lints clean."""
    robot = load_robot(task.robot, FsPath(task.source.directory))
    scene = build_scene(task.scene, people_with(task.scene, robot))
    path = build_path(task.task)
    return Workcell(
        task,
        robot,
        scene,
        CollisionWorld(robot, scene, task),
        path,
        ForceProfile(task, path),
        tuple(split(task, path)),
        path_limits(task, robot),
    )


def start_configuration(cell: Workcell, rng: np.random.Generator) -> np.ndarray:
    """q at the start of the task [rad]: q_init moved onto task.start (lint allows it 1 mm off), or IK.

    Raises:
        NoStartConfiguration: q_init is left out and no collision-free, regular IK solution was found.
    """
    robot, start = cell.robot, cell.path(0.0)
    if cell.task.robot.q_init is not None:
        q = robot.to_model_units(cell.task.robot.q_init)
        refined, error = solve_position_ik(robot, start, q)
        if error <= IK_TOLERANCE and np.linalg.norm(refined - q) < 10 * Q_INIT_TOLERANCE:
            return refined
        return q
    kin = Kinematics(robot)

    def acceptable(q: np.ndarray) -> bool:
        sigma = kin.pseudoinverse(kin.tip_jacobian(q)[1])[1]
        return not kin.singular(sigma) and cell.world.first_collision(q, 0, 0.0) is None

    axis = preferred_axis(cell.task.task.path[0], cell.scene) if cell.task.task.path else None
    found = initial_configuration(robot, start, rng, acceptable, axis=axis)
    if found is None:
        raise NoStartConfiguration("no collision-free configuration puts the tool tip at task.start; give q_init")
    return found
