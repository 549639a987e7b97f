"""TCMP: the first-order task-constrained planner (an RRT over the leaves of C_task), with moving obstacles.

From a vertex, chosen on a leaf drawn with a bias to the frontier and as the nearest to a random configuration,
the tree is extended by a forward, backward or self-motion whose residual input points towards that random
configuration (so the tree spreads over the null space as an RRT spreads over C). With moving obstacles
(TCMP_MO) each vertex carries its time, each extension moves at a random fraction of the joint velocity limits,
and waiting is one more kind of extension; collisions are checked against O(t).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .budget import Budget
from .checks import Rejection, SampleChecker
from .edges import MotionKind
from .motion import Steering, first_order_edge, self_motion_edge, wait_edge
from .problem import Problem
from .result import PlannedPath, PlanResult
from .search import GROWN, REJECTED, Frontier, Goals, Progress, Step, choose_leaf, grow, joint_weights, path_from_edges
from .tree import Tree, Vertex

#: Probabilities of a forward, backward and self-motion (static scenes).
MOTION_WEIGHTS = {MotionKind.FORWARD: 0.75, MotionKind.BACKWARD: 0.1, MotionKind.SELF_MOTION: 0.15}
#: With moving obstacles: waiting is possible too.
MOTION_WEIGHTS_MOVING = {
    MotionKind.FORWARD: 0.55,
    MotionKind.BACKWARD: 0.15,
    MotionKind.SELF_MOTION: 0.1,
    MotionKind.WAIT: 0.2,
}
#: Range of a self-motion's length [rad] and of a wait [s].
SELF_MOTION_LENGTH = (0.05, 0.4)
WAIT_DURATION = (0.05, 1.0)


def choose_motion(weights: dict[MotionKind, float], leaf: int, n_leaves: int, rng: np.random.Generator) -> MotionKind:
    kinds = [
        k
        for k in weights
        if not (k is MotionKind.BACKWARD and leaf == 0) and not (k is MotionKind.FORWARD and leaf == n_leaves - 1)
    ]
    p = np.array([weights[k] for k in kinds])
    return kinds[int(rng.choice(len(kinds), p=p / p.sum()))]


class KinematicSearch:
    """The TCMP tree of one subproblem, grown from problem.q_start."""

    def __init__(self, problem: Problem, kin: Kinematics, checker: SampleChecker, rng: np.random.Generator) -> None:
        self.problem, self.kin, self.checker, self.rng = problem, kin, checker, rng
        nq = problem.robot.nq
        root = Vertex(problem.q_start.copy(), 0, problem.t_start, -1, None, np.zeros(nq))
        self.tree = Tree(root, problem.n_leaves, joint_weights(problem))
        self.weights = MOTION_WEIGHTS_MOVING if problem.scene.moving else MOTION_WEIGHTS
        self.rejections: Counter = Counter()
        self.frontier = Frontier()

    @property
    def vertices(self) -> int:
        return len(self.tree)

    def extend(self, tried: int) -> Step:
        problem, rng, tree = self.problem, self.rng, self.tree
        n = problem.n_leaves
        limits = problem.robot.limits
        leaf = choose_leaf(tree, rng)
        q_rand = rng.uniform(limits.lower, limits.upper)
        parent = tree.nearest(leaf, q_rand)
        vertex = tree.vertices[parent]
        kind = choose_motion(self.weights, leaf, n, rng)
        direction = (q_rand - vertex.q) / max(np.linalg.norm(q_rand - vertex.q), 1e-12)
        speed = float(rng.uniform(0.2, 1.0)) if problem.scene.moving else 1.0
        if kind in (MotionKind.FORWARD, MotionKind.BACKWARD):
            forward = kind is MotionKind.FORWARD
            magnitude = float(rng.uniform(0.0, 1.0)) * problem.options.null_space_ratio * 3.0
            # A forward edge after a forward edge starts from the residual input that one ended with.
            goes_on = forward and (vertex.edge is None or vertex.edge.kind is MotionKind.FORWARD)
            w_start = vertex.w_end if goes_on else np.zeros(problem.robot.nq)
            steering = Steering(w_start, direction * magnitude, speed)
            result = first_order_edge(
                problem, self.kin, self.checker, vertex.q, vertex.t, leaf, 1 if forward else -1, steering
            )
        elif kind is MotionKind.SELF_MOTION:
            length = float(rng.uniform(*SELF_MOTION_LENGTH))
            result = self_motion_edge(
                problem, self.kin, self.checker, vertex.q, vertex.t, leaf, direction, length, speed
            )
        else:
            result = wait_edge(problem, self.checker, vertex.q, vertex.t, leaf, float(rng.uniform(*WAIT_DURATION)))
        if isinstance(result, Rejection):
            self.rejections[result.key] += 1
            self.frontier.record(tree, leaf, result)
            return REJECTED
        index = tree.add(Vertex(result.end.copy(), result.leaf_to, float(result.t[-1]), parent, result, result.w_end))
        if result.leaf_to < n - 1:
            return GROWN
        return Step(True, path_from_edges([v.edge for v in tree.branch(index)[1:]], problem.t_start))

    def solution(self, goals: Goals) -> tuple[PlannedPath, str]:
        return goals.best_solution()


def plan_kinematic(
    problem: Problem,
    rng: np.random.Generator,
    budget: Budget,
    *,
    seed: int = 0,
    progress: Progress | None = None,
) -> PlanResult:
    """Grow a TCMP tree from problem.q_start until it reaches the last leaf (the search, before any refinement)."""
    return grow(problem, rng, budget, KinematicSearch, method="kinematic", seed=seed, progress=progress)
