"""Check: clearance to every obstacle (moving ones at their time) and between bodies, with python-fcl.

python-fcl, not the planner's coal checker, and the rule of the task format read here on its own: every robot body
keeps `scene.clearance` from every obstacle (a person's parts their own clearance, the protective separation
distance at rest), except the tool from the surface's obstacle on a contact segment and on the free segments
right before and after it: it may touch it there, and how deep it goes is the contact_depth check's. Bodies
fixed to the base are not checked against static obstacles. Between
two samples the configuration is interpolated finely enough that no point of the robot moves more than the check
step, nor a moving obstacle.
"""

from __future__ import annotations

import math

import fcl
import numpy as np
import pinocchio as pin

from tcmpc.model.robot import TOOL_BODY, Robot, body_labels, self_collision_pairs
from tcmpc.model.scene import Scene, SceneObstacle
from tcmpc.task import model as tm

from .context import CheckContext
from .meshes import mesh_shape
from .result import Bound, CertificateUnsupported, CheckResult, Failure, Where
from .tolerances import DISTANCE_TOLERANCE
from .worst import exceeds

NAME = "clearance to every obstacle (moving ones at their time) and between bodies, with python-fcl"
#: Most configurations checked between two samples; a trajectory that needs more jumps (a real one needs a few).
MAX_SUBDIVISIONS = 10_000


def _fcl_shape(kind: str, radius: float = 0.0, half_length: float = 0.0, half_extents=(0, 0, 0)):
    if kind == "sphere":
        return fcl.Sphere(radius)
    if kind == "capsule":
        return fcl.Capsule(radius, 2 * half_length)
    if kind == "cylinder":
        return fcl.Cylinder(radius, 2 * half_length)
    return fcl.Box(*(2 * np.asarray(half_extents, dtype=float)))


def _robot_shape(geometry):
    name = type(geometry).__name__
    if name == "Sphere":
        return _fcl_shape("sphere", geometry.radius)
    if name == "Capsule":
        return _fcl_shape("capsule", geometry.radius, geometry.halfLength)
    if name == "Cylinder":
        return _fcl_shape("cylinder", geometry.radius, geometry.halfLength)
    if name == "Box":
        return _fcl_shape("box", half_extents=geometry.halfSide)
    raise CertificateUnsupported(
        f"the certificate checks collision bodies that are meshes, boxes, spheres, cylinders or "
        f"capsules; this robot has a {name}: describe its collision geometry with those"
    )


def _obstacle_shape(obstacle: SceneObstacle):
    s = obstacle.shape
    return _fcl_shape(s.kind, s.radius, s.half_length, s.half_extents)


class Clearance:
    """Distances between the robot's bodies and the obstacles (and between bodies), with python-fcl."""

    def __init__(self, robot: Robot, scene: Scene, task: tm.Task) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        objects = robot.geometry.geometryObjects
        self.labels = body_labels(robot)
        meshes = [mesh_shape(o) for o in objects]
        #: Triangles of the robot's collision meshes, read from their files (0 for a robot of primitives).
        self.triangles = sum(m[1] for m in meshes if m is not None)
        self.bodies = [
            (o.parentJoint, o.placement, fcl.CollisionObject(m[0] if m is not None else _robot_shape(o.geometry)))
            for o, m in zip(objects, meshes)
        ]
        self.tool = self.labels.index(TOOL_BODY) if TOOL_BODY in self.labels else None
        self.obstacles = [(o, fcl.CollisionObject(_obstacle_shape(o))) for o in scene.obstacles]
        self.self_pairs = self_collision_pairs(robot)
        self.clearance = scene.clearance
        self.scene = scene
        self.segments = task.task.path
        self.surface_obstacle = {n: s.obstacle for n, s in scene.surfaces.items()}

    def touched(self, segment: int) -> str | None:
        """The obstacle the tool tip may touch on this segment (its contact's, or a neighbouring contact's)."""
        if segment < 0:
            return None
        for k in (segment, segment - 1, segment + 1):
            contact = self.segments[k].contact if 0 <= k < len(self.segments) else None
            if contact is not None and contact in self.surface_obstacle:
                if k == segment or self.segments[segment].contact is None:
                    return self.surface_obstacle[contact]
        return None

    @staticmethod
    def _place(obj, M: pin.SE3) -> None:
        obj.setTransform(fcl.Transform(M.rotation, M.translation))

    def worst(
        self, q: np.ndarray, t: float, segment: int, per_obstacle: dict[str, tuple[float, str]] | None = None
    ) -> tuple[float, str]:
        """The smallest margin (distance minus the distance required) at q and time t [m], and its pair; with
        `per_obstacle`, each obstacle's smallest margin and body so far are updated in it as well."""
        pin.forwardKinematics(self.model, self.data, q)
        for joint, placement, obj in self.bodies:
            self._place(obj, self.data.oMi[joint] * placement)
        touched = self.touched(segment)
        best, where = math.inf, ""
        for obstacle, obj in self.obstacles:
            self._place(obj, obstacle.placement(t))
            for k, (joint, _, body) in enumerate(self.bodies):
                if joint == 0 and not obstacle.moving:
                    continue
                if obstacle.name == touched and k == self.tool:
                    continue  # the tool may touch it here: check_contact_depth bounds how deep it goes
                d, required = self._distance(body, obj), self.scene.clearance_of(obstacle)
                label = f"{self.labels[k]} / {obstacle.name}"
                if d - required < best:
                    best, where = d - required, label
                if per_obstacle is not None and d - required < per_obstacle.get(obstacle.name, (math.inf, ""))[0]:
                    per_obstacle[obstacle.name] = (d - required, self.labels[k])
        for i, j in self.self_pairs:
            d = self._distance(self.bodies[i][2], self.bodies[j][2])
            if d < best:
                best, where = d, f"{self.labels[i]} / {self.labels[j]}"
        return best, where

    @staticmethod
    def _distance(a, b) -> float:
        return float(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()))


