"""Second-order motion generation in state-time space (eqs. 12-16).

From a vertex (q, q', s, s-dot, t) a subtrajectory keeps s-ddot constant (eq. 14), so s(t) is quadratic: a
monotonic motion to the next (or previous) leaf, or one that reverses before it and ends on the leaf behind.
The geometric acceleration is eq. (15),

    q'' = J^+ (y_d'' - J' q' + K_p e + K_d e') + (I - J^+ J) a,   |null-space term| <= ratio |range-space term|,

integrated in s over the problem's grid with a Newton correction of q onto the leaf and of q' onto the task
velocity at every step (so the task error stays at round-off). At every sample q-dot = q' s-dot (12),
q-ddot = q'' s-dot^2 + q' s-ddot (13) and tau = B q-ddot + n + J^T f_d (16) are checked against the velocity and
torque limits, the configuration against the joint limits, singularity and the obstacles at its time t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from tcmpc.model.geometry import norm as vector_norm
from tcmpc.model.kinematics import Kinematics

from .budget import CHECK_EVERY
from .checks import Rejection, SampleChecker, any_true
from .edges import Edge, MotionKind, SecondOrderEdge
from .motion import KinematicState, evaluate, project
from .problem import Problem

#: A subtrajectory that would take longer than this is discarded as too slow [s] (s-dot near zero with s-ddot
#: near zero creeps along for ever).
MAX_EDGE_DURATION = 10.0


@dataclass
class DynamicState:
    """A point of a subtrajectory: configuration, geometric velocity q' = dq/ds, s, s-dot, time."""

    q: np.ndarray
    q_prime: np.ndarray
    s: float
    sdot: float
    t: float


def rest_velocity(kin: Kinematics, q: np.ndarray, dy: np.ndarray, w: np.ndarray) -> np.ndarray:
    """A geometric velocity for a vertex at rest: J q' = y_d' (dy), plus the null-space part of w."""
    _, J = kin.tip_jacobian(q)
    J_pinv, _ = kin.pseudoinverse(J)
    return J_pinv @ dy + (w - J_pinv @ (J @ w))


class _Samples:
    """The samples of an edge as it is integrated."""

    def __init__(self) -> None:
        self.s, self.q, self.t, self.sdot, self.sddot, self.qd, self.qdd, self.tau, self.q_prime = (
            [] for _ in range(9)
        )

    def add(self, s, q, t, sdot, sddot, qd, qdd, tau, q_prime) -> None:
        """Append one sample (the arrays are kept, not copied: every step makes new ones)."""
        self.s.append(s)
        self.q.append(q)
        self.t.append(t)
        self.sdot.append(sdot)
        self.sddot.append(sddot)
        self.qd.append(qd)
        self.qdd.append(qdd)
        self.tau.append(tau)
        self.q_prime.append(q_prime)


class _PathPoint(NamedTuple):
    """The task at one s: y_d [m], y_d' [-], y_d'' [1/m] (shape (3,)), f_d [N], the segment and its limits
    (velocity of the active joints [rad/s], torque of every joint [Nm]).

    A NamedTuple, as `_Moved`: one of each is made per integration step, and a frozen dataclass costs 3x more to
    make."""

    y: np.ndarray
    dy: np.ndarray
    ddy: np.ndarray
    force: np.ndarray
    segment: int
    velocity: np.ndarray
    torque: np.ndarray


def _path_at(problem: Problem, g: int | None, s: float) -> _PathPoint:
    """The task at grid index g (or at an off-grid s when g is None)."""
    if g is not None:
        return _PathPoint(
            problem.y[g],
            problem.dy[g],
            problem.ddy[g],
            problem.force[g],
            int(problem.segment[g]),
            problem.velocity_limit[g],
            problem.torque_limit[g],
        )
    y, dy, ddy = problem.path.evaluate(s)
    segment = int(min(problem.path.segment_index(np.array([s]))[0], problem.subproblem.last))
    force = problem.forces(s, segment)
    k = int(np.clip(np.searchsorted(problem.grid, s), 0, len(problem.grid) - 1))
    return _PathPoint(y, dy, ddy, force, segment, problem.velocity_limit[k], problem.torque_limit[k])


#: The s values an edge visits: (grid index, s [m]), the grid index None at a reversal between grid points.
_Visits = list[tuple[int | None, float]]


