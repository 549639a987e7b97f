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
from enum import Enum
from importlib import metadata, resources
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from tcmpc.constants import DEG, MAX_URDF_BYTES
from tcmpc.errors import RobotModelError, UnknownJointError
from tcmpc.task import model as tm

from .geometry import se3
from .meshes import convex_hulls, disabled_collisions, search_path
from .mobile import BASE_JOINTS, base_rate_limits, mount_on_base

TIP_FRAME = "tool_tip"
TOOL_BODY = "tool"
#: The install command that brings the models of the example-robot-data package.
ROBOTS_EXTRA = "pip install 'tcmpc[robots]'"

#: Franka's published limits of its 7-joint arm, joint for joint (A1..A7): acceleration [rad/s^2], jerk [rad/s^3]
#: and torque rate [Nm/s] (Franka Control Interface documentation, "Robot and interface specifications", and
#: libfranka's include/franka/rate_limiting.h: kMaxJointAcceleration, kMaxJointJerk, kMaxTorqueRate).
FRANKA_RATE_LIMITS = (
    (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
    (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
    (1000.0,) * 7,
)


class ModelSource(Enum):
    """Where a built-in model's files come from."""

    TCMPC = "tcmpc"  # shipped inside tcmpc (tcmpc.model.robots)
    EXAMPLE_ROBOT_DATA = "example-robot-data"  # the example-robot-data package: the `robots` extra


@dataclass(frozen=True)
class BuiltinModel:
    """A model `robot.model` names: its URDF and SRDF (paths inside its source), the frame the tool is mounted on
    by default, the joints it holds fixed (a gripper's fingers, at 0) and its acceleration [rad/s^2], jerk
    [rad/s^3] and torque-rate [Nm/s] limits per joint (None: the manufacturer publishes none)."""

    urdf: str
    flange: str
    source: ModelSource = ModelSource.TCMPC
    srdf: str | None = None
    locked: tuple[str, ...] = ()
    rate_limits: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]] | None = None


