"""The loop every tree planner shares: start-up checks, the budget, the goal, and the report of a failure.

A tree planner (kinematic, dynamic, cyclic) supplies a `TreeSearch`: one extension at a time, and what it has
grown. `grow` runs it: it checks the start (and, with a generator, that the task's forces can be held at all),
then extends until a solution is good enough (`Goals`), the extensions run out, or the deadline passes (between
extensions, or inside one: `TimeLimitReached`). A failure names where the tree stopped and why the extensions from
there fail.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .budget import Budget, TimeLimitReached
from .checks import Rejection, SampleChecker
from .edges import Edge
from .feasibility import check_holding
from .problem import Problem
from .result import PlannedPath, PlanResult, PlanStatus, describe_rejections
from .separation import path_separation, separation_cost
from .tree import Tree

#: Probability of extending from the furthest leaf reached (else a leaf drawn uniformly among those reached).
FRONTIER_BIAS = 0.5
#: After the first solution the tree keeps growing for this fraction of the extensions that took (at least
#: QUALITY_MIN_EXTRA more), and the branch with the fewest stops (then the shortest) is returned: every stop costs
#: the time law a braking and a start.
QUALITY_EXTRA = 0.5
QUALITY_MIN_EXTRA = 50
#: Progress is reported every this many extensions.
PROGRESS_EVERY = 50

#: progress(furthest leaf, leaves, vertices, elapsed [s])
Progress = Callable[[int, int, int, float], None]


class Goals:
    """The solutions found so far and when to stop looking for better ones.

    After the first solution, found at extension k, the search goes on until extension k + max(min_extra,
    extra * k); with extra = min_extra = 0 it stops at the first.
    """

    def __init__(
        self,
        extra: float = QUALITY_EXTRA,
        min_extra: int = QUALITY_MIN_EXTRA,
        separation: Callable[[PlannedPath], dict[str, float]] | None = None,
    ) -> None:
        """`separation` gives a path's distance from each person [m] (`tcmpc.plan.separation`); None: no people."""
        self.paths: list[PlannedPath] = []
        self.deadline: int | None = None
        self.extra = extra
        self.min_extra = min_extra
        self.separation = separation

    def add(self, path: PlannedPath, tried: int) -> None:
        self.paths.append(path)
        if self.deadline is None:
            self.deadline = tried + max(self.min_extra, int(self.extra * tried))

    def done(self, tried: int) -> bool:
        return self.deadline is not None and tried >= self.deadline

    def best(self) -> PlannedPath:
        """The path with the fewest rest points, then the lowest cost: the shortest in joint space, less the
        separation from the people it keeps (`separation_cost`)."""

        def score(path: PlannedPath) -> tuple[int, float]:
            length = float(np.linalg.norm(np.diff(path.q, axis=0), axis=1).sum())
            people = separation_cost(self.separation(path)) if self.separation is not None else 0.0
            return int(path.rest.sum()), length + people

        return min(self.paths, key=score)

    def best_solution(self) -> tuple[PlannedPath, str]:
        """The best path and the message that says how many it was chosen from."""
        return self.best(), f"exact solution (best of {len(self.paths)})"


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


@dataclass(frozen=True)
class Step:
    """What one extension did: whether the tree grew, and the branch's path when it reached the goal."""

    grown: bool
    goal: PlannedPath | None = None


REJECTED = Step(False)
GROWN = Step(True)


class TreeSearch(Protocol):
    """A tree planner while it grows, as `grow` drives it."""

    #: The tree a failure is reported on (where it stopped).
    tree: Tree
    rejections: Counter
    frontier: Frontier

    @property
    def vertices(self) -> int:
        """Vertices grown so far (every tree of the search)."""
        ...

    def extend(self, tried: int) -> Step:
        """Extension number `tried` (from 1)."""
        ...

    def solution(self, goals: Goals) -> tuple[PlannedPath, str]:
        """The path to return from the goals found, and its message."""
        ...


#: Makes a planner's search once the start-up checks have passed.
SearchFactory = Callable[[Problem, Kinematics, SampleChecker, np.random.Generator], TreeSearch]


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
        return _early(
            problem,
            PlanStatus.INVALID_START,
            method,
            seed,
            started,
            Counter({rejection.key: 1}),
            f"invalid start: {rejection.cause} {rejection.subject} {rejection.detail}".strip(),
        )
    blocked = check_holding(problem, rng) if rng is not None else None
    if blocked is not None:
        return _early(
            problem,
            PlanStatus.INFEASIBLE,
            method,
            seed,
            started,
            Counter({("holding torque", blocked.joint, blocked.segment): 1}),
            blocked.message,
        )
    return None


