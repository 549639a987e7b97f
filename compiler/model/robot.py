"""Robot models: a built-in model or a URDF, through Pinocchio, fitted to a task.

`load_robot` places the base, mounts the tool and its tip frame, merges capsules, freezes the joints the task
holds fixed (a reduced model for kinematics and collision) and applies the task's limit overrides and scales.
The full model is kept beside the reduced one: a frozen joint still has to hold its torque, so torques are
computed and checked on every joint.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from tcmpc.constants import DEG, MAX_URDF_BYTES
from tcmpc.errors import RobotModelError, UnknownJointError
from tcmpc.task import model as tm

from .forces import friction_force
from .geometry import se3

BUILTIN_MODELS = {"kuka_lwr4": "kuka_lwr4.urdf"}
#: Frame the tool is mounted on when the task does not say, for built-in models.
BUILTIN_FLANGE = {"kuka_lwr4": "flange"}
TIP_FRAME = "tool_tip"
TOOL_BODY = "tool"


#: The built-in models' acceleration [rad/s^2], jerk [rad/s^3] and torque-rate [Nm/s] limits, per joint in model
#: order. KUKA publishes no such figures for the LWR-IV; these are those Franka Emika publishes for its 7-joint,
#: 1 kHz torque-controlled arm of the same class (libfranka rate_limiting.h: acceleration 15, 7.5, 10, 12.5, 15, 20,
#: 20 rad/s^2, jerk 7500, 3750, 5000, 6250, 7500, 10000, 10000 rad/s^3, torque rate 1000 Nm/s), joint for joint
#: (A1, A2, E1, A3, A4, A5, A6): an assumption, to be replaced by the figures of the actual controller.
BUILTIN_RATE_LIMITS: dict[str, tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]] = {
    "kuka_lwr4": (
        (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
        (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
        (1000.0,) * 7,
    )
}


@dataclass(frozen=True)
class JointLimits:
    """Limits of a set of joints, in model order: positions [rad or m], velocities [rad/s or m/s], torques [Nm or N],
    accelerations [rad/s^2 or m/s^2], jerks [rad/s^3 or m/s^3] and torque rates [Nm/s or N/s] (inf where neither the
    model nor the task gives one: a URDF holds none of the last three)."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    torque_rate: np.ndarray


