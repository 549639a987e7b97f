"""The certificate: an independent re-check of a sampled trajectory against every requirement of its task.

It shares nothing with the planner but the robot model and the task's own geometry (path, forces, scene): torques
are recomputed by inverse dynamics with the contact force, the tip by forward kinematics, clearances by
python-fcl (not the planner's coal checker), each at every sample. The figures go into plan.json; a failure
names the requirement, the time and s, the joint or the obstacle, and by how much.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import fcl
import numpy as np
import pinocchio as pin

from tcmpc.errors import TcmpcError
from tcmpc.model.collision import CONTACT_TIP_ALLOWANCE
from tcmpc.model.robot import TOOL_BODY, Robot, body_labels, self_collision_pairs
from tcmpc.model.scene import SceneObstacle
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory


class CertificateUnsupported(TcmpcError):
    """The certificate cannot check this task (a collision body it does not handle)."""


#: Largest task error |k(q) - y_d(s)| accepted at any sample [m].
TASK_ERROR_TOLERANCE = 1e-5
#: Slack on every limit and distance (round-off) [relative / m].
LIMIT_TOLERANCE = 1e-9
DISTANCE_TOLERANCE = 1e-6
#: Largest disagreement between the exported torques and the ones recomputed from q, q-dot, q-ddot [Nm].
TORQUE_CONSISTENCY = 1e-6
#: Continuity between consecutive samples: besides what the accelerations around them allow (times this slack), q may
#: disagree with the integral of q-dot by POSITION_CONSISTENCY [rad] and q-dot change by VELOCITY_CONSISTENCY
#: [rad/s] (where the acceleration peaks between two samples; a real jump is far larger).
CONTINUITY_SLACK = 1.5
POSITION_CONSISTENCY = 1e-7
VELOCITY_CONSISTENCY = 1e-3
#: Largest velocity at a point of rest [rad/s] and largest desired force where contact is made or broken at speed
#: (interpolated at the transition point from the samples around it) [N].
REST_VELOCITY = 1e-9
TRANSITION_FORCE = 0.05
#: Largest joint-space gap between the end and the start of a cyclic task [rad].
CLOSURE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Failure:
    """One violated requirement: where (time [s], s [m], joint or obstacle) and by how much."""

    requirement: str
    time: float
    s: float
    subject: str
    value: float
    limit: float
    unit: str = ""

    @property
    def message(self) -> str:
        return (
            f"{self.requirement}: {self.subject} {self.value:.6g}{self.unit} exceeds {self.limit:.6g}{self.unit} "
            f"at t = {self.time:.3f} s (s = {self.s:.4f} m)"
        ).replace("  ", " ")


@dataclass(frozen=True)
class Extreme:
    """The worst value of a figure and where it occurs."""

    value: float
    time: float
    s: float
    subject: str = ""

    def as_dict(self) -> dict:
        out = {"value": float(self.value), "time": float(self.time), "s": float(self.s)}
        if self.subject:
            out["subject"] = self.subject
        return out


@dataclass(frozen=True)
class Certificate:
    """The outcome of the re-check: passed, the failures, and the figures."""

    failures: tuple[Failure, ...]
    duration: float
    task_error_max: Extreme
    clearance_min: Extreme
    torque_ratio_max: dict
    velocity_ratio_max: dict
    closure: float | None = None
    checks: tuple[str, ...] = field(default=())

    @property
    def passed(self) -> bool:
        return not self.failures

    def as_dict(self) -> dict:
        out = {
            "passed": self.passed,
            "duration": self.duration,
            "task_error_max": self.task_error_max.as_dict(),
            "clearance_min": self.clearance_min.as_dict(),
            "torque_ratio_max": {k: v.as_dict() for k, v in self.torque_ratio_max.items()},
            "velocity_ratio_max": {k: v.as_dict() for k, v in self.velocity_ratio_max.items()},
            "checks": list(self.checks),
            "failures": [f.message for f in self.failures],
        }
        if self.closure is not None:
            out["closure"] = self.closure
        return out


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
        f"the certificate checks collision bodies that are boxes, spheres, cylinders or "
        f"capsules; this robot has a {name}: describe its collision geometry with those"
    )


def _obstacle_shape(obstacle: SceneObstacle):
    s = obstacle.shape
    return _fcl_shape(s.kind, s.radius, s.half_length, s.half_extents)


class _Clearance:
    """Distances between the robot's bodies and the obstacles (and between bodies), with python-fcl."""

    def __init__(self, cell: Workcell) -> None:
        robot = cell.robot
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        objects = robot.geometry.geometryObjects
        self.labels = body_labels(robot)
        self.bodies = [(o.parentJoint, o.placement, fcl.CollisionObject(_robot_shape(o.geometry))) for o in objects]
        self.tool = self.labels.index(TOOL_BODY) if TOOL_BODY in self.labels else None
        self.shaft = None
        if self.tool is not None:
            g = objects[self.tool].geometry
            if type(g).__name__ in ("Cylinder", "Capsule"):
                cut = min(CONTACT_TIP_ALLOWANCE, g.halfLength)
                shape = (
                    fcl.Cylinder(g.radius, 2 * g.halfLength - cut)
                    if type(g).__name__ == "Cylinder"
                    else fcl.Capsule(g.radius, max(2 * g.halfLength - cut, 1e-6))
                )
                placement = objects[self.tool].placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, -cut / 2]))
                self.shaft = (objects[self.tool].parentJoint, placement, fcl.CollisionObject(shape))
        self.obstacles = [(o, fcl.CollisionObject(_obstacle_shape(o))) for o in cell.scene.obstacles]
        self.self_pairs = self_collision_pairs(robot)
        self.clearance = cell.scene.clearance
        self.segments = cell.task.task.path
        self.surface_obstacle = {n: s.obstacle for n, s in cell.scene.surfaces.items()}

    def touched(self, segment: int) -> str | None:
        """The obstacle the tool tip may touch on this segment (its contact's, or a neighbouring contact's)."""
        if segment < 0:
            return None
        for k in (segment, segment - 1, segment + 1):
            if 0 <= k < len(self.segments) and self.segments[k].contact in self.surface_obstacle:
                if k == segment or self.segments[segment].contact is None:
                    return self.surface_obstacle[self.segments[k].contact]
        return None

    @staticmethod
    def _place(obj, M: pin.SE3) -> None:
        obj.setTransform(fcl.Transform(M.rotation, M.translation))

    def worst(self, q: np.ndarray, t: float, segment: int) -> tuple[float, str]:
        """The smallest margin (distance minus the distance required) at q and time t, and its pair."""
        pin.forwardKinematics(self.model, self.data, q)
        for joint, placement, obj in self.bodies:
            self._place(obj, self.data.oMi[joint] * placement)
        if self.shaft is not None:
            self._place(self.shaft[2], self.data.oMi[self.shaft[0]] * self.shaft[1])
        touched = self.touched(segment)
        best, where = math.inf, ""
        for obstacle, obj in self.obstacles:
            self._place(obj, obstacle.placement(t))
            for k, (joint, _, body) in enumerate(self.bodies):
                if joint == 0 and not obstacle.moving:
                    continue
                if obstacle.name == touched and k == self.tool:
                    if self.shaft is None:
                        continue
                    d, required, label = self._distance(self.shaft[2], obj), 0.0, f"tool shaft / {obstacle.name}"
                else:
                    d, required, label = (
                        self._distance(body, obj),
                        self.clearance,
                        f"{self.labels[k]} / {obstacle.name}",
                    )
                if d - required < best:
                    best, where = d - required, label
        for i, j in self.self_pairs:
            d = self._distance(self.bodies[i][2], self.bodies[j][2])
            if d < best:
                best, where = d, f"{self.labels[i]} / {self.labels[j]}"
        return best, where

    @staticmethod
    def _distance(a, b) -> float:
        return float(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()))


