"""What every check reads: the task's world and the trajectory, with the arrays several checks need computed once."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tcmpc.model.paths import Path
from tcmpc.model.robot import Robot
from tcmpc.model.scene import Scene
from tcmpc.model.split import Subproblem
from tcmpc.model.workcell import Workcell
from tcmpc.task import model as tm
from tcmpc.trajectory import Trajectory

from .contact import coulomb_friction, surface_properties
from .limits import limits_at_samples


@dataclass(frozen=True)
class CheckContext:
    """The shared, read-only input of the checks (every array is read-only).

    velocity_limit [rad/s] and torque_limit [Nm]: each sample's limits, shape (n, nq) of the full model;
    torque [Nm]: the torques recomputed by RNEA from q, q-dot, q-ddot plus J^T (f - f_mu) for the desired contact
    force f and the surface's friction f_mu on the sliding tip, shape (n, nq); tip [m]: the tool tip by forward
    kinematics, shape (n, 3).
    """

    task: tm.Task
    robot: Robot
    scene: Scene
    path: Path
    subproblems: tuple[Subproblem, ...]
    trajectory: Trajectory
    velocity_limit: np.ndarray
    torque_limit: np.ndarray
    torque: np.ndarray
    tip: np.ndarray

    @property
    def velocity_ratio(self) -> np.ndarray:
        """|q-dot| over its limit at every sample, shape (n, nq)."""
        return np.abs(self.trajectory.qd) / self.velocity_limit

    @property
    def torque_ratio(self) -> np.ndarray:
        """The larger of the exported and the recomputed |torque| over its limit, shape (n, nq)."""
        return np.maximum(np.abs(self.trajectory.tau), np.abs(self.torque)) / self.torque_limit


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def inverse_dynamics(robot: Robot, trajectory: Trajectory, task: tm.Task) -> np.ndarray:
    """RNEA torques with the desired contact force at every sample [Nm], shape (n, nq), plus the Coulomb friction
    of the task's pressed surfaces against the tip's sliding (`contact.coulomb_friction`)."""
    tr = trajectory
    model, data = robot.full_model, robot.full_model.createData()
    _, friction = surface_properties(task, tr.segment)
    out = np.empty_like(tr.tau)
    for k in range(len(tr)):
        out[k] = pin.rnea(model, data, tr.q[k], tr.qd[k], tr.qdd[k])
        if tr.force[k].any():
            J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            out[k] += J.T @ (tr.force[k] - coulomb_friction(friction[k], tr.force[k], J @ tr.qd[k]))
    return out


def tip_positions(robot: Robot, trajectory: Trajectory) -> np.ndarray:
    """The tool tip by forward kinematics at every sample [m], shape (n, 3)."""
    model, data = robot.full_model, robot.full_model.createData()
    out = np.empty((len(trajectory), 3))
    for k, q in enumerate(trajectory.q):
        pin.forwardKinematics(model, data, q)
        out[k] = pin.updateFramePlacement(model, data, robot.full_tip_frame).translation
    return out


def check_context(cell: Workcell, trajectory: Trajectory) -> CheckContext:
    """The context of a trajectory of a task's workcell (its task, robot, scene, path and subproblems)."""
    velocity, torque = limits_at_samples(cell.task, cell.robot, trajectory.segment)
    return CheckContext(
        cell.task,
        cell.robot,
        cell.scene,
        cell.path,
        cell.subproblems,
        trajectory,
        _read_only(velocity),
        _read_only(torque),
        _read_only(inverse_dynamics(cell.robot, trajectory, cell.task)),
        _read_only(tip_positions(cell.robot, trajectory)),
    )
