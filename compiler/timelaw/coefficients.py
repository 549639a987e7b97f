"""Path dynamics on a grid: tau(lambda) = A lambda-ddot + B lambda-dot^2 + C, and the limits that bound it.

Along a fixed joint path q(lambda), q-dot = q' lambda-dot and q-ddot = q'' lambda-dot^2 + q' lambda-ddot, so the
torques of eq. (16) are linear in (lambda-ddot, lambda-dot^2):
A = B(q) q', B = B(q) q'' + C(q, q') q', C = g(q) + J^T(q) (f_d(s(lambda)) - f_mu), f_mu the surface's
Coulomb friction mu |f_d| on the tip, against its motion along the surface (direction of J q'), which the arm
overcomes. Every joint of the full model is included (a frozen joint still holds its torque). toppra and the
CasADi smoother use the same arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tcmpc.model.forces import ForceProfile, coulomb_direction
from tcmpc.model.limits import PathLimits, path_limits
from tcmpc.model.paths import Path
from tcmpc.model.robot import Robot
from tcmpc.model.split import Subproblem
from tcmpc.task import model as tm

from .geometric import JointPath
from .separation import separation_xmax
from .speed import speed_xmax


@dataclass(frozen=True)
class PathDynamics:
    """Coefficients and limits at the grid points `lam` (N+1 of them) of one joint path.

    A, B, C: shape (N+1, joints) [Nm, Nm, Nm]; tau_max: (N+1, joints) [Nm] (the torque limits, with the
    segment scales and the time law's margin applied); xmax: (N+1,) the largest lambda-dot^2 the velocity limits
    and the segments' tool speed bounds (`speed`) allow [rad^2/s^2]; q_prime: (N+1, active joints). For the
    rate-limited law: q_second = q'' (N+1, active joints), and the acceleration [rad/s^2], jerk [rad/s^3] (active
    joints) and torque-rate [Nm/s] (every joint) limits at the grid points (inf where there are none; no margin).
    """

    lam: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    tau_max: np.ndarray
    xmax: np.ndarray
    q_prime: np.ndarray
    q_second: np.ndarray | None = None
    acceleration_max: np.ndarray | None = None
    jerk_max: np.ndarray | None = None
    torque_rate_max: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of grid intervals."""
        return len(self.lam) - 1


def segment_limits(task: tm.Task, robot: Robot, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (active joints) [rad/s] and torque (every joint) [Nm] limits at samples on the given segments
    (`PathLimits.along`; the workcell holds the task's `PathLimits` built once)."""
    return path_limits(task, robot).along(segments)


def segments_of(path: Path, sub: Subproblem, s: np.ndarray) -> np.ndarray:
    """The segment of each s, kept inside the subproblem (its end point belongs to its last segment)."""
    return np.clip(path.segment_index(s), sub.first, sub.last)


def path_dynamics(
    robot: Robot,
    task: tm.Task,
    path: Path,
    forces: ForceProfile,
    sub: Subproblem,
    joint_path: JointPath,
    lam: np.ndarray,
    limits: PathLimits | None = None,
) -> PathDynamics:
    """The coefficients of a joint path at the grid points `lam` [rad]; `limits` those of the task for the robot
    (built from them when left out)."""
    limits = path_limits(task, robot) if limits is None else limits
    model, data = robot.full_model, robot.full_model.createData()
    q = joint_path.q(lam)
    q1 = joint_path.q(lam, 1)
    q2 = joint_path.q(lam, 2)
    s = joint_path.s(lam)
    segments = segments_of(path, sub, s)
    f = forces(s, segments)
    mu = forces.mu(segments)
    n, joints = len(lam), model.nv
    A, B, C = np.empty((n, joints)), np.empty((n, joints)), np.empty((n, joints))
    zero = np.zeros(joints)
    for k in range(n):
        qf, v, a = robot.q_full(q[k]), robot.v_full(q1[k]), robot.v_full(q2[k])
        gravity = pin.rnea(model, data, qf, zero, zero)
        A[k] = pin.rnea(model, data, qf, zero, v) - gravity
        B[k] = pin.rnea(model, data, qf, v, a) - gravity
        C[k] = gravity
        if f[k].any():
            J = pin.computeFrameJacobian(model, data, qf, robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            # Friction at its Coulomb value against the tip's direction of motion (lambda-dot >= 0): the exported
            # feed-forward's regularised friction is never larger, and the sampled torques are checked with it.
            C[k] += J.T @ (f[k] - mu[k] * np.linalg.norm(f[k]) * coulomb_direction(f[k], J @ v))
    velocity, torque = limits.along(segments)
    speed = np.abs(q1)
    with np.errstate(divide="ignore"):
        allowed = limits.time_law_velocity(velocity) / np.maximum(speed, 1e-12)
        xmax = np.min(np.where(speed > 1e-12, allowed**2, np.inf), axis=1)
    xmax = np.minimum(xmax, speed_xmax(task, robot, path.offsets, s, q, q1))
    xmax = separation_xmax(task, robot, q, q1, xmax)
    acceleration, jerk, torque_rate = limits.rates_along(segments)
    return PathDynamics(lam, A, B, C, limits.time_law_torque(torque), xmax, q1, q2, acceleration, jerk, torque_rate)


def static_torque_violation(dynamics: PathDynamics, names: tuple[str, ...]) -> tuple[int, int, float, float] | None:
    """(grid index, joint, |C|, limit) where standing still already exceeds the torque limit, else None.

    If |g + J^T f_d| exceeds a limit somewhere, no timing of the path can be feasible: report it before solving.
    """
    ratio = np.abs(dynamics.C) / dynamics.tau_max
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if ratio[k, j] >= 1.0:
        return int(k), int(j), float(abs(dynamics.C[k, j])), float(dynamics.tau_max[k, j])
    return None