@dataclass(frozen=True)
class Robot:
    """A robot fitted to a task.

    `model` and `geometry` hold the active joints only (frozen joints locked, nq = number of active joints);
    `full_model` holds every joint, for torques. `tip_frame` / `full_tip_frame` are the tool tip's frame ids.
    """

    name: str
    urdf: str
    model: pin.Model
    geometry: pin.GeometryModel
    full_model: pin.Model
    tip_frame: int
    full_tip_frame: int
    joint_names: tuple[str, ...]
    active_joints: tuple[str, ...]
    active_index: np.ndarray
    revolute: np.ndarray
    frozen_q: np.ndarray
    limits: JointLimits
    full_limits: JointLimits
    tool_geometry: tuple[str, ...]

    @property
    def nq(self) -> int:
        """Number of active joints."""
        return int(self.model.nq)

    def q_full(self, q: np.ndarray) -> np.ndarray:
        """Full-model configurations from active ones (frozen joints at their value). Shape (..., full nq)."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:
            out = self.frozen_q.copy()
        else:
            out = np.broadcast_to(self.frozen_q, q.shape[:-1] + self.frozen_q.shape).copy()
        out[..., self.active_index] = q
        return out

    def v_full(self, v: np.ndarray) -> np.ndarray:
        """Full-model velocities or accelerations from active ones (frozen joints at rest)."""
        v = np.asarray(v, dtype=float)
        out = np.zeros(v.shape[:-1] + self.frozen_q.shape)
        out[..., self.active_index] = v
        return out

    def to_model_units(self, values_deg: tuple[float, ...] | np.ndarray, *, full: bool = False) -> np.ndarray:
        """Joint values from the task file's units (deg for revolute, m for prismatic) to rad / m."""
        revolute = self.revolute if full else self.revolute[self.active_index]
        values = np.asarray(values_deg, dtype=float)
        return np.where(revolute, values * DEG, values)

    def contact_torques(
        self, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray, force: np.ndarray, mu: float = 0.0
    ) -> np.ndarray:
        """tau = M(q) a + n(q, v) + J^T(q) (f - f_mu) [Nm] on the full model (q, v, a of every joint; `data` its
        scratch): the torques that move the arm so while the tool tip presses f [N, world frame] on a surface with
        friction coefficient mu, f_mu the surface's friction on the tip, against its sliding
        (`forces.friction_force`), which the arm overcomes."""
        tau: np.ndarray = pin.rnea(self.full_model, data, q, v, a).copy()
        if force.any():
            J = pin.computeFrameJacobian(self.full_model, data, q, self.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            tau += J.T @ (force - friction_force(mu, force, J @ v))
        return tau

    def tip_position(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """k(q): the tool tip in the world frame [m] at active configuration q."""
        data = data or self.model.createData()
        pin.forwardKinematics(self.model, data, q)
        tip: np.ndarray = pin.updateFramePlacement(self.model, data, self.tip_frame).translation.copy()
        return tip


@contextlib.contextmanager
def _captured_stderr() -> Iterator[dict[str, str]]:
    """Collect what C++ parsers print on file descriptor 2, so that it can go into our own message."""
    captured = {"text": ""}
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured["text"] = sink.read().decode("utf-8", "replace")


def resolve_urdf(spec: tm.Robot, task_dir: Path) -> tuple[str, Path]:
    """The model's name and URDF path for a task's `robot:`.

    Raises:
        RobotModelError: unknown built-in model or missing URDF file (TC101).
    """
    if spec.model is not None:
        if spec.model not in BUILTIN_MODELS:
            raise RobotModelError(
                f"unknown built-in model {spec.model!r} (built-in: {', '.join(BUILTIN_MODELS)})", field="model"
            )
        builtin = resources.files("tcmpc.model.robots") / BUILTIN_MODELS[spec.model]
        return spec.model, Path(str(builtin))
    if spec.urdf is None:
        raise RobotModelError("the robot names neither a built-in `model` nor a `urdf` file", field="model")
    path = (task_dir / spec.urdf) if not os.path.isabs(spec.urdf) else Path(spec.urdf)
    _check_urdf_file(spec.urdf, path)
    return path.stem, path


def _check_urdf_file(written: str, path: Path) -> None:
    """A URDF path must name an existing, readable regular file of at most MAX_URDF_BYTES, checked before reading.

    Raises:
        RobotModelError: it does not (TC101).
    """
    shown = written if len(written) <= 80 else written[:60] + f"... ({len(written)} characters)"
    try:
        status = os.stat(path)
    except FileNotFoundError:
        where = f" (looked for {path})" if len(str(path)) <= 200 else ""
        raise RobotModelError(f"URDF file {shown!r} not found{where}", field="urdf") from None
    except (OSError, ValueError) as exc:  # a name too long, a NUL character, a directory not searchable
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise RobotModelError(f"URDF file {shown!r} cannot be looked up: {reason}", field="urdf") from None
    if not stat.S_ISREG(status.st_mode):
        raise RobotModelError(f"URDF path {shown!r} is not a regular file", field="urdf")
    if status.st_size > MAX_URDF_BYTES:
        raise RobotModelError(
            f"URDF file {shown!r} is too large ({status.st_size / 1e6:.1f} MB; at most {MAX_URDF_BYTES // 2**20} MiB)",
            field="urdf",
        )
    if not os.access(path, os.R_OK):
        raise RobotModelError(f"URDF file {shown!r} is not readable (permission denied)", field="urdf")


def _parse_urdf(path: Path) -> tuple[pin.Model, pin.GeometryModel]:
    try:
        with _captured_stderr() as err:
            model = pin.buildModelFromUrdf(str(path))
            geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=[str(path.parent)])
    except (ValueError, RuntimeError, OSError) as exc:
        detail = " ".join((err["text"] or str(exc)).split())
        raise RobotModelError(f"URDF {path.name} is unreadable: {detail}", field="urdf") from None
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq != 1 or joint.nv != 1:
            raise RobotModelError(
                f"joint {model.names[j]!r} of {path.name} is a {joint.shortname()} joint; tcmpc "
                "plans for revolute and prismatic joints",
                field="urdf",
            )
    if model.njoints < 2:
        raise RobotModelError(f"URDF {path.name} has no moving joint", field="urdf")
    return model, geometry


def _merge_capsules(geometry: pin.GeometryModel) -> pin.GeometryModel:
    """Replace each cylinder capped by two spheres of its radius (how a URDF writes a capsule) by one capsule."""
    objects = list(geometry.geometryObjects)
    used: set[int] = set()
    merged = pin.GeometryModel()
    for i, obj in enumerate(objects):
        if i in used:
            continue
        g = obj.geometry
        if isinstance(g, coal.Cylinder):
            axis = obj.placement.rotation[:, 2]
            ends = [obj.placement.translation + sign * g.halfLength * axis for sign in (1.0, -1.0)]
            caps = []
            for end in ends:
                for k, other in enumerate(objects):
                    if (
                        k not in used
                        and k != i
                        and other.parentJoint == obj.parentJoint
                        and isinstance(other.geometry, coal.Sphere)
                        and abs(other.geometry.radius - g.radius) < 1e-9
                        and np.linalg.norm(other.placement.translation - end) < 1e-6
                        and k not in caps
                    ):
                        caps.append(k)
                        break
            if len(caps) == 2:
                used.update(caps)
                capsule = coal.Capsule(g.radius, 2 * g.halfLength)
                merged.addGeometryObject(
                    pin.GeometryObject(obj.name, obj.parentJoint, obj.parentFrame, obj.placement, capsule)
                )
                continue
        merged.addGeometryObject(obj)
    return merged


def _tool_shape(shape: tm.ToolShape, tip: np.ndarray) -> tuple[coal.CollisionGeometry, pin.SE3]:
    if shape.cylinder is not None:
        return coal.Cylinder(shape.cylinder.radius, shape.cylinder.length), pin.SE3(
            np.eye(3), np.array([0.0, 0.0, shape.cylinder.length / 2])
        )
    if shape.capsule is not None:
        c = shape.capsule
        return coal.Capsule(c.radius, c.length), pin.SE3(np.eye(3), np.array([0.0, 0.0, c.radius + c.length / 2]))
    centre = pin.SE3(np.eye(3), tip / 2)
    if shape.sphere is not None:
        return coal.Sphere(shape.sphere.radius), centre
    assert shape.box is not None, "a tool shape has exactly one kind (the loader checks that)"
    return coal.Box(*shape.box), centre


def _default_flange(name: str, model: pin.Model) -> str:
    if name in BUILTIN_FLANGE:
        return BUILTIN_FLANGE[name]
    deepest = max(range(1, model.njoints), key=lambda j: (model.parents[j] >= 0, j))
    bodies = [f for f in model.frames if f.parentJoint == deepest and f.type == pin.FrameType.BODY]
    return str(bodies[-1].name if bodies else model.names[deepest])


def _rate_limits(name: str, nv: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The model's acceleration, jerk and torque-rate limits (inf for a model that gives none)."""
    if name in BUILTIN_RATE_LIMITS:
        acceleration, jerk, torque_rate = BUILTIN_RATE_LIMITS[name]
        return np.array(acceleration), np.array(jerk), np.array(torque_rate)
    return np.full(nv, np.inf), np.full(nv, np.inf), np.full(nv, np.inf)


def _apply_limits(  # noqa: C901 -- one override per kind of limit
    full: pin.Model, spec: tm.RobotLimits, names: list[str], revolute: np.ndarray, model_name: str = ""
) -> JointLimits:
    lower = np.array(full.lowerPositionLimit, dtype=float)
    upper = np.array(full.upperPositionLimit, dtype=float)
    velocity = np.array(full.velocityLimit, dtype=float) * spec.velocity_scale
    torque = np.array(full.effortLimit, dtype=float) * spec.torque_scale
    acceleration, jerk, torque_rate = _rate_limits(model_name, full.nv)
    acceleration, jerk = acceleration * spec.acceleration_scale, jerk * spec.jerk_scale
    torque_rate = torque_rate * spec.torque_rate_scale
    for joint, override in spec.joints.items():
        if joint not in names:
            raise UnknownJointError(joint, names, where="limits")
        k = names.index(joint)
        unit = DEG if revolute[k] else 1.0
        if override.position is not None:
            lo, hi = (
                (-override.position, override.position) if isinstance(override.position, float) else override.position
            )
            lower[k], upper[k] = lo * unit, hi * unit
        if override.velocity is not None:
            velocity[k] = override.velocity * unit
        if override.torque is not None:
            torque[k] = override.torque
        if override.acceleration is not None:
            acceleration[k] = override.acceleration * unit
        if override.jerk is not None:
            jerk[k] = override.jerk * unit
        if override.torque_rate is not None:
            torque_rate[k] = override.torque_rate
    for k, name in enumerate(names):
        if not np.isfinite(lower[k]) or not np.isfinite(upper[k]) or lower[k] >= upper[k]:
            raise RobotModelError(
                f"joint {name!r} has no usable position limits; give them in robot.limits.joints.{name}.position",
                field="limits",
            )
        if velocity[k] <= 0 or torque[k] <= 0:
            raise RobotModelError(
                f"joint {name!r} has no velocity or torque limit in the model; give them in robot.limits.joints.{name}",
                field="limits",
            )
    return JointLimits(tuple(names), lower, upper, velocity, torque, acceleration, jerk, torque_rate)


def load_robot(spec: tm.Robot, task_dir: Path | str = ".") -> Robot:
    """The robot of a task's `robot:` section.

    Raises:
        RobotModelError: unknown model, unreadable URDF, unknown tool frame (TC101).
        UnknownJointError: a joint named in `frozen` or `limits` is not in the model (TC102).
    """
    name, path = resolve_urdf(spec, Path(task_dir))
    full, geometry = _parse_urdf(path)
    names = [full.names[j] for j in range(1, full.njoints)]
    # JointModelRX/RY/RZ/RevoluteUnaligned are revolute, JointModelPX/.../PrismaticUnaligned prismatic.
    revolute = np.array([full.joints[j].shortname().startswith("JointModelR") for j in range(1, full.njoints)])
    geometry = _merge_capsules(geometry)

    base = se3(spec.base)
    for j in range(1, full.njoints):
        if full.parents[j] == 0:
            full.jointPlacements[j] = base * full.jointPlacements[j]
    for frame in full.frames:
        if frame.parentJoint == 0 and frame.name != "universe":
            frame.placement = base * frame.placement
    for obj in geometry.geometryObjects:
        if obj.parentJoint == 0:
            obj.placement = base * obj.placement

    flange_name = spec.tool.frame or _default_flange(name, full)
    if not full.existFrame(flange_name):
        frames = sorted({f.name for f in full.frames if f.name != "universe"})
        raise RobotModelError(
            f"tool frame {flange_name!r} is not a frame of {path.name} (frames: {', '.join(frames)})", field="tool"
        )
    flange = full.frames[full.getFrameId(flange_name)]
    tip = np.asarray(spec.tool.tip, dtype=float)
    full.addFrame(
        pin.Frame(
            TIP_FRAME,
            flange.parentJoint,
            full.getFrameId(flange_name),
            flange.placement * pin.SE3(np.eye(3), tip),
            pin.FrameType.OP_FRAME,
        )
    )
    if spec.tool.mass > 0:
        # A point-like mass half-way to the tip, with a tiny inertia so that the body stays physically consistent.
        com = flange.placement.act(tip / 2)
        full.appendBodyToJoint(
            flange.parentJoint, pin.Inertia(spec.tool.mass, com, np.eye(3) * 1e-6 * spec.tool.mass), pin.SE3.Identity()
        )
    tool_geometry: list[str] = []
    if spec.tool.shape is not None:
        shape, placement = _tool_shape(spec.tool.shape, tip)
        geometry.addGeometryObject(
            pin.GeometryObject(
                TOOL_BODY, flange.parentJoint, full.getFrameId(flange_name), flange.placement * placement, shape
            )
        )
        tool_geometry.append(TOOL_BODY)

    full_limits = _apply_limits(full, spec.limits, names, revolute, spec.model or "")
    frozen_q = pin.neutral(full)
    locked: list[int] = []
    for joint, value in spec.frozen.items():
        if joint not in names:
            raise UnknownJointError(joint, names, where="frozen")
        k = names.index(joint)
        frozen_q[k] = value * (DEG if revolute[k] else 1.0)
        locked.append(full.getJointId(joint))
    active = [n for n in names if n not in spec.frozen]
    if not active:
        raise RobotModelError("every joint is frozen; nothing is left to move", field="frozen")
    if locked:
        model, geometry = pin.buildReducedModel(full, geometry, sorted(locked), frozen_q)
    else:
        model = full.copy()
    active_index = np.array([names.index(n) for n in active])
    limits = JointLimits(
        tuple(active),
        full_limits.lower[active_index],
        full_limits.upper[active_index],
        full_limits.velocity[active_index],
        full_limits.torque[active_index],
        full_limits.acceleration[active_index],
        full_limits.jerk[active_index],
        full_limits.torque_rate[active_index],
    )
    model.lowerPositionLimit = limits.lower.copy()
    model.upperPositionLimit = limits.upper.copy()
    return Robot(
        name=name,
        urdf=str(path),
        model=model,
        geometry=geometry,
        full_model=full,
        tip_frame=model.getFrameId(TIP_FRAME),
        full_tip_frame=full.getFrameId(TIP_FRAME),
        joint_names=tuple(names),
        active_joints=tuple(active),
        active_index=active_index,
        revolute=revolute,
        frozen_q=frozen_q,
        limits=limits,
        full_limits=full_limits,
        tool_geometry=tuple(tool_geometry),
    )


def body_labels(robot: Robot) -> list[str]:
    """A readable name per robot collision object: its link's name (with a number if the link has several)."""
    frames = [
        robot.model.frames[o.parentFrame].name if o.name != TOOL_BODY else TOOL_BODY
        for o in robot.geometry.geometryObjects
    ]
    labels = []
    for k, name in enumerate(frames):
        same = [i for i, f in enumerate(frames) if f == name]
        labels.append(name if len(same) == 1 else f"{name}[{same.index(k) + 1}]")
    return labels


def self_collision_pairs(robot: Robot) -> list[tuple[int, int]]:
    """The pairs of robot collision objects checked against each other (indices in robot.geometry).

    Every pair except objects on the same joint or on joints directly connected (parent and child), and pairs that
    already overlap in the model's zero configuration (neighbours in the chain that the robot's design keeps apart,
    like the LWR-IV's flange and forearm around the wrist).
    """
    model, geometry = robot.model, robot.geometry
    objects = geometry.geometryObjects
    parents = model.parents
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    placements = [data.oMi[o.parentJoint] * o.placement for o in objects]
    pairs = []
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            a, b = objects[i].parentJoint, objects[j].parentJoint
            if a == b or parents[a] == b or parents[b] == a:
                continue
            request, result = coal.CollisionRequest(), coal.CollisionResult()
            if coal.collide(objects[i].geometry, placements[i], objects[j].geometry, placements[j], request, result):
                continue
            pairs.append((i, j))
    return pairs


def model_joint_names(spec: tm.Robot, task_dir: Path | str = ".") -> list[str]:
    """The joint names of the model a task's `robot:` names, in model order.

    Raises:
        RobotModelError: unknown model or unreadable URDF (TC101).
    """
    _, path = resolve_urdf(spec, Path(task_dir))
    model, _ = _parse_urdf(path)
    return [model.names[j] for j in range(1, model.njoints)]
