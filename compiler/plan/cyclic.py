"""C-TCMP: cyclic tasks. Two trees on the leaves of the last subproblem, joined by a feedback loop closure.

For a cyclic task the joints must come back to where the task started, so that the plan can be repeated. One
tree grows forwards from the subproblem's start; the other grows backwards from the task's start configuration
placed on the last leaf (the path ends where it begins). When a new vertex lands on a leaf where the other tree has
a vertex close by, a self-motion on that leaf drives the joints from one to the other with the feedback
q' = (I - J^+ J) (q_other - q) (Newton-corrected onto the leaf), checked like any other subpath. The solution is
the forward branch, the closure, and the backward branch reversed: it ends exactly at the start configuration.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .budget import Budget
from .checks import Rejection, SampleChecker
from .edges import Edge, MotionKind
from .motion import Steering, first_order_edge, loop_closure, self_motion_edge
from .problem import Problem
from .result import PlannedPath, PlanResult
from .search import GROWN, REJECTED, Frontier, Goals, Progress, Step, grow, joint_weights, path_from_edges
from .tcmp import SELF_MOTION_LENGTH
from .tree import Tree, Vertex

#: Weighted joint distance (fractions of the joint ranges, summed) under which two vertices on a leaf try to join.
CLOSURE_DISTANCE = 0.35
#: Probability of a self-motion (else a motion along the path, towards the other tree).
SELF_MOTION_PROBABILITY = 0.15

_OPPOSITE = {MotionKind.BACKWARD: MotionKind.FORWARD, MotionKind.FORWARD: MotionKind.BACKWARD}


def _reversed(edge: Edge) -> Edge:
    """The edge run backwards (a backward tree's edge, in the order the solution runs it)."""
    return replace(
        edge,
        kind=_OPPOSITE.get(edge.kind, edge.kind),
        leaf_from=edge.leaf_to,
        leaf_to=edge.leaf_from,
        s=edge.s[::-1].copy(),
        q=edge.q[::-1].copy(),
        t=edge.t[::-1].copy(),
        w_end=np.zeros_like(edge.w_end),
    )


class CyclicSearch:
    """Two trees on the leaves of a cyclic task's last subproblem: forwards from its start, backwards from the
    task's start configuration `q_home` on the last leaf; extended in turn until a loop closure joins them."""

    def __init__(
        self,
        problem: Problem,
        kin: Kinematics,
        checker: SampleChecker,
        rng: np.random.Generator,
        q_home: np.ndarray,
    ) -> None:
        self.problem, self.kin, self.checker, self.rng = problem, kin, checker, rng
        n, nq = problem.n_leaves, problem.robot.nq
        self.weights = joint_weights(problem)
        self.tree = Tree(Vertex(problem.q_start.copy(), 0, 0.0, -1, None, np.zeros(nq)), n, self.weights)
        home = Vertex(np.asarray(q_home, dtype=float).copy(), n - 1, 0.0, -1, None, np.zeros(nq))
        self.backward = Tree(home, n, self.weights)
        self.rejections: Counter = Counter()
        self.frontier = Frontier()
        self.closed_on = -1

    @property
    def vertices(self) -> int:
        return len(self.tree) + len(self.backward)

    def extend(self, tried: int) -> Step:
        fw, bw = self.tree, self.backward
        forward = tried % 2 == 1
        tree, other = (fw, bw) if forward else (bw, fw)
        frontier_leaf = tree.leaves_reached[-1] if forward else tree.leaves_reached[0]
        vertex, rejection = self._extend(tree, forward, frontier_leaf)
        if rejection is not None:
            self.rejections[rejection.key] += 1
            if forward:
                self.frontier.record(fw, vertex.leaf, rejection)
            return REJECTED
        if not other.by_leaf[vertex.leaf]:
            return GROWN
        mate = other.nearest(vertex.leaf, vertex.q)
        if float((np.abs(other.vertices[mate].q - vertex.q) * self.weights).sum()) > CLOSURE_DISTANCE:
            return GROWN
        a, b = (len(fw) - 1, mate) if forward else (mate, len(bw) - 1)
        closure = loop_closure(self.problem, self.kin, self.checker, fw.vertices[a].q, bw.vertices[b].q, vertex.leaf)
        if isinstance(closure, Rejection):
            self.rejections[closure.key] += 1
            return GROWN
        edges = [v.edge for v in fw.branch(a)[1:]]
        if len(closure.q) > 1:
            edges.append(closure)
        edges += [_reversed(v.edge) for v in reversed(bw.branch(b)[1:])]
        if not edges:
            return GROWN
        self.closed_on = vertex.leaf
        return Step(True, path_from_edges(edges, self.problem.t_start))

    def _extend(self, tree: Tree, forward: bool, frontier_leaf: int) -> tuple[Vertex, Rejection | None]:
        problem, kin, checker, rng = self.problem, self.kin, self.checker, self.rng
        n = problem.n_leaves
        reached = tree.leaves_reached
        leaf = frontier_leaf if rng.random() < 0.5 else reached[int(rng.integers(len(reached)))]
        lower, upper = problem.robot.limits.lower, problem.robot.limits.upper
        q_rand = rng.uniform(lower, upper)
        parent = tree.nearest(leaf, q_rand)
        vertex = tree.vertices[parent]
        direction = (q_rand - vertex.q) / max(np.linalg.norm(q_rand - vertex.q), 1e-12)
        blocked = (forward and leaf == n - 1) or (not forward and leaf == 0)
        if blocked or rng.random() < SELF_MOTION_PROBABILITY:
            length = float(rng.uniform(*SELF_MOTION_LENGTH))
            result = self_motion_edge(problem, kin, checker, vertex.q, vertex.t, leaf, direction, length)
        else:
            along = MotionKind.FORWARD if forward else MotionKind.BACKWARD
            same = vertex.edge is None or vertex.edge.kind is along
            w_start = vertex.w_end if same else np.zeros(len(vertex.q))
            magnitude = float(rng.uniform(0.0, 1.0)) * problem.options.null_space_ratio * 3.0
            steering = Steering(w_start, direction * magnitude)
            result = first_order_edge(problem, kin, checker, vertex.q, vertex.t, leaf, 1 if forward else -1, steering)
        if isinstance(result, Rejection):
            return vertex, result
        child = Vertex(result.end.copy(), result.leaf_to, float(result.t[-1]), parent, result, result.w_end)
        tree.add(child)
        return child, None

    def solution(self, goals: Goals) -> tuple[PlannedPath, str]:
        n = self.problem.n_leaves
        return goals.paths[0], f"exact solution, closed on leaf {self.closed_on + 1} of {n}"


def plan_cyclic(
    problem: Problem,
    q_home: np.ndarray,
    rng: np.random.Generator,
    budget: Budget,
    *,
    seed: int = 0,
    progress: Progress | None = None,
) -> PlanResult:
    """Plan the last subproblem of a cyclic task so that it ends exactly at `q_home` (the task's start)."""

    def make_search(problem: Problem, kin: Kinematics, checker: SampleChecker, rng: np.random.Generator):
        return CyclicSearch(problem, kin, checker, rng, q_home)

    # The first closure found is the solution: the two trees meet where they meet.
    first = Goals(extra=0.0, min_extra=0)
    return grow(problem, rng, budget, make_search, method="kinematic", seed=seed, goals=first, progress=progress)
