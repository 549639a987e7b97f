"""The scene: obstacles (static or moving on known waypoints), their poses at time t, and contact surfaces.

People are in the scene as obstacles too, one per capsule of their bodies, each with its own clearance (the
person's protective separation distance at rest, see `Person`; `tcmpc.model.people` builds them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tcmpc.task import model as tm

from .geometry import interpolate_se3, rotation_rpy_deg, se3, unit


@dataclass(frozen=True)
class Shape:
    """A primitive solid in its own frame: kind "box" (half extents), "sphere", "cylinder" or "capsule" (along z)."""

    kind: str
    half_extents: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    half_length: float = 0.0

    @staticmethod
    def of(obstacle: tm.Obstacle) -> Shape:
        if obstacle.box is not None:
            x, y, z = obstacle.box
            return Shape("box", half_extents=(0.5 * float(x), 0.5 * float(y), 0.5 * float(z)))
        if obstacle.sphere is not None:
            return Shape("sphere", radius=obstacle.sphere.radius)
        if obstacle.cylinder is not None:
            return Shape("cylinder", radius=obstacle.cylinder.radius, half_length=obstacle.cylinder.length / 2)
        capsule = obstacle.capsule
        assert capsule is not None, "an obstacle has exactly one shape (the loader checks that)"
        return Shape("capsule", radius=capsule.radius, half_length=capsule.length / 2)

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        """Signed distance [m] from points p (shape (n, 3), shape frame) to the solid: negative inside."""
        p = np.atleast_2d(p)
        distance: np.ndarray
        if self.kind == "sphere":
            distance = np.linalg.norm(p, axis=1) - self.radius
        elif self.kind == "box":
            q = np.abs(p) - np.asarray(self.half_extents)
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
            distance = outside + np.minimum(q.max(axis=1), 0.0)
        elif self.kind == "capsule":
            z = np.clip(p[:, 2], -self.half_length, self.half_length)
            axis_point = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1)
            distance = np.linalg.norm(p - axis_point, axis=1) - self.radius
        else:
            # Cylinder: the 2-D box distance in (radial, axial).
            q = np.stack([np.linalg.norm(p[:, :2], axis=1) - self.radius, np.abs(p[:, 2]) - self.half_length], axis=1)
            distance = np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)
        return distance


@dataclass(frozen=True)
class SceneObstacle:
    """An obstacle with its shape and placement; a moving one interpolates its waypoints. `clearance` [m] is its
    own (a person's part), None: the scene's."""

    name: str
    shape: Shape
    pose: pin.SE3
    waypoint_times: tuple[float, ...] = ()
    waypoint_poses: tuple[pin.SE3, ...] = ()
    clearance: float | None = None

    @property
    def moving(self) -> bool:
        return bool(self.waypoint_times)

    def placement(self, t: float = 0.0) -> pin.SE3:
        """oMobstacle at time t [s]; a moving one rests at its first waypoint before it and at its last after it."""
        if not self.moving:
            return self.pose
        times = self.waypoint_times
        if t <= times[0]:
            return self.waypoint_poses[0]
        if t >= times[-1]:
            return self.waypoint_poses[-1]
        k = int(np.searchsorted(times, t, side="right")) - 1
        alpha = (t - times[k]) / (times[k + 1] - times[k])
        return interpolate_se3(self.waypoint_poses[k], self.waypoint_poses[k + 1], alpha)

    def max_speed(self, lever: float = 0.0) -> float:
        """Upper bound of the speed of any point of the obstacle within `lever` [m] of its origin [m/s]."""
        if not self.moving:
            return 0.0
        best = 0.0
        for k in range(len(self.waypoint_times) - 1):
            dt = self.waypoint_times[k + 1] - self.waypoint_times[k]
            a, b = self.waypoint_poses[k], self.waypoint_poses[k + 1]
            dp = float(np.linalg.norm(b.translation - a.translation))
            dr = float(np.linalg.norm(pin.log3(a.rotation.T @ b.rotation)))
            best = max(best, (dp + dr * lever) / dt)
        return best

    def bounding_radius(self) -> float:
        """Radius of a sphere about the obstacle's origin that holds it [m]."""
        s = self.shape
        if s.kind == "box":
            return float(np.linalg.norm(s.half_extents))
        return s.radius + s.half_length

    def signed_distance(self, points: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Signed distance [m] from world points (shape (n, 3)) to the obstacle at time t."""
        m = self.placement(t)
        local = (np.atleast_2d(points) - m.translation) @ m.rotation
        return self.shape.signed_distance(local)


@dataclass(frozen=True)
class Person:
    """A person with the parts of its body as obstacles (named `person/part`) and its separation parameters:
    approach speed v_h [m/s], reaction time T_r [s], stopping time T_s [s], intrusion distance C [m] and the
    uncertainties Z_d, Z_r [m]."""

    name: str
    parts: tuple[SceneObstacle, ...]
    approach_speed: float
    reaction_time: float
    stopping_time: float
    intrusion: float
    sensor_uncertainty: float
    robot_uncertainty: float

    @property
    def moving(self) -> bool:
        return any(p.moving for p in self.parts)

    @property
    def rest_distance(self) -> float:
        """S_p with the robot at rest [m]: S_h + C + Z_d + Z_r."""
        s_h = self.approach_speed * (self.reaction_time + self.stopping_time)
        return s_h + self.intrusion + self.sensor_uncertainty + self.robot_uncertainty

    @property
    def speed_lever(self) -> float:
        """How much S_p grows per m/s of the robot's speed towards the person [s]: T_r + T_s / 2."""
        return self.reaction_time + 0.5 * self.stopping_time

    def protective_distance(self, speed: np.ndarray | float) -> np.ndarray:
        """S_p [m] at the robot's speed towards the person [m/s] (a speed away from it counts as 0)."""
        distance: np.ndarray = self.rest_distance + self.speed_lever * np.maximum(np.asarray(speed, dtype=float), 0.0)
        return distance

    def speed_bound(self, distance: np.ndarray | float) -> np.ndarray:
        """The largest speed towards the person [m/s] at which `distance` [m] is still at least S_p (negative: the
        robot must be at rest, and farther away)."""
        bound: np.ndarray = (np.asarray(distance, dtype=float) - self.rest_distance) / max(self.speed_lever, 1e-9)
        return bound


@dataclass(frozen=True)
class ContactSurface:
    """A plane on an obstacle's boundary: a point on it and its outward unit normal."""

    name: str
    obstacle: str
    point: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True)
class Scene:
    """Everything around the robot, in SI units; `obstacles` holds the task's obstacles, then the people's parts."""

    clearance: float
    obstacles: tuple[SceneObstacle, ...]
    surfaces: dict[str, ContactSurface]
    people: tuple[Person, ...] = ()

    def obstacle(self, name: str) -> SceneObstacle:
        return next(o for o in self.obstacles if o.name == name)

    def clearance_of(self, obstacle: SceneObstacle) -> float:
        """The distance every robot body keeps from an obstacle [m]: its own, else the scene's."""
        return self.clearance if obstacle.clearance is None else obstacle.clearance

    @property
    def smallest_clearance(self) -> float:
        """The smallest clearance any obstacle asks for [m] (the scene's when there are no people)."""
        return min([self.clearance, *(o.clearance for o in self.obstacles if o.clearance is not None)])

    @property
    def moving(self) -> bool:
        return any(o.moving for o in self.obstacles)


def build_scene(scene: tm.Scene, people: tuple[Person, ...] = ()) -> Scene:
    """The scene of a task (names must be unique and shapes valid: lint checks that first), with its `people`
    (`tcmpc.model.people.build_people`) as obstacles after the task's."""
    obstacles = []
    for o in scene.obstacles:
        times = tuple(w.t for w in o.motion) if o.motion else ()
        poses = (
            tuple(pin.SE3(rotation_rpy_deg(w.rpy), np.asarray(w.xyz, dtype=float)) for w in o.motion)
            if o.motion
            else ()
        )
        obstacles.append(SceneObstacle(o.name, Shape.of(o), se3(o.pose), times, poses))
    surfaces = {
        s.name: ContactSurface(s.name, s.obstacle, np.asarray(s.point, dtype=float), unit(s.normal))
        for s in scene.surfaces
    }
    obstacles += [part for person in people for part in person.parts]
    return Scene(scene.clearance, tuple(obstacles), surfaces, people)
