"""A failed search said in the user's terms where the robot could not come to rest, and which moving obstacle is
over that point then.

The dynamic planner lands on the last leaf of a subproblem only at rest; an extension that cannot brake to rest
there within `planner.sddot_max` is rejected as "cannot brake". When most extensions end so, the robot keeps
arriving at the subproblem's end while the way to rest there is closed, typically by a moving obstacle that
passes over the point (lint's TC205 warns of it).
"""

from __future__ import annotations

from tcmpc.model.split import Subproblem
from tcmpc.model.sweeps import covering_windows, window_text
from tcmpc.model.workcell import Workcell

from .result import PlanResult

#: The rejection of an extension that cannot come to rest at the subproblem's end (plan.dynamic).
CANNOT_BRAKE = "cannot brake"
#: Braking rejections this frequent are the search's pattern, not one branch's that the time limit cut short.
REPEATED = 10


def rest_blocked_note(cell: Workcell, sub: Subproblem, result: PlanResult) -> str | None:
    """What a failed search on `sub` means where the robot must come to rest at its end: its braking rejections
    (when they are the most frequent cause, REPEATED times at least) and the moving obstacles over that point;
    None when neither applies."""
    if result.ok:
        return None
    braking = any(cause == CANNOT_BRAKE and count >= REPEATED for (cause, _, _), count in result.top_rejections(1))
    point = cell.path(sub.s_end)
    over = [
        f"{obstacle.name!r} {window_text(*window)}"
        for obstacle in cell.scene.obstacles
        if obstacle.moving
        for window in covering_windows(obstacle, point, cell.scene.clearance)
    ]
    if not braking and not over:
        return None
    at = ", ".join(f"{x:.4f}" for x in point)
    stop = "the task's end" if sub is cell.subproblems[-1] else f"the stop at the end of segment {sub.last + 1}"
    where = f"{stop} (s = {sub.s_end:.4f} m, [{at}])"
    said = []
    if braking:
        said.append(
            f"'{CANNOT_BRAKE}': the planner's branches arrive at {where} too fast to come to rest there within "
            f"planner.sddot_max = {cell.task.planner.sddot_max:g} m/s^2"
        )
    if over:
        said.append(
            f"the moving obstacle {', '.join(over)} is within the clearance of {'that point' if braking else where}, "
            "where the robot must rest, so it cannot arrive then: change the obstacle's motion or move that point, "
            "or give the planner more time (planner.time_limit) to arrive after the obstacle has passed"
        )
    else:
        said.append("give the planner more time (planner.time_limit) or more room to brake (planner.sddot_max)")
    return "; ".join(said)
