"""The plan stage: every subproblem of a task, in order, each starting where the previous one stopped."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from tcmpc.model.kinematics import Kinematics
from tcmpc.model.workcell import Workcell, start_configuration

from .checks import SampleChecker
from .cyclic import plan_cyclic
from .dynamic import plan_dynamic
from .naive import plan_naive
from .problem import Problem, build_problem
from .relax import relax
from .result import PlanResult, PlanStatus
from .shortcut import across_subproblems
from .tcmp import Progress, plan_kinematic

METHODS = ("kinematic", "dynamic", "naive")


@dataclass(frozen=True)
class TaskPlan:
    """The planning results of a task's subproblems (stops at the first that failed)."""

    method: str
    seed: int
    q_start: np.ndarray
    results: tuple[PlanResult, ...]
    planning_time: float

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


def plan_task(
    cell: Workcell,
    seed: int | None = None,
    *,
    method: str | None = None,
    time_limit: float | None = None,
    progress: Progress | None = None,
) -> TaskPlan:
    """Plan every subproblem of the workcell's task with one seeded generator.

    `seed`, `method` and `time_limit` override the task's planner settings; the time limit is for the whole task.
    `progress(leaf, leaves, vertices, elapsed, subproblem, subproblems)` is called now and then while planning.
    """
    task = cell.task
    seed = task.planner.seed if seed is None else seed
    method = method or cell.method
    options = task.planner if time_limit is None else replace(task.planner, time_limit=time_limit)
    rng = np.random.default_rng(seed)
    started = time.perf_counter()
    q = start_configuration(cell, rng)
    q_start = q.copy()
    t = 0.0
    results = []
    problems = []
    for sub in cell.subproblems:
        remaining = options.time_limit - (time.perf_counter() - started)
        if progress is not None:
            progress(0, task.planner.samples, 0, 0.0, sub.index, len(cell.subproblems))
        problem = build_problem(
            task,
            cell.robot,
            cell.scene,
            cell.world,
            cell.path,
            cell.forces,
            sub,
            q,
            t,
            replace(options, time_limit=max(remaining, 1e-3)),
        )
        report = (
            None
            if progress is None
            else (
                lambda leaf, leaves, vertices, elapsed, k=sub.index: progress(
                    leaf, leaves, vertices, elapsed, k, len(cell.subproblems)
                )
            )
        )
        cyclic_end = task.task.cyclic and sub is cell.subproblems[-1]
        if cyclic_end and method == "kinematic":
            result = plan_cyclic(problem, q_start, rng, seed=seed, progress=report)
        elif cyclic_end and method == "dynamic":
            result = PlanResult(
                PlanStatus.INFEASIBLE,
                method,
                seed,
                None,
                0,
                0,
                0,
                0,
                0.0,
                message=(
                    "cyclic tasks are planned by the first-order planner and its loop closure: set planner.method: "
                    "kinematic (the time law then respects the torque limits)"
                ),
            )
        elif method == "kinematic":
            result = plan_kinematic(problem, rng, seed=seed, progress=report)
        elif method == "dynamic":
            result = plan_dynamic(problem, rng, seed=seed, progress=report)
        elif method == "naive":
            result = plan_naive(problem, seed=seed)
        else:
            raise ValueError(f"unknown planner method {method!r} (one of {', '.join(METHODS)})")
        results.append(result)
        problems.append(problem)
        if not result.ok:
            break
        q, t = result.path.q[-1], float(result.path.t[-1])
    if (
        method in ("kinematic", "dynamic")
        and not cell.scene.moving
        and not task.task.cyclic
        and all(r.ok for r in results)
    ):
        results = _reconfigured_on_the_way(problems, results, method)
    return TaskPlan(method, seed, q_start, tuple(results), time.perf_counter() - started)


def _reconfigured_on_the_way(problems: list[Problem], results: list[PlanResult], method: str) -> list[PlanResult]:
    """The results with every self-motion that starts a subproblem made on the way there, where that gets through
    (`shortcut.across_subproblems`; static scenes, where the time law re-times the paths anyway)."""
    kins = [Kinematics(p.robot) for p in problems]
    checkers = [SampleChecker(p) for p in problems]
    paths = across_subproblems(problems, kins, checkers, [r.path for r in results])
    if paths is None:
        return results
    out = []
    for problem, kin, checker, result, path in zip(problems, kins, checkers, results, paths):
        if path is result.path:
            out.append(result)
            continue
        if method == "kinematic":
            path = relax(problem, kin, checker, path)
        out.append(
            replace(
                result,
                path=path,
                message=result.message + "; followed again (a reconfiguration a "
                "subproblem started with is now made on the way there)",
            )
        )
    return out
