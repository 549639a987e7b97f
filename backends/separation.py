"""Separation between the robot and each person over a trajectory, for the separation plot.

Per person, at no more than `most` samples: the smallest distance [m] of any robot body to the person's capsules
(moving people at the sample's time, coal) and, for the body with the smallest margin, the protective separation
distance S_p it must keep there (its speed towards the person from J(q) v at its nearest point; see
`tcmpc.model.scene.Person`), with S_p at rest for reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from tcmpc.model.collision import obstacle_geometry
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory

from .clearance import sample_rows


@dataclass(frozen=True)
class PersonSeparation:
    """One person's distances at the sampled times t [s], shape (n,): `distance` the smallest over the robot's
    bodies [m], `protective` S_p of the body with the smallest margin [m], `margin` that margin [m], `at_rest` S_p
    with the robot at rest [m]."""

    name: str
    t: np.ndarray
    distance: np.ndarray
    protective: np.ndarray
    margin: np.ndarray
    at_rest: float


def separations(cell: Workcell, trajectory: Trajectory, most: int) -> list[PersonSeparation]:
    """The separation of the robot from every person at no more than `most` samples of the trajectory."""
    robot = cell.robot
    objects = list(robot.geometry.geometryObjects)
    rows = sample_rows(len(trajectory), most)
    data = robot.model.createData()
    request = coal.DistanceRequest()
    active = robot.active_index
    out = []
    for person in cell.scene.people:
        shapes = [(part, obstacle_geometry(part)) for part in person.parts]
        distance, protective, margin = (np.full(len(rows), np.inf) for _ in range(3))
        for i, row in enumerate(rows):
            pin.forwardKinematics(robot.model, data, trajectory.q[row, active], trajectory.qd[row, active])
            t = float(trajectory.t[row])
            for body in objects:
                placed = data.oMi[body.parentJoint] * body.placement
                where = coal.Transform3s(placed.rotation, placed.translation)
                best, result = np.inf, coal.DistanceResult()
                for part, shape in shapes:
                    M = part.placement(t)
                    candidate = coal.DistanceResult()
                    d = coal.distance(
                        body.geometry, where, shape, coal.Transform3s(M.rotation, M.translation), request, candidate
                    )
                    if d < best:
                        best, result = float(d), candidate
                speed = 0.0
                if body.parentJoint != 0:
                    p_robot, p_person = np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2())
                    gap = p_person - p_robot
                    twist = pin.getVelocity(robot.model, data, body.parentJoint, pin.LOCAL_WORLD_ALIGNED)
                    velocity = twist.linear + np.cross(twist.angular, p_robot - data.oMi[body.parentJoint].translation)
                    norm = float(np.linalg.norm(gap))
                    speed = float(velocity @ gap) / norm if norm > 1e-12 else 0.0
                s_p = float(person.protective_distance(speed))
                distance[i] = min(distance[i], best)
                if best - s_p < margin[i]:
                    margin[i], protective[i] = best - s_p, s_p
        out.append(
            PersonSeparation(person.name, trajectory.t[rows], distance, protective, margin, person.rest_distance)
        )
    return out


def fastest_approach(cell: Workcell, trajectory: Trajectory, person: str, within: float) -> float:
    """The largest speed [m/s] of any robot body towards `person` (at its nearest point, J(q) v) at a sample where
    that body is within `within` [m] of the person; 0 if none is (or none moves towards them)."""
    robot = cell.robot
    target = next(p for p in cell.scene.people if p.name == person)
    shapes = [(part, obstacle_geometry(part)) for part in target.parts]
    data = robot.model.createData()
    request = coal.DistanceRequest()
    active = robot.active_index
    fastest = 0.0
    for row in range(len(trajectory)):
        pin.forwardKinematics(robot.model, data, trajectory.q[row, active], trajectory.qd[row, active])
        t = float(trajectory.t[row])
        placed_parts = [(part.placement(t), shape) for part, shape in shapes]
        for body in robot.geometry.geometryObjects:
            if body.parentJoint == 0:
                continue
            placed = data.oMi[body.parentJoint] * body.placement
            where = coal.Transform3s(placed.rotation, placed.translation)
            best, result = np.inf, coal.DistanceResult()
            for M, shape in placed_parts:
                candidate = coal.DistanceResult()
                d = coal.distance(
                    body.geometry, where, shape, coal.Transform3s(M.rotation, M.translation), request, candidate
                )
                if d < best:
                    best, result = float(d), candidate
            if best > within:
                continue
            p_robot, p_person = np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2())
            gap = p_person - p_robot
            twist = pin.getVelocity(robot.model, data, body.parentJoint, pin.LOCAL_WORLD_ALIGNED)
            velocity = twist.linear + np.cross(twist.angular, p_robot - data.oMi[body.parentJoint].translation)
            fastest = max(fastest, float(velocity @ gap) / max(float(np.linalg.norm(gap)), 1e-12))
    return fastest
