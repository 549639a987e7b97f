"""TCMP: the first-order task-constrained planner (an RRT over the leaves of C_task), with moving obstacles.

From a vertex, chosen on a leaf drawn with a bias to the frontier and as the nearest to a random configuration,
the tree is extended by a forward, backward or self-motion whose residual input points towards that random
configuration (so the tree spreads over the null space as an RRT spreads over C). With moving obstacles
(TCMP_MO) each vertex carries its time, each extension moves at a random fraction of the joint velocity limits,
and waiting is one more kind of extension; collisions are checked against O(t).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .checks import Rejection, SampleChecker
from .feasibility import check_holding
from .motion import Edge, first_order_edge, self_motion_edge, wait_edge
from .problem import Problem
from .relax import relax
from .result import PlannedPath, PlanResult, PlanStatus, describe_rejections
from .shortcut import shortcut
from .tree import Tree, Vertex

#: Probability of extending from the furthest leaf reached (else a leaf drawn uniformly among those reached).
FRONTIER_BIAS = 0.5
#: Probabilities of a forward, backward and self-motion (static scenes).
MOTION_WEIGHTS = {"forward": 0.75, "backward": 0.1, "self": 0.15}
#: With moving obstacles: waiting is possible too.
MOTION_WEIGHTS_MOVING = {"forward": 0.55, "backward": 0.15, "self": 0.1, "wait": 0.2}
#: Range of a self-motion's length [rad] and of a wait [s].
SELF_MOTION_LENGTH = (0.05, 0.4)
WAIT_DURATION = (0.05, 1.0)

#: After the first solution the tree keeps growing for this fraction of the extensions that took (at least
#: QUALITY_MIN_EXTRA more), and the branch with the fewest stops (then the shortest) is returned: every stop costs
#: the time law a braking and a start.
QUALITY_EXTRA = 0.5
QUALITY_MIN_EXTRA = 50

Progress = Callable[[int, int, int, float], None]


class Goals:
    """The solutions found so far and when to stop looking for better ones."""

    def __init__(self) -> None:
        self.paths: list[PlannedPath] = []
        self.deadline: int | None = None

    def add(self, path: PlannedPath, tried: int) -> None:
        self.paths.append(path)
        if self.deadline is None:
            self.deadline = tried + max(QUALITY_MIN_EXTRA, int(QUALITY_EXTRA * tried))

    def done(self, tried: int) -> bool:
        return self.deadline is not None and tried >= self.deadline

    def best(self) -> PlannedPath:
        """The path with the fewest rest points, then the shortest in joint space."""

        def score(path: PlannedPath) -> tuple[int, float]:
            return int(path.rest.sum()), float(np.linalg.norm(np.diff(path.q, axis=0), axis=1).sum())

        return min(self.paths, key=score)


def check_start(problem: Problem, kin: Kinematics, checker: SampleChecker) -> Rejection | None:
    """The start configuration: inside the limits, regular, collision-free, its holding torque within limits."""
    q, g0 = problem.q_start, 0
    segment, s = int(problem.segment[0]), float(problem.grid[0])
    tip, J = kin.tip_jacobian(q)
    if np.linalg.norm(tip - problem.y[0]) > 1e-6:
        return Rejection("start off the path", f"{np.linalg.norm(tip - problem.y[0]) * 1000:.2f} mm", segment, s)
    if kin.singular(kin.pseudoinverse(J)[1]):
        return Rejection("singularity", "", segment, s)
    rejection = checker.configuration(q, segment, problem.t_start, s)
    if rejection is not None:
        return rejection
    return checker.holding_torque(kin.holding_torques(q, problem.force[g0]), problem.torque_limit[g0], segment, s)


def preflight(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    rng: np.random.Generator | None,
    method: str,
    seed: int,
    started: float,
) -> PlanResult | None:
    """The result to return before growing a tree: an invalid start, or a force no posture can hold (None: go on).

    Without `rng` only the start is checked.
    """
    rejection = check_start(problem, kin, checker)
    if rejection is not None:
        return PlanResult(
            PlanStatus.INVALID_START,
            method,
            seed,
            None,
            0,
            0,
            problem.n_leaves,
            0,
            time.perf_counter() - started,
            Counter({rejection.key: 1}),
            f"invalid start: {rejection.cause} {rejection.subject} {rejection.detail}".strip(),
        )
    blocked = check_holding(problem, rng) if rng is not None else None
    if blocked is not None:
        return PlanResult(
            PlanStatus.INFEASIBLE,
            method,
            seed,
            None,
            0,
            0,
            problem.n_leaves,
            0,
            time.perf_counter() - started,
            Counter({("holding torque", blocked.joint, blocked.segment): 1}),
            blocked.message,
        )
    return None


def choose_leaf(tree: Tree, rng: np.random.Generator) -> int:
    reached = tree.leaves_reached
    if rng.random() < FRONTIER_BIAS:
        return reached[-1]
    return reached[int(rng.integers(len(reached)))]


def choose_motion(weights: dict[str, float], leaf: int, n_leaves: int, rng: np.random.Generator) -> str:
    kinds = [
        k for k in weights if not (k == "backward" and leaf == 0) and not (k == "forward" and leaf == n_leaves - 1)
    ]
    p = np.array([weights[k] for k in kinds])
    return kinds[int(rng.choice(len(kinds), p=p / p.sum()))]


def joint_weights(problem: Problem) -> np.ndarray:
    """Weights of the joint distance: 1 / joint range, so each joint counts by the fraction of its range."""
    limits = problem.robot.limits
    return 1.0 / (limits.upper - limits.lower)


def path_from_edges(edges: list[Edge], t_start: float) -> PlannedPath:
    """Concatenate edges into one dense path; rest at the ends and wherever the kind of motion changes."""
    s, q, t, rest = [edges[0].s[:1]], [edges[0].q[:1]], [edges[0].t[:1]], [np.array([True])]
    for k, edge in enumerate(edges):
        s.append(edge.s[1:])
        q.append(edge.q[1:])
        t.append(edge.t[1:])
        flags = np.zeros(len(edge.s) - 1, dtype=bool)
        last = k == len(edges) - 1
        if last or edges[k + 1].kind != edge.kind or edge.kind in ("self", "wait", "closure"):
            flags[-1] = True
        rest.append(flags)
    t_all = np.concatenate(t)
    return PlannedPath(np.concatenate(s), np.concatenate(q), t_all - t_all[0] + t_start, np.concatenate(rest))


class Frontier:
    """Why extensions from the furthest leaf reached fail: the cause that blocks the tree."""

    def __init__(self) -> None:
        self.leaf = 0
        self.rejections: Counter = Counter()

    def record(self, tree: Tree, leaf: int, rejection: Rejection) -> None:
        furthest = tree.leaves_reached[-1]
        if furthest != self.leaf:
            self.leaf, self.rejections = furthest, Counter()
        if leaf == furthest:
            self.rejections[rejection.key] += 1


def failure(
    problem: Problem,
    status: PlanStatus,
    tree: Tree,
    tried: int,
    started: float,
    rejections: Counter,
    seed: int,
    method: str,
    frontier: Frontier | None = None,
) -> PlanResult:
    furthest = tree.leaves_reached[-1] if tree is not None else 0
    n = problem.n_leaves
    s = problem.leaves[furthest]
    blocking = frontier.rejections if frontier is not None and frontier.rejections else rejections
    message = (
        f"{status.value}: the tree reached leaf {furthest + 1} of {n} (s = {s:.4f} m) after {tried} extensions "
        f"({len(tree) if tree else 0} vertices); extensions from there fail for: {describe_rejections(blocking)}"
    )
    return PlanResult(
        status,
        method,
        seed,
        None,
        len(tree) if tree else 0,
        tried,
        n,
        furthest,
        time.perf_counter() - started,
        blocking if frontier is not None and frontier.rejections else rejections,
        message,
    )


def plan_kinematic(
    problem: Problem, rng: np.random.Generator, *, seed: int = 0, progress: Progress | None = None
) -> PlanResult:
    """Grow a TCMP tree from problem.q_start until it reaches the last leaf."""
    started = time.perf_counter()
    options = problem.options
    kin = Kinematics(problem.robot)
    checker = SampleChecker(problem)
    early = preflight(problem, kin, checker, rng, "kinematic", seed, started)
    if early is not None:
        return early
    n = problem.n_leaves
    nq = problem.robot.nq
    root = Vertex(problem.q_start.copy(), 0, problem.t_start, -1, None, np.zeros(nq))
    tree = Tree(root, n, joint_weights(problem))
    weights = MOTION_WEIGHTS_MOVING if problem.scene.moving else MOTION_WEIGHTS
    lower, upper = problem.robot.limits.lower, problem.robot.limits.upper
    rejections: Counter = Counter()
    frontier = Frontier()
    goals = Goals()
    for tried in range(1, options.max_iterations + 1):
        if goals.done(tried) or (goals.paths and time.perf_counter() - started > options.time_limit):
            break
        if time.perf_counter() - started > options.time_limit:
            return failure(
                problem, PlanStatus.TIMEOUT, tree, tried - 1, started, rejections, seed, "kinematic", frontier
            )
        leaf = choose_leaf(tree, rng)
        q_rand = rng.uniform(lower, upper)
        parent = tree.nearest(leaf, q_rand)
        vertex = tree.vertices[parent]
        kind = choose_motion(weights, leaf, n, rng)
        direction = (q_rand - vertex.q) / max(np.linalg.norm(q_rand - vertex.q), 1e-12)
        speed = float(rng.uniform(0.2, 1.0)) if problem.scene.moving else 1.0
        if kind in ("forward", "backward"):
            step = 1 if kind == "forward" else -1
            magnitude = float(rng.uniform(0.0, 1.0)) * options.null_space_ratio * 3.0
            w_start = (
                vertex.w_end
                if kind == "forward" and (vertex.edge is None or vertex.edge.kind == "forward")
                else np.zeros(nq)
            )
            result = first_order_edge(
                problem, kin, checker, vertex.q, vertex.t, leaf, step, w_start, direction * magnitude, speed
            )
        elif kind == "self":
            length = float(rng.uniform(*SELF_MOTION_LENGTH))
            result = self_motion_edge(problem, kin, checker, vertex.q, vertex.t, leaf, direction, length, speed)
        else:
            result = wait_edge(problem, checker, vertex.q, vertex.t, leaf, float(rng.uniform(*WAIT_DURATION)))
        if isinstance(result, Rejection):
            rejections[result.key] += 1
            frontier.record(tree, leaf, result)
            continue
        index = tree.add(Vertex(result.end.copy(), result.leaf_to, float(result.t[-1]), parent, result, result.w_end))
        if progress is not None and tried % 50 == 0:
            progress(tree.leaves_reached[-1], n, len(tree), time.perf_counter() - started)
        if result.leaf_to == n - 1:
            goals.add(path_from_edges([v.edge for v in tree.branch(index)[1:]], problem.t_start), tried)
    if goals.paths:
        best = goals.best()
        if not problem.scene.moving:  # with moving obstacles the stops may be waits, and the timing matters
            best = relax(problem, kin, checker, shortcut(problem, kin, checker, best))
        return PlanResult(
            PlanStatus.EXACT,
            "kinematic",
            seed,
            best,
            len(tree),
            tried,
            n,
            n - 1,
            time.perf_counter() - started,
            rejections,
            f"exact solution (best of {len(goals.paths)})",
        )
    return failure(
        problem, PlanStatus.EXHAUSTED, tree, options.max_iterations, started, rejections, seed, "kinematic", frontier
    )
