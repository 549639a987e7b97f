"""People in the cell: the default figure, the stopping time from the robot's limits, and the task's people built.

Speed and separation monitoring (ISO/TS 15066:2016, 5.5.4): at every instant the robot must be able to stop
before it reaches a person, so the distance between them is at least

    S_p = S_h + S_r + S_s + C + Z_d + Z_r,
    S_h = v_h (T_r + T_s)    the person approaching at v_h while the robot reacts and stops,
    S_r = v_r T_r            the robot going on towards the person at v_r while it reacts,
    S_s = v_r T_s / 2        the robot braking from v_r to rest in T_s at a constant deceleration,

with v_r the robot's speed towards the person (0 when it moves away), C the intrusion distance and Z_d, Z_r the
person's and the robot's position uncertainties (`tcmpc.model.scene.Person`). With the robot at rest S_p is the
person's `rest_distance`: the clearance every robot body keeps from the person's capsules (the planner's, the time
law's windows', the certificate's). Above it, the distance left bounds the robot's speed towards the person
(`speed_bound`).

The default figure is a standing adult of body height H (x forward, z up, origin on the floor between the feet).
Heights and breadths are Drillis and Contini's segment proportions (1966, as tabulated in D. A. Winter,
Biomechanics and Motor Control of Human Movement, 4th ed., 2009, fig. 4.1): ankle 0.039 H, knee 0.285 H, hip
0.530 H, wrist 0.485 H, elbow 0.630 H, shoulder 0.818 H, chin 0.870 H, knuckles 0.377 H, shoulder breadth
0.259 H, hip breadth 0.191 H. The limbs' radii are rounded up from the mean circumferences of ANSUR II (Gordon et
al., 2014; about 0.33 m for the upper arm and 0.29 m for the forearm of a 1.75 m adult: radii 0.030 H and
0.026 H); the head's is half the chin to crown height.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from tcmpc.task import model as tm

from .geometry import rotation_rpy_deg, se3
from .robot import Robot
from .scene import Person, SceneObstacle, Shape

#: Stopping time [s] when the robot has no finite acceleration limit to compute it from (a URDF gives none).
DEFAULT_STOPPING_TIME = 0.5

#: The default figure, fractions of the body height: per part, the ends of its axis (y, z) and its radius.
_FIGURE: tuple[tuple[str, tuple[float, float], tuple[float, float], float], ...] = (
    ("legs", (0.0, 0.039), (0.0, 0.530), 0.191 / 2),
    ("torso", (0.0, 0.530), (0.0, 0.818), 0.191 / 2),
    ("head", (0.0, 0.935), (0.0, 0.935), 0.065),
    ("left upper arm", (0.259 / 2, 0.818), (0.259 / 2, 0.630), 0.030),
    ("left lower arm", (0.259 / 2, 0.630), (0.259 / 2, 0.377), 0.026),
    ("right upper arm", (-0.259 / 2, 0.818), (-0.259 / 2, 0.630), 0.030),
    ("right lower arm", (-0.259 / 2, 0.630), (-0.259 / 2, 0.377), 0.026),
)


def default_figure(height: float) -> tuple[tm.BodyPart, ...]:
    """The capsules of a standing adult of body `height` [m], arms hanging, in the person's frame."""
    parts = []
    for name, (y0, z0), (y1, z1), radius in _FIGURE:
        centre = (0.0, round(0.5 * (y0 + y1) * height, 6), round(0.5 * (z0 + z1) * height, 6))
        length = round(abs(z1 - z0) * height, 6)
        parts.append(tm.BodyPart(name, round(radius * height, 6), length, tm.Pose(centre)))
    return tuple(parts)


def body_parts(human: tm.Human) -> tuple[tm.BodyPart, ...]:
    """The person's capsules: the given ones, or the default figure of its height."""
    return human.parts if human.parts is not None else default_figure(human.height)


def robot_stopping_time(velocity: np.ndarray, acceleration: np.ndarray) -> float:
    """T_s from the robot's limits [s]: the longest joint's braking from its velocity limit [rad/s] at its
    acceleration limit [rad/s^2]; DEFAULT_STOPPING_TIME when no acceleration limit is finite."""
    finite = np.isfinite(acceleration) & (acceleration > 0)
    if not finite.any():
        return DEFAULT_STOPPING_TIME
    return float(np.max(velocity[finite] / acceleration[finite]))


def _part_obstacle(person: str, part: tm.BodyPart, human: tm.Human, clearance: float) -> SceneObstacle:
    local = se3(part.pose)
    shape = Shape("capsule", radius=part.radius, half_length=part.length / 2)
    name = f"{person}/{part.name}"
    if not human.motion:
        return SceneObstacle(name, shape, se3(human.pose) * local, clearance=clearance)
    times = tuple(w.t for w in human.motion)
    poses = tuple(pin.SE3(rotation_rpy_deg(w.rpy), np.asarray(w.xyz, dtype=float)) * local for w in human.motion)
    return SceneObstacle(name, shape, poses[0], times, poses, clearance=clearance)


def build_person(human: tm.Human, stopping_time: float) -> Person:
    """A person of the task; `stopping_time` [s] is the robot's T_s, used unless the task gives its own."""
    sep = human.separation
    t_s = sep.stopping_time if sep.stopping_time is not None else stopping_time
    person = Person(
        human.name,
        (),
        sep.approach_speed,
        sep.reaction_time,
        t_s,
        sep.intrusion,
        sep.sensor_uncertainty,
        sep.robot_uncertainty,
    )
    parts = tuple(_part_obstacle(human.name, p, human, person.rest_distance) for p in body_parts(human))
    return replace(person, parts=parts)


def build_people(scene: tm.Scene, stopping_time: float) -> tuple[Person, ...]:
    """The people of a scene (names must be unique: lint checks that first); T_s [s] as in `build_person`."""
    return tuple(build_person(h, stopping_time) for h in scene.humans)


def people_with(scene: tm.Scene, robot: Robot | None) -> tuple[Person, ...]:
    """The people of a scene with the stopping time of `robot` (DEFAULT_STOPPING_TIME when it is not known)."""
    t_s = (
        DEFAULT_STOPPING_TIME
        if robot is None
        else robot_stopping_time(robot.limits.velocity, robot.limits.acceleration)
    )
    return build_people(scene, t_s)
