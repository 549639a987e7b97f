"""The task model, format 1: what a task file says, typed and immutable.

Values keep the units of the file (lengths in metres, forces in newtons, times in seconds, angles in degrees); the
stages that compute convert angles to radians where they read them. Each field's description, unit and range are
declared here once (see `tcmpc.fields`) and shared by the loader, the JSON Schema and the lint rules.
`Task.source` maps every node back to its file, line and column.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

from tcmpc.constants import (
    MAX_ANGLE,
    MAX_COORDINATE,
    MAX_DIRECTION,
    MAX_FORCE,
    MAX_HUMANS,
    MAX_JOINT_VELOCITY,
    MAX_MASS,
    MAX_OBSTACLES,
    MAX_PROFILE_POINTS,
    MAX_SEGMENTS,
    MAX_SIZE,
    MAX_SPLINE_POINTS,
    MAX_SURFACES,
    MAX_TIME,
    MAX_TOOL_OFFSET,
    MAX_TORQUE,
    MAX_TURNS,
    MAX_WAYPOINTS,
    MIN_SIZE,
)

from .fields import spec
from .sourcemap import SourceMap

Vec3 = tuple[float, float, float]
FORMAT_VERSION = 1
OUTPUT_FORMATS = ("csv", "fmu", "modelica", "c", "plots", "ros2", "replay")
#: What a build writes when neither the task nor the command line says: ros2 and replay are asked for by name.
DEFAULT_FORMATS = ("csv", "fmu", "modelica", "c", "plots")

_EMPTY: Mapping[str, Any] = MappingProxyType({})

# The format's physical bounds, as keyword arguments of `spec` (see tcmpc.constants).
_COORDINATE: dict[str, Any] = {"minimum": -MAX_COORDINATE, "maximum": MAX_COORDINATE}
_ANGLE: dict[str, Any] = {"minimum": -MAX_ANGLE, "maximum": MAX_ANGLE}
#: Largest joint acceleration [deg/s^2], jerk [deg/s^3] and torque rate [Nm/s] a task may give.
MAX_JOINT_ACCELERATION = 1e5
MAX_JOINT_JERK = 1e8
MAX_TORQUE_RATE = 1e6
#: Smallest and largest tool speed a task may give [m/s].
MIN_TOOL_SPEED = 1e-4
MAX_TOOL_SPEED = 10.0
_DIRECTION: dict[str, Any] = {"minimum": -MAX_DIRECTION, "maximum": MAX_DIRECTION}
_SIZE: dict[str, Any] = {"minimum": 0.0, "maximum": MAX_SIZE}
_FORCE: dict[str, Any] = {"minimum": -MAX_FORCE, "maximum": MAX_FORCE}


@dataclass(frozen=True)
class Pose:
    """A rigid placement: translation, then roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll), as in URDF)."""

    xyz: Vec3 = spec("translation", default=(0.0, 0.0, 0.0), unit="m", **_COORDINATE)
    rpy: Vec3 = spec("roll, pitch, yaw about the fixed x, y, z axes", default=(0.0, 0.0, 0.0), unit="deg", **_ANGLE)


@dataclass(frozen=True)
class Cylinder:
    """A solid cylinder along its local z axis, centred on its pose."""

    radius: float = spec("radius", unit="m", **_SIZE)
    length: float = spec("length along z", unit="m", **_SIZE)


@dataclass(frozen=True)
class Sphere:
    """A solid sphere centred on its pose."""

    radius: float = spec("radius", unit="m", **_SIZE)


@dataclass(frozen=True)
class Capsule:
    """A cylinder with hemispherical ends along its local z axis, centred on its pose; `length` excludes the ends."""

    radius: float = spec("radius", unit="m", **_SIZE)
    length: float = spec("length of the cylindrical part along z", unit="m", **_SIZE)


@dataclass(frozen=True)
class ToolShape:
    """The collision body of the tool, along the flange z axis from the flange (a box or sphere centred at tip/2)."""

    ONE_OF = (("cylinder", "capsule", "sphere", "box"),)
    cylinder: Cylinder | None = spec("a cylinder from the flange along its z axis", default=None)
    capsule: Capsule | None = spec("a capsule from the flange along its z axis", default=None)
    sphere: Sphere | None = spec("a sphere centred half-way to the tip", default=None)
    box: Vec3 | None = spec("a box of these full extents centred half-way to the tip", default=None, unit="m", **_SIZE)


@dataclass(frozen=True)
class Tool:
    """The tool on the robot's flange and its task point (the tip)."""

    tip: Vec3 = spec(
        "the task point in the flange frame",
        default=(0.0, 0.0, 0.0),
        unit="m",
        minimum=-MAX_TOOL_OFFSET,
        maximum=MAX_TOOL_OFFSET,
    )
    shape: ToolShape | None = spec("collision body of the tool; none means the tool is not checked", default=None)
    frame: str | None = spec(
        "the model frame the tool is mounted on; default: the model's flange "
        "(`flange` on kuka_lwr4, the last link of a URDF)",
        default=None,
    )
    mass: float = spec(
        "mass of the tool, at half the way to the tip", default=0.0, unit="kg", minimum=0.0, maximum=MAX_MASS
    )


