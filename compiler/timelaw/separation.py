"""Speed and separation monitoring in the time law: how far over its speed bound towards each person a law goes.

At a sample with configuration q and joint velocity v, every robot body b and person p have a distance d_bp
(coal, between the body and the person's capsules at the sample's absolute time: moving people at their own
times) and a speed towards each other v_bp, the velocity of the body's nearest point along the unit vector to
the person's nearest point (J(q) v at that point; moving away counts as 0). ISO/TS 15066's protective
separation distance allows v_bp <= (d_bp - S_p(0)) / (T_r + T_s / 2) (`tcmpc.model.people.Person.speed_bound`).
The ratio of v_bp to that bound, the largest over bodies and people, is what the piece's law is checked and
tightened against, with the joint velocity and torque ratios: the law is timed, its samples are checked, the
limits of the grid points that shape an over-fast sample are lowered, and the law is solved again. Where the
bound is zero or below (a person within S_p(0)) the ratio is RATIO_CAP; the windows of the moving obstacles,
which hold the people's parts with S_p(0) as their clearance, keep the robot waiting there instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from tcmpc.model.collision import obstacle_geometry
from tcmpc.model.people import Person
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import TrajectoryPart

#: The ratio of a sample that moves towards a person already within its protective distance at rest.
RATIO_CAP = 100.0


@dataclass(frozen=True)
class Approach:
    """The worst sample of a part for one person: its index, the body, distance [m], speed towards the person
    [m/s] and the speed allowed there [m/s]."""

    sample: int
    body: str
    distance: float
    speed: float
    allowed: float


def _transform(M: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(M.rotation, M.translation)


class SeparationMonitor:
    """Distances and approach speeds between the robot's bodies and the people of a workcell, with coal."""

    def __init__(self, cell: Workcell) -> None:
        robot = cell.robot
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.bodies = [(o.name, o.parentJoint, o.placement, o.geometry) for o in robot.geometry.geometryObjects]
        self.people: list[tuple[Person, list[tuple[object, coal.CollisionGeometry]]]] = [
            (person, [(part, obstacle_geometry(part)) for part in person.parts]) for person in cell.scene.people
        ]
        self.request = coal.DistanceRequest()

    def _nearest(self, body: coal.CollisionGeometry, M: pin.SE3, person: int, t: float) -> tuple[float, np.ndarray]:
        """The distance [m] from a body placed at M to a person's capsules at time t, and the unit direction from
        the body's nearest point to the person's (world frame) together with that point: shape (2, 3)."""
        best, points = np.inf, np.zeros((2, 3))
        tb = _transform(M)
        for part, geometry in self.people[person][1]:
            result = coal.DistanceResult()
            d = coal.distance(body, tb, geometry, _transform(part.placement(t)), self.request, result)
            if d < best:
                best = float(d)
                points = np.array([result.getNearestPoint1(), result.getNearestPoint2()])
        return best, points

    def sample(self, q: np.ndarray, v: np.ndarray, t: float) -> list[list[tuple[float, float]]]:
        """Per person, per body: (distance [m], speed towards the person [m/s]) at active q [rad], v [rad/s] and
        absolute time t [s]."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        out = []
        for k in range(len(self.people)):
            row = []
            for _, joint, placement, geometry in self.bodies:
                oMi = data.oMi[joint]
                d, (p_robot, p_person) = self._nearest(geometry, oMi * placement, k, t)
                gap = p_person - p_robot
                norm = float(np.linalg.norm(gap))
                if joint == 0 or norm < 1e-12:
                    row.append((d, 0.0))
                    continue
                twist = pin.getVelocity(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
                velocity = twist.linear + np.cross(twist.angular, p_robot - oMi.translation)
                row.append((d, float(velocity @ gap) / norm))
            out.append(row)
        return out

    def worst(self, part: TrajectoryPart, start: float) -> tuple[np.ndarray, list[Approach | None]]:
        """Per sample of a part that starts at absolute time `start` [s], the largest ratio of a speed towards a
        person to its bound (0 at rest or moving away), and per person its worst sample."""
        active = self.robot.active_index
        ratios = np.zeros(len(part.t))
        worst: list[Approach | None] = [None] * len(self.people)
        worst_ratio = [-np.inf] * len(self.people)
        for i in range(len(part.t)):
            if part.rest[i] or not np.any(part.qd[i, active]):
                continue
            for k, row in enumerate(self.sample(part.q[i, active], part.qd[i, active], start + float(part.t[i]))):
                person = self.people[k][0]
                for b, (d, speed) in enumerate(row):
                    if speed <= 0.0:
                        continue
                    allowed = float(person.speed_bound(d))
                    ratio = speed / allowed if allowed > 0.0 else RATIO_CAP
                    ratio = min(ratio, RATIO_CAP)
                    ratios[i] = max(ratios[i], ratio)
                    if ratio > worst_ratio[k]:
                        worst_ratio[k] = ratio
                        worst[k] = Approach(i, self.bodies[b][0], d, speed, allowed)
        return ratios, worst


def separation_ratios(cell: Workcell, part: TrajectoryPart, start: float) -> np.ndarray:
    """Per sample of a part that starts at absolute time `start` [s]: the largest speed towards a person over the
    speed its protective separation distance allows (zeros without people)."""
    if not cell.scene.people:
        return np.zeros(len(part.t))
    return SeparationMonitor(cell).worst(part, start)[0]
