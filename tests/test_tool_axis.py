"""The tool's axis: its tilt and gradient, the axis IK, the segments' bounds, and the planners' use of them (the
state check and the null-space correction), on the whiteboard task's robot."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXAMPLES

from tcmpc.constants import DEG
from tcmpc.model.tool_axis import axis_bound, solve_axis_ik, tilt, tilt_and_gradient, tool_axis

ON_BOARD = np.array([0.70, 0.05, 0.50])


def towards_board(tilt_deg: float) -> np.ndarray:
    a = np.radians(tilt_deg)
    return np.array([np.cos(a), 0.0, -np.sin(a)])


def posed(cell, tilt_deg: float) -> np.ndarray:
    """The tip on the board, the tool's axis tilted by tilt_deg from the board's inward normal (+x)."""
    robot = cell.robot
    q, error, left = solve_axis_ik(
        robot, ON_BOARD, towards_board(tilt_deg), robot.to_model_units(cell.task.robot.q_init)
    )
    assert error < 1e-9 and left < 1e-6
    return q


def test_the_tilt_gradient_matches_finite_differences(smooth_cell):
    robot = smooth_cell.robot
    data = robot.model.createData()
    rng = np.random.default_rng(3)
    direction = np.array([1.0, 0.0, 0.0])
    for _ in range(5):
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        angle, gradient = tilt_and_gradient(robot, data, q, direction)
        assert angle == pytest.approx(tilt(tool_axis(robot, data, q), direction), abs=1e-12)
        h = 1e-6
        numeric = [
            (tilt(tool_axis(robot, data, q + h * e), direction) - tilt(tool_axis(robot, data, q - h * e), direction))
            / (2 * h)
            for e in np.eye(robot.nq)
        ]
        assert np.allclose(gradient, numeric, atol=1e-6)


def test_axis_ik_puts_the_tip_and_the_axis_where_asked(smooth_cell):
    robot = smooth_cell.robot
    for tilt_deg in (0.0, 20.0, 40.0):
        q = posed(smooth_cell, tilt_deg)
        data = robot.model.createData()
        assert np.linalg.norm(robot.tip_position(q) - ON_BOARD) < 1e-9
        assert tilt(tool_axis(robot, data, q), np.array([1.0, 0.0, 0.0])) == pytest.approx(tilt_deg * DEG, abs=1e-6)


def test_a_contact_segment_is_held_to_its_inward_normal_a_free_one_to_its_direction(smooth_cell):
    path, scene = smooth_cell.task.task.path, smooth_cell.scene
    contact = axis_bound(path[1], scene)
    assert contact is not None and np.allclose(contact.direction, [1, 0, 0]) and contact.max_tilt == 15 * DEG
    free = axis_bound(path[0], scene)
    assert free is not None and np.allclose(free.direction, [1, 0, 0])


def test_the_checker_rejects_a_state_beyond_the_bound_and_keeps_one_within(smooth_cell):
    from tcmpc.plan.checks import SampleChecker
    from tcmpc.plan.problem import build_problem

    problem = build_problem(smooth_cell, smooth_cell.subproblems[0], posed(smooth_cell, 0.0))
    checker = SampleChecker(problem)
    assert checker.tool_tilt(posed(smooth_cell, 14.0), 1, 0.5) is None
    rejection = checker.tool_tilt(posed(smooth_cell, 16.0), 1, 0.5)
    assert rejection is not None and rejection.cause == "tool tilt"
    assert checker.collision(posed(smooth_cell, 0.0), posed(smooth_cell, 16.0), 0.0, 0.0, 1, 0.5) == rejection


@pytest.mark.parametrize("tilt_deg", [7.5, 10.5, 14.0])
def test_above_near_bound_the_corrected_null_space_term_turns_the_tool_back(smooth_cell, tilt_deg):
    """Whatever the null-space input and the motion along the path, the corrected step lowers the tilt at the rate the
    correction asks, from FULL_BOUND on, and part of the way between NEAR_BOUND and FULL_BOUND (by a weight that
    rises from 0, so that the joint path does not turn a corner where the correction sets in); the correction stays
    in the null space (the tip's velocity is unchanged)."""
    from tcmpc.model.forces import smoothstep
    from tcmpc.model.kinematics import Kinematics
    from tcmpc.plan.tilt import FULL_BOUND, NEAR_BOUND, TILT_RATE, TiltKeeper

    robot, kin = smooth_cell.robot, Kinematics(smooth_cell.robot)
    keeper = TiltKeeper(robot, smooth_cell.task, smooth_cell.scene)
    q = posed(smooth_cell, tilt_deg)
    _, J = kin.tip_jacobian(q)
    J_pinv, _ = kin.pseudoinverse(J)
    rng = np.random.default_rng(0)
    direction = np.array([1.0, 0.0, 0.0])
    _, gradient = tilt_and_gradient(robot, robot.model.createData(), q, direction)
    over = tilt_deg * DEG - NEAR_BOUND * 15 * DEG
    weight = smoothstep(over / ((FULL_BOUND - NEAR_BOUND) * 15 * DEG))
    assert (weight == 1.0) == (tilt_deg >= FULL_BOUND * 15)
    for _ in range(10):
        range_term = J_pinv @ rng.normal(size=3)
        w = rng.normal(size=robot.nq) * 5
        null = w - J_pinv @ (J @ w)
        corrected = keeper.first_order_null(q, J, J_pinv, 1, range_term, null)
        assert np.allclose(J @ corrected, 0.0, atol=1e-9)
        rate = gradient @ (range_term + null)
        target = -TILT_RATE * over
        asked = rate if rate <= target else weight * target + (1.0 - weight) * rate
        assert gradient @ (range_term + corrected) <= asked + 1e-4  # posed to 1e-6 rad
    below = posed(smooth_cell, 5.0)
    _, J = kin.tip_jacobian(below)
    J_pinv, _ = kin.pseudoinverse(J)
    null = rng.normal(size=robot.nq)
    assert np.array_equal(keeper.first_order_null(below, J, J_pinv, 1, null * 0, null), null)


def test_the_start_found_without_q_init_points_the_tool_along_the_first_segments_direction():
    from tcmpc.model.workcell import build_workcell, start_configuration
    from tcmpc.task.loader import load_task

    task, _ = load_task(EXAMPLES / "cyclic_circle.yaml")  # no q_init; a contact segment with a tilt bound
    assert task is not None and task.robot.q_init is None
    cell = build_workcell(task)
    q = start_configuration(cell, np.random.default_rng(0))
    bound = axis_bound(task.task.path[0], cell.scene)
    assert bound is not None
    assert tilt(tool_axis(cell.robot, cell.robot.model.createData(), q), bound.direction) <= bound.max_tilt