#: The built-in models. KUKA publishes no acceleration, jerk or torque-rate figures for the LWR-IV: it gets
#: Franka's, of an arm of the same class (7 joints, 1 kHz torque control), joint for joint (A1, A2, E1, A3, A4, A5,
#: A6): an assumption, to be replaced by the figures of the actual controller. Universal Robots publishes none for
#: the UR5 (its controller limits the tool's acceleration, not the joints'): give them in robot.limits.
BUILTINS: dict[str, BuiltinModel] = {
    "kuka_lwr4": BuiltinModel("kuka_lwr4.urdf", "flange", rate_limits=FRANKA_RATE_LIMITS),
    "franka_panda": BuiltinModel(
        "example-robot-data/robots/panda_description/urdf/panda.urdf",
        "panda_link8",
        ModelSource.EXAMPLE_ROBOT_DATA,
        "example-robot-data/robots/panda_description/srdf/panda.srdf",
        ("panda_finger_joint1", "panda_finger_joint2"),
        FRANKA_RATE_LIMITS,
    ),
    "ur5": BuiltinModel(
        "example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
        "tool0",
        ModelSource.EXAMPLE_ROBOT_DATA,
        "example-robot-data/robots/ur_description/srdf/ur5.srdf",
    ),
}
BUILTIN_MODELS = tuple(BUILTINS)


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
    #: Link pairs never checked against each other (an SRDF's disable_collisions), each a sorted pair of names.
    disabled_collisions: frozenset[tuple[str, str]] = frozenset()
    #: The SRDF read, if any, and the folders mesh files were looked up in.
    srdf: str | None = None
    package_dirs: tuple[str, ...] = ()
    #: Per active joint, its cost in the redundancy resolution (None: every joint alike); shape (nq,).
    joint_weights: np.ndarray | None = None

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
        self, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray, force: np.ndarray
    ) -> np.ndarray:
        """tau = M(q) a + n(q, v) + J^T(q) f [Nm] on the full model (q, v, a of every joint; `data` its scratch):
        the torques that move the arm so while the tool tip presses f [N, world frame]."""
        tau: np.ndarray = pin.rnea(self.full_model, data, q, v, a).copy()
        if force.any():
            J = pin.computeFrameJacobian(self.full_model, data, q, self.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            tau += J.T @ force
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


@dataclass(frozen=True)
class ModelFiles:
    """The files of a task's robot: its name, URDF, SRDF (None: no self-collision pair is disabled by name), the
    folders mesh files are looked up in, and the joints the model holds fixed at 0."""

    name: str
    urdf: Path
    srdf: Path | None
    package_dirs: tuple[str, ...]
    locked: tuple[str, ...] = ()


def example_robot_data() -> Path:
    """The folder that holds the example-robot-data package's `example-robot-data/robots/` tree.

    Raises:
        RobotModelError: the package is not installed (TC101, naming the install command).
    """
    try:
        share = Path(str(metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share")))
    except metadata.PackageNotFoundError:
        share = None
    if share is None or not (share / "example-robot-data" / "robots").is_dir():
        raise RobotModelError(
            f"this built-in model comes from the example-robot-data package, which is not installed: {ROBOTS_EXTRA}",
            field="model",
        )
    return share


def resolve_model(spec: tm.Robot, task_dir: Path) -> ModelFiles:
    """The files of a task's `robot:`.

    Raises:
        RobotModelError: unknown built-in model, its package missing, or a missing URDF or SRDF file (TC101).
    """
    srdf = _task_file(spec.srdf, task_dir, "SRDF", "srdf") if spec.srdf is not None else None
    if spec.model is not None:
        if spec.model not in BUILTINS:
            raise RobotModelError(
                f"unknown built-in model {spec.model!r} (built-in: {', '.join(BUILTIN_MODELS)})", field="model"
            )
        builtin = BUILTINS[spec.model]
        if builtin.source is ModelSource.TCMPC:
            root = Path(str(resources.files("tcmpc.model.robots")))
        else:
            root = example_robot_data()
        if srdf is None and builtin.srdf is not None:
            srdf = root / builtin.srdf
        urdf = root / builtin.urdf
        dirs = search_path(spec.package_path, task_dir, urdf, (root,))
        return ModelFiles(spec.model, urdf, srdf, dirs, builtin.locked)
    if spec.urdf is None:
        raise RobotModelError("the robot names neither a built-in `model` nor a `urdf` file", field="model")
    path = _task_file(spec.urdf, task_dir, "URDF", "urdf")
    return ModelFiles(path.stem, path, srdf, search_path(spec.package_path, task_dir, path))


def resolve_urdf(spec: tm.Robot, task_dir: Path) -> tuple[str, Path]:
    """The model's name and URDF path for a task's `robot:`.

    Raises:
        RobotModelError: unknown built-in model or missing URDF file (TC101).
    """
    files = resolve_model(spec, task_dir)
    return files.name, files.urdf


def _task_file(written: str, task_dir: Path, kind: str, field: str) -> Path:
    path = (task_dir / written) if not os.path.isabs(written) else Path(written)
    _check_urdf_file(written, path, kind, field)
    return path


def _check_urdf_file(written: str, path: Path, kind: str = "URDF", field: str = "urdf") -> None:
    """A URDF (or SRDF) path must name an existing, readable regular file of at most MAX_URDF_BYTES, checked before
    reading.

    Raises:
        RobotModelError: it does not (TC101).
    """
    shown = written if len(written) <= 80 else written[:60] + f"... ({len(written)} characters)"
    try:
        status = os.stat(path)
    except FileNotFoundError:
        where = f" (looked for {path})" if len(str(path)) <= 200 else ""
        raise RobotModelError(f"{kind} file {shown!r} not found{where}", field=field) from None
    except (OSError, ValueError) as exc:  # a name too long, a NUL character, a directory not searchable
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise RobotModelError(f"{kind} file {shown!r} cannot be looked up: {reason}", field=field) from None
    if not stat.S_ISREG(status.st_mode):
        raise RobotModelError(f"{kind} path {shown!r} is not a regular file", field=field)
    if status.st_size > MAX_URDF_BYTES:
        raise RobotModelError(
            f"{kind} file {shown!r} is too large ({status.st_size / 1e6:.1f} MB; "
            f"at most {MAX_URDF_BYTES // 2**20} MiB)",
            field=field,
        )
    if not os.access(path, os.R_OK):
        raise RobotModelError(f"{kind} file {shown!r} is not readable (permission denied)", field=field)


def _parse_urdf(
    path: Path, package_dirs: tuple[str, ...] = (), locked: tuple[str, ...] = ()
) -> tuple[pin.Model, pin.GeometryModel]:
    """The model and collision geometry of a URDF (meshes looked up in `package_dirs`; the joints `locked` fixed
    at 0 and left out of the model)."""
    dirs = list(package_dirs) or [str(path.parent)]
    try:
        with _captured_stderr() as err:
            model = pin.buildModelFromUrdf(str(path))
            geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=dirs)
    except (ValueError, RuntimeError, OSError) as exc:
        detail = " ".join((err["text"] or str(exc)).split())
        if "could not be found" in detail:
            raise RobotModelError(
                f"URDF {path.name}: {detail} (looked in {', '.join(dirs)}); give the folder that holds the mesh's "
                "package in robot.package_path or ROS_PACKAGE_PATH",
                field="urdf",
            ) from None
        raise RobotModelError(f"URDF {path.name} is unreadable: {detail}", field="urdf") from None
    if locked:
        ids = [model.getJointId(name) for name in locked]
        model, geometry = pin.buildReducedModel(model, geometry, ids, pin.neutral(model))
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
    if name in BUILTINS:
        return BUILTINS[name].flange
    deepest = max(range(1, model.njoints), key=lambda j: (model.parents[j] >= 0, j))
    bodies = [f for f in model.frames if f.parentJoint == deepest and f.type == pin.FrameType.BODY]
    return str(bodies[-1].name if bodies else model.names[deepest])


def _rate_limits(name: str, nv: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The model's acceleration, jerk and torque-rate limits (inf for a model that gives none)."""
    limits = BUILTINS[name].rate_limits if name in BUILTINS else None
    if limits is not None:
        acceleration, jerk, torque_rate = limits
        return np.array(acceleration), np.array(jerk), np.array(torque_rate)
    return np.full(nv, np.inf), np.full(nv, np.inf), np.full(nv, np.inf)


def _apply_limits(  # noqa: C901 -- one override per kind of limit
    full: pin.Model,
    spec: tm.RobotLimits,
    names: list[str],
    revolute: np.ndarray,
    model_name: str = "",
    mobile: tm.MobileBase | None = None,
) -> JointLimits:
    lower = np.array(full.lowerPositionLimit, dtype=float)
    upper = np.array(full.upperPositionLimit, dtype=float)
    velocity = np.array(full.velocityLimit, dtype=float) * spec.velocity_scale
    torque = np.array(full.effortLimit, dtype=float) * spec.torque_scale
    acceleration, jerk, torque_rate = _rate_limits(model_name, full.nv - (3 if mobile is not None else 0))
    if mobile is not None:
        acceleration, jerk, torque_rate = (
            np.concatenate([b, a]) for b, a in zip(base_rate_limits(mobile), (acceleration, jerk, torque_rate))
        )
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


def _place_base(full: pin.Model, geometry: pin.GeometryModel, spec: tm.Base) -> tuple[pin.Model, pin.GeometryModel]:
    """The arm placed at `spec` in the world, or mounted there on its mobile base."""
    base = se3(tm.Pose(spec.xyz, spec.rpy))
    if spec.mobile is not None:
        return mount_on_base(full, geometry, spec.mobile, base)
    for j in range(1, full.njoints):
        if full.parents[j] == 0:
            full.jointPlacements[j] = base * full.jointPlacements[j]
    for frame in full.frames:
        if frame.parentJoint == 0 and frame.name != "universe":
            frame.placement = base * frame.placement
    for obj in geometry.geometryObjects:
        if obj.parentJoint == 0:
            obj.placement = base * obj.placement
    return full, geometry


def load_robot(spec: tm.Robot, task_dir: Path | str = ".") -> Robot:
    """The robot of a task's `robot:` section.

    Raises:
        RobotModelError: unknown model, unreadable URDF, unknown tool frame (TC101).
        UnknownJointError: a joint named in `frozen` or `limits` is not in the model (TC102).
    """
    files = resolve_model(spec, Path(task_dir))
    name, path = files.name, files.urdf
    full, geometry = _parse_urdf(path, files.package_dirs, files.locked)
    disabled = disabled_collisions(files.srdf) if files.srdf is not None else frozenset()
    full, geometry = _place_base(full, convex_hulls(_merge_capsules(geometry)), spec.base)
    names = [full.names[j] for j in range(1, full.njoints)]
    # JointModelRX/RY/RZ/RevoluteUnaligned are revolute, JointModelPX/.../PrismaticUnaligned prismatic.
    revolute = np.array([full.joints[j].shortname().startswith("JointModelR") for j in range(1, full.njoints)])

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

    full_limits = _apply_limits(full, spec.limits, names, revolute, spec.model or "", spec.base.mobile)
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
        disabled_collisions=disabled,
        srdf=str(files.srdf) if files.srdf is not None else None,
        package_dirs=files.package_dirs,
        joint_weights=_joint_weights(spec.base.mobile, active),
    )


def _joint_weights(mobile: tm.MobileBase | None, active: list[str]) -> np.ndarray | None:
    """The base joints' redundancy weight, 1 for the arm's; None without a mobile base."""
    if mobile is None:
        return None
    return np.array([mobile.weight if name in BASE_JOINTS else 1.0 for name in active])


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
    like the LWR-IV's flange and forearm around the wrist), and pairs of links the SRDF disables.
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
            links = sorted((model.frames[objects[i].parentFrame].name, model.frames[objects[j].parentFrame].name))
            if (links[0], links[1]) in robot.disabled_collisions:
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
    files = resolve_model(spec, Path(task_dir))
    model, _ = _parse_urdf(files.urdf, files.package_dirs, files.locked)
    base = list(BASE_JOINTS) if spec.base.mobile is not None else []
    return base + [model.names[j] for j in range(1, model.njoints)]
