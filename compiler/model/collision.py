"""The planner's collision world: robot bodies against the scene and against themselves, with Pinocchio and coal.

Every robot body keeps `scene.clearance` from every obstacle, and a person's own clearance from its parts (a coal
security margin, so a collision query is a clearance query; the margin carries half the check resolution, so the
clearance holds between checks too).
One exception, about the tool touching a contact surface by design: on a contact segment, and on the free segments
right before and after it (where the tip reaches the surface), the tool is not held to the clearance from the
surface's obstacle; instead its collision shape may go into that obstacle by at most CONTACT_PENETRATION
(`contact_penetration`, coal's signed distance between the two shapes), so that a tilted flat-ended tool may not
dig its rim in. Every other body keeps the clearance from that obstacle as everywhere else, and the tool from every
other obstacle.
Bodies fixed to the base are not checked against static obstacles (nothing could change that); they are checked
against moving ones. Self-collision pairs are listed by `self_collision_pairs`.

Besides yes/no queries the world answers distance queries (`free_distances`: per active pair, how much further
than required it is) and bounds how fast each pair's distance can change with the joints (`DistanceProfile.motion`,
from the kinematic chain), so that a motion can be checked by conservative advancement: a configuration whose pairs
are all some distance clear keeps them clear until the motion can have used that distance up.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from tcmpc.constants import CONTACT_PENETRATION
from tcmpc.task import model as tm

from .robot import TOOL_BODY, Robot, body_labels, self_collision_pairs
from .scene import Scene, SceneObstacle

#: Largest displacement of any point of the robot between two collision checks of the planner [m] (at most half
#: the clearance). Every pair is checked with its distance plus half of it, so that between two checked
#: configurations no point comes closer than the required distance.
CHECK_RESOLUTION = 0.005

#: How far coal's distance and collision queries may disagree about the same pair [m] (GJK's tolerance): a
#: distance query clears a configuration only by this much more than a collision query would.
DISTANCE_TOLERANCE = 1e-6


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


def bounding_radius(geometry: coal.CollisionGeometry) -> float:
    """An upper bound of the distance from a shape's own origin to any of its points [m]."""
    geometry.computeLocalAABB()
    return float(np.linalg.norm(geometry.aabb_center)) + float(geometry.aabb_radius)


def _ancestors(model: pin.Model, joint: int) -> list[int]:
    """The joints from `joint` down to the root (the universe excluded), `joint` first."""
    chain = []
    while joint > 0:
        chain.append(joint)
        joint = model.parents[joint]
    return chain


def _revolute_only(model: pin.Model) -> bool:
    return model.nq == model.nv and all(
        model.joints[j].nq == 1 and model.joints[j].shortname().startswith("JointModelR")
        for j in range(1, model.njoints)
    )


def body_motion_bounds(model: pin.Model, geometry: pin.GeometryModel, fallback_reach: float) -> np.ndarray:
    """Per geometry object and joint: an upper bound of the distance from the joint's axis to any point of the
    object [m], so that no point of object i moves more than rows[i] @ |dq| along a joint-space segment dq
    (shape (n_objects, nq)). Objects fixed to the world get zeros; models with other than one-dof revolute joints
    get `fallback_reach` for every joint that carries the object."""
    rows = np.zeros((len(geometry.geometryObjects), model.nq))
    exact = _revolute_only(model)
    for i, obj in enumerate(geometry.geometryObjects):
        chain = _ancestors(model, obj.parentJoint)
        if not chain:
            continue
        own = float(np.linalg.norm(obj.placement.translation)) + bounding_radius(obj.geometry)
        # chain[0] is the object's joint; every joint further down adds the links between it and the object.
        links = 0.0
        for k, joint in enumerate(chain):
            if k > 0:
                links += float(np.linalg.norm(model.jointPlacements[chain[k - 1]].translation))
            index = model.joints[joint].idx_q
            rows[i, index : index + model.joints[joint].nq] = links + own if exact else fallback_reach
    return rows


def _fallback_reach(robot: Robot) -> float:
    """An upper bound of the distance from any joint axis to any point of the robot's bodies [m]."""
    model = robot.model
    length = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(2, model.njoints))
    tip = float(np.linalg.norm(model.frames[robot.tip_frame].placement.translation))
    return length + tip + 0.2


