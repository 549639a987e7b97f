"""C-TCMP: cyclic tasks. Two trees on the leaves of the last subproblem, joined by a feedback loop closure.

For a cyclic task the joints must come back to where the task started, so that the plan can be repeated. One
tree grows forwards from the subproblem's start; the other grows backwards from the task's start configuration
placed on the last leaf (the path ends where it begins). When a new vertex lands on a leaf where the other tree has
a vertex close by, a self-motion on that leaf drives the joints from one to the other with the feedback
q' = (I - J^+ J) (q_other - q) (Newton-corrected onto the leaf), checked like any other subpath. The solution is
the forward branch, the closure, and the backward branch reversed: it ends exactly at the start configuration.
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .checks import Rejection, SampleChecker
from .motion import Edge, first_order_edge, loop_closure, self_motion_edge
from .problem import Problem
from .result import PlanResult, PlanStatus
from .tcmp import SELF_MOTION_LENGTH, Frontier, failure, joint_weights, path_from_edges, preflight
from .tree import Tree, Vertex

#: Weighted joint distance (fractions of the joint ranges, summed) under which two vertices on a leaf try to join.
CLOSURE_DISTANCE = 0.35


def _reversed(edge: Edge) -> Edge:
    kind = {"backward": "forward", "forward": "backward"}.get(edge.kind, edge.kind)
    return Edge(
        kind,
        edge.leaf_to,
        edge.leaf_from,
        edge.s[::-1].copy(),
        edge.q[::-1].copy(),
        edge.t[::-1].copy(),
        np.zeros_like(edge.w_end),
    )


def _extend(
    problem, kin, checker, tree: Tree, forward: bool, rng, frontier_leaf: int
) -> tuple[Vertex, Rejection | None]:
    n = problem.n_leaves
    reached = tree.leaves_reached
    leaf = frontier_leaf if rng.random() < 0.5 else reached[int(rng.integers(len(reached)))]
    lower, upper = problem.robot.limits.lower, problem.robot.limits.upper
    q_rand = rng.uniform(lower, upper)
    parent = tree.nearest(leaf, q_rand)
    vertex = tree.vertices[parent]
    direction = (q_rand - vertex.q) / max(np.linalg.norm(q_rand - vertex.q), 1e-12)
    step = 1 if forward else -1
    blocked = (forward and leaf == n - 1) or (not forward and leaf == 0)
    if blocked or rng.random() < 0.15:
        result = self_motion_edge(
            problem, kin, checker, vertex.q, vertex.t, leaf, direction, float(rng.uniform(*SELF_MOTION_LENGTH))
        )
    else:
        same = vertex.edge is None or vertex.edge.kind == ("forward" if forward else "backward")
        w_start = vertex.w_end if same else np.zeros(len(vertex.q))
        magnitude = float(rng.uniform(0.0, 1.0)) * problem.options.null_space_ratio * 3.0
        result = first_order_edge(problem, kin, checker, vertex.q, vertex.t, leaf, step, w_start, direction * magnitude)
    if isinstance(result, Rejection):
        return vertex, result
    child = Vertex(result.end.copy(), result.leaf_to, float(result.t[-1]), parent, result, result.w_end)
    tree.add(child)
    return child, None


def plan_cyclic(
    problem: Problem, q_home: np.ndarray, rng: np.random.Generator, *, seed: int = 0, progress=None
) -> PlanResult:
    """Plan the last subproblem of a cyclic task so that it ends exactly at `q_home` (the task's start)."""
    started = time.perf_counter()
    options = problem.options
    kin = Kinematics(problem.robot)
    checker = SampleChecker(problem)
    early = preflight(problem, kin, checker, rng, "kinematic", seed, started)
    if early is not None:
        return early
    n = problem.n_leaves
    nq = problem.robot.nq
    weights = joint_weights(problem)
    fw = Tree(Vertex(problem.q_start.copy(), 0, 0.0, -1, None, np.zeros(nq)), n, weights)
    bw = Tree(Vertex(np.asarray(q_home, dtype=float).copy(), n - 1, 0.0, -1, None, np.zeros(nq)), n, weights)
    rejections: Counter = Counter()
    frontier = Frontier()
    for tried in range(1, options.max_iterations + 1):
        if time.perf_counter() - started > options.time_limit:
            return failure(problem, PlanStatus.TIMEOUT, fw, tried - 1, started, rejections, seed, "kinematic", frontier)
        forward = tried % 2 == 1
        tree, other = (fw, bw) if forward else (bw, fw)
        frontier_leaf = tree.leaves_reached[-1] if forward else tree.leaves_reached[0]
        vertex, rejection = _extend(problem, kin, checker, tree, forward, rng, frontier_leaf)
        if rejection is not None:
            rejections[rejection.key] += 1
            if forward:
                frontier.record(fw, vertex.leaf, rejection)
            continue
        if progress is not None and tried % 50 == 0:
            progress(fw.leaves_reached[-1], n, len(fw) + len(bw), time.perf_counter() - started)
        if not other.by_leaf[vertex.leaf]:
            continue
        mate = other.nearest(vertex.leaf, vertex.q)
        if float((np.abs(other.vertices[mate].q - vertex.q) * weights).sum()) > CLOSURE_DISTANCE:
            continue
        a, b = (len(fw) - 1, mate) if forward else (mate, len(bw) - 1)
        closure = loop_closure(problem, kin, checker, fw.vertices[a].q, bw.vertices[b].q, vertex.leaf)
        if isinstance(closure, Rejection):
            rejections[closure.key] += 1
            continue
        edges = [v.edge for v in fw.branch(a)[1:]]
        if len(closure.q) > 1:
            edges.append(closure)
        edges += [_reversed(v.edge) for v in reversed(bw.branch(b)[1:])]
        if not edges:
            continue
        path = path_from_edges(edges, problem.t_start)
        return PlanResult(
            PlanStatus.EXACT,
            "kinematic",
            seed,
            path,
            len(fw) + len(bw),
            tried,
            n,
            n - 1,
            time.perf_counter() - started,
            rejections,
            f"exact solution, closed on leaf {vertex.leaf + 1} of {n}",
        )
    return failure(
        problem, PlanStatus.EXHAUSTED, fw, options.max_iterations, started, rejections, seed, "kinematic", frontier
    )