def reach(robot: Robot) -> float:
    """An upper bound on how far a point of the robot moves per radian of joint motion [m/rad]."""
    model = robot.model
    return sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(2, model.njoints)) + 0.5


def check_clearance(ctx: CheckContext) -> CheckResult:
    """worst: the smallest margin, distance minus the distance required, over samples and between them [m]."""
    tr, scene = ctx.trajectory, ctx.scene
    clearance = Clearance(ctx.robot, scene, ctx.task)
    lever = reach(ctx.robot)
    n = len(tr)
    best, where = math.inf, Where(0.0, 0.0, "")
    q_active = tr.q[:, ctx.robot.active_index]
    max_speed = max((o.max_speed(o.bounding_radius()) for o in scene.obstacles), default=0.0)
    step = min(scene.clearance, 0.01) if scene.clearance > 0 else 0.005
    failures = []
    per_obstacle: dict[str, tuple[float, str]] = {}
    nearest: dict[str, Where] = {}
    for k in range(n):
        subdivide = 1
        if k + 1 < n:
            moved = lever * float(np.abs(q_active[k + 1] - q_active[k]).sum()) + max_speed * tr.period
            subdivide = max(1, int(math.ceil(moved / step))) if moved / step <= MAX_SUBDIVISIONS else 0
        if subdivide == 0:
            failures.append(
                Failure(
                    "clearance between samples", tr.t[k], tr.s[k], "robot", moved, MAX_SUBDIVISIONS * step, " m moved"
                )
            )
            subdivide = 1
        for i in range(subdivide if k + 1 < n else 1):
            a = i / subdivide
            q = q_active[k] if i == 0 else q_active[k] + a * (q_active[k + 1] - q_active[k])
            t = tr.t[k] + a * tr.period
            before = dict(per_obstacle)
            margin, pair = clearance.worst(q, float(t), int(tr.segment[k]), per_obstacle)
            if margin < best:
                best, where = margin, Where(float(t), float(tr.s[k]), pair)
            for name, (value, body) in per_obstacle.items():
                if before.get(name) != (value, body):
                    nearest[name] = Where(float(t), float(tr.s[k]), body)
    if exceeds(-best, DISTANCE_TOLERANCE):
        failures.insert(0, Failure("clearance", where.time, where.s, where.subject, -best, 0.0, " m short"))
    by_obstacle = tuple((name, per_obstacle[name][0] + 0.0, nearest[name]) for name in sorted(per_obstacle))
    return CheckResult(NAME, best + 0.0, where, -DISTANCE_TOLERANCE, " m", tuple(failures), Bound.AT_LEAST, by_obstacle)
