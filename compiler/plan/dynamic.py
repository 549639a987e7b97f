"""The motion-force planner: an RRT-like tree in the task-constrained state-time space (section 4).

Vertices are (q, q-dot, t) on the leaves, with s-dot and q' = dq/ds. An extension picks a leaf (biased to the
frontier), the vertex on it nearest to a random configuration, a constant s-ddot in [-c_max, c_max] and a
null-space input a, and integrates the second-order scheme (`second_order`) until the subtrajectory lands on the
next or the previous leaf; any violation of a limit, a singularity or a collision discards it. The first edge
starts from rest; an edge into the last leaf chooses the s-ddot that brings s-dot to zero exactly there, so the
task ends at rest (method.md). With moving obstacles a vertex at rest may also wait. A vertex at rest may
reconfigure the arm in the null space, on a leaf where going on has failed often enough to need it.

The search returns the branch as both `path` and `state_time`; among static obstacles the refine step
(`refine`) then replaces `path` by the branch with as many stops as possible replaced by one smooth forward motion,
and `state_time` stays the branch with the planner's own timing.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from enum import Enum

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .budget import Budget
from .checks import Rejection, SampleChecker
from .edges import Edge, MotionKind, SecondOrderEdge
from .motion import loop_closure, self_motion_edge, wait_edge
from .problem import Problem
from .rest_blocked import CANNOT_BRAKE
from .result import PlannedPath, PlanResult
from .search import GROWN, REJECTED, Frontier, Goals, Progress, Step, choose_leaf, grow, joint_weights
from .second_order import DynamicState, rest_velocity, second_order_edge, timed_self_motion
from .tree import Tree, Vertex


class SddotChoice(Enum):
    """How s-ddot is drawn for a vertex in motion."""

    UNIFORM = "uniform"
    TARGET_SPEED = "target speed"
    BRAKE_TO_END = "brake to end"
    BRAKE_TO_NEXT = "brake to next"


#: How s-ddot is drawn when the motion may go on past the next leaf: uniformly in [-c_max, c_max], to reach a random
#: speed at the next leaf, to brake to rest at the end of the subproblem, or to brake to rest at the next leaf
#: (where the arm may then reconfigure in the null space or wait).
SDDOT_CHOICES = {
    SddotChoice.UNIFORM: 0.4,
    SddotChoice.TARGET_SPEED: 0.33,
    SddotChoice.BRAKE_TO_END: 0.2,
    SddotChoice.BRAKE_TO_NEXT: 0.07,
}
#: At a leaf next to an end of the subproblem, the motion must land there at rest or turn back before it:
#: probability of the exact braking value (else a stronger deceleration, which turns the motion around).
BRAKE_AT_END = 0.7
#: From rest: probability of starting forwards (else backwards, where there is a leaf behind).
FORWARD_FROM_REST = 0.85
#: From a vertex a forward edge braked to rest on, probability of going on with the same q' (no corner there).
KEEP_DIRECTION = 0.7
#: Probability that a vertex at rest waits (moving obstacles only), and for how long [s].
WAIT_PROBABILITY = 0.25
WAIT_DURATION = (0.05, 1.0)
#: Probability that a vertex at rest reconfigures the arm in the null space, and the length of that motion [rad].
#: Self-motions are tried on a leaf only once this many extensions from it have been rejected: each one is a stop
#: the time law pays for, so the tree reconfigures only where going on is hard.
SELF_MOTION_PROBABILITY = 0.2
SELF_MOTION_AFTER = 30
SELF_MOTION_LENGTH = (0.05, 0.8)


def _braking(sdot: float, distance: float) -> float:
    """The constant s-ddot that brings s-dot to zero after `distance` [m] (signed like the motion)."""
    return -sdot * abs(sdot) / (2.0 * distance)


def choose_sddot(problem: Problem, vertex: Vertex, rng: np.random.Generator) -> float | None:
    """s-ddot for an extension from `vertex`, or None when no admissible value exists.

    Motions that turn back along the path (backwards from rest, or a deceleration that reverses the motion) are
    drawn only when obstacles move: among static obstacles they come back where the tree has been, and every
    reversal is a stop.
    """
    c = problem.options.sddot_max
    n = problem.n_leaves
    leaf, sdot = vertex.leaf, vertex.sdot
    leaves = problem.leaves
    reversals = problem.scene.moving
    if sdot == 0.0:
        forward = leaf == 0 or (leaf < n - 1 and (not reversals or rng.random() < FORWARD_FROM_REST))
        return float(rng.uniform(0.05 * c, c)) * (1.0 if forward else -1.0)
    sign = 1 if sdot > 0 else -1
    ahead = leaf + sign
    spacing = abs(leaves[ahead] - leaves[leaf])
    if ahead in (0, n - 1):
        # The next leaf ends the subproblem: land there at rest, or decelerate harder and turn back before it.
        brake = _braking(sdot, spacing)
        if abs(brake) > c:
            return None
        if not reversals or rng.random() < BRAKE_AT_END:
            return brake
        return float(rng.uniform(-c, brake)) if sign > 0 else float(rng.uniform(brake, c))
    if not reversals:
        # At most braking to rest at the next leaf.
        lowest = max(-c, _braking(sdot, spacing)) if sign > 0 else -c
        highest = c if sign > 0 else min(c, _braking(sdot, spacing))
        value = _draw(problem, vertex, rng, c, sign, spacing)
        return float(np.clip(value, lowest, highest)) if value is not None else None
    return _draw(problem, vertex, rng, c, sign, spacing)


def _draw(
    problem: Problem, vertex: Vertex, rng: np.random.Generator, c: float, sign: int, spacing: float
) -> float | None:
    """One of the SDDOT_CHOICES for a vertex in motion that is not next to an end of the subproblem."""
    leaf, sdot = vertex.leaf, vertex.sdot
    leaves = problem.leaves
    kinds = list(SDDOT_CHOICES)
    kind = kinds[int(rng.choice(len(kinds), p=np.array(list(SDDOT_CHOICES.values()))))]
    if kind is SddotChoice.BRAKE_TO_END:
        brake = _braking(sdot, abs((leaves[-1] if sign > 0 else leaves[0]) - leaves[leaf]))
        if abs(brake) <= c:
            return brake
    elif kind is SddotChoice.BRAKE_TO_NEXT:
        brake = _braking(sdot, spacing)
        if abs(brake) <= c:
            return brake
    elif kind is SddotChoice.TARGET_SPEED:
        top = float(np.sqrt(sdot * sdot + 2 * c * spacing))
        target = float(rng.uniform(0.0, top))
        return float(np.clip((target * target - sdot * sdot) / (2 * spacing) * sign, -c, c))
    return float(rng.uniform(-c, c))


def _null_input(problem: Problem, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A null-space input pointing towards a random configuration (the cap in the scheme bounds its effect)."""
    target = rng.uniform(problem.robot.limits.lower, problem.robot.limits.upper)
    direction = target - q
    return direction / max(np.linalg.norm(direction), 1e-12) * float(rng.uniform(0.0, 50.0))


