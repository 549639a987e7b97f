"""The refine step: a found plan made better without searching again.

A search returns a branch of its tree, with its stops: every reconfiguration at rest, every turn between forward
and backward motion. Per subproblem, the branch is first made to run forwards only (`forward.forward_only`: a
run back along the path is cut into a reconfiguration at rest), then the stops a forward motion can replace are
shortcut (`shortcut`; a cyclic task's last subproblem must still end at its start configuration), and a
first-order path is relaxed in the null space (`relax`). With moving obstacles every motion is checked against
the obstacles at the planner's times, so a wait can be shortcut too where the obstacle is gone by then. Across
subproblems (static scenes, tasks that are not cyclic): a reconfiguration a subproblem starts with is made on the
way there (`shortcut.across_subproblems`). Each step takes the results in and gives new ones out; a refinement
the deadline cuts short fails the subproblem (an unrefined path would depend on the machine's speed).
"""

from __future__ import annotations

import time
from dataclasses import replace
from enum import Enum

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .budget import Deadline, TimeLimitReached
from .checks import Rejection, SampleChecker
from .forward import forward_only
from .problem import Problem
from .relax import relax
from .result import PlanResult, PlanStatus
from .shortcut import across_subproblems, between_stops, shortcut


class Refinement(Enum):
    """What a planner's paths are refined by."""

    #: Runs back along the path cut out, stops replaced by a first-order forward motion (per subproblem, and
    #: across subproblems).
    SHORTCUT = "shortcut"
    #: The joint path smoothed in the null space between its rest points (first-order paths).
    RELAX = "relax"


def refine(
    problem: Problem,
    result: PlanResult,
    refinements: tuple[Refinement, ...],
    deadline: Deadline,
    q_end: np.ndarray | None = None,
) -> PlanResult:
    """The result of a subproblem's search with its path refined; `state_time` keeps the branch as found.

    `q_end` [rad]: the configuration the path must end at (a cyclic task's last subproblem), kept by every step.
    """
    if not result.ok or not refinements:
        return result
    started = time.perf_counter()
    kin, checker = Kinematics(problem.robot), SampleChecker(problem, deadline)
    found = result.path
    assert found is not None  # a result that is ok has its path
    message = result.message
    try:
        path, blocked = found, dict[float, Rejection]()
        if Refinement.SHORTCUT in refinements:
            path, stuck = forward_only(problem, kin, checker, found)
            if stuck is not None:
                message += (
                    f"; it runs back along the path at s = {stuck.s:.4f} m (no cut: {stuck.cause} {stuck.subject})"
                )
            cut = path
            path, blocked = shortcut(problem, kin, checker, path, q_end)
            path = between_stops(problem, kin, checker, path)
            if cut is not found:
                message += "; its runs back along the path cut out"
            if path is not cut:
                removed = int(cut.rest.sum() - path.rest.sum())
                message += f"; {removed} of its stops replaced by a first-order forward motion"
        if Refinement.RELAX in refinements:
            path = relax(problem, kin, checker, path)
    except TimeLimitReached:
        # An unrefined path would make the plan depend on the machine's speed: the subproblem fails instead.
        return replace(
            result,
            status=PlanStatus.TIMEOUT,
            message=result.message + "; the time limit passed while its path was being refined: raise "
            "planner.time_limit",
        )
    elapsed = time.perf_counter() - started
    return replace(result, path=path, message=message, planning_time=result.planning_time + elapsed, blocked=blocked)


def refine_across(
    problems: list[Problem], results: list[PlanResult], refinements: tuple[Refinement, ...], deadline: Deadline
) -> list[PlanResult]:
    """The results with every self-motion that starts a subproblem made on the way there, where that gets through
    (static scenes, where the time law re-times the paths anyway; planners that shortcut)."""
    if (
        Refinement.SHORTCUT not in refinements
        or not results
        or not all(r.ok for r in results)
        or any(p.scene.moving for p in problems)
    ):
        return results
    kins = [Kinematics(p.robot) for p in problems]
    checkers = [SampleChecker(p, deadline) for p in problems]
    try:
        found = [r.path for r in results if r.path is not None]  # every result is ok here, with its path
        paths = across_subproblems(problems, kins, checkers, found)
        if paths is None:
            return results
        out = []
        for problem, kin, checker, result, path in zip(problems, kins, checkers, results, paths):
            if path is result.path:
                out.append(result)
                continue
            if Refinement.RELAX in refinements:
                path = relax(problem, kin, checker, path)
            message = result.message + (
                "; followed again (a reconfiguration a subproblem started with is now made on the way there)"
            )
            out.append(replace(result, path=path, message=message))
    except TimeLimitReached:
        last = results[-1]
        return [
            *results[:-1],
            replace(
                last,
                status=PlanStatus.TIMEOUT,
                message=last.message + "; the time limit passed while the subproblems were being followed again: "
                "raise planner.time_limit",
            ),
        ]
    return out