@dataclass(frozen=True)
class JointLimit:
    """Limits of one joint that replace the model's values (absolute values, not scaled)."""

    position: float | tuple[float, float] | None = spec(
        "position limit: a number for +-value, or [lower, upper]", default=None, unit="deg", **_ANGLE
    )
    velocity: float | None = spec(
        "velocity limit", default=None, unit="deg/s", minimum=1e-3, maximum=MAX_JOINT_VELOCITY
    )
    torque: float | None = spec("torque limit", default=None, unit="Nm", minimum=1e-3, maximum=MAX_TORQUE)
    acceleration: float | None = spec(
        "acceleration limit", default=None, unit="deg/s^2", minimum=1e-3, maximum=MAX_JOINT_ACCELERATION
    )
    jerk: float | None = spec("jerk limit", default=None, unit="deg/s^3", minimum=1e-3, maximum=MAX_JOINT_JERK)
    torque_rate: float | None = spec(
        "torque-rate limit", default=None, unit="Nm/s", minimum=1e-3, maximum=MAX_TORQUE_RATE
    )


@dataclass(frozen=True)
class MobileBase:
    """A holonomic mobile base under the arm: three joints in front of the arm's (base_x, base_y along the world's
    x and y, base_yaw about its z), their limits, its footprint on the floor and its share of the motion."""

    kind: Literal["holonomic"] = spec("holonomic: x, y and yaw move independently (no differential drive)")
    x: tuple[float, float] = spec("range of the base's x", unit="m", **_COORDINATE)
    y: tuple[float, float] = spec("range of the base's y", unit="m", **_COORDINATE)
    yaw: tuple[float, float] = spec("range of the base's heading", default=(-180.0, 180.0), unit="deg", **_ANGLE)
    velocity: float = spec(
        "velocity limit of x and y", default=0.5, unit="m/s", minimum=1e-3, maximum=MAX_JOINT_VELOCITY
    )
    yaw_velocity: float = spec(
        "velocity limit of the heading", default=45.0, unit="deg/s", minimum=1e-3, maximum=MAX_JOINT_VELOCITY
    )
    acceleration: float = spec(
        "acceleration limit of x and y (held by the time law)",
        default=1.0,
        unit="m/s^2",
        minimum=1e-3,
        maximum=MAX_JOINT_ACCELERATION,
    )
    yaw_acceleration: float = spec(
        "acceleration limit of the heading", default=90.0, unit="deg/s^2", minimum=1e-3, maximum=MAX_JOINT_ACCELERATION
    )
    mass: float = spec(
        "mass of the base, at the centre of its footprint", default=30.0, unit="kg", minimum=0.0, maximum=MAX_MASS
    )
    force: float = spec(
        "drive force limit along x and along y", default=500.0, unit="N", minimum=1e-3, maximum=MAX_TORQUE
    )
    torque: float = spec("drive torque limit about z", default=200.0, unit="Nm", minimum=1e-3, maximum=MAX_TORQUE)
    footprint: Vec3 = spec(
        "the base's collision body: a box of these full extents standing on the floor under the base frame",
        default=(0.6, 0.5, 0.4),
        unit="m",
        minimum=MIN_SIZE,
        maximum=MAX_SIZE,
    )
    weight: float = spec(
        "cost of the base's motion against the arm's in the redundancy resolution: the base's joints move as if "
        "`weight` times heavier (1: alike; larger: the arm moves more, the base less)",
        default=1.0,
        minimum=1e-3,
        maximum=1e3,
    )


