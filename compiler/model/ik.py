"""Position inverse kinematics of the tool tip: damped least squares inside the joint limits.

Used by lint (is every path point reachable?) and to find q_init when the task leaves it out.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tcmpc.constants import IK_TOLERANCE

from .robot import Robot

_DAMPING = 1e-6
_MAX_STEP = 0.3  # [rad] per iteration: keeps the iteration inside the basin it starts in


def tip_and_jacobian(robot: Robot, data: pin.Data, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool tip position [m] and its world-aligned linear Jacobian (shape (3, nq)) at active configuration q."""
    J = pin.computeFrameJacobian(robot.model, data, q, robot.tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    return data.oMf[robot.tip_frame].translation.copy(), J


def solve_position_ik(
    robot: Robot, target: np.ndarray, q0: np.ndarray, data: pin.Data | None = None, max_iterations: int = 100
) -> tuple[np.ndarray, float]:
    """Move the tip to `target` [m] from q0, staying inside the joint limits.

    Returns the configuration reached and its remaining tip error [m] (at most IK_TOLERANCE when it converged).
    """
    data = data or robot.model.createData()
    lower, upper = robot.limits.lower, robot.limits.upper
    q = np.clip(np.asarray(q0, dtype=float), lower, upper)
    error = np.inf
    for _ in range(max_iterations):
        pin.forwardKinematics(robot.model, data, q)
        tip, J = tip_and_jacobian(robot, data, q)
        e = target - tip
        error = float(np.linalg.norm(e))
        if error <= IK_TOLERANCE:
            break
        dq = J.T @ np.linalg.solve(J @ J.T + _DAMPING * np.eye(3), e)
        norm = np.linalg.norm(dq)
        if norm > _MAX_STEP:
            dq *= _MAX_STEP / norm
        q_next = np.clip(q + dq, lower, upper)
        if np.allclose(q_next, q, atol=1e-14, rtol=0):
            break
        q = q_next
    return q, error


def random_configurations(robot: Robot, rng: np.random.Generator, count: int) -> np.ndarray:
    """Configurations drawn uniformly inside the joint limits, shape (count, nq)."""
    return rng.uniform(robot.limits.lower, robot.limits.upper, size=(count, robot.nq))


def reach(
    robot: Robot, target: np.ndarray, guesses: np.ndarray, data: pin.Data | None = None
) -> tuple[np.ndarray | None, float]:
    """Try IK from each guess in turn; the first converged configuration, else None and the smallest error [m]."""
    data = data or robot.model.createData()
    best = np.inf
    for guess in guesses:
        q, error = solve_position_ik(robot, target, guess, data)
        if error <= IK_TOLERANCE:
            return q, error
        best = min(best, error)
    return None, best


def track_points(
    robot: Robot, points: np.ndarray, q_start: np.ndarray | None, rng: np.random.Generator, restarts: int = 16
) -> tuple[list[np.ndarray | None], np.ndarray]:
    """IK along a sequence of points, each solution seeding the next (then random restarts where that fails).

    Returns one configuration per point (None where the point was not reached) and the tip errors [m].
    """
    data = robot.model.createData()
    guesses_pool = random_configurations(robot, rng, restarts)
    out: list[np.ndarray | None] = []
    errors = np.zeros(len(points))
    previous = q_start
    for k, target in enumerate(points):
        guesses = guesses_pool if previous is None else np.vstack([previous, guesses_pool])
        q, errors[k] = reach(robot, target, guesses, data)
        out.append(q)
        previous = q if q is not None else previous
    return out, errors


def initial_configuration(
    robot: Robot, target: np.ndarray, rng: np.random.Generator, is_free, tries: int = 64
) -> np.ndarray | None:
    """A configuration with the tip at `target` for a task that leaves q_init out.

    Among IK solutions from `tries` random starts that `is_free(q)` accepts (collision-free, regular), the one
    farthest from its joint limits (the smallest margin, as a fraction of each joint's range, largest); None if
    no start converged to an acceptable solution.
    """
    data = robot.model.createData()
    span = robot.limits.upper - robot.limits.lower
    best, best_score = None, -np.inf
    for guess in random_configurations(robot, rng, tries):
        q, error = solve_position_ik(robot, target, guess, data)
        if error > IK_TOLERANCE or not is_free(q):
            continue
        margin = float(np.min(np.minimum(q - robot.limits.lower, robot.limits.upper - q) / span))
        if margin > best_score:
            best, best_score = q, margin
    return best