def _dynamic_path(edges: list[SecondOrderEdge], t_start: float) -> PlannedPath:
    """The dense state-time path of a branch: samples of every edge, each vertex once."""
    keys = ("s", "q", "t", "sdot", "sddot", "qd", "qdd", "tau")
    samples = {k: [getattr(edges[0], k)[:1]] for k in keys}
    for edge in edges:
        for k in keys:
            samples[k].append(getattr(edge, k)[1:])
    joined = {k: np.concatenate(v) for k, v in samples.items()}
    sdot, qd = joined["sdot"], joined["qd"]
    # At rest: the tip stands still and so do the joints (a self-motion at rest keeps s-dot = 0 but moves them).
    rest = (sdot == 0.0) & np.all(qd == 0.0, axis=1)
    # ... except where an edge goes on the way the one before it came (q' continuous there): the planner's own
    # timing stops there, the path need not.
    junction = 0
    for edge in edges:
        if edge.continues:
            rest[junction] = False
        junction += len(edge.s) - 1
    rest[0] = rest[-1] = True
    t_all = joined["t"]
    return PlannedPath(
        joined["s"],
        joined["q"],
        t_all - t_all[0] + t_start,
        rest,
        sdot=sdot,
        sddot=joined["sddot"],
        qd=qd,
        qdd=joined["qdd"],
        tau=joined["tau"],
    )


def merge_self_motions(
    problem: Problem, kin: Kinematics, checker: SampleChecker, edges: list[SecondOrderEdge]
) -> list[SecondOrderEdge]:
    """Replace each run of consecutive self-motions at rest on one leaf by one (a closure from the run's first
    configuration to its last), where that passes the checks: each self-motion is a stop, one is enough."""
    out: list[SecondOrderEdge] = []
    shift = 0.0  # the edges after a merged run start earlier (or later) by this much [s]
    k = 0
    while k < len(edges):
        j = _run_of_self_motions(edges, k)
        if j > k:
            timed = _merged(problem, kin, checker, edges[k], edges[j], shift)
            if timed is not None:
                out.append(timed)
                shift = float(timed.t[-1] - edges[j].t[-1])
                k = j + 1
                continue
        out.append(edges[k] if shift == 0.0 else replace(edges[k], t=edges[k].t + shift))
        k += 1
    return out