@dataclass(frozen=True)
class Base:
    """Where the arm stands: a fixed placement in the world, or one on a mobile base (then in the base's frame)."""

    xyz: Vec3 = spec(
        "translation (on a mobile base: the arm's mount in the base frame)",
        default=(0.0, 0.0, 0.0),
        unit="m",
        **_COORDINATE,
    )
    rpy: Vec3 = spec("roll, pitch, yaw about the fixed x, y, z axes", default=(0.0, 0.0, 0.0), unit="deg", **_ANGLE)
    mobile: MobileBase | None = spec("a mobile base under the arm; none: the arm stands where `xyz` says", default=None)


@dataclass(frozen=True)
class RobotLimits:
    """Limits that replace or scale the model's."""

    velocity_scale: float = spec("factor on every velocity limit of the model", default=1.0, minimum=1e-3, maximum=1.0)
    torque_scale: float = spec("factor on every torque limit of the model", default=1.0, minimum=1e-3, maximum=1.0)
    acceleration_scale: float = spec(
        "factor on every acceleration limit of the model", default=1.0, minimum=1e-3, maximum=1.0
    )
    jerk_scale: float = spec("factor on every jerk limit of the model", default=1.0, minimum=1e-3, maximum=1.0)
    torque_rate_scale: float = spec(
        "factor on every torque-rate limit of the model", default=1.0, minimum=1e-3, maximum=1.0
    )
    joints: Mapping[str, JointLimit] = spec(
        "per joint: position, velocity, torque, acceleration, jerk, torque rate", default=_EMPTY
    )


@dataclass(frozen=True)
class Robot:
    """Which robot, where it stands, its tool, its frozen joints and where it starts."""

    ONE_OF = (("model", "urdf"),)
    model: str | None = spec("a built-in model: kuka_lwr4, franka_panda, ur5", default=None)
    urdf: str | None = spec("a URDF file, relative to the task file", default=None)
    srdf: str | None = spec(
        "an SRDF file whose disable_collisions pairs are not checked, relative to the task file; default: the "
        "built-in model's own, none for a URDF",
        default=None,
    )
    package_path: tuple[str, ...] = spec(
        "folders where package://NAME/... mesh files are looked up as FOLDER/NAME/..., relative to the task file; "
        "searched before ROS_PACKAGE_PATH and the URDF's folder",
        default=(),
        max_items=32,
    )
    base: Base = spec("robot base in the world frame, fixed or on a mobile base", default=Base())
    tool: Tool = spec("the tool and its tip", default=Tool())
    frozen: Mapping[str, float] = spec("joints held fixed, by name", default=_EMPTY, unit="deg", **_ANGLE)
    q_init: tuple[float, ...] | None = spec(
        "start configuration of the active (not frozen) joints, in model order; if left out, inverse kinematics "
        "from task.start",
        default=None,
        unit="deg",
        max_items=64,
        **_ANGLE,
    )
    limits: RobotLimits = spec("limits that replace or scale the model's", default=RobotLimits())


