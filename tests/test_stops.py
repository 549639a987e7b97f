"""Added stops: where a planned path rests without the task asking, what the plan records about each, and the
refinements that remove them (runs back along the path cut out, rests shortcut for every kind of task)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXAMPLES, example_cell

from tcmpc.lint.driver import lint_file
from tcmpc.model.kinematics import Kinematics
from tcmpc.model.workcell import build_workcell, start_configuration
from tcmpc.plan.checks import Rejection, SampleChecker
from tcmpc.plan.driver import plan_task
from tcmpc.plan.edges import Edge
from tcmpc.plan.forward import forward_only
from tcmpc.plan.motion import Steering, first_order_edge
from tcmpc.plan.problem import build_problem
from tcmpc.plan.result import PlannedPath
from tcmpc.plan.search import path_from_edges
from tcmpc.plan.stops import AddedStop, StopCause, StopKind, added_stops, cause_of, interior_stops, runs_backwards

#: A time limit no test run reaches [s]: what a seed plans must not depend on how loaded the machine is.
UNHURRIED = 1e6


def _path(s, q, rest) -> PlannedPath:
    s = np.asarray(s, dtype=float)
    q = np.asarray(q, dtype=float).reshape(len(s), -1)
    return PlannedPath(s, q, np.arange(len(s), dtype=float), np.asarray(rest, dtype=bool))


def test_a_path_at_rest_only_at_its_ends_adds_no_stop():
    path = _path([0, 1, 2, 3], [[0, 0], [1, 0.1], [2, 0.2], [3, 0.3]], [1, 0, 0, 1])
    assert interior_stops(path) == []
    assert added_stops(path, 0, np.zeros(4, dtype=int), path.s, {}, False) == ()


def test_a_reconfiguration_at_rest_is_one_stop_with_its_kind_and_place():
    # forward to s = 1, a self-motion there (two rests at one s), forward to the end
    path = _path([0, 1, 1, 1, 2], [[0, 0], [1, 0], [1, 1], [1, 2], [2, 2]], [1, 1, 0, 1, 1])
    assert interior_stops(path) == [(1, 3)]
    (stop,) = added_stops(path, 2, np.array([0, 1, 1]), np.array([0.0, 1.0, 2.0]), {}, False)
    assert (stop.subproblem, stop.s, stop.segment, stop.kind) == (2, 1.0, 1, StopKind.SELF_MOTION)
    assert stop.cause is StopCause.NOT_REFINED and np.isnan(stop.blocked_at)


def test_a_wait_a_reversal_and_a_corner_are_told_apart():
    wait = _path([0, 1, 1, 2], [[0], [1], [1], [2]], [1, 1, 1, 1])
    assert [k for k in (interior_stops(wait))] == [(1, 2)]
    reversal = _path([0, 1, 0.5, 2], [[0], [1], [0.5], [2]], [1, 1, 1, 1])
    corner = _path([0, 1, 2], [[0, 0], [1, 0], [1, 1]], [1, 0, 1])  # turns 90 degrees, unmarked
    kinds = [added_stops(p, 0, np.zeros(3, dtype=int), np.array([0.0, 1.0, 2.0]), {}, False) for p in (wait, reversal)]
    assert [stops[0].kind for stops in kinds] == [StopKind.WAIT, StopKind.REVERSAL]
    (stop,) = added_stops(corner, 0, np.zeros(3, dtype=int), np.array([0.0, 1.0, 2.0]), {}, False)
    assert stop.kind is StopKind.CORNER
    assert runs_backwards(reversal) and not runs_backwards(wait) and not runs_backwards(corner)


def test_a_reconfiguration_before_the_path_starts_is_a_stop_but_the_start_itself_is_not():
    path = _path([0, 0, 1, 2], [[0, 0], [0, 1], [1, 1], [2, 1]], [1, 1, 0, 1])
    assert interior_stops(path) == [(0, 1)]
    still = _path([0, 0, 1, 2], [[0, 0], [0, 0], [1, 0], [2, 0]], [1, 1, 0, 1])
    assert interior_stops(still) == []


def test_a_stop_says_what_blocked_its_removal():
    rejection = Rejection("collision", "link_4 / lamp", 1, 0.43)
    path = _path([0, 1, 1, 2], [[0, 0], [1, 0], [1, 1], [2, 1]], [1, 1, 1, 1])
    (stop,) = added_stops(path, 0, np.array([0, 1, 1]), np.array([0.0, 1.0, 2.0]), {1.0: rejection}, False)
    assert (stop.cause, stop.subject, stop.blocked_at) == (StopCause.COLLISION, "link_4 / lamp", 0.43)
    assert stop.describe() == (
        "reconfiguration at rest at s = 1.000 m (segment 2): collision link_4 / lamp at s = 0.430 m"
    )
    assert cause_of(rejection, moving=True)[0] is StopCause.MOVING_OBSTACLE
    assert cause_of(Rejection("holding torque", "A2", 0, 0.1), moving=False)[0] is StopCause.HOLDING_TORQUE
    assert cause_of(Rejection("velocity", "A1", 0, 0.1), moving=False)[:2] == (StopCause.OTHER, "velocity A1")


def test_an_added_stop_is_frozen():
    stop = AddedStop(0, 0.1, 0, StopKind.WAIT, StopCause.MOVING_OBSTACLE, "tool / part", 0.2)
    with pytest.raises(AttributeError):
        stop.s = 0.2  # type: ignore[misc]


def _edges_there_and_back(cell):
    """Forward edges over the first three leaves, back one leaf, and forward again to leaf 3 with another null-space
    input (a loop back along the path), as a tree branch would hold them."""
    problem = build_problem(cell, cell.subproblems[0], start_configuration(cell, np.random.default_rng(0)))
    kin, checker = Kinematics(cell.robot), SampleChecker(problem)
    nq = cell.robot.nq
    zero = np.zeros(nq)
    edges: list[Edge] = []
    q, t = problem.q_start, 0.0
    plan = [(0, 1, zero), (1, 1, zero), (2, -1, zero), (1, 1, 0.3 * np.eye(nq)[0])]
    for leaf, direction, w in plan:
        edge = first_order_edge(problem, kin, checker, q, t, leaf, direction, Steering(w, w))
        assert isinstance(edge, Edge), edge
        edges.append(edge)
        q, t = edge.end, float(edge.t[-1])
    return problem, kin, checker, path_from_edges(edges, 0.0)


def test_a_run_back_along_the_path_is_cut_into_a_reconfiguration_at_rest(smooth_cell):
    problem, kin, checker, path = _edges_there_and_back(smooth_cell)
    assert runs_backwards(path)
    cut, stuck = forward_only(problem, kin, checker, path)
    assert stuck is None and not runs_backwards(cut)
    # it still tracks the path, and ends where the branch ended
    data = smooth_cell.robot.model.createData()
    tips = np.array([smooth_cell.robot.tip_position(q, data) for q in cut.q])
    assert np.abs(tips - smooth_cell.path(cut.s)).max() < 1e-6
    np.testing.assert_array_equal(cut.q[-1], path.q[-1])
    stops = added_stops(cut, 0, problem.segment, problem.grid, {}, False)
    # the turn back became a reconfiguration at rest (the tool-axis correction may leave corners at leaf joins)
    kinds = {stop.kind for stop in stops}
    assert StopKind.SELF_MOTION in kinds and StopKind.REVERSAL not in kinds


@pytest.fixture(scope="module")
def wipe_cell():
    return example_cell("cyclic_wipe")


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_a_cyclic_wipe_goes_round_forwards_with_its_stops_accounted_for(wipe_cell, seed):
    planned = plan_task(wipe_cell, seed, time_limit=UNHURRIED)
    assert planned.ok, planned.failed.message
    assert planned.closure == 0.0  # the refinement still brings the joints back exactly
    for result in planned.results:
        assert not runs_backwards(result.path)
    counted = sum(len(interior_stops(r.path)) for r in planned.results)
    assert len(planned.stops) == counted
    assert all(stop.cause is not StopCause.NOT_REFINED for stop in planned.stops)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["kinematic", "dynamic"])
def test_among_moving_obstacles_the_plan_runs_forwards_and_each_stop_says_why(method):
    task, diagnostics = lint_file(str(EXAMPLES / "moving_obstacle.yaml"))
    assert task is not None and not diagnostics
    planned = plan_task(build_workcell(task), 0, method=method, time_limit=UNHURRIED)
    assert planned.ok, planned.failed.message
    assert not any(runs_backwards(r.path) for r in planned.results)
    for stop in planned.stops:
        assert stop.cause is not StopCause.NOT_REFINED
        assert stop.describe().startswith(stop.kind.value)