def _visits(
    problem: Problem, start: DynamicState, leaf: int, direction: int, sddot: float
) -> tuple[_Visits, bool] | Rejection:
    """The s values an edge from `start` on `leaf` visits with constant s-ddot, and whether it reverses: the grid
    points in the first direction (up to the reversal), then back to the leaf behind."""
    grid, leaf_index = problem.grid, problem.leaf_index
    n = problem.n_leaves
    if (direction > 0 and leaf == n - 1) or (direction < 0 and leaf == 0):
        return Rejection("path end", "", int(problem.segment[leaf_index[leaf]]), start.s)
    sdot2 = start.sdot * start.sdot
    # Where would s-dot reach zero? A reversal inside the leaf interval turns the motion around.
    s_rev = start.s + direction * sdot2 / (2 * abs(sddot)) if sddot * direction < 0 else None
    g = int(leaf_index[leaf])
    g_ahead = int(leaf_index[leaf + direction])
    if s_rev is None or direction * (grid[g_ahead] - s_rev) <= 1e-12:
        return [(int(i), float(grid[i])) for i in range(g + direction, g_ahead + direction, direction)], False
    behind = leaf - direction
    if behind < 0 or behind > n - 1:
        return Rejection("path end", "", int(problem.segment[g]), start.s)
    if start.sdot == 0.0:
        return Rejection("no motion", "", int(problem.segment[g]), start.s)
    visits: _Visits = []
    i = g + direction
    while direction * (grid[i] - s_rev) < -1e-12:
        visits.append((i, float(grid[i])))
        i += direction
    visits.append((None, float(s_rev)))
    i -= direction
    g_behind = int(leaf_index[leaf - direction])
    while True:
        visits.append((i, float(grid[i])))
        if i == g_behind:
            break
        i -= direction
    return visits, True