@dataclass(frozen=True)
class Waypoint:
    """A pose of a moving obstacle at time t (linear interpolation between waypoints)."""

    t: float = spec("time from the start of the plan", unit="s", minimum=0.0, maximum=MAX_TIME)
    xyz: Vec3 = spec("position", unit="m", **_COORDINATE)
    rpy: Vec3 = spec("orientation", default=(0.0, 0.0, 0.0), unit="deg", **_ANGLE)


@dataclass(frozen=True)
class Obstacle:
    """A solid the robot must keep `scene.clearance` from; with `motion`, it moves on known waypoints."""

    ONE_OF = (("box", "cylinder", "sphere", "capsule"),)
    name: str = spec("unique name, used by surfaces and in reports")
    box: Vec3 | None = spec("a box of these full extents, centred on its pose", default=None, unit="m", **_SIZE)
    cylinder: Cylinder | None = spec("a cylinder along the local z axis", default=None)
    sphere: Sphere | None = spec("a sphere", default=None)
    capsule: Capsule | None = spec("a capsule along the local z axis", default=None)
    pose: Pose = spec("placement in the world frame (a moving obstacle follows its `motion` instead)", default=Pose())
    motion: tuple[Waypoint, ...] | None = spec(
        "waypoints {t, xyz, rpy} with strictly increasing t; at rest before the first and after the last",
        default=None,
        min_items=1,
        max_items=MAX_WAYPOINTS,
    )


@dataclass(frozen=True)
class BodyPart:
    """One capsule of a person's body, placed in the person's frame (x forward, z up, origin on the floor)."""

    name: str = spec("name of the part, unique in the person (reports say `person/part`)")
    radius: float = spec("radius of the capsule", unit="m", **_SIZE)
    length: float = spec("length of the cylindrical part along the local z axis (without the ends)", unit="m", **_SIZE)
    pose: Pose = spec("the capsule's centre and orientation in the person's frame", default=Pose())


@dataclass(frozen=True)
class Separation:
    """Speed and separation monitoring (ISO/TS 15066:2016, 5.5.4): the protective separation distance
    S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r the robot keeps from a person at every instant."""

    approach_speed: float = spec(
        "v_h, the speed the person may approach at (ISO 13855: 1.6 m/s for walking)",
        default=1.6,
        unit="m/s",
        minimum=0.0,
        maximum=10.0,
    )
    reaction_time: float = spec(
        "T_r, from the person's intrusion to the robot starting to brake (sensor and controller)",
        default=0.1,
        unit="s",
        minimum=0.0,
        maximum=10.0,
    )
    stopping_time: float | None = spec(
        "T_s, the time a protective stop takes; default: the largest velocity limit over acceleration limit of "
        "the robot's active joints",
        default=None,
        unit="s",
        exclusive_minimum=0.0,
        maximum=10.0,
    )
    intrusion: float = spec(
        "C, the distance a body part may reach towards the robot before it is detected; 0 because the person's "
        "capsules already hold the arms (ISO 13855's 0.85 m is for a sensor that does not see them)",
        default=0.0,
        unit="m",
        minimum=0.0,
        maximum=10.0,
    )
    sensor_uncertainty: float = spec(
        "Z_d, the position uncertainty of the person's detection (take it from the sensor's data sheet)",
        default=0.05,
        unit="m",
        minimum=0.0,
        maximum=10.0,
    )
    robot_uncertainty: float = spec(
        "Z_r, the position uncertainty of the robot (its positioning and the controller's tracking error)",
        default=0.01,
        unit="m",
        minimum=0.0,
        maximum=10.0,
    )


