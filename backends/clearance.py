"""Distances between the robot and each obstacle over a trajectory, for the clearance plot.

The minimum distance [m] of the arm's bodies (every robot collision body but the tool) and of the tool to each
obstacle, moving obstacles placed at each sample's time, computed with coal on the robot's own collision bodies.
Bodies fixed to the base are left out against static obstacles (nothing in the plan can change that distance; the
planner and the certificate leave them out too). What each distance must keep: `scene.clearance`, except the tool
from the obstacle of a contact surface on the contact segment and the free segments next to it: there its tip may
touch, so the tool's distance is signed (negative when it goes in) and must stay above -CONTACT_PENETRATION, as the
planner and the certificate check it. People's parts
are left out: the separation plot (`tcmpc.backends.separation`) shows them against S_p.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from tcmpc.constants import CONTACT_PENETRATION
from tcmpc.model.collision import obstacle_geometry
from tcmpc.model.robot import TOOL_BODY, body_labels
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory


@dataclass(frozen=True)
class ObstacleClearance:
    """One obstacle's distances [m] at the sampled times t [s], shape (n,); `tool` (signed: negative where the tool
    goes in) and its requirement are None without a tool body. `arm` is all inf when no arm body is checked against
    the obstacle."""

    name: str
    t: np.ndarray
    arm: np.ndarray
    tool: np.ndarray | None
    required: float
    tool_required: np.ndarray | None


def sample_rows(n: int, most: int) -> np.ndarray:
    """At most `most` row indices spread evenly over n rows, first and last included."""
    if n <= most:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, most).round().astype(int))


def _touched(cell: Workcell, segment: int) -> str | None:
    return cell.world.touching_obstacle(segment) if segment >= 0 else None


def clearances(cell: Workcell, trajectory: Trajectory, most: int) -> list[ObstacleClearance]:
    """The distances of the robot to every obstacle at no more than `most` samples of the trajectory."""
    robot = cell.robot
    objects = list(robot.geometry.geometryObjects)
    labels = body_labels(robot)
    tool = labels.index(TOOL_BODY) if TOOL_BODY in labels else None
    rows = sample_rows(len(trajectory), most)
    data = robot.model.createData()
    request = coal.DistanceRequest()
    obstacles = [o for o in cell.scene.obstacles if o.clearance is None]
    arm = np.full((len(obstacles), len(rows)), np.inf)
    tool_distance = np.full((len(obstacles), len(rows)), np.nan)
    q_active = trajectory.q[:, robot.active_index]
    shapes = [obstacle_geometry(o) for o in obstacles]
    touched = [_touched(cell, int(trajectory.segment[row])) for row in rows]
    for i, row in enumerate(rows):
        pin.forwardKinematics(robot.model, data, q_active[row])
        t = float(trajectory.t[row])
        for k, obstacle in enumerate(obstacles):
            M = obstacle.placement(t)
            where = coal.Transform3s(M.rotation, M.translation)
            for b, body in enumerate(objects):
                if body.parentJoint == 0 and not obstacle.moving:
                    continue
                placed = data.oMi[body.parentJoint] * body.placement
                d = coal.distance(
                    body.geometry,
                    coal.Transform3s(placed.rotation, placed.translation),
                    shapes[k],
                    where,
                    request,
                    coal.DistanceResult(),
                )
                if b == tool:
                    tool_distance[k, i] = d
                else:
                    arm[k, i] = min(arm[k, i], d)
    times = trajectory.t[rows]
    out = []
    for k, obstacle in enumerate(obstacles):
        tool_required = None
        if tool is not None:
            tool_required = np.array(
                [-CONTACT_PENETRATION if name == obstacle.name else cell.scene.clearance for name in touched]
            )
        out.append(
            ObstacleClearance(
                obstacle.name,
                times,
                arm[k],
                tool_distance[k] if tool is not None else None,
                cell.scene.clearance,
                tool_required,
            )
        )
    return out
