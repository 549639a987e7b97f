"""Position inverse kinematics of the tool tip: damped least squares inside the joint limits.

Used by lint (is every path point reachable?) and to find q_init when the task leaves it out.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from tcmpc.constants import IK_TOLERANCE

from .robot import Robot
from .tool_axis import solve_axis_ik

_DAMPING = 1e-6
_MAX_STEP = 0.3  # [rad] per iteration: keeps the iteration inside the basin it starts in
#: [m] A target this far (or not finite) is not tried: no robot reaches it, and its squared error would overflow.
_FAR = 1e100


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
    q, error, _ = _solve(robot, target, q0, data or robot.model.createData(), max_iterations)
    return q, error


def _solve(
    robot: Robot, target: np.ndarray, q0: np.ndarray, data: pin.Data, max_iterations: int
) -> tuple[np.ndarray, float, int]:
    """`solve_position_ik`, and the number of iterations it ran."""
    lower, upper = robot.limits.lower, robot.limits.upper
    q = np.clip(np.asarray(q0, dtype=float), lower, upper)
    target = np.asarray(target, dtype=float)
    error = np.inf
    if not (np.all(np.abs(target) < _FAR) and np.all(np.isfinite(q))):
        return q, error, 0
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        pin.forwardKinematics(robot.model, data, q)
        tip, J = tip_and_jacobian(robot, data, q)
        e = target - tip
        error = float(np.linalg.norm(e))
        if error <= IK_TOLERANCE:
            break
        dq = _damped_step(J, e)
        if dq is None:  # a Jacobian of a degenerate model (not finite, singular even with damping): nowhere to go
            break
        q_next = np.clip(q + dq, lower, upper)
        if float(np.max(np.abs(q_next - q))) <= 1e-14:
            break
        q = q_next
    return q, error, iterations


def _damped_step(J: np.ndarray, e: np.ndarray) -> np.ndarray | None:
    """The damped least-squares step J^T (J J^T + d I)^-1 e [rad], at most _MAX_STEP long; None when J J^T is
    singular even with the damping, or J or e is not finite (the step is then not finite)."""
    try:
        dq: np.ndarray = J.T @ np.linalg.solve(J @ J.T + _DAMPING * np.eye(3), e)
    except np.linalg.LinAlgError:
        return None
    norm = float(np.linalg.norm(dq))
    if not np.isfinite(norm):
        return None
    if norm > _MAX_STEP:
        dq *= _MAX_STEP / norm
    return dq


def random_configurations(robot: Robot, rng: np.random.Generator, count: int) -> np.ndarray:
    """Configurations drawn uniformly inside the joint limits, shape (count, nq).

    The task format bounds every limit to +-360 deg (or m), so the range `upper - lower` cannot overflow.
    """
    out: np.ndarray = rng.uniform(robot.limits.lower, robot.limits.upper, size=(count, robot.nq))
    return out


def reach(
    robot: Robot, target: np.ndarray, guesses: np.ndarray, data: pin.Data | None = None
) -> tuple[np.ndarray | None, float]:
    """Try IK from each guess in turn; the first converged configuration, else None and the smallest error [m]."""
    q, error, _ = _reach_counted(robot, target, guesses, data or robot.model.createData())
    return q, error


def _reach_counted(
    robot: Robot, target: np.ndarray, guesses: np.ndarray, data: pin.Data, budget: int = 10**9
) -> tuple[np.ndarray | None, float, int]:
    """`reach` within `budget` IK iterations in all, and the number of iterations it ran."""
    best, spent = np.inf, 0
    for guess in guesses:
        if spent >= budget:
            break
        q, error, iterations = _solve(robot, target, guess, data, min(100, budget - spent))
        spent += iterations
        if error <= IK_TOLERANCE:
            return q, error, spent
        best = min(best, error)
    return None, best, spent


def track_points(
    robot: Robot,
    points: np.ndarray,
    q_start: np.ndarray | None,
    rng: np.random.Generator,
    restarts: int = 16,
    max_iterations: int | None = None,
) -> tuple[list[np.ndarray | None], np.ndarray]:
    """IK along a sequence of points, each solution seeding the next (then random restarts where that fails).

    Returns one configuration per point tried (None where the point was not reached) and the tip errors [m] of
    those points. With `max_iterations`, tracking stops once that many IK iterations are spent in all: the list is
    then shorter than `points` (a point whose solves the budget cut short is not reported as unreached).
    """
    data = robot.model.createData()
    guesses_pool = random_configurations(robot, rng, restarts)
    out: list[np.ndarray | None] = []
    errors = np.zeros(len(points))
    previous = q_start
    budget = 10**18 if max_iterations is None else max_iterations
    for k, target in enumerate(points):
        guesses = guesses_pool if previous is None else np.vstack([previous, guesses_pool])
        q, errors[k], spent = _reach_counted(robot, target, guesses, data, budget)
        budget -= spent
        if q is None and budget <= 0:
            break
        out.append(q)
        previous = q if q is not None else previous
    return out, errors[: len(out)]


def reach_ball(robot: Robot) -> tuple[np.ndarray, float]:
    """A ball that holds every tip position the arm can reach: its centre [m] (world frame) and radius [m].

    The centre is the origin of the first joint of the chain to the tip (it stays where it is whatever q); the
    radius is the sum of the distances between the joints of the chain, then to the tip, plus the travel of each
    prismatic joint. A point outside the ball is out of reach without any inverse kinematics.
    """
    model = robot.model
    frame = model.frames[robot.tip_frame]
    chain: list[int] = []
    joint = int(frame.parentJoint)
    while joint > 0:
        chain.append(joint)
        joint = int(model.parents[joint])
    chain.reverse()
    centre = np.array(model.jointPlacements[chain[0]].translation, dtype=float)
    radius = float(np.linalg.norm(frame.placement.translation))
    radius += sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in chain[1:])
    for j in chain:
        if not model.joints[j].shortname().startswith("JointModelR"):
            k = model.joints[j].idx_q
            radius += float(max(abs(model.lowerPositionLimit[k]), abs(model.upperPositionLimit[k])))
    return centre, radius


def initial_configuration(
    robot: Robot,
    target: np.ndarray,
    rng: np.random.Generator,
    is_free: Callable[[np.ndarray], bool],
    tries: int = 64,
    axis: np.ndarray | None = None,
) -> np.ndarray | None:
    """A configuration with the tip at `target` for a task that leaves q_init out.

    Among IK solutions from `tries` random starts that `is_free(q)` accepts (collision-free, regular), the one
    farthest from its joint limits (the smallest margin, as a fraction of each joint's range, largest); None if
    no start converged to an acceptable solution. With `axis` (a unit direction: `tool_axis.preferred_axis`) every
    solution also points the tool's axis along it.
    """
    data = robot.model.createData()
    span = robot.limits.upper - robot.limits.lower
    best, best_score = None, -np.inf
    for guess in random_configurations(robot, rng, tries):
        if axis is None:
            q, error = solve_position_ik(robot, target, guess, data)
        else:
            q, error, tilt = solve_axis_ik(robot, target, axis, guess, data)
            error = error if tilt <= IK_TOLERANCE else np.inf
        if error > IK_TOLERANCE or not is_free(q):
            continue
        margin = float(np.min(np.minimum(q - robot.limits.lower, robot.limits.upper - q) / span))
        if margin > best_score:
            best, best_score = q, margin
    return best