@dataclass(frozen=True)
class Human:
    """A person in the cell: a body of capsules (a standing adult's unless given), static or moving on waypoints,
    that the robot keeps the protective separation distance from."""

    name: str = spec("unique name among obstacles and people, used in reports")
    pose: Pose = spec(
        "the person's frame in the world: origin on the floor between the feet, x forward, z up (a moving "
        "person follows its `motion` instead)",
        default=Pose(),
    )
    height: float = spec(
        "body height of the default figure (its parts scale with it)", default=1.75, unit="m", minimum=0.5, maximum=2.5
    )
    parts: tuple[BodyPart, ...] | None = spec(
        "the body's capsules in the person's frame; default: a standing adult of `height` (legs, torso, head, "
        "upper and lower arms)",
        default=None,
        min_items=1,
        max_items=32,
    )
    motion: tuple[Waypoint, ...] | None = spec(
        "waypoints {t, xyz, rpy} of the person's frame with strictly increasing t; at rest before the first and "
        "after the last",
        default=None,
        min_items=1,
        max_items=MAX_WAYPOINTS,
    )
    separation: Separation = spec("the protective separation distance's parameters", default=Separation())


@dataclass(frozen=True)
class Surface:
    """A plane on an obstacle's boundary that the tool may touch and press on."""

    name: str = spec("unique name, used by path segments' `contact`")
    obstacle: str = spec("the obstacle this surface belongs to")
    point: Vec3 = spec("a point of the surface", unit="m", **_COORDINATE)
    normal: Vec3 = spec("outward normal, pointing out of the obstacle", **_DIRECTION)
    stiffness: float = spec(
        "contact stiffness of the surface along its normal, in `tcmpc simulate`",
        default=3.0e4,
        unit="N/m",
        exclusive_minimum=0.0,
        maximum=1.0e9,
    )
    damping: float = spec(
        "contact damping along the normal, in `tcmpc simulate`",
        default=100.0,
        unit="N s/m",
        minimum=0.0,
        maximum=1.0e6,
    )
    friction: float = spec(
        "Coulomb friction coefficient mu of the tool tip on the surface", default=0.2, minimum=0.0, maximum=10.0
    )


@dataclass(frozen=True)
class Scene:
    """What is around the robot."""

    clearance: float = spec(
        "minimum distance kept from every obstacle; 0, or at least 0.1 mm (the planner checks collisions at "
        "half the clearance)",
        default=0.01,
        unit="m",
        minimum=0.0,
        minimum_unless_zero=1e-4,
        maximum=1.0,
    )
    obstacles: tuple[Obstacle, ...] = spec("solids to avoid", default=(), max_items=MAX_OBSTACLES)
    surfaces: tuple[Surface, ...] = spec("surfaces the tool may touch", default=(), max_items=MAX_SURFACES)
    humans: tuple[Human, ...] = spec(
        "people in the cell: the robot keeps the protective separation distance from each",
        default=(),
        max_items=MAX_HUMANS,
    )


@dataclass(frozen=True)
class LineSegment:
    """A straight line from the previous end point."""

    to: Vec3 = spec("end point", unit="m", **_COORDINATE)


@dataclass(frozen=True)
class ArcSegment:
    """A circular arc from the previous end point; the short way unless `normal` sets the sense."""

    to: Vec3 = spec("end point, on the circle through the start", unit="m", **_COORDINATE)
    center: Vec3 = spec("centre of the circle", unit="m", **_COORDINATE)
    normal: Vec3 | None = spec(
        "axis of rotation by the right-hand rule; required when start, centre and end are collinear",
        default=None,
        **_DIRECTION,
    )


@dataclass(frozen=True)
class CircleSegment:
    """A full circle from the previous end point back to it."""

    center: Vec3 = spec("centre of the circle", unit="m", **_COORDINATE)
    normal: Vec3 = spec("axis of rotation by the right-hand rule", **_DIRECTION)
    turns: int = spec("number of full turns", default=1, minimum=1, maximum=MAX_TURNS)


@dataclass(frozen=True)
class SplineSegment:
    """A smooth curve through the points, C2 inside, tangent-continuous with the previous segment."""

    through: tuple[Vec3, ...] = spec(
        "points to pass through; the last is the end point",
        unit="m",
        min_items=1,
        max_items=MAX_SPLINE_POINTS,
        **_COORDINATE,
    )
    end_tangent: Vec3 | None = spec("direction at the end point; default: a natural end", default=None, **_DIRECTION)


