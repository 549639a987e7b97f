"""The naive baseline: the pure pseudoinverse solution (w = 0), with the planner's checks.

It tracks the path from q_start with q' = J^+ y_d' alone: no search, no use of the redundancy. Where it fails, the
result names the check that stopped it (the obstacle hit, the joint limit, the singularity), which shows what the
planner's null-space search is for. For a cyclic path it also reports the joint-space drift over one cycle.
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .budget import Budget, TimeLimitReached
from .checks import Rejection, SampleChecker
from .motion import Steering, first_order_edge
from .problem import Problem
from .result import PlanResult, PlanStatus
from .search import path_from_edges, preflight


def plan_naive(problem: Problem, budget: Budget, *, seed: int = 0) -> PlanResult:
    """Track the whole subproblem with the pseudoinverse from problem.q_start; INFEASIBLE at the first failed check,
    TIMEOUT when the deadline passes first."""
    started = time.perf_counter()
    kin = Kinematics(problem.robot)
    checker = SampleChecker(problem, budget.deadline)
    early = preflight(problem, kin, checker, None, "naive", seed, started)
    if early is not None:
        return early
    zero = np.zeros(problem.robot.nq)
    q, t = problem.q_start, problem.t_start
    edges = []
    n = problem.n_leaves
    for leaf in range(n - 1):
        try:
            result = first_order_edge(problem, kin, checker, q, t, leaf, 1, Steering(zero, zero))
        except TimeLimitReached as exc:
            elapsed = time.perf_counter() - started
            message = f"{PlanStatus.TIMEOUT.value}: the pseudoinverse solution reached leaf {leaf + 1} of {n}; {exc}"
            return PlanResult(
                PlanStatus.TIMEOUT, "naive", seed, None, leaf + 1, leaf, n, leaf, elapsed, message=message
            )
        if isinstance(result, Rejection):
            where = f"at s = {result.s:.4f} m (segment {result.segment + 1})"
            return PlanResult(
                PlanStatus.INFEASIBLE,
                "naive",
                seed,
                None,
                leaf + 1,
                leaf + 1,
                n,
                leaf,
                time.perf_counter() - started,
                Counter({result.key: 1}),
                f"the pseudoinverse solution fails {where}: {result.cause} {result.subject} {result.detail}".strip(),
            )
        edges.append(result)
        q, t = result.end, float(result.t[-1])
    return PlanResult(
        PlanStatus.EXACT,
        "naive",
        seed,
        path_from_edges(edges, problem.t_start),
        n,
        n - 1,
        n,
        n - 1,
        time.perf_counter() - started,
        Counter(),
        "exact solution",
    )