def _early(
    problem: Problem, status: PlanStatus, method: str, seed: int, started: float, rejections: Counter, message: str
) -> PlanResult:
    elapsed = time.perf_counter() - started
    return PlanResult(status, method, seed, None, 0, 0, problem.n_leaves, 0, elapsed, rejections, message)


def choose_leaf(tree: Tree, rng: np.random.Generator) -> int:
    reached = tree.leaves_reached
    if rng.random() < FRONTIER_BIAS:
        return reached[-1]
    return reached[int(rng.integers(len(reached)))]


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
        if last or edges[k + 1].kind is not edge.kind or edge.kind.on_one_leaf:
            flags[-1] = True
        rest.append(flags)
    t_all = np.concatenate(t)
    return PlannedPath(np.concatenate(s), np.concatenate(q), t_all - t_all[0] + t_start, np.concatenate(rest))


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
    """The report of a search that ended without a solution: how far the tree got and what blocks it there."""
    furthest = tree.leaves_reached[-1]
    n = problem.n_leaves
    s = problem.leaves[furthest]
    blocking = frontier.rejections if frontier is not None and frontier.rejections else rejections
    message = (
        f"{status.value}: the tree reached leaf {furthest + 1} of {n} (s = {s:.4f} m) after {tried} extensions "
        f"({len(tree)} vertices); extensions from there fail for: {describe_rejections(blocking)}"
    )
    elapsed = time.perf_counter() - started
    return PlanResult(status, method, seed, None, len(tree), tried, n, furthest, elapsed, blocking, message)


def grow(
    problem: Problem,
    rng: np.random.Generator,
    budget: Budget,
    make_search: SearchFactory,
    *,
    method: str,
    seed: int,
    goals: Goals | None = None,
    progress: Progress | None = None,
) -> PlanResult:
    """Run a tree planner on one subproblem within its budget: its solution, or the report of its failure."""
    started = time.perf_counter()
    kin = Kinematics(problem.robot)
    checker = SampleChecker(problem, budget.deadline)
    early = preflight(problem, kin, checker, rng, method, seed, started)
    if early is not None:
        return early
    search = make_search(problem, kin, checker, rng)
    goals = Goals(separation=_separation_of(problem)) if goals is None else goals
    tried = 0
    for tried in range(1, budget.max_iterations + 1):
        if goals.done(tried):
            break
        # A deadline that passes while better branches are still being looked for fails the search too: returning
        # the best branch so far would make the plan depend on the machine's speed, and a build must not.
        if budget.deadline.passed():
            return _timeout(problem, search, tried - 1, started, seed, method, found=len(goals.paths))
        try:
            step = search.extend(tried)
        except TimeLimitReached:
            return _timeout(problem, search, tried - 1, started, seed, method, found=len(goals.paths))
        if step.grown and progress is not None and tried % PROGRESS_EVERY == 0:
            progress(search.tree.leaves_reached[-1], problem.n_leaves, search.vertices, time.perf_counter() - started)
        if step.goal is not None:
            goals.add(step.goal, tried)
            if goals.done(tried):
                break
    if not goals.paths:
        return failure(
            problem, PlanStatus.EXHAUSTED, search.tree, tried, started, search.rejections, seed, method, search.frontier
        )
    path, message = search.solution(goals)
    n = problem.n_leaves
    separation = path_separation(problem, path)
    if separation:
        message += "; " + ", ".join(f"{name} {d:.3f} m away at the closest" for name, d in separation.items())
    return PlanResult(
        PlanStatus.EXACT,
        method,
        seed,
        path,
        search.vertices,
        tried,
        n,
        n - 1,
        time.perf_counter() - started,
        search.rejections,
        message,
        # The state-time planner's paths carry their own timing (s-dot, q-dot, torques).
        state_time=path if path.sdot is not None else None,
        separation=separation,
    )


def _separation_of(problem: Problem) -> Callable[[PlannedPath], dict[str, float]] | None:
    """The separation of a path from the people of the problem's scene, None without people."""
    if not problem.scene.people:
        return None
    return lambda path: path_separation(problem, path)


def _timeout(
    problem: Problem, search: TreeSearch, tried: int, started: float, seed: int, method: str, *, found: int = 0
) -> PlanResult:
    result = failure(
        problem, PlanStatus.TIMEOUT, search.tree, tried, started, search.rejections, seed, method, search.frontier
    )
    if not found:
        return result
    return replace(
        result,
        message=f"{result.message}; the time limit passed after {found} branch(es) had been found, while better "
        "ones were still being looked for (the plan would depend on the machine's speed): raise planner.time_limit",
    )