@dataclass(frozen=True)
class Force:
    """The force pressed into the surface, along its inward normal."""

    ONE_OF = (("normal", "profile"),)
    REQUIRES = {"ramp": "normal"}
    normal: float | None = spec("force pressed into the surface", default=None, unit="N", **_FORCE)
    ramp: float = spec(
        "distance over which the force rises from 0 at the start of the segment and falls back to 0 "
        "at its end (smoothly, C2); 0 means at full force on the whole segment",
        default=0.0,
        unit="m",
        minimum=0.0,
        minimum_unless_zero=MIN_SIZE,
        maximum=MAX_SIZE,
    )
    profile: tuple[tuple[float, float], ...] | None = spec(
        "[[distance along the segment in m, force in N], ...], piecewise linear, distances increasing",
        default=None,
        min_items=1,
        max_items=MAX_PROFILE_POINTS,
        **_FORCE,
    )


@dataclass(frozen=True)
class SegmentLimits:
    """Limits that hold while one segment is executed."""

    velocity_scale: float = spec("factor on every velocity limit", default=1.0, minimum=1e-3, maximum=1.0)
    torque_scale: float = spec("factor on every torque limit", default=1.0, minimum=1e-3, maximum=1.0)
    acceleration_scale: float = spec("factor on every acceleration limit", default=1.0, minimum=1e-3, maximum=1.0)
    jerk_scale: float = spec("factor on every jerk limit", default=1.0, minimum=1e-3, maximum=1.0)
    torque_rate_scale: float = spec("factor on every torque-rate limit", default=1.0, minimum=1e-3, maximum=1.0)


@dataclass(frozen=True)
class SegmentSpeed:
    """The speed of the tool tip along one segment: a bound, or a speed to hold."""

    ONE_OF = (("max", "target"),)
    max: float | None = spec(
        "the tool tip never moves faster than this on the segment",
        default=None,
        unit="m/s",
        minimum=MIN_TOOL_SPEED,
        maximum=MAX_TOOL_SPEED,
    )
    target: float | None = spec(
        "the tool tip moves at this speed along the segment (within 1 % over at least 90 % of its length), "
        "accelerating to it and away from it inside the segment or the free segments next to it",
        default=None,
        unit="m/s",
        minimum=MIN_TOOL_SPEED,
        maximum=MAX_TOOL_SPEED,
    )


@dataclass(frozen=True)
class ToolAxis:
    """A bound on the tilt of the tool's axis (the tool frame's z axis, from the flange towards the tip)."""

    max_tilt: float = spec(
        "largest angle between the tool's axis and `direction` at every point of the segment",
        unit="deg",
        minimum=0.0,
        maximum=180.0,
    )
    direction: Vec3 | None = spec(
        "the direction the tool's axis points to, world frame; default on a contact segment: into the surface "
        "(its inward normal); required on a free segment",
        default=None,
        **_DIRECTION,
    )


@dataclass(frozen=True)
class Segment:
    """One piece of the path y_d(s), from the previous end point."""

    ONE_OF = (("line", "arc", "circle", "spline"),)
    line: LineSegment | None = spec("a straight line", default=None)
    arc: ArcSegment | None = spec("a circular arc", default=None)
    circle: CircleSegment | None = spec("a full circle", default=None)
    spline: SplineSegment | None = spec("a smooth curve through points", default=None)
    contact: str | None = spec("the surface the tool tip is on during the whole segment", default=None)
    force: Force | None = spec("force pressed into the contact surface (only with `contact`)", default=None)
    stop: bool = spec("the robot comes to rest at the end of this segment", default=False)
    limits: SegmentLimits | None = spec("limits while this segment is executed", default=None)
    speed: SegmentSpeed | None = spec("the tool tip's speed on this segment: a max or a target", default=None)
    tool_axis: ToolAxis | None = spec("a bound on the tilt of the tool's axis during this segment", default=None)

    @property
    def kind(self) -> str:
        return next(k for k in ("line", "arc", "circle", "spline") if getattr(self, k) is not None)

    @property
    def geometry(self) -> LineSegment | ArcSegment | CircleSegment | SplineSegment:
        chosen: LineSegment | ArcSegment | CircleSegment | SplineSegment = getattr(self, self.kind)
        return chosen


