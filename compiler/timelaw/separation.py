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

import coal
import numpy as np
import pinocchio as pin

from tcmpc.model.collision import bounding_radius, obstacle_geometry
from tcmpc.model.scene import Person, SceneObstacle
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import TrajectoryPart

#: The ratio of a sample that moves towards a person already within its protective distance at rest.
RATIO_CAP = 100.0


def _transform(M: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(M.rotation, M.translation)


class SeparationMonitor:
    """Distances and approach speeds between the robot's bodies and the people of a workcell, with coal."""

    def __init__(self, cell: Workcell) -> None:
        robot = cell.robot
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.bodies = [
            (o.name, o.parentJoint, o.placement, o.geometry, bounding_radius(o.geometry))
            for o in robot.geometry.geometryObjects
        ]
        self.people: list[tuple[Person, list[tuple[SceneObstacle, coal.CollisionGeometry]]]] = [
            (person, [(part, obstacle_geometry(part)) for part in person.parts]) for person in cell.scene.people
        ]
        self.request = coal.DistanceRequest()

    def _nearest(
        self, body: coal.CollisionGeometry, M: pin.SE3, parts: list[tuple[pin.SE3, float, coal.CollisionGeometry]]
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """The distance [m] from a body placed at M to a person's capsules placed as given, and the nearest points
        on the body and on the person (world frame)."""
        best, p_body, p_person = np.inf, np.zeros(3), np.zeros(3)
        tb = _transform(M)
        for placement, _, geometry in parts:
            result = coal.DistanceResult()
            d = coal.distance(body, tb, geometry, _transform(placement), self.request, result)
            if d < best:
                best, p_body, p_person = (
                    float(d),
                    np.array(result.getNearestPoint1()),
                    np.array(result.getNearestPoint2()),
                )
        return best, p_body, p_person

    def sample(self, q: np.ndarray, v: np.ndarray, t: float) -> list[list[tuple[float, float]]]:
        """Per person, per moving body: (distance [m], speed towards the person [m/s]) at active q [rad], v [rad/s]
        and absolute time t [s], for the pairs that may go faster than their bound; a pair whose bounding spheres
        are far enough apart for the body's fastest point to be within the bound is left out."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        placed = []
        for _, joint, placement, geometry, radius in self.bodies:
            if joint == 0:
                continue  # fixed to the base: it does not move towards anyone
            oMi = data.oMi[joint]
            twist = pin.getVelocity(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
            M = oMi * placement
            origin_speed = twist.linear + np.cross(twist.angular, M.translation - oMi.translation)
            top = float(np.linalg.norm(origin_speed)) + float(np.linalg.norm(twist.angular)) * radius
            placed.append((oMi, M, geometry, twist, top))
        centres = np.array([p[1].translation for p in placed])
        radii = np.array([self.bodies[k][4] for k in range(len(self.bodies)) if self.bodies[k][1] != 0])
        fastest = np.array([p[4] for p in placed])
        out = []
        for person, parts in self.people:
            where = [(part.placement(t), part.bounding_radius(), geometry) for part, geometry in parts]
            part_centres = np.array([w[0].translation for w in where])
            part_radii = np.array([w[1] for w in where])
            gaps = np.linalg.norm(centres[:, None, :] - part_centres[None, :, :], axis=2) - part_radii[None, :]
            apart = gaps.min(axis=1) - radii
            # Where even the fastest point of a body keeps its bound at the spheres' distance, it keeps it at the
            # body's real distance, which is no smaller.
            maybe = np.flatnonzero(person.speed_bound(apart) < fastest)
            row = []
            for b in maybe:
                oMi, M, geometry, twist, _ = placed[int(b)]
                d, p_robot, p_person = self._nearest(geometry, M, where)
                gap = p_person - p_robot
                norm = float(np.linalg.norm(gap))
                velocity = twist.linear + np.cross(twist.angular, p_robot - oMi.translation)
                row.append((d, float(velocity @ gap) / norm if norm > 1e-12 else 0.0))
            out.append(row)
        return out

    def ratios(self, part: TrajectoryPart, start: float) -> np.ndarray:
        """Per sample of a part that starts at absolute time `start` [s], the largest ratio of a speed towards a
        person to its bound (exact where it may exceed 1; 0 at rest, moving away, or where it is clearly below 1)."""
        active = self.robot.active_index
        ratios = np.zeros(len(part.t))
        for i in range(len(part.t)):
            if part.rest[i] or not np.any(part.qd[i, active]):
                continue
            for k, row in enumerate(self.sample(part.q[i, active], part.qd[i, active], start + float(part.t[i]))):
                person = self.people[k][0]
                for d, speed in row:
                    if speed <= 0.0:
                        continue
                    allowed = float(person.speed_bound(d))
                    ratio = speed / allowed if allowed > 0.0 else RATIO_CAP
                    ratios[i] = max(ratios[i], min(ratio, RATIO_CAP))
        return ratios


def separation_ratios(cell: Workcell, part: TrajectoryPart, start: float) -> np.ndarray:
    """Per sample of a part that starts at absolute time `start` [s]: the largest speed towards a person over the
    speed its protective separation distance allows, where it may exceed 1 (zeros without people)."""
    if not cell.scene.people:
        return np.zeros(len(part.t))
    return SeparationMonitor(cell).ratios(part, start)
