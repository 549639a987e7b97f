"""The lint rules, one module each, run in this order by `tcmpc.lint`.

Each module's docstring says what it checks, why, and shows a task fragment that fails it. Each exports `CODE` and
`check(context) -> Iterator[Finding]`.
"""

from __future__ import annotations

from . import (
    bad_geometry,
    base_in_obstacle,
    corner_needs_stop,
    curvature_jump,
    degenerate_segment,
    duplicate_name,
    force_jump,
    force_profile,
    force_without_contact,
    motion_time_order,
    off_surface,
    open_cycle,
    path_in_obstacle,
    person_at_rest_point,
    person_on_path,
    pulling_force,
    q_init_limits,
    q_init_mismatch,
    rest_point_blocked,
    rest_point_swept,
    tool_axis_direction,
    tool_axis_start,
    transition_force,
    transition_tangent,
    unknown_joint,
    unknown_obstacle,
    unknown_robot,
    unreachable,
)

_MODULES = [
    force_profile,
    unknown_robot,
    unknown_joint,
    q_init_limits,
    q_init_mismatch,
    bad_geometry,
    duplicate_name,
    motion_time_order,
    unknown_obstacle,
    person_on_path,
    person_at_rest_point,
    degenerate_segment,
    corner_needs_stop,
    unreachable,
    off_surface,
    path_in_obstacle,
    rest_point_swept,
    rest_point_blocked,
    base_in_obstacle,
    open_cycle,
    force_without_contact,
    pulling_force,
    force_jump,
    transition_force,
    transition_tangent,
    curvature_jump,
    tool_axis_direction,
    tool_axis_start,
]

RULES = [m.check for m in _MODULES]

#: The rules whose findings make the scene unusable for the rules after them.
SCENE_RULES = (bad_geometry.check_scene, duplicate_name.check_scene, unknown_obstacle.check_scene)