def _reach(robot: Robot) -> float:
    model = robot.model
    return sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(2, model.njoints)) + 0.5


def certify(cell: Workcell, trajectory: Trajectory) -> Certificate:  # noqa: C901, PLR0915  (split up in its stage's refactor)
    """Re-check every requirement of the task at every sample of the trajectory."""
    task, robot, path = cell.task, cell.robot, cell.path
    tr = trajectory
    n = len(tr)
    names = robot.joint_names
    failures: list[Failure] = []
    checks: list[str] = []
    model, data = robot.full_model, robot.full_model.createData()
    active = robot.active_index
    frozen = np.setdiff1d(np.arange(len(names)), active)

    # --- limits: positions, velocities, torques (recomputed) -----------------------------------------------------
    lower, upper = robot.full_limits.lower, robot.full_limits.upper
    velocity = np.tile(robot.full_limits.velocity, (n, 1))
    torque = np.tile(robot.full_limits.torque, (n, 1))
    for k, segment in enumerate(task.task.path):  # noqa: C901, PLR0915  (split up in its stage's refactor)
        if segment.limits is not None:
            mask = tr.segment == k
            velocity[mask] *= segment.limits.velocity_scale
            torque[mask] *= segment.limits.torque_scale
    below, above = tr.q < lower - LIMIT_TOLERANCE, tr.q > upper + LIMIT_TOLERANCE
    for k, j in np.argwhere(below | above)[:1]:
        limit = lower[j] if below[k, j] else upper[j]
        failures.append(Failure("joint limit", tr.t[k], tr.s[k], names[j], tr.q[k, j], limit, " rad"))
    checks.append("joint position limits")
    if len(frozen) and np.any(tr.q[:, frozen] != robot.frozen_q[frozen]):
        k, j = np.argwhere(tr.q[:, frozen] != robot.frozen_q[frozen])[0]
        failures.append(
            Failure(
                "frozen joint moves",
                tr.t[k],
                tr.s[k],
                names[frozen[j]],
                tr.q[k, frozen[j]],
                robot.frozen_q[frozen[j]],
                " rad",
            )
        )
    checks.append("frozen joints held")
    velocity_ratio = np.abs(tr.qd) / velocity
    recomputed = np.empty_like(tr.tau)
    for k in range(n):
        recomputed[k] = pin.rnea(model, data, tr.q[k], tr.qd[k], tr.qdd[k])
        if tr.force[k].any():
            J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            recomputed[k] += J.T @ tr.force[k]
    torque_ratio = np.maximum(np.abs(tr.tau), np.abs(recomputed)) / torque
    for ratio, what, table, unit in (
        (velocity_ratio, "velocity limit", tr.qd, " rad/s"),
        (torque_ratio, "torque limit", tr.tau, " Nm"),
    ):
        over = np.argwhere(ratio > 1.0 + LIMIT_TOLERANCE)
        if len(over):
            k, j = over[np.argmax(ratio[over[:, 0], over[:, 1]])]
            limits = velocity if what == "velocity limit" else torque
            value = abs(table[k, j]) if what == "velocity limit" else max(abs(tr.tau[k, j]), abs(recomputed[k, j]))
            failures.append(Failure(what, tr.t[k], tr.s[k], names[j], value, limits[k, j], unit))
    checks += ["velocity limits", "torque limits (recomputed by RNEA with the contact force)"]
    mismatch = np.abs(recomputed - tr.tau)
    if mismatch.max() > TORQUE_CONSISTENCY:
        k, j = np.unravel_index(int(np.argmax(mismatch)), mismatch.shape)
        failures.append(
            Failure(
                "exported torque differs from inverse dynamics",
                tr.t[k],
                tr.s[k],
                names[j],
                float(tr.tau[k, j]),
                float(recomputed[k, j]),
                " Nm",
            )
        )
    checks.append("exported torques equal inverse dynamics")

    # --- the task: tip on the path, desired tip and force consistent with the task -----------------------------------
    on_path = tr.segment >= 0
    tip = np.empty((n, 3))
    for k in range(n):
        pin.forwardKinematics(model, data, tr.q[k])
        tip[k] = pin.updateFramePlacement(model, data, robot.full_tip_frame).translation
    desired = path(tr.s)
    error = np.where(on_path, np.linalg.norm(tip - desired, axis=1), 0.0)
    k = int(np.argmax(error))
    task_error = Extreme(float(error[k]), float(tr.t[k]), float(tr.s[k]))
    if error[k] > TASK_ERROR_TOLERANCE:
        failures.append(
            Failure("task error |k(q) - y_d(s)|", tr.t[k], tr.s[k], "tip", error[k], TASK_ERROR_TOLERANCE, " m")
        )
    checks.append("task error at every sample")

    # --- clearance, with python-fcl, at every sample and between samples -----------------------------------------
    clearance = _Clearance(cell)
    reach = _reach(robot)
    worst = Extreme(math.inf, 0.0, 0.0, "")
    q_active = tr.q[:, active]
    max_speed = max((o.max_speed(o.bounding_radius()) for o in cell.scene.obstacles), default=0.0)
    step = min(cell.scene.clearance, 0.01) if cell.scene.clearance > 0 else 0.005
    for k in range(n):
        subdivide = 1
        if k + 1 < n:
            moved = reach * float(np.abs(q_active[k + 1] - q_active[k]).sum()) + max_speed * tr.period
            subdivide = max(1, int(math.ceil(moved / step)))
        for i in range(subdivide if k + 1 < n else 1):
            a = i / subdivide
            q = q_active[k] if i == 0 else q_active[k] + a * (q_active[k + 1] - q_active[k])
            t = tr.t[k] + a * tr.period
            margin, pair = clearance.worst(q, float(t), int(tr.segment[k]))
            if margin < worst.value:
                worst = Extreme(margin, float(t), float(tr.s[k]), pair)
    clearance_min = Extreme(worst.value + 0.0, worst.time, worst.s, worst.subject)
    if worst.value < -DISTANCE_TOLERANCE:
        failures.append(Failure("clearance", worst.time, worst.s, worst.subject, -worst.value, 0.0, " m short"))
    checks.append("clearance to every obstacle (moving ones at their time) and between bodies, with python-fcl")

    # --- rest at the ends and at the stops; transitions; closure --------------------------------------------------
    for k, what in ((0, "start"), (n - 1, "end")):
        if np.abs(tr.qd[k]).max() > REST_VELOCITY:
            j = int(np.argmax(np.abs(tr.qd[k])))
            failures.append(
                Failure(f"rest at the {what}", tr.t[k], tr.s[k], names[j], abs(tr.qd[k, j]), REST_VELOCITY, " rad/s")
            )
    for sub in cell.subproblems[:-1]:
        at = np.flatnonzero(
            np.isclose(tr.s, sub.s_end, atol=1e-9, rtol=0.0) & (np.abs(tr.qd).max(axis=1) <= REST_VELOCITY)
        )
        if not len(at):
            failures.append(Failure("rest at a stop", 0.0, sub.s_end, "robot", math.nan, 0.0))
    checks.append("rest at the ends and at every stop")
    for j in range(len(task.task.path) - 1):
        seg_in, seg_out = task.task.path[j], task.task.path[j + 1]
        if seg_in.contact == seg_out.contact or seg_in.stop:
            continue
        s_j = float(path.offsets[j + 1])
        crossing = np.flatnonzero((tr.segment[:-1] == j) & (tr.segment[1:] == j + 1))
        for k in crossing:
            force = np.linalg.norm(tr.force[k : k + 2], axis=1)
            ds = tr.s[k + 1] - tr.s[k]
            at = force[0] + (force[1] - force[0]) * ((s_j - tr.s[k]) / ds if ds else 0.0)
            if at > TRANSITION_FORCE:
                failures.append(
                    Failure("force at a transition point", tr.t[k], s_j, "desired force", at, TRANSITION_FORCE, " N")
                )
    checks.append("no desired force where contact is made or broken at speed")
    closure = None
    if task.task.cyclic:
        rows = np.flatnonzero(on_path)
        closure = float(np.linalg.norm(tr.q[rows[-1]] - tr.q[rows[0]]))
        if closure > CLOSURE_TOLERANCE:
            failures.append(
                Failure(
                    "cyclic closure |q(T) - q(0)|",
                    tr.t[rows[-1]],
                    tr.s[rows[-1]],
                    "joints",
                    closure,
                    CLOSURE_TOLERANCE,
                    " rad",
                )
            )
        checks.append("joint-space closure of the cycle")

    # --- continuity: q is the integral of q-dot, q-dot the integral of q-ddot ------------------------------------
    # With the acceleration between a and b over one period (it may step there), the trapezoid rule for q is off by
    # at most h^2 (|a| + |b|) / 8 and q-dot changes by at most h max(|a|, |b|): anything more is a jump.
    h = tr.period
    # The acceleration between two samples is bounded by the largest at them and their neighbours (a peak between
    # samples stays below what the neighbours show, up to the slack).
    acc = np.abs(tr.qdd)
    padded = np.vstack([acc[:1], acc, acc[-1:]])
    window = np.maximum.reduce([padded[:-3], padded[1:-2], padded[2:-1], padded[3:]])
    gap = np.abs(np.diff(tr.q, axis=0) - 0.5 * h * (tr.qd[1:] + tr.qd[:-1]))
    allowed = CONTINUITY_SLACK * h * h * window / 4 + POSITION_CONSISTENCY
    jump = np.abs(np.diff(tr.qd, axis=0))
    allowed_jump = CONTINUITY_SLACK * h * window + VELOCITY_CONSISTENCY
    for excess, value, what, unit in (
        (gap - allowed, gap, "continuity of q", " rad"),
        (jump - allowed_jump, jump, "continuity of q-dot", " rad/s"),
    ):
        if excess.max() > 0:
            k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
            limit = (allowed if what == "continuity of q" else allowed_jump)[k, j]
            failures.append(Failure(what, tr.t[k], tr.s[k], names[j], value[k, j], limit, unit))
    checks.append("continuity of q and q-dot")

    def extremes(ratio: np.ndarray) -> dict:
        out = {}
        for j, name in enumerate(names):
            k = int(np.argmax(ratio[:, j]))
            out[name] = Extreme(float(ratio[k, j]), float(tr.t[k]), float(tr.s[k]))
        return out

    return Certificate(
        tuple(failures),
        tr.duration,
        task_error,
        clearance_min,
        extremes(torque_ratio),
        extremes(velocity_ratio),
        closure,
        tuple(checks),
    )
