"""Tool speeds: the segments' bounds and targets, the law held to them, and a target the limits forbid said where."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXAMPLES, task_variant

from tcmpc.join import join
from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.timelaw.law import time_task
from tcmpc.timelaw.speed import (
    HELD_FRACTION,
    HOLD_BAND,
    SPEED_LAG,
    grid_bounds,
    held_fraction,
    held_targets,
    speed_limits,
    tip_speeds,
)
from tcmpc.timelaw.targets import SpeedTargetUnreachable

BOARD = "      force: {normal: 10, ramp: 0.05}\n      speed: {target: 0.1}"


def test_a_target_is_a_bound_at_the_target_and_a_max_a_bound(smooth_task):
    limits = speed_limits(smooth_task)
    assert np.isinf(limits.bound[0]) and np.isinf(limits.bound[2])
    assert limits.bound[1] == limits.target[1] == smooth_task.task.path[1].speed.target
    assert limits.targets == [(1, smooth_task.task.path[1].speed.target)]
    assert np.all(np.isinf(limits.bound_along(np.array([-1, 0, 2]))))


def test_a_bound_holds_beyond_its_segment_for_the_sampled_average_and_one_grid_point_more(smooth_task, smooth_cell):
    offsets = smooth_cell.path.offsets
    v = smooth_task.task.path[1].speed.target
    s = np.linspace(0.0, smooth_cell.path.length, 2001)
    bound = grid_bounds(smooth_task, offsets, s)
    inside = (s >= offsets[1] - SPEED_LAG * v) & (s <= offsets[2] + SPEED_LAG * v)
    assert np.all(bound[inside] == v)
    first, last = np.flatnonzero(inside)[[0, -1]]
    assert bound[first - 1] == v and bound[last + 1] == v  # x is linear between grid points
    assert np.all(np.isinf(bound[: first - 1])) and np.all(np.isinf(bound[last + 2 :]))


def test_the_held_fraction_counts_length_where_both_ends_of_an_interval_are_held():
    s = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    assert held_fraction(s, np.array([True] * 5)) == 1.0
    assert held_fraction(s, np.array([False, True, True, True, True])) == pytest.approx(0.75)
    assert held_fraction(s, np.array([True, True, False, True, True])) == pytest.approx(0.5)
    assert held_fraction(np.zeros(3), np.zeros(3, dtype=bool)) == 1.0  # at rest: no length to hold


@pytest.fixture(scope="module")
def smooth_plan(smooth_kinematic_plan):
    return smooth_kinematic_plan


def variant_cell(tmp_path, replace: dict[str, str]):
    task, _ = lint_file(str(task_variant(EXAMPLES / "whiteboard_smooth.yaml", tmp_path, replace)))
    return build_workcell(task)


@pytest.mark.slow
def test_the_law_holds_the_target_on_the_board_and_the_max_on_an_arc(smooth_plan, tmp_path):
    # The example's target on the board, and a max on the first arc (slower than the law would go there).
    arc = "    - arc: {to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}\n"
    cell = variant_cell(tmp_path, {arc: arc + "      speed: {max: 0.5}\n"})
    tr = join(time_task(cell, smooth_plan), cell.robot)
    speed = tip_speeds(cell.robot, tr.q, tr.qd)
    target = cell.task.task.path[1].speed.target
    assert np.all(speed[tr.segment == 0] <= 0.5 * (1 + 1e-9))
    assert speed[tr.segment == 0].max() > 0.99 * 0.5  # the max is reached, not just kept
    assert np.all(speed[tr.segment == 1] <= target * (1 + 1e-9))
    (held,) = held_targets(cell.task, cell.robot, tr.s, tr.segment, tr.q, tr.qd)
    assert held.segment == 1 and held.fraction >= HELD_FRACTION


@pytest.mark.slow
def test_a_target_the_torque_or_velocity_limits_forbid_is_reported_with_the_segment_s_and_limit(smooth_plan, tmp_path):
    cell = variant_cell(tmp_path, {BOARD: BOARD.replace("0.1", "3.0")})
    with pytest.raises(SpeedTargetUnreachable) as info:
        time_task(cell, smooth_plan)
    error = info.value
    assert error.segment == 1 and cell.path.offsets[1] <= error.s <= cell.path.offsets[2]
    assert error.limit.split()[0] in cell.robot.joint_names and error.limit.split()[1] in ("torque", "velocity")
    assert str(error).startswith("speed target 3.00 m/s cannot be held on segment 2 at s = ")


@pytest.mark.slow
def test_a_target_too_fast_to_reach_and_leave_on_a_short_segment_is_reported(tmp_path):
    # The nonsmooth example starts and ends its board segment at rest: with a quarter of the torques, 0.5 m/s cannot
    # be reached and left within a tenth of its 0.25 m, though the limits allow holding it (1 m/s they do not, with
    # the marker held towards the board).
    task, _ = lint_file(
        str(
            task_variant(
                EXAMPLES / "whiteboard_nonsmooth.yaml",
                tmp_path,
                {"      speed: {target: 0.1}": "      speed: {target: 0.5}\n      limits: {torque_scale: 0.25}"},
            )
        )
    )
    cell = build_workcell(task)
    plan = plan_task(cell, 0, method="kinematic")
    with pytest.raises(SpeedTargetUnreachable) as info:
        time_task(cell, plan)
    assert info.value.segment == 1
    assert f"held within {100 * HOLD_BAND:g} % over" in str(info.value)


def test_a_motion_in_the_null_space_has_no_speed_to_hold_and_a_tip_motion_does(lwr, smooth_task):
    # Holding the target needs more torque than the limits give (C above tau_max) at every point: only a joint path
    # that moves the tip is held to it; a self-motion (q' in the null space of the tip's Jacobian) is not.
    import pinocchio as pin

    from tcmpc.model.limits import path_limits
    from tcmpc.timelaw.coefficients import PathDynamics
    from tcmpc.timelaw.targets import check_target_profile

    n = 5
    q = np.tile(lwr.to_model_units((-17.57, -12.77, -16.05, 83.3, -5.78, -62.14)), (n, 1))
    model, data = lwr.full_model, lwr.full_model.createData()
    J = pin.computeFrameJacobian(model, data, lwr.q_full(q[0]), lwr.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    _, _, vt = np.linalg.svd(J[:, lwr.active_index])
    lam = np.linspace(0.0, 0.01, n)
    nv = model.nv
    segments = np.ones(n, dtype=int)
    s = np.full(n, 0.5)
    limits = path_limits(smooth_task, lwr)

    def dynamics(direction: np.ndarray) -> PathDynamics:
        zero = np.zeros((n, nv))
        return PathDynamics(
            lam, zero, zero, np.full((n, nv), 2.0), np.ones((n, nv)), np.full(n, np.inf), np.tile(direction, (n, 1))
        )

    check_target_profile(smooth_task, lwr, limits, dynamics(vt[-1]), segments, s, q)  # the null space: nothing
    with pytest.raises(SpeedTargetUnreachable) as info:
        check_target_profile(smooth_task, lwr, limits, dynamics(vt[0]), segments, s, q)
    assert info.value.segment == 1 and info.value.limit.endswith("torque")
