"""Speed and separation monitoring in the time law: the bound along the path before the law is solved, and how far
over it a sampled law goes.

At a configuration q moving at joint velocity v, every robot body b and person p have a distance d_bp (coal,
between the body and the person's capsules) and a speed towards each other v_bp, the velocity of the body's
nearest point along the unit vector n to the person's nearest point (n . J_b(q) v; moving away counts as 0).
ISO/TS 15066's protective separation distance allows v_bp <= (d_bp - S_p(0)) / (T_r + T_s / 2)
(`tcmpc.model.people.Person.speed_bound`).

Before the law is solved (`separation_xmax`), along the joint path v = q' lambda-dot, so a standing person's
bound is one on x = lambda-dot^2 at every grid point: x <= (bound(d_bp) / (n . J_b q'))^2, next to the joint
velocity limits. A moving person's bound depends on when the law passes each point, which is not known before it
is solved, and is left to the check below. A bound at times fixed beforehand makes the law crawl past every point
the walker comes near, though the law timed by itself passes it before or after the walker: with a walker 1.0 m
behind the base of the people example, its law took 5.1 s with the bound over the walker's whole track, 6.0 s and
9.7 s with it within 0.2 s of the planner's times or at them exactly, and 0.95 s with the check alone.

After the law is solved (`separation_ratios`), its samples are checked at their own absolute times: the ratio of
v_bp to the bound, the largest over bodies and people, joins the joint velocity and torque ratios that the piece's
law is checked and tightened against (the limits of the grid points that shape an over-fast sample are lowered,
and the law solved again). Where the bound is zero or below (a person within S_p(0)) the ratio is RATIO_CAP; the
windows of the moving obstacles, which hold the people's parts with S_p(0) as their clearance, keep the robot
waiting there instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from tcmpc.model.collision import obstacle_geometry
from tcmpc.model.people import people_with
from tcmpc.model.robot import Robot
from tcmpc.model.scene import Person, SceneObstacle
from tcmpc.model.workcell import Workcell
from tcmpc.task import model as tm
from tcmpc.trajectory import TrajectoryPart

#: The ratio of a sample that moves towards a person already within its protective distance at rest.
RATIO_CAP = 100.0
#: Fraction of each separation bound the law keeps in reserve before it is solved: it bounds the speed at the grid
#: points, and between them the distance and the direction to the person change (the samples are checked against
#: the bound itself).
SEPARATION_RESERVE = 0.02


def _transform(M: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(M.rotation, M.translation)


@dataclass(frozen=True)
class _Body:
    """A moving robot body placed at a configuration: its joint's placement oMi, its own M, its geometry, the
    twist of its joint at the configuration's velocity (LOCAL_WORLD_ALIGNED), the centre of its bounding sphere
    (world frame) [m], and the largest speed of any of its points [m/s]."""

    oMi: pin.SE3
    M: pin.SE3
    geometry: coal.CollisionGeometry
    twist: pin.Motion
    centre: np.ndarray
    fastest: float


class SeparationMonitor:
    """Distances and approach speeds between the robot's bodies and people, with coal."""

    def __init__(self, robot: Robot, people: tuple[Person, ...]) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        moving = [o for o in robot.geometry.geometryObjects if o.parentJoint != 0]  # the base's do not move
        for o in moving:
            o.geometry.computeLocalAABB()
        # Each body's bounding sphere about its AABB's centre (tighter than about its origin).
        self.bodies = [(o.parentJoint, o.placement, o.geometry, np.array(o.geometry.aabb_center)) for o in moving]
        self.radii = np.array([float(o.geometry.aabb_radius) for o in moving])
        self.people: list[tuple[Person, list[tuple[SceneObstacle, coal.CollisionGeometry]]]] = [
            (person, [(part, obstacle_geometry(part)) for part in person.parts]) for person in people
        ]
        self.request = coal.DistanceRequest()

    def _placed(self, q: np.ndarray, v: np.ndarray) -> list[_Body]:
        """The moving bodies at active q [rad] and v [rad/s] (or q' [rad/rad]: speeds per unit lambda-dot)."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        placed = []
        for (joint, placement, geometry, local), radius in zip(self.bodies, self.radii):
            oMi = data.oMi[joint]
            twist = pin.getVelocity(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
            M = oMi * placement
            centre = M.act(local)
            centre_speed = twist.linear + np.cross(twist.angular, centre - oMi.translation)
            top = float(np.linalg.norm(centre_speed)) + float(np.linalg.norm(twist.angular)) * radius
            placed.append(_Body(oMi, M, geometry, twist, centre, top))
        return placed

    def _approach(
        self,
        body: _Body,
        placements: list[coal.Transform3s],
        geometries: list[coal.CollisionGeometry],
        gaps: np.ndarray,
    ) -> tuple[float, float]:
        """The distance [m] from a placed body to a person's capsules placed as given, and the body's speed towards
        the person there (the velocity of its nearest point along the unit vector to the person's) [m/s]; `gaps`
        [m], per part, a lower bound of its distance (a part whose bound is above the nearest found is not
        measured)."""
        best, p_body, p_person = np.inf, np.zeros(3), np.zeros(3)
        tb = _transform(body.M)
        for k in np.argsort(gaps):
            if gaps[k] >= best:
                break
            result = coal.DistanceResult()
            d = coal.distance(body.geometry, tb, geometries[k], placements[k], self.request, result)
            if d < best:
                best, p_body, p_person = float(d), result.getNearestPoint1(), result.getNearestPoint2()
        gap = np.asarray(p_person) - np.asarray(p_body)
        norm = float(np.linalg.norm(gap))
        if norm <= 1e-12:
            return best, 0.0
        w, r = body.twist.angular, np.asarray(p_body) - body.oMi.translation
        # w x r by hand: numpy's cross costs several times the rest of this for one pair of 3-vectors.
        velocity = body.twist.linear + np.array(
            [w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]]
        )
        return best, float(velocity @ gap) / norm

    def _gaps(self, placed: list[_Body], centres: np.ndarray, part_radii: np.ndarray) -> np.ndarray:
        """Lower bounds of the distances [m] between the bodies and a person's parts whose centres are `centres`
        (..., parts, 3), from the bounding spheres: shape (..., bodies, parts)."""
        body_centres = np.array([b.centre for b in placed])
        gaps: np.ndarray = (
            np.linalg.norm(centres[..., None, :, :] - body_centres[:, None, :], axis=-1)
            - part_radii
            - self.radii[:, None]
        )
        return gaps

    def sample(self, q: np.ndarray, v: np.ndarray, t: float) -> list[list[tuple[float, float]]]:
        """Per person, per moving body: (distance [m], speed towards the person [m/s]) at active q [rad], v [rad/s]
        and absolute time t [s], for the pairs that may go faster than their bound; a pair whose bounding spheres
        are far enough apart for the body's fastest point to be within the bound is left out."""
        placed = self._placed(q, v)
        fastest = np.array([b.fastest for b in placed])
        out = []
        for person, parts in self.people:
            where = [part.placement(t) for part, _ in parts]
            placements = [_transform(M) for M in where]
            geometries = [g for _, g in parts]
            centres = np.array([M.translation for M in where])
            gaps = self._gaps(placed, centres, np.array([part.bounding_radius() for part, _ in parts]))
            # Where even the fastest point of a body keeps its bound at the spheres' distance, it keeps it at the
            # body's real distance, which is no smaller.
            maybe = np.flatnonzero(person.speed_bound(gaps.min(axis=1)) < fastest)
            out.append([self._approach(placed[int(b)], placements, geometries, gaps[b]) for b in maybe])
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

    def allowed_x(self, q: np.ndarray, q_prime: np.ndarray, below: float) -> float:
        """The largest lambda-dot^2 [rad^2/s^2] at which every body's speed towards every standing person at active
        q [rad] moving along q' [rad/rad] keeps its bound, at most `below` (the other limits'); a body whose
        bounding sphere shows it allows at least as much is not measured."""
        placed = self._placed(q, q_prime)
        best = below
        for person, parts in self.people:
            if person.moving:
                continue  # at the law's own times: the sampled check
            placements = [_transform(part.pose) for part, _ in parts]
            geometries = [g for _, g in parts]
            centres = np.array([part.pose.translation for part, _ in parts])
            gaps = self._gaps(placed, centres, np.array([part.bounding_radius() for part, _ in parts]))
            rest, lever, keep = person.rest_distance, max(person.speed_lever, 1e-9), 1.0 - SEPARATION_RESERVE
            # Nearest bodies first: the bound at a sphere's distance is no larger, and the speed towards the person
            # no larger than the body's fastest point's, than they are, so a body whose sphere allows `best` is
            # not measured.
            low = gaps.min(axis=1)
            for b in np.argsort(low):
                body = placed[int(b)]
                if low[b] >= np.sqrt(best) * body.fastest / keep * lever + rest:
                    continue
                d, gain = self._approach(body, placements, geometries, gaps[b])
                if gain <= 0.0 or d <= rest:
                    continue  # moving away, or within S_p(0), which the planner's clearance does not allow
                best = min(best, ((d - rest) / lever * keep / gain) ** 2)
        return best


def separation_xmax(task: tm.Task, robot: Robot, q: np.ndarray, q_prime: np.ndarray, xmax: np.ndarray) -> np.ndarray:
    """`xmax`, the largest lambda-dot^2 the other limits allow at the grid points of one joint path [rad^2/s^2],
    lowered where a body's speed towards a standing person of the task would exceed its bound (active q [rad] and
    q' [rad/rad] at the grid points, shapes (n, nq)): shape (n,). A grid point's bound also holds at its
    neighbours (x is linear in lambda between them, and the sampled law's moving average lags behind it)."""
    people = tuple(p for p in people_with(task.scene, robot) if not p.moving)
    if not people:
        return xmax
    monitor = SeparationMonitor(robot, people)
    x = np.array([monitor.allowed_x(q[k], q_prime[k], float(xmax[k])) for k in range(len(q))])
    lowered = np.minimum(x, np.minimum(np.r_[x[1:], x[-1]], np.r_[x[0], x[:-1]]))
    return np.minimum(xmax, lowered)


def separation_ratios(cell: Workcell, part: TrajectoryPart, start: float) -> np.ndarray:
    """Per sample of a part that starts at absolute time `start` [s]: the largest speed towards a person over the
    speed its protective separation distance allows, where it may exceed 1 (zeros without people)."""
    if not cell.scene.people:
        return np.zeros(len(part.t))
    return SeparationMonitor(cell.robot, cell.scene.people).ratios(part, start)
