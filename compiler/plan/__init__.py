"""The task-constrained motion planners.

`tcmp.plan_kinematic` is the first-order TCMP planner (with moving obstacles and, through `cyclic`, cyclic tasks);
`dynamic.plan_dynamic` the second-order motion-force planner in state-time space; `naive.plan_naive` the pure
pseudoinverse baseline. Each takes a `Problem` (one subproblem of a task) and a seeded random generator and
returns a `PlanResult`.
"""

from .problem import Problem, build_problem
from .result import PlannedPath, PlanResult, PlanStatus

__all__ = ["Problem", "build_problem", "PlannedPath", "PlanResult", "PlanStatus"]
