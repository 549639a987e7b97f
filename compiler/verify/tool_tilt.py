"""The tool's tilt on contact segments: the angle between the tool's axis and the contact surface's inward normal.

The tool's axis is the z axis of its tip frame (the frame the tool is mounted on, moved to the tip: the tool's
collision body runs along it from the flange to the tip), pointing from the flange to the tip; a tool held
straight into the surface has a tilt of 0. Computed from the exported joints with the robot model and the task's
surfaces, sample by sample.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tcmpc.model.robot import Robot
from tcmpc.model.scene import Scene
from tcmpc.task import model as tm
from tcmpc.trajectory import Trajectory


def tool_tilt(robot: Robot, scene: Scene, task: tm.Task, trajectory: Trajectory) -> np.ndarray:
    """The tilt of the tool's axis from its contact surface's inward normal at every sample [rad], shape (n,); NaN
    at samples off a contact segment."""
    model, data = robot.full_model, robot.full_model.createData()
    path = task.task.path
    out = np.full(len(trajectory), np.nan)
    for k, (q, segment) in enumerate(zip(trajectory.q, trajectory.segment)):
        contact = path[segment].contact if segment >= 0 else None
        if contact is None or contact not in scene.surfaces:
            continue
        pin.forwardKinematics(model, data, q)
        axis = pin.updateFramePlacement(model, data, robot.full_tip_frame).rotation[:, 2]
        inward = -scene.surfaces[contact].normal
        out[k] = float(np.arccos(np.clip(axis @ inward, -1.0, 1.0)))
    return out
