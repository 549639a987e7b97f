"""The refine step: a found plan made better without searching again (static scenes only).

A search returns a branch of its tree; among static obstacles the time law re-times the path anyway, so its
stops are worth removing. Per subproblem: the stops a forward motion can replace are shortcut (`shortcut`), and a
first-order path is relaxed in the null space (`relax`). Across subproblems: a reconfiguration a subproblem starts
with is made on the way there (`shortcut.across_subproblems`). Each step takes the results in and gives new ones
out; a refinement the deadline cuts short leaves the result as the search found it.
"""

from __future__ import annotations

import time
from dataclasses import replace
from enum import Enum

from tcmpc.model.kinematics import Kinematics

from .budget import Deadline, TimeLimitReached
from .checks import SampleChecker
from .problem import Problem
from .relax import relax
from .result import PlanResult, PlanStatus
from .shortcut import across_subproblems, shortcut


class Refinement(Enum):
    """What a planner's paths are refined by."""

    #: Stops replaced by a first-order forward motion (per subproblem, and across subproblems).
    SHORTCUT = "shortcut"
    #: The joint path smoothed in the null space between its rest points (first-order paths).
    RELAX = "relax"


def refine(problem: Problem, result: PlanResult, refinements: tuple[Refinement, ...], deadline: Deadline) -> PlanResult:
    """The result of a subproblem's search with its path refined; `state_time` keeps the branch as found."""
    if not result.ok or not refinements or problem.scene.moving:
        # With moving obstacles the stops may be waits, and the timing matters.
        return result
    started = time.perf_counter()
    kin, checker = Kinematics(problem.robot), SampleChecker(problem, deadline)
    found = result.path
    try:
        path = shortcut(problem, kin, checker, found) if Refinement.SHORTCUT in refinements else found
        shortcut_path = path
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
    message = result.message
    if shortcut_path is not found:
        message += f"; {int(found.rest.sum() - path.rest.sum())} of its stops replaced by a first-order forward motion"
    elapsed = time.perf_counter() - started
    return replace(result, path=path, message=message, planning_time=result.planning_time + elapsed)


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
        paths = across_subproblems(problems, kins, checkers, [r.path for r in results])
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
