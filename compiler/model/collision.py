"""The planner's collision world: robot bodies against the scene and against themselves, with Pinocchio and coal.

Every robot body keeps `scene.clearance` from every obstacle (a coal security margin, so a collision query is a
clearance query; the margin carries half the check resolution, so the clearance holds between checks too).
Two exceptions, both about the tool tip touching a contact surface by design:
- on a contact segment, and on the free segments right before and after it, the tool is checked against the
  surface's obstacle with no margin and without its last CONTACT_TIP_ALLOWANCE towards the tip (the "shaft"), so
  the tip may touch the surface, tilted, but the tool may not go into it;
- every other body keeps the clearance from that obstacle as everywhere else.
Bodies fixed to the base are not checked against static obstacles (nothing could change that); they are checked
against moving ones. Self-collision pairs are listed by `self_collision_pairs`.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from tcmpc.task import model as tm

from .robot import TOOL_BODY, Robot, body_labels, self_collision_pairs
from .scene import Scene, SceneObstacle

#: Length of the tool, from its tip, that may touch a contact surface's obstacle [m] (at most half the tool).
CONTACT_TIP_ALLOWANCE = 0.02
SHAFT = "tool shaft"
#: Largest displacement of any point of the robot between two collision checks of the planner [m] (at most half
#: the clearance). Every pair is checked with its distance plus half of it, so that between two checked
#: configurations no point comes closer than the required distance.
CHECK_RESOLUTION = 0.005


def check_resolution(clearance: float) -> float:
    """The planner's check resolution for a scene's clearance [m]."""
    return min(CHECK_RESOLUTION, clearance / 2) if clearance > 0 else CHECK_RESOLUTION / 2


def obstacle_geometry(obstacle: SceneObstacle) -> coal.CollisionGeometry:
    """The coal shape of an obstacle."""
    s = obstacle.shape
    if s.kind == "box":
        return coal.Box(*(2 * np.asarray(s.half_extents)))
    if s.kind == "sphere":
        return coal.Sphere(s.radius)
    if s.kind == "cylinder":
        return coal.Cylinder(s.radius, 2 * s.half_length)
    return coal.Capsule(s.radius, 2 * s.half_length)


def _shaft(robot: Robot) -> pin.GeometryObject | None:
    tool = next((o for o in robot.geometry.geometryObjects if o.name == TOOL_BODY), None)
    if tool is None or not isinstance(tool.geometry, (coal.Cylinder, coal.Capsule)):
        return None
    g = tool.geometry
    half = g.halfLength
    cut = min(CONTACT_TIP_ALLOWANCE, half)
    # The tool runs along its placement's z axis towards the tip: keep the flange end, drop `cut` at the tip end.
    shape = (
        coal.Cylinder(g.radius, 2 * half - cut)
        if isinstance(g, coal.Cylinder)
        else coal.Capsule(g.radius, max(2 * half - cut, 1e-6))
    )
    placement = tool.placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, -cut / 2]))
    return pin.GeometryObject(SHAFT, tool.parentJoint, tool.parentFrame, placement, shape)


@dataclass(frozen=True)
class Pair:
    """A checked pair: indices in the world's geometry model, a label and the distance it must keep [m]."""

    first: int
    second: int
    label: str
    margin: float


class CollisionWorld:
    """Collision queries for one robot in one scene, by path segment (the contact rules differ per segment)."""

    def __init__(self, robot: Robot, scene: Scene, task: tm.Task) -> None:
        self.robot = robot
        self.scene = scene
        self.resolution = check_resolution(scene.clearance)
        slack = self.resolution / 2
        gm = robot.geometry.copy()
        labels = body_labels(robot)
        n_robot = len(labels)
        shaft = _shaft(robot)
        self.shaft_index = gm.addGeometryObject(shaft) if shaft is not None else None
        self.tool_index = labels.index(TOOL_BODY) if TOOL_BODY in labels else None
        self.obstacle_index: dict[str, int] = {}
        for obstacle in scene.obstacles:
            idx = gm.addGeometryObject(
                pin.GeometryObject(obstacle.name, 0, 0, obstacle.placement(0.0), obstacle_geometry(obstacle))
            )
            self.obstacle_index[obstacle.name] = idx
        self.moving = [(self.obstacle_index[o.name], o) for o in scene.obstacles if o.moving]
        pairs: list[Pair] = []
        for i, j in self_collision_pairs(robot):
            pairs.append(Pair(i, j, f"{labels[i]} / {labels[j]}", slack))
        for obstacle in scene.obstacles:
            k = self.obstacle_index[obstacle.name]
            for i in range(n_robot):
                if robot.geometry.geometryObjects[i].parentJoint == 0 and not obstacle.moving:
                    continue
                pairs.append(Pair(i, k, f"{labels[i]} / {obstacle.name}", scene.clearance + slack))
            if self.shaft_index is not None:
                pairs.append(Pair(self.shaft_index, k, f"{SHAFT} / {obstacle.name}", slack))
        self.pairs = pairs
        for p in pairs:
            gm.addCollisionPair(pin.CollisionPair(p.first, p.second))
        self.geometry = gm
        self.model = robot.model
        self._profiles: dict[int, pin.GeometryData] = {}
        self._segments = task.task.path
        self._surface_obstacle = {name: s.obstacle for name, s in scene.surfaces.items()}

    def touching_obstacle(self, segment: int) -> str | None:
        """The obstacle the tool tip may touch on this segment (its own contact surface's, or a neighbour's)."""
        for k in (segment, segment - 1, segment + 1):
            contact = self._segments[k].contact if 0 <= k < len(self._segments) else None
            if contact is not None and contact in self._surface_obstacle:
                if k == segment or self._segments[segment].contact is None:
                    return self._surface_obstacle[contact]
        return None

    def geometry_data(self, segment: int) -> pin.GeometryData:
        """Scratch data with the pairs active on `segment`. Each caller should keep its own (not thread-safe)."""
        if segment not in self._profiles:
            data = pin.GeometryData(self.geometry)
            touched = self.touching_obstacle(segment)
            touched_index = self.obstacle_index.get(touched) if touched else None
            for k, p in enumerate(self.pairs):
                data.collisionRequests[k].security_margin = p.margin
                is_shaft = p.first == self.shaft_index
                is_tool_touch = touched_index is not None and p.second == touched_index and p.first == self.tool_index
                active = (not is_shaft and not is_tool_touch) or (is_shaft and p.second == touched_index)
                if not active:
                    data.deactivateCollisionPair(k)
            self._profiles[segment] = data
        return self._profiles[segment]

    def first_collision(self, q: np.ndarray, segment: int, t: float = 0.0, data: pin.Data | None = None) -> str | None:
        """The label of a pair closer than it may be at q (active joints) and time t [s], or None when free."""
        data = data if data is not None else self.model.createData()
        gd = self.geometry_data(segment)
        pin.updateGeometryPlacements(self.model, data, self.geometry, gd, q)
        for idx, obstacle in self.moving:
            gd.oMg[idx] = obstacle.placement(t)
        if not pin.computeCollisions(self.geometry, gd, True):
            return None
        for k, result in enumerate(gd.collisionResults):
            if result.isCollision():
                return self.pairs[k].label
        return "unknown pair"
