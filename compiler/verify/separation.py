"""Check: speed and separation monitoring (ISO/TS 15066:2016, 5.5.4) at every exported sample, with python-fcl.

Per person and robot body, at every sample: the distance d between the body and the person's capsules (moving
people at the sample's time), the body's speed towards the person v_r (the velocity J(q) v of the body's nearest
point along the unit vector to the person's nearest point, from the exported q and v; moving away counts as 0),
and the protective separation distance S_p = v_h (T_r + T_s) + v_r T_r + v_r T_s / 2 + C + Z_d + Z_r, read here
from the task on its own: the parameters from `scene.humans[].separation`, T_s when not given as the longest
braking of an active joint from its velocity limit at its acceleration limit (DEFAULT_STOPPING_TIME without
finite acceleration limits). The margin d - S_p must be at least 0; the worst is reported with its time, body,
person, distance and S_p, and per person the smallest distance and the smallest margin.
"""

from __future__ import annotations

import math

import fcl
import numpy as np
import pinocchio as pin

from tcmpc.model.robot import Robot, body_labels
from tcmpc.task import model as tm

from .clearance import _obstacle_shape, _robot_shape
from .context import CheckContext
from .result import Bound, CheckResult, Failure, Where
from .tolerances import DISTANCE_TOLERANCE
from .worst import exceeds

NAME = "protective separation distance S_p to every person (ISO/TS 15066), with python-fcl"
#: T_s [s] for a robot without finite acceleration limits (the task format's documented default).
DEFAULT_STOPPING_TIME = 0.5


def stopping_time(robot: Robot, human: tm.Human) -> float:
    """T_s [s]: the task's, else the longest braking of an active joint from its velocity to rest."""
    if human.separation.stopping_time is not None:
        return float(human.separation.stopping_time)
    velocity, acceleration = np.asarray(robot.limits.velocity), np.asarray(robot.limits.acceleration)
    finite = np.isfinite(acceleration) & (acceleration > 0)
    return float(np.max(velocity[finite] / acceleration[finite])) if finite.any() else DEFAULT_STOPPING_TIME


def protective_distance(human: tm.Human, t_s: float, speed: float) -> float:
    """S_p [m] for the robot approaching at `speed` [m/s] (0 when moving away)."""
    sep = human.separation
    v_r = max(speed, 0.0)
    s_h = sep.approach_speed * (sep.reaction_time + t_s)
    return (
        s_h + v_r * sep.reaction_time + v_r * t_s / 2 + sep.intrusion + sep.sensor_uncertainty + sep.robot_uncertainty
    )


class _Bodies:
    """The robot's bodies as python-fcl objects, placed and with their point velocities at a sample."""

    def __init__(self, robot: Robot) -> None:
        self.model, self.data = robot.model, robot.model.createData()
        objects = robot.geometry.geometryObjects
        self.labels = body_labels(robot)
        self.bodies = [(o.parentJoint, o.placement, fcl.CollisionObject(_robot_shape(o.geometry))) for o in objects]

    def place(self, q: np.ndarray, v: np.ndarray) -> None:
        pin.forwardKinematics(self.model, self.data, q, v)
        for joint, placement, obj in self.bodies:
            M = self.data.oMi[joint] * placement
            obj.setTransform(fcl.Transform(M.rotation, M.translation))

    def point_velocity(self, body: int, point: np.ndarray) -> np.ndarray:
        joint = self.bodies[body][0]
        if joint == 0:
            return np.zeros(3)
        twist = pin.getVelocity(self.model, self.data, joint, pin.LOCAL_WORLD_ALIGNED)
        return np.asarray(twist.linear + np.cross(twist.angular, point - self.data.oMi[joint].translation))


def _nearest(body: fcl.CollisionObject, parts: list) -> tuple[float, np.ndarray, np.ndarray]:
    best, p_body, p_person = math.inf, np.zeros(3), np.zeros(3)
    for obj in parts:
        result = fcl.DistanceResult()
        d = float(fcl.distance(body, obj, fcl.DistanceRequest(enable_nearest_points=True), result))
        if d < best:
            best, p_body, p_person = d, np.asarray(result.nearest_points[0]), np.asarray(result.nearest_points[1])
    return best, p_body, p_person


def check_separation(ctx: CheckContext) -> CheckResult | None:
    """worst: the smallest d - S_p over samples, bodies and people [m]; None without people."""
    humans, people = ctx.task.scene.humans, ctx.scene.people
    if not humans:
        return None
    tr, bodies = ctx.trajectory, _Bodies(ctx.robot)
    active = ctx.robot.active_index
    t_s = [stopping_time(ctx.robot, h) for h in humans]
    parts = [[(part, fcl.CollisionObject(_obstacle_shape(part))) for part in person.parts] for person in people]
    best, where, worst_detail = math.inf, Where(0.0, 0.0, ""), (0.0, 0.0)
    figures: dict[str, dict[str, float | str]] = {
        h.name: {"separation_min": math.inf, "margin_min": math.inf} for h in humans
    }
    for k in range(len(tr)):
        bodies.place(tr.q[k, active], tr.qd[k, active])
        t = float(tr.t[k])
        for h, human in enumerate(humans):
            for part, obj in parts[h]:
                M = part.placement(t)
                obj.setTransform(fcl.Transform(M.rotation, M.translation))
            for b, (_, _, body) in enumerate(bodies.bodies):
                d, p_body, p_person = _nearest(body, [obj for _, obj in parts[h]])
                gap = p_person - p_body
                norm = float(np.linalg.norm(gap))
                speed = float(bodies.point_velocity(b, p_body) @ gap) / norm if norm > 1e-12 else 0.0
                s_p = protective_distance(human, t_s[h], speed)
                margin = d - s_p
                entry = figures[human.name]
                entry["separation_min"] = min(float(entry["separation_min"]), d)
                if margin < float(entry["margin_min"]):
                    entry.update(margin_min=margin, time=t, body=bodies.labels[b], distance=d, protective_distance=s_p)
                if margin < best:
                    best, worst_detail = margin, (d, s_p)
                    where = Where(t, float(tr.s[k]), f"{bodies.labels[b]} / {human.name}")
    failures = []
    if exceeds(-best, DISTANCE_TOLERANCE):
        d, s_p = worst_detail
        failures.append(
            Failure(
                f"separation {d:.4f} m below S_p {s_p:.4f} m",
                where.time,
                where.s,
                where.subject,
                -best,
                0.0,
                " m short",
            )
        )
    return CheckResult(
        NAME, best + 0.0, where, -DISTANCE_TOLERANCE, " m", tuple(failures), Bound.AT_LEAST, details=figures
    )