@dataclass(frozen=True)
class Move:
    """A jerk-limited rest-to-rest joint move between a home configuration and the task."""

    q: tuple[float, ...] = spec(
        "the home configuration of the active joints, in model order", unit="deg", max_items=64, **_ANGLE
    )
    acceleration: float = spec(
        "acceleration limit of every joint", default=90.0, unit="deg/s^2", minimum=0.1, maximum=1e5
    )
    jerk: float = spec("jerk limit of every joint", default=450.0, unit="deg/s^3", minimum=0.1, maximum=1e6)


@dataclass(frozen=True)
class PathTask:
    """Where the tool tip must go and what force it must press."""

    start: Vec3 = spec("tool tip at the start of the path, world frame", unit="m", **_COORDINATE)
    path: tuple[Segment, ...] = spec(
        "segments joined end to start; s is the arc length", min_items=1, max_items=MAX_SEGMENTS
    )
    cyclic: bool = spec("the path ends where it starts and the joints must return to q_init", default=False)
    approach: Move | None = spec("move from this home configuration to q_init before the task", default=None)
    retract: Move | None = spec("move from the end of the task to this home configuration", default=None)


@dataclass(frozen=True)
class PlannerOptions:
    """How the joint path is searched for."""

    method: Literal["dynamic", "kinematic"] | None = spec(
        "dynamic: state-time, second order, torque limits checked while planning; kinematic: first order, time law "
        "afterwards; default: dynamic for tasks with forces or moving obstacles, else kinematic",
        default=None,
    )
    samples: int = spec("N leaves, equispaced in s, ends included", default=11, minimum=2, maximum=1000)
    kp: float = spec("position gain of the second-order scheme", default=300.0, unit="1/m^2", minimum=1e-3, maximum=1e6)
    kd: float = spec("velocity gain of the second-order scheme", default=50.0, unit="1/m", minimum=1e-3, maximum=1e6)
    kt: float = spec("gain of the first-order scheme", default=100.0, unit="1/m", minimum=1e-3, maximum=1e6)
    null_space_ratio: float = spec(
        "|null-space term| <= ratio * |range-space term|", default=1.0, minimum=0.0, maximum=1e3
    )
    sddot_max: float = spec("c_max, bound on |s double dot|", default=1.0, unit="m/s^2", minimum=1e-3, maximum=1e3)
    step: float = spec("integration step in s", default=0.002, unit="m", minimum=1e-4, maximum=0.05)
    seed: int = spec("seed of the random generator", default=0, minimum=0, maximum=2**32 - 1)
    time_limit: float = spec(
        "seconds of planning before giving up", default=60.0, unit="s", exclusive_minimum=0.0, maximum=MAX_TIME
    )
    max_iterations: int = spec("tree extensions tried before giving up", default=20000, minimum=1, maximum=10**7)


@dataclass(frozen=True)
class TimeLawOptions:
    """How the found joint path is timed."""

    torque_margin: float = spec(
        "fraction of each torque limit kept in reserve for feedback", default=0.05, minimum=0.0, exclusive_maximum=1.0
    )
    velocity_margin: float = spec(
        "fraction of each velocity limit kept in reserve for feedback", default=0.05, minimum=0.0, exclusive_maximum=1.0
    )
    force_rate: float = spec(
        "how fast a force is built up or released while at rest",
        default=50.0,
        unit="N/s",
        minimum=0.1,
        maximum=MAX_FORCE * 10,
    )
    grid: int | None = spec(
        "grid points per path piece; default: chosen from the path length", default=None, minimum=10, maximum=5000
    )