def _run_of_self_motions(edges: list[SecondOrderEdge], k: int) -> int:
    """The last index of the run of self-motions on one leaf that starts at k (k itself when there is none)."""
    j = k
    while (
        j + 1 < len(edges)
        and edges[j + 1].kind is MotionKind.SELF_MOTION
        and edges[k].kind is MotionKind.SELF_MOTION
        and edges[j + 1].leaf_from == edges[k].leaf_from
    ):
        j += 1
    return j


def _merged(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    first: SecondOrderEdge,
    last: SecondOrderEdge,
    shift: float,
) -> SecondOrderEdge | None:
    """One timed self-motion from `first`'s start to `last`'s end, starting `shift` [s] later than `first`; None
    where no closure gets there or it cannot be timed."""
    closure = loop_closure(problem, kin, checker, first.q[0], last.q[-1], first.leaf_from)
    if not isinstance(closure, Edge) or len(closure.q) <= 2:
        return None
    closure = replace(closure, t=np.full(len(closure.q), first.t[0] + shift))
    timed = timed_self_motion(problem, kin, checker, closure)
    return timed if isinstance(timed, SecondOrderEdge) else None


def _wait_as_dynamic(edge: Edge, kin: Kinematics, problem: Problem) -> SecondOrderEdge:
    """A wait edge with the state-time samples of standing still (q-dot = q-ddot = 0, holding torque)."""
    g = int(problem.leaf_index[edge.leaf_from])
    tau = kin.holding_torques(edge.q[0], problem.force[g])
    m = len(edge.s)
    zeros = np.zeros((m, kin.nq))
    return SecondOrderEdge(
        edge.kind,
        edge.leaf_from,
        edge.leaf_to,
        edge.s,
        edge.q,
        edge.t,
        edge.w_end,
        sdot=np.zeros(m),
        sddot=np.zeros(m),
        qd=zeros,
        qdd=zeros,
        tau=np.tile(tau, (m, 1)),
        q_prime=np.zeros((m, kin.nq)),
    )


