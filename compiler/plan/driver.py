"""The plan stage: every subproblem of a task, in order, each starting where the previous one stopped.

plan = search then refine: each subproblem is searched by the planner of its method (`registry`) and its path
refined (`refine`) before the next one starts from where it ends; then the paths are refined across subproblems.
The stage is `plan(cell, options) -> TaskPlan`; `plan_task` is the same with the options as keywords.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from tcmpc.model.workcell import Workcell, start_configuration
from tcmpc.task import model as tm

from .budget import Budget, Deadline
from .problem import Problem, build_problem
from .refine import refine, refine_across
from .registry import METHODS, PlanRequest, cannot_close_cycle, default_method, planner, subproblem_planner
from .rest_blocked import rest_blocked_note
from .result import PlanResult
from .search import Progress
from .stops import AddedStop, added_stops

__all__ = ["METHODS", "PlanOptions", "TaskPlan", "TaskProgress", "plan", "plan_options", "plan_task"]

#: progress(leaf, leaves, vertices, elapsed [s], subproblem, subproblems), called now and then while planning.
TaskProgress = Callable[[int, int, int, float, int, int], None]


@dataclass(frozen=True)
class TaskPlan:
    """The planning results of a task's subproblems (stops at the first that failed), and the rests the plan adds
    to those the task asks for, each with what keeps it (`stops`, of the subproblems planned)."""

    method: str
    seed: int
    q_start: np.ndarray
    results: tuple[PlanResult, ...]
    planning_time: float
    stops: tuple[AddedStop, ...] = ()

    @property
    def ok(self) -> bool:
        return bool(self.results) and all(r.ok for r in self.results)

    @property
    def failed(self) -> PlanResult | None:
        return next((r for r in self.results if not r.ok), None)

    @property
    def vertices(self) -> int:
        return sum(r.vertices for r in self.results)

    @property
    def closure(self) -> float | None:
        """|q(T) - q(0)| [rad] of a complete plan: what a cyclic task must bring to zero."""
        if not self.ok:
            return None
        return float(np.linalg.norm(self.results[-1].path.q[-1] - self.q_start))


@dataclass(frozen=True)
class PlanOptions:
    """What the plan stage is asked for: the planner method, the seed of its one generator, the task's planner
    options (with any override; `planner.time_limit` [s] is for the whole task) and a progress callback."""

    method: str
    seed: int
    planner: tm.PlannerOptions
    progress: TaskProgress | None = None


def plan_options(
    cell: Workcell,
    seed: int | None = None,
    *,
    method: str | None = None,
    time_limit: float | None = None,
    progress: TaskProgress | None = None,
) -> PlanOptions:
    """The task's planner settings with the given overrides."""
    task = cell.task
    options = task.planner if time_limit is None else replace(task.planner, time_limit=time_limit)
    return PlanOptions(method or default_method(cell), task.planner.seed if seed is None else seed, options, progress)


def plan(cell: Workcell, options: PlanOptions) -> TaskPlan:
    """Plan every subproblem of the workcell's task with one generator seeded by options.seed.

    Raises:
        UnknownPlanner: options.method is not a planner method.
        NoStartConfiguration: q_init is left out and no start configuration was found.
    """
    planner(options.method)  # an unknown method fails before any planning
    started = time.perf_counter()
    limit = options.planner.time_limit
    rng = np.random.default_rng(options.seed)
    q = start_configuration(cell, rng)
    q_start = q.copy()
    t = 0.0
    results: list[PlanResult] = []
    problems: list[Problem] = []
    count = len(cell.subproblems)
    for sub in cell.subproblems:
        remaining = limit - (time.perf_counter() - started)
        if options.progress is not None:
            options.progress(0, options.planner.samples, 0, 0.0, sub.index, count)
        problem = build_problem(cell, sub, q, t, options.planner)
        closes_cycle = cell.task.task.cyclic and sub is cell.subproblems[-1]
        chosen = subproblem_planner(options.method, closes_cycle)
        if chosen is None:
            result = cannot_close_cycle(options.method, options.seed)
        else:
            deadline = Deadline.after(max(remaining, 1e-3))
            request = PlanRequest(
                problem,
                Budget(deadline, options.planner.max_iterations),
                options.seed,
                q_start,
                _subproblem_progress(options.progress, sub.index, count),
            )
            q_end = q_start if closes_cycle else None
            result = refine(problem, chosen.search(request, rng), chosen.refinements, deadline, q_end)
        note = rest_blocked_note(cell, sub, result)
        if note is not None:
            result = replace(result, message=f"{result.message}; {note}")
        results.append(result)
        problems.append(problem)
        if not result.ok:
            break
        q, t = result.path.q[-1], float(result.path.t[-1])
    if not cell.task.task.cyclic:
        refinements = planner(options.method).refinements
        results = refine_across(problems, results, refinements, Deadline(started + limit, limit))
    stops = _added_stops(problems, results)
    return TaskPlan(options.method, options.seed, q_start, tuple(results), time.perf_counter() - started, stops)


def _added_stops(problems: list[Problem], results: list[PlanResult]) -> tuple[AddedStop, ...]:
    out: list[AddedStop] = []
    for k, (problem, result) in enumerate(zip(problems, results)):
        if result.path is None:
            break
        out += added_stops(result.path, k, problem.segment, problem.grid, result.blocked, problem.scene.moving)
    return tuple(out)


def _subproblem_progress(progress: TaskProgress | None, index: int, count: int) -> Progress | None:
    if progress is None:
        return None

    def report(leaf: int, leaves: int, vertices: int, elapsed: float) -> None:
        progress(leaf, leaves, vertices, elapsed, index, count)

    return report


def plan_task(
    cell: Workcell,
    seed: int | None = None,
    *,
    method: str | None = None,
    time_limit: float | None = None,
    progress: TaskProgress | None = None,
) -> TaskPlan:
    """`plan` with the options given as keywords: `seed`, `method` and `time_limit` [s] override the task's planner
    settings (the time limit is for the whole task)."""
    return plan(cell, plan_options(cell, seed, method=method, time_limit=time_limit, progress=progress))
