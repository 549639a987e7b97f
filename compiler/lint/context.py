"""What a lint rule sees: the task and what is derived from it (robot, path, scene, forces), built once, lazily.

A part that cannot be built is None and its error is kept: a rule that needs it is then skipped, its cause being
reported by the rule that owns it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np

from tcmpc.constants import PATH_CHECK_STEP
from tcmpc.errors import PathGeometryError, RobotModelError
from tcmpc.model.forces import ForceProfile
from tcmpc.model.paths import Path, build_path
from tcmpc.model.people import people_with
from tcmpc.model.robot import Robot, load_robot, model_joint_names
from tcmpc.model.scene import Scene, build_scene
from tcmpc.model.transitions import Junction, junctions
from tcmpc.task.model import Task
from tcmpc.task.sourcemap import NodePath


@dataclass(frozen=True)
class Finding:
    """What a rule found: a code, the node at fault (`key=True` points at its key) and the message."""

    code: str
    path: NodePath
    message: str
    hint: str | None = None
    key: bool = False


class LintContext:
    """The task and what is derived from it, built on first use."""

    def __init__(self, task: Task, scene_rules: Sequence[Callable[[LintContext], Iterator[Finding]]] = ()) -> None:
        """`scene_rules` are the checks whose findings make the scene unusable for the rules after them."""
        self.task = task
        self._scene_rules = tuple(scene_rules)
        self.task_dir = FsPath(task.source.directory)
        self.robot_error: RobotModelError | None = None
        self.path_error: PathGeometryError | None = None

    @functools.cached_property
    def robot(self) -> Robot | None:
        try:
            return load_robot(self.task.robot, self.task_dir)
        except RobotModelError as exc:
            self.robot_error = exc
            return None

    @functools.cached_property
    def joint_names(self) -> list[str] | None:
        """The model's joint names, or None when the model cannot be read (TC101)."""
        try:
            return model_joint_names(self.task.robot, self.task_dir)
        except RobotModelError as exc:
            self.robot_error = exc
            return None

    @functools.cached_property
    def path(self) -> Path | None:
        try:
            return build_path(self.task.task)
        except PathGeometryError as exc:
            self.path_error = exc
            return None

    @functools.cached_property
    def scene(self) -> Scene | None:
        """The scene with its people, or None when a scene rule (TC201-TC204) found a problem that makes it
        unusable."""
        return build_scene(self.task.scene, people_with(self.task.scene, self.robot)) if self.scene_valid else None

    @functools.cached_property
    def scene_valid(self) -> bool:
        """Scene rules (TC201-TC204) found nothing: names are unique, shapes and normals usable."""
        return not any(any(True for _ in check(self)) for check in self._scene_rules)

    @functools.cached_property
    def forces(self) -> ForceProfile | None:
        return ForceProfile(self.task, self.path) if self.path is not None and self.scene_valid else None

    @functools.cached_property
    def junctions(self) -> list[Junction] | None:
        scene, forces = self.scene, self.forces
        if self.path is None or scene is None or forces is None:
            return None
        return junctions(self.task, self.path, scene, forces)

    @functools.cached_property
    def q_init(self) -> np.ndarray | None:
        """q_init [rad] when given, of the right length and inside the limits."""
        robot, given = self.robot, self.task.robot.q_init
        if robot is None or given is None or len(given) != robot.nq:
            return None
        q = robot.to_model_units(given)
        return q if np.all(q >= robot.limits.lower - 1e-9) and np.all(q <= robot.limits.upper + 1e-9) else None

    def sample(self, segment: int, step: float) -> np.ndarray:
        """s values along one segment, at most `step` apart (farther on a path longer than MAX_PATH_CHECK_POINTS
        steps, so that the path rules' work is bounded), both ends included."""
        assert self.path is not None
        return self.path.sample_segment(segment, step)

    @functools.cached_property
    def checked_points(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per segment, the s values `sample(segment, PATH_CHECK_STEP)` [m] and the path points there (shape
        (n, 3)), evaluated in one pass over the whole path for the path rules to share."""
        path = self.path
        assert path is not None
        s = [self.sample(k, PATH_CHECK_STEP) for k in range(len(path.segments))]
        points = path(np.concatenate(s))
        split = np.cumsum([len(x) for x in s])[:-1]
        return list(zip(s, np.split(points, split)))


Rule = Callable[[LintContext], Iterator[Finding]]