class DynamicSearch:
    """The state-time tree of one subproblem, grown from (q_start, at rest, t_start)."""

    def __init__(self, problem: Problem, kin: Kinematics, checker: SampleChecker, rng: np.random.Generator) -> None:
        self.problem, self.kin, self.checker, self.rng = problem, kin, checker, rng
        n, nq = problem.n_leaves, problem.robot.nq
        root = Vertex(problem.q_start.copy(), 0, problem.t_start, -1, None, np.zeros(nq), None, 0.0)
        self.tree = Tree(root, n, joint_weights(problem))
        self.rejections: Counter = Counter()
        self.frontier = Frontier()
        self.stalled = np.zeros(n, dtype=int)  # rejected extensions from each leaf

    @property
    def vertices(self) -> int:
        return len(self.tree)

    def _reject(self, leaf: int, key: tuple, rejection: Rejection | None = None) -> Step:
        """Count a rejected extension from `leaf`: by cause, by leaf, and at the frontier when it has a Rejection."""
        self.rejections[key] += 1
        self.stalled[leaf] += 1
        if rejection is not None:
            self.frontier.record(self.tree, leaf, rejection)
        return REJECTED

    def extend(self, tried: int) -> Step:
        problem, rng, tree = self.problem, self.rng, self.tree
        limits = problem.robot.limits
        leaf = choose_leaf(tree, rng)
        parent = tree.nearest(leaf, rng.uniform(limits.lower, limits.upper))
        vertex = tree.vertices[parent]
        if vertex.sdot == 0.0 and problem.scene.moving and rng.random() < WAIT_PROBABILITY:
            return self._wait(leaf, parent, vertex)
        if vertex.sdot == 0.0 and self.stalled[leaf] >= SELF_MOTION_AFTER and rng.random() < SELF_MOTION_PROBABILITY:
            return self._self_motion(leaf, parent, vertex)
        return self._along_the_path(leaf, parent, vertex)

    def _wait(self, leaf: int, parent: int, vertex: Vertex) -> Step:
        """Stand still at a vertex at rest while the obstacles move."""
        problem = self.problem
        duration = float(self.rng.uniform(*WAIT_DURATION))
        result = wait_edge(problem, self.checker, vertex.q, vertex.t, leaf, duration)
        if isinstance(result, Rejection):
            return self._reject(leaf, result.key, result)
        edge = _wait_as_dynamic(result, self.kin, problem)
        nq = problem.robot.nq
        self.tree.add(Vertex(vertex.q.copy(), leaf, float(edge.t[-1]), parent, edge, np.zeros(nq), vertex.q_prime, 0.0))
        return GROWN

    def _self_motion(self, leaf: int, parent: int, vertex: Vertex) -> Step:
        """Reconfigure the arm in the null space at a vertex at rest, timed from rest to rest."""
        problem, kin, checker, rng = self.problem, self.kin, self.checker, self.rng
        direction = _null_input(problem, vertex.q, rng)
        length = float(rng.uniform(*SELF_MOTION_LENGTH))
        geometric = self_motion_edge(problem, kin, checker, vertex.q, vertex.t, leaf, direction, length)
        timed = geometric if isinstance(geometric, Rejection) else timed_self_motion(problem, kin, checker, geometric)
        if isinstance(timed, Rejection):
            return self._reject(leaf, timed.key, timed)
        nq = problem.robot.nq
        self.tree.add(Vertex(timed.end.copy(), leaf, float(timed.t[-1]), parent, timed, np.zeros(nq), None, 0.0))
        return GROWN

    def _start_velocity(self, vertex: Vertex, g: int, sddot: float) -> tuple[np.ndarray, bool]:
        """q' to leave `vertex` with, and whether that goes on the way the edge into it came."""
        problem, kin, rng = self.problem, self.kin, self.rng
        q_prime = vertex.q_prime
        if vertex.sdot != 0.0 and q_prime is not None:
            return q_prime, False
        edge = vertex.edge
        came_forward = (
            isinstance(edge, SecondOrderEdge)
            and edge.kind is MotionKind.SECOND_ORDER
            and edge.leaf_to > edge.leaf_from
            and not edge.reversal
        )
        if came_forward and q_prime is not None and sddot > 0 and rng.random() < KEEP_DIRECTION:
            # Go on the way the braking edge came: the joint path stays smooth (C1) through this rest, so the
            # time law need not stop here.
            return q_prime, True
        # At rest q' is free (q-dot = 0 whatever it is): start along the task, random null-space part.
        w = _null_input(problem, vertex.q, rng) * 0.02
        return rest_velocity(kin, vertex.q, problem.dy[g], w), False

    def _along_the_path(self, leaf: int, parent: int, vertex: Vertex) -> Step:
        """A second-order edge with a random constant s-ddot to the next leaf (or back to the one behind)."""
        problem, rng, n = self.problem, self.rng, self.problem.n_leaves
        g = int(problem.leaf_index[leaf])
        sddot = choose_sddot(problem, vertex, rng)
        if sddot is None or (sddot == 0.0 and vertex.sdot == 0.0):
            rejection = Rejection(CANNOT_BRAKE, "", int(problem.segment[g]), float(problem.leaves[leaf]))
            return self._reject(leaf, rejection.key, rejection)
        q_prime, continues = self._start_velocity(vertex, g, sddot)
        start = DynamicState(vertex.q, q_prime, float(problem.leaves[leaf]), vertex.sdot, vertex.t)
        a, a_after = _null_input(problem, vertex.q, rng), _null_input(problem, vertex.q, rng)
        result = second_order_edge(problem, self.kin, self.checker, start, leaf, sddot, a, a_after)
        if isinstance(result, Rejection):
            return self._reject(leaf, result.key, result)
        edge = replace(result, continues=continues)
        end_sdot = float(edge.sdot[-1])
        if edge.leaf_to in (0, n - 1) and end_sdot != 0.0:
            # Past the first or the last leaf there is no path: an edge may only land there at rest.
            segment = int(problem.segment[problem.leaf_index[edge.leaf_to]])
            return self._reject(leaf, ("not at rest at an end", "", segment))
        zeros, q_prime_end = np.zeros(problem.robot.nq), edge.q_prime[-1].copy()
        index = self.tree.add(
            Vertex(edge.end.copy(), edge.leaf_to, float(edge.t[-1]), parent, edge, zeros, q_prime_end, end_sdot)
        )
        if edge.leaf_to < n - 1:
            return GROWN
        edges = [v.edge for v in self.tree.branch(index)[1:]]
        if not problem.scene.moving:  # with moving obstacles the timing of each self-motion matters
            edges = merge_self_motions(problem, self.kin, self.checker, edges)
        return Step(True, _dynamic_path(edges, problem.t_start))

    def solution(self, goals: Goals) -> tuple[PlannedPath, str]:
        return goals.best_solution()


def plan_dynamic(
    problem: Problem,
    rng: np.random.Generator,
    budget: Budget,
    *,
    seed: int = 0,
    progress: Progress | None = None,
) -> PlanResult:
    """Grow the state-time tree from (q_start, 0, t_start) until a vertex at rest on the last leaf (the search,
    before any refinement)."""
    return grow(problem, rng, budget, DynamicSearch, method="dynamic", seed=seed, progress=progress)