def _state_at(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    state: KinematicState,
    q_prime: np.ndarray,
    sdot: float,
    sddot: float,
    point: _PathPoint,
    a: np.ndarray,
    s: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | Rejection:
    """At one sample: the geometric acceleration q'' (eq. 15), q-dot, q-ddot (12, 13) and the torques (16), or the
    limit they break (singularity, velocity, torque)."""
    options = problem.options
    if kin.singular(state.sigma_min):
        return Rejection("singularity", "", point.segment, s)
    q = state.q
    e = point.y - state.tip
    e_prime = point.dy - state.J @ q_prime
    drift = kin.drift(q, q_prime)
    range_term = state.J_pinv @ (point.ddy - drift + options.kp * e + options.kd * e_prime)
    null_term = a - state.J_pinv @ (state.J @ a)
    cap = options.null_space_ratio * vector_norm(range_term)
    norm = vector_norm(null_term)
    if norm > cap:
        null_term *= cap / norm if norm > 0 else 0.0
    null_term = checker.tilt.second_order_null(q, q_prime, state.J, state.J_pinv, point.segment, range_term, null_term)
    q_second = range_term + null_term
    qd = q_prime * sdot
    qdd = q_second * sdot * sdot + q_prime * sddot
    if any_true(np.abs(qd) > point.velocity):
        k = int(np.argmax(np.abs(qd) / point.velocity))
        return Rejection("velocity", problem.robot.active_joints[k], point.segment, s)
    mu = problem.forces.friction[point.segment] if any_true(point.force) else 0.0
    tau = kin.torques(q, qd, qdd, point.force, mu)
    if any_true(np.abs(tau) > point.torque):
        return _torque_rejection(problem, kin, q, tau, point, s)
    return q_second, qd, qdd, tau


def _torque_rejection(
    problem: Problem, kin: Kinematics, q: np.ndarray, tau: np.ndarray, point: _PathPoint, s: float
) -> Rejection:
    """The joint furthest over its torque limit, and whether standing still there would already be over it."""
    tlim = point.torque
    k = int(np.argmax(np.abs(tau) / tlim))
    holding = kin.holding_torques(q, point.force)
    cause = "holding torque" if abs(holding[k]) > tlim[k] else "torque"
    return Rejection(
        cause,
        problem.robot.joint_names[k],
        point.segment,
        s,
        f"|tau| = {abs(tau[k]):.1f} Nm > {tlim[k]:.1f} Nm"
        + (f" (|g + J^T f_d| = {abs(holding[k]):.1f} Nm)" if cause == "holding torque" else ""),
    )


class _Moved(NamedTuple):
    """The state after one integration step: on the leaf of the next s, with its time step [s] and task point."""

    state: KinematicState
    q_prime: np.ndarray
    sdot: float
    dt: float
    point: _PathPoint


def _step(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    state: KinematicState,
    q_prime: np.ndarray,
    q_second: np.ndarray,
    s: float,
    sdot: float,
    sddot: float,
    visit: tuple[int | None, float],
) -> _Moved | Rejection:
    """One step from s to the next visited s: s-dot from constant s-ddot, q and q' by the second-order Taylor step,
    corrected onto the new leaf and its task velocity; joint limits checked."""
    g_next, s_next = visit
    delta = s_next - s
    # d(s-dot^2)/ds = 2 s-ddot, whichever way s moves; s-dot takes the sign of the step.
    sdot2_next = max(sdot * sdot + 2.0 * sddot * delta, 0.0)
    sdot_next = 0.0 if g_next is None else math.copysign(math.sqrt(sdot2_next), delta)
    if abs(sddot) > 1e-15:
        dt = (sdot_next - sdot) / sddot
    else:
        dt = delta / sdot
    q = state.q
    q_pred = q + q_prime * delta + 0.5 * q_second * delta * delta
    q_prime_pred = q_prime + q_second * delta
    point = _path_at(problem, g_next, s_next)
    new = project(kin, q_pred, point.y)
    # Put q' back on the task velocity of the new leaf: J q' = y_d'.
    q_prime_next = q_prime_pred + new.J_pinv @ (point.dy - new.J @ q_prime_pred)
    rejection = checker.joint_limit(new.q, point.segment, s_next)
    if rejection is not None:
        return rejection
    return _Moved(new, q_prime_next, sdot_next, dt, point)


def second_order_edge(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    start: DynamicState,
    leaf: int,
    sddot: float,
    a: np.ndarray,
    a_after: np.ndarray,
) -> SecondOrderEdge | Rejection:
    """Integrate from `start` on leaf `leaf` with constant s-ddot until landing on an adjacent leaf.

    `a` is the null-space input; `a_after` replaces it after a reversal of the motion (s-dot = 0 inside).
    """
    direction = 1 if start.sdot > 0 else -1 if start.sdot < 0 else (1 if sddot > 0 else -1)
    visited = _visits(problem, start, leaf, direction, sddot)
    if isinstance(visited, Rejection):
        return visited
    visits, reverses = visited
    out = _Samples()
    q_prime, s, sdot, t = start.q_prime.copy(), start.s, start.sdot, start.t
    state = evaluate(kin, start.q.copy())
    point = _path_at(problem, int(problem.leaf_index[leaf]), s)
    a_now = a
    for step in range(len(visits) + 1):
        if step % CHECK_EVERY == 0:
            checker.deadline.check()
        sample = _state_at(problem, kin, checker, state, q_prime, sdot, sddot, point, a_now, s)
        if isinstance(sample, Rejection):
            return sample
        q_second, qd, qdd, tau = sample
        out.add(s, state.q, t, sdot, sddot, qd, qdd, tau, q_prime)
        if step == len(visits):
            break
        moved = _step(problem, kin, checker, state, q_prime, q_second, s, sdot, sddot, visits[step])
        if isinstance(moved, Rejection):
            return moved
        s_next = visits[step][1]
        if t + moved.dt - start.t > MAX_EDGE_DURATION:
            return Rejection("too slow", "", moved.point.segment, s_next)
        rejection = checker.collision(state.q, moved.state.q, t, t + moved.dt, moved.point.segment, s_next)
        if rejection is not None:
            return rejection
        state, q_prime, s, sdot, t, point = moved.state, moved.q_prime, s_next, moved.sdot, t + moved.dt, moved.point
        if visits[step][0] is None:
            # After the reversal the motion goes the other way, with a new null-space input.
            a_now = a_after
    leaf_to = leaf - direction if reverses else leaf + direction
    return SecondOrderEdge(
        MotionKind.SECOND_ORDER,
        leaf,
        leaf_to,
        np.array(out.s),
        np.array(out.q),
        np.array(out.t),
        np.zeros(kin.nq),
        sdot=np.array(out.sdot),
        sddot=np.array(out.sddot),
        qd=np.array(out.qd),
        qdd=np.array(out.qdd),
        tau=np.array(out.tau),
        q_prime=np.array(out.q_prime),
        reversal=reverses,
    )


#: Tries at timing a self-motion at rest: each lengthens the duration by this factor when a torque limit is hit.
_TIMING_TRIES, _TIMING_GROWTH = 6, 1.6


def _quintic(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest profile p(x) = 10x^3 - 15x^4 + 6x^5 on [0, 1] and its first two derivatives."""
    return (x**3 * (10 - 15 * x + 6 * x * x), 30 * x * x * (1 - x) ** 2, 60 * x * (1 - x) * (1 - 2 * x))


def timed_self_motion(
    problem: Problem, kin: Kinematics, checker: SampleChecker, geometric: Edge
) -> SecondOrderEdge | Rejection:
    """Time a self-motion between two rests: q(lambda(t)) with a quintic lambda, slow enough for every limit.

    The state-time planner reconfigures the arm in the null space only at rest (s-dot = 0: the tip stands still,
    pressing its force): q-dot = q_lambda lambda-dot is no longer q' s-dot, so such an edge is timed on its own,
    from rest to rest, and checked like any other (velocity, torque, and the obstacles at the new times).
    """
    q = geometric.q
    m = len(q) - 1
    if m < 2:
        return Rejection("no motion", "", 0, float(geometric.s[0]))
    g = int(problem.leaf_index[geometric.leaf_from])
    force, vlim, tlim = problem.force[g], problem.velocity_limit[g], problem.torque_limit[g]
    segment = int(problem.segment[g])
    mu = problem.forces.friction[segment]
    s = float(geometric.s[0])
    lam = np.linspace(0.0, 1.0, m + 1)
    q_lam = np.gradient(q, lam, axis=0, edge_order=2)
    q_lamlam = np.gradient(q_lam, lam, axis=0, edge_order=2)
    duration = 1.875 * float(np.max(np.abs(q_lam) / vlim)) * 1.05
    x_of_lambda = None
    for _ in range(_TIMING_TRIES):
        # Invert lambda = p(t / T) at the samples (p is monotonic): bisection, vectorized.
        lo, hi = np.zeros(m + 1), np.ones(m + 1)
        for _ in range(50):
            mid = (lo + hi) / 2
            below = _quintic(mid)[0] < lam
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        x_of_lambda = (lo + hi) / 2
        _, p1, p2 = _quintic(x_of_lambda)
        lam_dot, lam_ddot = p1 / duration, p2 / duration**2
        qd = q_lam * lam_dot[:, None]
        qdd = q_lamlam * (lam_dot**2)[:, None] + q_lam * lam_ddot[:, None]
        tau = np.array([kin.torques(q[j], qd[j], qdd[j], force, mu) for j in range(m + 1)])
        # Exactly at rest at both ends (the profile's slope vanishes there; bisection leaves round-off).
        qd[0] = qd[-1] = 0.0
        qdd[0], qdd[-1] = q_lamlam[0] * 0.0 + q_lam[0] * lam_ddot[0], q_lam[-1] * lam_ddot[-1]
        tau[[0, -1]] = [kin.torques(q[j], qd[j], qdd[j], force, mu) for j in (0, m)]
        if np.all(np.abs(qd) <= vlim) and np.all(np.abs(tau) <= tlim):
            break
        duration *= _TIMING_GROWTH
    else:
        k = int(np.argmax(np.max(np.abs(tau) / tlim, axis=0)))
        return Rejection("torque", problem.robot.joint_names[k], segment, s, "self-motion at rest")
    t = geometric.t[0] + x_of_lambda * duration
    if problem.scene.moving:
        for j in range(m):
            if j % CHECK_EVERY == 0:
                checker.deadline.check()
            rejection = checker.collision(q[j], q[j + 1], float(t[j]), float(t[j + 1]), segment, s)
            if rejection is not None:
                return rejection
    zeros = np.zeros(m + 1)
    return SecondOrderEdge(
        MotionKind.SELF_MOTION,
        geometric.leaf_from,
        geometric.leaf_to,
        geometric.s.copy(),
        q.copy(),
        t,
        np.zeros(kin.nq),
        sdot=zeros,
        sddot=zeros,
        qd=qd,
        qdd=qdd,
        tau=tau,
        q_prime=np.zeros_like(q),
    )