@dataclass(frozen=True)
class DistanceProfile:
    """The pairs active on one segment, for distance queries: their indices in `CollisionWorld.pairs`, how fast each
    one's distance can change per unit of joint motion [m/rad] (shape (n_active, nq): the distance changes by at
    most motion @ |dq| along a segment dq) and which of them face a moving obstacle."""

    indices: np.ndarray
    motion: np.ndarray
    moving: np.ndarray
    labels: tuple[str, ...]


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
        self.resolution = check_resolution(scene.smallest_clearance)
        slack = self.resolution / 2
        gm = robot.geometry.copy()
        labels = body_labels(robot)
        n_robot = len(labels)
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
                pairs.append(Pair(i, k, f"{labels[i]} / {obstacle.name}", scene.clearance_of(obstacle) + slack))
        self.pairs = pairs
        for p in pairs:
            gm.addCollisionPair(pin.CollisionPair(p.first, p.second))
        self.geometry = gm
        self.model = robot.model
        self._profiles: dict[int, pin.GeometryData] = {}
        self.slack = slack
        self.required = np.array([p.margin - slack for p in pairs])
        self._body_motion = body_motion_bounds(robot.model, gm, _fallback_reach(robot))
        self._moving_indices = {idx for idx, _ in self.moving}
        self._distance_profiles: dict[int, tuple[DistanceProfile, list[Any]]] = {}
        self._segments = task.task.path
        self._surface_obstacle = {name: s.obstacle for name, s in scene.surfaces.items()}
        self._depth_request = coal.DistanceRequest()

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
                if touched_index is not None and p.second == touched_index and p.first == self.tool_index:
                    data.deactivateCollisionPair(k)  # the tool's depth into it is checked on its own
            self._profiles[segment] = data
        return self._profiles[segment]

    def _pair_motion(self, pair: Pair) -> np.ndarray:
        """Per joint, how fast the pair's distance can change [m/rad]: only the joints that move one body relative
        to the other count (a joint that carries both moves them rigidly)."""
        first, second = self.geometry.geometryObjects[pair.first], self.geometry.geometryObjects[pair.second]
        model = self.model
        chain_first, chain_second = (
            set(_ancestors(model, first.parentJoint)),
            set(_ancestors(model, second.parentJoint)),
        )
        rows = np.zeros(model.nq)
        for body, own, other in ((pair.first, chain_first, chain_second), (pair.second, chain_second, chain_first)):
            for joint in own - other:
                index = model.joints[joint].idx_q
                rows[index : index + model.joints[joint].nq] += self._body_motion[
                    body, index : index + model.joints[joint].nq
                ]
        return rows

    def distance_profile(self, segment: int) -> DistanceProfile:
        """The active pairs of `segment` with their motion bounds."""
        return self._distance_view(segment)[0]

    def _distance_view(self, segment: int) -> tuple[DistanceProfile, list[Any]]:
        if segment not in self._distance_profiles:
            gd = self.geometry_data(segment)
            indices = np.flatnonzero(np.array(gd.activeCollisionPairs))
            profile = DistanceProfile(
                indices,
                np.array([self._pair_motion(self.pairs[k]) for k in indices]).reshape(len(indices), self.model.nq),
                np.array([self.pairs[k].second in self._moving_indices for k in indices], dtype=bool),
                tuple(self.pairs[k].label for k in indices),
            )
            # References into the data's result vector, which computeDistances updates in place (reading them
            # through the vector each time costs several times more).
            results = [gd.distanceResults[int(k)] for k in indices]
            self._distance_profiles[segment] = (profile, results)
        return self._distance_profiles[segment]

    def free_distances(self, q: np.ndarray, segment: int, t: float = 0.0, data: pin.Data | None = None) -> np.ndarray:
        """Per active pair of `segment` (in `distance_profile(segment)` order): its distance at q (active joints) and
        time t [s] minus the distance it must keep [m]; negative when too close."""
        data = data if data is not None else self.model.createData()
        profile, results = self._distance_view(segment)
        gd = self.geometry_data(segment)
        pin.updateGeometryPlacements(self.model, data, self.geometry, gd, q)
        for idx, obstacle in self.moving:
            gd.oMg[idx] = obstacle.placement(t)
        pin.computeDistances(self.geometry, gd)
        distances = np.fromiter((r.min_distance for r in results), dtype=float, count=len(results))
        free: np.ndarray = distances - self.required[profile.indices]
        return free

    def first_collision(self, q: np.ndarray, segment: int, t: float = 0.0, data: pin.Data | None = None) -> str | None:
        """The label of a pair closer than it may be at q (active joints) and time t [s], or None when free."""
        data = data if data is not None else self.model.createData()
        gd = self.geometry_data(segment)
        pin.updateGeometryPlacements(self.model, data, self.geometry, gd, q)
        for idx, obstacle in self.moving:
            gd.oMg[idx] = obstacle.placement(t)
        if not pin.computeCollisions(self.geometry, gd, True):
            return self._too_deep(segment, gd)
        for k, result in enumerate(gd.collisionResults):
            if result.isCollision():
                return self.pairs[k].label
        return "unknown pair"

    def _too_deep(self, segment: int, gd: pin.GeometryData) -> str | None:
        """The label of the tool's contact pair when the tool is deeper than CONTACT_PENETRATION in it (gd placed)."""
        touched = self.touching_obstacle(segment)
        if touched is None or self.tool_index is None:
            return None
        if self._depth(gd, self.obstacle_index[touched]) > CONTACT_PENETRATION:
            return f"{TOOL_BODY} / {touched} (deeper than {CONTACT_PENETRATION * 1e3:g} mm)"
        return None

    def _depth(self, gd: pin.GeometryData, obstacle: int) -> float:
        """How deep the tool's shape is in an obstacle's [m] (0 when apart), with geometry data already placed."""
        assert self.tool_index is not None
        objects = self.geometry.geometryObjects
        d = coal.distance(
            objects[self.tool_index].geometry,
            gd.oMg[self.tool_index],
            objects[obstacle].geometry,
            gd.oMg[obstacle],
            self._depth_request,
            coal.DistanceResult(),
        )
        return max(0.0, -float(d))

    def contact_penetration(self, q: np.ndarray, segment: int, t: float = 0.0, data: pin.Data | None = None) -> float:
        """How deep the tool's collision shape is in the obstacle of the surface it may touch on `segment` at q (active
        joints) and time t [s] [m]: 0 when apart, or when nothing may be touched there (then the clearance rules)."""
        touched = self.touching_obstacle(segment)
        if touched is None or self.tool_index is None:
            return 0.0
        data = data if data is not None else self.model.createData()
        gd = self.geometry_data(segment)
        pin.updateGeometryPlacements(self.model, data, self.geometry, gd, q)
        for idx, obstacle in self.moving:
            gd.oMg[idx] = obstacle.placement(t)
        return self._depth(gd, self.obstacle_index[touched])
