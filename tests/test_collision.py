"""The tool at its contact surface: the planner's coal world and the certificate's python-fcl geometry each bound how
deep the tool's collision shape goes into the surface's obstacle, on posed configurations of the whiteboard task."""

from __future__ import annotations

import fcl
import numpy as np
import pinocchio as pin
import pytest

from tcmpc.constants import CONTACT_PENETRATION
from tcmpc.model.robot import TOOL_BODY, body_labels
from tcmpc.model.tool_axis import solve_axis_ik
from tcmpc.verify.clearance import _obstacle_shape, _robot_shape
from tcmpc.verify.contact_depth import penetration_depth

#: The board's face, a point of the contact segment of both whiteboard examples [m], and its inward normal.
ON_BOARD = np.array([0.70, 0.05, 0.50])
INTO_BOARD = np.array([1.0, 0.0, 0.0])
CONTACT_SEGMENT = 1


def posed(cell, tilt_deg: float) -> np.ndarray:
    """A configuration with the tip on the board and the tool's axis tilted by tilt_deg from the board's normal."""
    a = np.radians(tilt_deg)
    direction = np.array([np.cos(a), 0.0, -np.sin(a)])
    robot = cell.robot
    q, error, tilt = solve_axis_ik(robot, ON_BOARD, direction, robot.to_model_units(cell.task.robot.q_init))
    assert error < 1e-9 and tilt < 1e-6
    return q


def fcl_depth(cell, q: np.ndarray) -> float:
    """The certificate's reading: python-fcl's depth of the tool in the whiteboard at q [m]."""
    robot = cell.robot
    body = robot.geometry.geometryObjects[body_labels(robot).index(TOOL_BODY)]
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    M = data.oMi[body.parentJoint] * body.placement
    tool = fcl.CollisionObject(_robot_shape(body.geometry), fcl.Transform(M.rotation, M.translation))
    board = next(o for o in cell.scene.obstacles if o.name == "whiteboard")
    B = board.placement(0.0)
    return penetration_depth(
        tool, fcl.CollisionObject(_obstacle_shape(board), fcl.Transform(B.rotation, B.translation))
    )


@pytest.fixture(scope="module")
def flat_cell(smooth_task):
    """The smooth whiteboard task with a flat-ended tool of radius 10 mm: tilted by a, its rim goes 10 mm sin(a) in.
    Without the lamp, which the forearm of the tilted poses reaches."""
    import dataclasses

    from tcmpc.model.workcell import build_workcell
    from tcmpc.task.model import Cylinder, ToolShape

    tool = dataclasses.replace(smooth_task.robot.tool, shape=ToolShape(cylinder=Cylinder(0.01, 0.10)))
    robot = dataclasses.replace(smooth_task.robot, tool=tool)
    obstacles = tuple(o for o in smooth_task.scene.obstacles if o.name != "lamp")
    scene = dataclasses.replace(smooth_task.scene, obstacles=obstacles)
    return build_workcell(dataclasses.replace(smooth_task, robot=robot, scene=scene))


@pytest.mark.parametrize("tilt_deg", [0.0, 1.0, 10.0, 45.0])
def test_both_sides_measure_the_rim_depth_of_a_tilted_flat_tool(flat_cell, tilt_deg):
    q = posed(flat_cell, tilt_deg)
    expected = 0.01 * np.sin(np.radians(tilt_deg))
    assert flat_cell.world.contact_penetration(q, CONTACT_SEGMENT) == pytest.approx(expected, abs=1e-6)
    assert fcl_depth(flat_cell, q) == pytest.approx(expected, abs=1e-6)


def test_a_rim_deeper_than_the_allowance_collides_only_where_the_tool_may_touch(flat_cell):
    world = flat_cell.world
    deep = posed(flat_cell, 10.0)
    assert world.contact_penetration(deep, CONTACT_SEGMENT) > CONTACT_PENETRATION
    assert "whiteboard" in (world.first_collision(deep, CONTACT_SEGMENT) or "")
    shallow = posed(flat_cell, 1.0)
    assert 0 < world.contact_penetration(shallow, CONTACT_SEGMENT) <= CONTACT_PENETRATION
    assert world.first_collision(shallow, CONTACT_SEGMENT) is None
    # Off the contact and its neighbours (here: a move before the task, segment -1 is no segment of the path), the
    # tool keeps the full clearance from the board: touching it is a collision.
    assert world.contact_penetration(shallow, -1) == 0.0
    assert world.first_collision(shallow, -1) == f"{TOOL_BODY} / whiteboard"


def test_the_planners_checker_rejects_a_step_onto_a_deep_rim(flat_cell):
    from tcmpc.plan.checks import SampleChecker
    from tcmpc.plan.problem import build_problem

    problem = build_problem(flat_cell, flat_cell.subproblems[0], posed(flat_cell, 0.0))
    checker = SampleChecker(problem)
    q0, deep = posed(flat_cell, 0.0), posed(flat_cell, 10.0)
    rejection = checker.collision(q0, deep, 0.0, 0.0, CONTACT_SEGMENT, 0.3)
    assert rejection is not None and rejection.cause == "collision" and "contact obstacle" in rejection.subject
    assert checker.collision(q0, posed(flat_cell, 1.0), 0.0, 0.0, CONTACT_SEGMENT, 0.3) is None