@dataclass(frozen=True)
class OutputOptions:
    """What is written into the plan folder."""

    rate: float = spec(
        "samples per second in every exported table", default=1000.0, unit="Hz", minimum=1.0, maximum=10000.0
    )
    formats: tuple[Literal["csv", "fmu", "modelica", "c", "plots", "ros2", "replay"], ...] = spec(
        "files to write besides plan.json", default=DEFAULT_FORMATS, max_items=len(OUTPUT_FORMATS)
    )
    c_type: Literal["float", "double"] = spec("C type of the arrays in plan.c", default="float")


@dataclass(frozen=True)
class ControllerOptions:
    """The joint controller `tcmpc simulate` replays the plan's references with, at the plan's rate."""

    kind: Literal["impedance", "pd"] = spec(
        "impedance: damping from the mass matrix at every step; pd: constant gains (damping from the mass matrix at "
        "the start configuration unless given); both add the plan's torques as feed-forward",
        default="impedance",
    )
    stiffness: tuple[float, ...] | None = spec(
        "per joint of the model, frozen ones too, in model order; default: 10 Nm/rad per Nm of the joint's torque "
        "limit",
        default=None,
        unit="Nm/rad",
        exclusive_minimum=0.0,
        maximum=1.0e6,
        min_items=1,
        max_items=64,
    )
    damping: tuple[float, ...] | None = spec(
        "per joint of the model, in model order; default: 2 damping_ratio sqrt(stiffness M_jj) with M the mass matrix",
        default=None,
        unit="Nm s/rad",
        minimum=0.0,
        maximum=1.0e5,
        min_items=1,
        max_items=64,
    )
    damping_ratio: float = spec(
        "damping ratio of the default damping", default=0.7, exclusive_minimum=0.0, maximum=10.0
    )
    feed_forward: bool = spec("add the plan's joint torques (tau_) to the feedback", default=True)


@dataclass(frozen=True)
class SimulationTolerance:
    """Bounds `tcmpc simulate` checks (exit status 5 when one is exceeded); a bound left out is not checked."""

    tip_error: float | None = spec(
        "largest tool tip error over the plan", default=None, unit="m", minimum=0.0, maximum=1.0
    )
    force_error: float | None = spec(
        "largest relative contact force error where the desired force is at least force_floor",
        default=None,
        minimum=0.0,
        maximum=100.0,
    )
    force_error_mean: float | None = spec(
        "mean relative contact force error where the desired force is at least force_floor",
        default=None,
        minimum=0.0,
        maximum=100.0,
    )
    contact_timing: float | None = spec(
        "largest difference between the simulated and the planned making or breaking of a contact",
        default=None,
        unit="s",
        minimum=0.0,
        maximum=86400.0,
    )
    force_floor: float = spec(
        "desired force from which relative force errors are counted",
        default=2.0,
        unit="N",
        exclusive_minimum=0.0,
        maximum=1.0e4,
    )


@dataclass(frozen=True)
class SimulationOptions:
    """How `tcmpc simulate` replays a plan in MuJoCo."""

    controller: ControllerOptions = spec("the joint controller", default=ControllerOptions())
    tolerance: SimulationTolerance = spec("bounds checked on the simulated run", default=SimulationTolerance())


@dataclass(frozen=True)
class Task:
    """A whole task file."""

    version: int = spec("format version", key="tcmpc")
    robot: Robot = spec("the robot")
    task: PathTask = spec("the path and the forces")
    name: str | None = spec("task name; defaults to the file name", default=None)
    scene: Scene = spec("obstacles and surfaces", default=Scene())
    planner: PlannerOptions = spec("planner settings", default=PlannerOptions())
    time_law: TimeLawOptions = spec("time law settings", default=TimeLawOptions())
    output: OutputOptions = spec("output settings", default=OutputOptions())
    simulation: SimulationOptions = spec("settings of `tcmpc simulate`", default=SimulationOptions())
    source: SourceMap = field(default_factory=SourceMap, compare=False, repr=False)

    @property
    def title(self) -> str:
        """The task's name, or its file's stem."""
        return self.name or self.source.stem
