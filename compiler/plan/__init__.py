"""The plan stage: `driver.plan(cell, options) -> TaskPlan`, each subproblem searched, then refined.

The planners are in `registry` by name: `kinematic` (`tcmp`, the first-order TCMP planner, with moving
obstacles), `cyclic` (its loop closure for a cyclic task's last subproblem), `dynamic` (the second-order
motion-force planner in state-time space) and `naive` (the pure pseudoinverse baseline). Each searches a `Problem`
(one subproblem of a task) within a `Budget` with a seeded random generator and returns a `PlanResult`; the tree
planners share one loop (`search.grow`). `refine` then shortcuts and relaxes the paths found. Edges are typed
(`edges.MotionKind`, frozen `Edge` and `SecondOrderEdge`).
"""

from .problem import Problem, build_problem
from .result import PlannedPath, PlanResult, PlanStatus

__all__ = ["Problem", "build_problem", "PlannedPath", "PlanResult", "PlanStatus"]
