"""First-order motion generation (eqs. 9-11): forward, backward and self-motions from a vertex.

q' = J^+ (sigma' y_d' + k_t e) + (I - J^+ J) w, integrated over the grid of the problem with an explicit step
followed by a Newton correction onto the leaf of the next grid point, so that every sample is on its leaf to
round-off (method.md allows any scheme at least as accurate as the source's Euler steps). The residual input w
blends smoothly (quintic smoothstep) from the value the previous edge ended with to this edge's random target, so
that consecutive forward edges join with a continuous q'. Every sample is checked for joint limits, singularity,
collision (sub-sampled so no point of the robot moves more than the check resolution between checks) and holding
torque |g + J^T f_d| <= tau_M.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.model.forces import smoothstep
from tcmpc.model.geometry import norm as vector_norm
from tcmpc.model.kinematics import Kinematics

from .budget import CHECK_EVERY
from .checks import Rejection, SampleChecker
from .edges import Edge, MotionKind
from .problem import Problem

#: A correction larger than this is checked again (one Newton step leaves an error quadratic in it) [m].
_RECHECK = 1e-7
#: Joint-space step of a self-motion [rad].
SELF_MOTION_STEP = 0.01
#: Path length over which a reference-following residual input settles to its feedback value [m].
REFERENCE_FILTER = 0.02
#: A reference that moves by more than this between two grid points jumps there [rad].
REFERENCE_JUMP = 0.02
#: Joint-space step of a closure (a self-motion to a given configuration) [rad] and its largest number of steps.
CLOSURE_STEP = 0.01
CLOSURE_STEPS = 400
#: Converged when the joints are this close to the configuration aimed at [rad].
CLOSURE_TOLERANCE = 1e-10


@dataclass(frozen=True)
class Steering:
    """How a first-order edge uses the null space, and how fast the planner's timing moves along it.

    The residual input w blends smoothly from `w_start` to `w_target` [rad/m]. With `reference` (a configuration
    per grid point, shape (grid, nq)) it follows the feedback `gain` (reference - q) [1/m] through a first-order
    filter over REFERENCE_FILTER of path, starting from w_start, instead. `speed` is the fraction of the joint
    velocity limits the timing uses; `null_space_ratio` overrides the planner's cap on |null-space term| /
    |range-space term| (math.inf: none).
    """

    w_start: np.ndarray
    w_target: np.ndarray
    speed: float = 1.0
    reference: np.ndarray | None = None
    gain: float = 0.0
    null_space_ratio: float | None = None


@dataclass
class KinematicState:
    """A configuration q [rad] with its tip position [m], the tip Jacobian J, its pseudoinverse and smallest
    singular value."""

    q: np.ndarray
    tip: np.ndarray
    J: np.ndarray
    J_pinv: np.ndarray
    sigma_min: float


def evaluate(kin: Kinematics, q: np.ndarray) -> KinematicState:
    tip, J = kin.tip_jacobian(q)
    J_pinv, sigma = kin.pseudoinverse(J)
    return KinematicState(q, tip, J, J_pinv, sigma)


def project(kin: Kinematics, q_pred: np.ndarray, target: np.ndarray) -> KinematicState:
    """Newton correction of q_pred onto the leaf k(q) = target; returns the corrected state."""
    state = evaluate(kin, q_pred)
    for _ in range(4):
        e = target - state.tip
        error = vector_norm(e)
        q = state.q + state.J_pinv @ e
        if error <= _RECHECK:
            # Keep J from the predicted point: the step is tiny and the next step re-evaluates anyway.
            return KinematicState(q, target.copy(), state.J, state.J_pinv, state.sigma_min)
        # Most corrections land within _RECHECK: the tip alone (no Jacobian) tells, and a last correction with the
        # Jacobian of the predicted point then leaves an error of order |J(q) - J(q_pred)| |e| / sigma (~1e-12 m).
        e = target - kin.tip_position(q)
        if vector_norm(e) <= _RECHECK:
            return KinematicState(q + state.J_pinv @ e, target.copy(), state.J, state.J_pinv, state.sigma_min)
        state = evaluate(kin, q)
    return state


def check_step(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    q_from: np.ndarray,
    new: KinematicState,
    g: int,
    t_from: float,
    t_to: float,
    segment: int,
    s: float,
) -> Rejection | None:
    """Every check of a first-order step from q_from to `new` (on grid point g): singularity, joint limits, collision
    along the step at times t_from..t_to, holding torque."""
    if kin.singular(new.sigma_min):
        return Rejection("singularity", "", segment, s)
    rejection = checker.joint_limit(new.q, segment, s)
    if rejection is not None:
        return rejection
    rejection = checker.collision(q_from, new.q, t_from, t_to, segment, s)
    if rejection is not None:
        return rejection
    tau = kin.holding_torques(new.q, problem.force[g])
    return checker.holding_torque(tau, problem.torque_limit[g], segment, s)


def _time_step(dq: np.ndarray, velocity_limit: np.ndarray, speed: float) -> float:
    """The time to move by dq at `speed` times the joint velocity limits (the slowest joint sets it) [s]."""
    return float(np.max(np.abs(dq) / (speed * velocity_limit)))


def reference_rate(problem: Problem, reference: np.ndarray, g: int, g_next: int) -> np.ndarray:
    """d(reference)/ds between grid points g and g_next [rad/m], or zero where the reference jumps there (moves by
    more than REFERENCE_JUMP)."""
    ds = abs(float(problem.grid[g_next] - problem.grid[g]))
    rate = (reference[g_next] - reference[g]) / ds
    return np.zeros_like(rate) if np.linalg.norm(rate) * ds > REFERENCE_JUMP else rate


def first_order_edge(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    q0: np.ndarray,
    t0: float,
    leaf: int,
    direction: int,
    steering: Steering,
) -> Edge | Rejection:
    """A forward (direction +1) or backward (-1) subpath from q0 [rad] at t0 [s] on leaf `leaf` to the adjacent leaf.

    With a reference in `steering` the subpath follows it through the null space as far as the cap allows, and
    where the reference jumps (a detour it made at rest) the joint path still turns smoothly.
    """
    options = problem.options
    g0 = int(problem.leaf_index[leaf])
    g1 = int(problem.leaf_index[leaf + direction])
    indices = np.arange(g0, g1 + direction, direction)
    m = len(indices) - 1
    qs = np.empty((m + 1, kin.nq))
    ts = np.empty(m + 1)
    qs[0], ts[0] = q0, t0
    state = evaluate(kin, q0)
    if kin.singular(state.sigma_min):
        return Rejection("singularity", "", int(problem.segment[g0]), float(problem.grid[g0]))
    ratio = options.null_space_ratio if steering.null_space_ratio is None else steering.null_space_ratio
    w = steering.w_start
    t = t0
    for j in range(m):
        if j % CHECK_EVERY == 0:
            checker.deadline.check()
        g, g_next = indices[j], indices[j + 1]
        w = _residual_input(problem, steering, state.q, w, j, m, g, g_next)
        e = problem.y[g] - state.tip
        range_term = state.J_pinv @ (direction * problem.dy[g] + options.kt * e)
        null_term = w - state.J_pinv @ (state.J @ w)
        cap = ratio * vector_norm(range_term)
        norm = vector_norm(null_term)
        if norm > cap:
            null_term *= cap / norm
        null_term = checker.tilt.first_order_null(
            state.q, state.J, state.J_pinv, int(problem.segment[g]), range_term, null_term
        )
        ds = abs(problem.grid[g_next] - problem.grid[g])
        q_pred = state.q + (range_term + null_term) * ds
        new = project(kin, q_pred, problem.y[g_next])
        s_next = float(problem.grid[g_next])
        segment = int(problem.segment[min(g, g_next)])
        dt = _time_step(new.q - state.q, problem.velocity_limit[g_next], steering.speed)
        rejection = check_step(problem, kin, checker, state.q, new, g_next, t, t + dt, segment, s_next)
        if rejection is not None:
            return rejection
        t += dt
        qs[j + 1], ts[j + 1] = new.q, t
        state = new
    kind = MotionKind.FORWARD if direction > 0 else MotionKind.BACKWARD
    w_end = steering.w_target.copy() if steering.reference is None else w.copy()
    return Edge(kind, leaf, leaf + direction, problem.grid[indices].copy(), qs, ts, w_end)


def _residual_input(
    problem: Problem, steering: Steering, q: np.ndarray, w_prev: np.ndarray, j: int, m: int, g: int, g_next: int
) -> np.ndarray:
    """The residual input w of step j of m (from grid point g to g_next), given the one of the step before."""
    if steering.reference is None:
        return steering.w_start + (steering.w_target - steering.w_start) * smoothstep((j + 0.5) / m)
    reference = steering.reference
    ds = abs(problem.grid[g_next] - problem.grid[g])
    # The reference's own rate is fed forward (a smooth reference is followed without lag), except across a jump
    # in it, which the feedback smooths; the filter rounds the corners where the rate jumps.
    rate = reference_rate(problem, reference, g, g_next)
    return w_prev + (ds / (ds + REFERENCE_FILTER)) * (steering.gain * (reference[g] - q) + rate - w_prev)


def self_motion_edge(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    q0: np.ndarray,
    t0: float,
    leaf: int,
    w: np.ndarray,
    length: float,
    speed: float = 1.0,
) -> Edge | Rejection:
    """A self-motion on leaf `leaf`: the tip stays, the joints move along (I - J^+ J) w for `length` [rad]."""
    g = int(problem.leaf_index[leaf])
    target = problem.y[g]
    segment = int(problem.segment[min(g, len(problem.segment) - 1)])
    s = float(problem.grid[g])
    steps = max(1, int(np.ceil(length / SELF_MOTION_STEP)))
    qs = [q0]
    ts = [t0]
    state = evaluate(kin, q0)
    for _ in range(steps):
        checker.deadline.check()
        null_term = w - state.J_pinv @ (state.J @ w)
        norm = vector_norm(null_term)
        if norm < 1e-9:
            return Rejection("singularity", "", segment, s)
        new = project(kin, state.q + null_term * (length / steps / norm), target)
        dt = _time_step(new.q - state.q, problem.velocity_limit[g], speed)
        rejection = check_step(problem, kin, checker, state.q, new, g, ts[-1], ts[-1] + dt, segment, s)
        if rejection is not None:
            return rejection
        qs.append(new.q)
        ts.append(ts[-1] + dt)
        state = new
    return Edge(MotionKind.SELF_MOTION, leaf, leaf, np.full(len(qs), s), np.array(qs), np.array(ts), np.zeros(kin.nq))


def wait_edge(
    problem: Problem, checker: SampleChecker, q0: np.ndarray, t0: float, leaf: int, duration: float
) -> Edge | Rejection:
    """Stay at q0 on leaf `leaf` for `duration` [s] (configuration-time space only: moving obstacles pass)."""
    g = int(problem.leaf_index[leaf])
    segment = int(problem.segment[min(g, len(problem.segment) - 1)])
    s = float(problem.grid[g])
    speed = max(checker.max_obstacle_speed, 1e-9)
    n = max(1, int(np.ceil(duration * speed / checker.resolution)))
    times = t0 + duration * np.arange(n + 1) / n
    for i, t in enumerate(times[1:]):
        if i % CHECK_EVERY == 0:
            checker.deadline.check()
        hit = checker.world.first_collision(q0, segment, float(t), checker.data)
        if hit is not None:
            return Rejection("collision", hit, segment, s)
    return Edge(MotionKind.WAIT, leaf, leaf, np.full(n + 1, s), np.tile(q0, (n + 1, 1)), times, np.zeros(len(q0)))


def loop_closure(
    problem: Problem, kin: Kinematics, checker: SampleChecker, q_from: np.ndarray, q_to: np.ndarray, leaf: int
) -> Edge | Rejection:
    """A self-motion on `leaf` from q_from to q_to (both on it), by null-space feedback; ends exactly at q_to."""
    g = int(problem.leaf_index[leaf])
    target_tip = problem.y[g]
    segment = int(problem.segment[g])
    s = float(problem.grid[g])
    qs = [q_from.copy()]
    state = evaluate(kin, q_from)
    for _ in range(CLOSURE_STEPS):
        checker.deadline.check()
        error = q_to - state.q
        distance = float(np.linalg.norm(error))
        if distance <= CLOSURE_TOLERANCE:
            break
        direction = error - state.J_pinv @ (state.J @ error)
        norm = float(np.linalg.norm(direction))
        if norm < 0.2 * distance:
            return Rejection("closure stalls", "", segment, s)
        step = direction * min(1.0, CLOSURE_STEP / norm)
        new = project(kin, state.q + step, target_tip)
        rejection = check_step(problem, kin, checker, state.q, new, g, 0.0, 0.0, segment, s)
        if rejection is not None:
            return rejection
        qs.append(new.q)
        state = new
    else:
        return Rejection("closure does not converge", "", segment, s)
    if len(qs) > 1 and np.linalg.norm(qs[-1] - q_to) < CLOSURE_STEP / 10:
        qs[-1] = q_to.copy()  # snap the last sample (within the tolerance) rather than add a near-duplicate
    else:
        qs.append(q_to.copy())
    n = len(qs)
    return Edge(MotionKind.CLOSURE, leaf, leaf, np.full(n, s), np.array(qs), np.zeros(n), np.zeros(kin.nq))
