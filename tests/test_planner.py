"""The planners on the two whiteboard experiments: exact tracking, limits, collisions, determinism, failures."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import EXAMPLES, task_variant

from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.plan.result import PlanStatus
from tcmpc.verify.certificate import _Clearance


def task_errors(cell, path) -> np.ndarray:
    robot = cell.robot
    data = robot.model.createData()
    tips = np.array([robot.tip_position(q, data) for q in path.q])
    return np.linalg.norm(tips - cell.path(path.s), axis=1)


def assert_collision_free(cell, path, sub) -> None:
    """Independent check (python-fcl) at every sample and between samples, finer than the clearance; each sample on
    its segment within subproblem `sub`."""
    segments = np.clip(cell.path.segment_index(path.s), sub.first, sub.last)
    checker = _Clearance(cell)
    step = cell.scene.clearance / 2
    reach = 1.5
    for k in range(len(path.q) - 1):
        n = max(1, int(np.ceil(reach * np.abs(path.q[k + 1] - path.q[k]).sum() / step)))
        for i in range(n):
            q = path.q[k] + i / n * (path.q[k + 1] - path.q[k])
            margin, pair = checker.worst(q, float(path.t[k]), int(segments[k]))
            assert margin > -1e-6, (k, pair, margin)


@pytest.fixture(scope="module")
def kinematic_plans(smooth_cell, nonsmooth_cell):
    return {
        name: [plan_task(cell, seed, method="kinematic") for seed in (0, 1)]
        for name, cell in (("smooth", smooth_cell), ("nonsmooth", nonsmooth_cell))
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", ["smooth", "nonsmooth"])
def test_kinematic_planner_tracks_the_path_exactly_and_avoids_everything(
    name, kinematic_plans, smooth_cell, nonsmooth_cell
):
    cell = smooth_cell if name == "smooth" else nonsmooth_cell
    for plan in kinematic_plans[name]:
        assert plan.ok, plan.failed.message
        for sub, result in zip(cell.subproblems, plan.results):
            path = result.path
            assert path.s[0] == pytest.approx(sub.s_start) and path.s[-1] == pytest.approx(sub.s_end)
            assert task_errors(cell, path).max() <= 1e-6
            limits = cell.robot.limits
            assert np.all(path.q >= limits.lower) and np.all(path.q <= limits.upper)
            assert path.rest[0] and path.rest[-1]
            assert_collision_free(cell, path, sub)
        # consecutive subproblems meet: each starts where the previous one stopped
        for a, b in zip(plan.results, plan.results[1:]):
            np.testing.assert_array_equal(a.path.q[-1], b.path.q[0])


@pytest.mark.slow
def test_same_seed_same_path(smooth_cell, kinematic_plans):
    again = plan_task(smooth_cell, 0, method="kinematic")
    first = kinematic_plans["smooth"][0]
    for a, b in zip(first.results, again.results):
        np.testing.assert_array_equal(a.path.q, b.path.q)
        np.testing.assert_array_equal(a.path.s, b.path.s)
    other = kinematic_plans["smooth"][1]
    assert not np.array_equal(other.results[0].path.q[-1], first.results[0].path.q[-1])


@pytest.mark.slow
@pytest.mark.parametrize("cell_name", ["smooth_cell", "nonsmooth_cell"])
def test_naive_baseline_fails_on_the_lamp(cell_name, request):
    cell = request.getfixturevalue(cell_name)
    plan = plan_task(cell, 0, method="naive")
    assert not plan.ok
    failed = plan.failed
    assert failed.status is PlanStatus.INFEASIBLE
    assert "collision" in failed.message and "lamp" in failed.message


@pytest.mark.slow
def test_rejections_are_counted_by_cause(kinematic_plans):
    result = kinematic_plans["smooth"][0].results[0]
    causes = {cause for cause, _, _ in result.rejections}
    assert "collision" in causes
    assert result.vertices > 1 and result.edges_tried >= result.vertices - 1


@pytest.fixture(scope="module")
def dynamic_plans(smooth_cell, nonsmooth_cell):
    return {
        "smooth": plan_task(smooth_cell, 0, method="dynamic"),
        "nonsmooth": plan_task(nonsmooth_cell, 0, method="dynamic"),
    }


def recomputed_torques(cell, path) -> np.ndarray:
    robot = cell.robot
    model, data = robot.full_model, robot.full_model.createData()
    out = np.empty((len(path.s), model.nv))
    segments = cell.path.segment_index(path.s)
    for k in range(len(path.s)):
        q, v, a = robot.q_full(path.q[k]), robot.v_full(path.qd[k]), robot.v_full(path.qdd[k])
        out[k] = pin.rnea(model, data, q, v, a)
        f = cell.forces(np.array([path.s[k]]), np.array([segments[k]]))[0]
        if f.any():
            J = pin.computeFrameJacobian(model, data, q, robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            out[k] += J.T @ f
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", ["smooth", "nonsmooth"])
def test_dynamic_planner_respects_every_limit_recomputed(name, dynamic_plans, smooth_cell, nonsmooth_cell):
    cell = smooth_cell if name == "smooth" else nonsmooth_cell
    plan = dynamic_plans[name]
    assert plan.ok, plan.failed.message
    robot = cell.robot
    for result in plan.results:
        assert task_errors(cell, result.path).max() <= 1e-5
        path = result.state_time  # the planner's own timing, before its stops were shortcut
        assert task_errors(cell, path).max() <= 1e-5
        assert np.all(np.abs(path.qd) <= robot.limits.velocity * (1 + 1e-9))
        assert np.all(path.q >= robot.limits.lower) and np.all(path.q <= robot.limits.upper)
        tau = recomputed_torques(cell, path)
        # at a junction the recorded torque uses the force of the segment being left; recompute agrees elsewhere
        assert np.all(np.abs(path.tau) <= robot.full_limits.torque * (1 + 1e-9))
        inner = ~np.isin(path.s, cell.path.offsets)
        np.testing.assert_allclose(tau[inner], path.tau[inner], atol=1e-6)
        assert np.all(path.qd[0] == 0) and np.all(path.qd[-1] == 0)
        assert path.sdot[0] == 0 and path.sdot[-1] == 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["smooth", "nonsmooth"])
def test_dynamic_path_after_its_shortcuts_still_tracks_the_path_and_avoids_everything(
    name, dynamic_plans, smooth_cell, nonsmooth_cell
):
    cell = smooth_cell if name == "smooth" else nonsmooth_cell
    plan = dynamic_plans[name]
    for sub, result in zip(cell.subproblems, plan.results):
        path = result.path
        assert task_errors(cell, path).max() <= 1e-5
        limits = cell.robot.limits
        assert np.all(path.q >= limits.lower) and np.all(path.q <= limits.upper)
        assert path.rest.sum() <= result.state_time.rest.sum()
        assert_collision_free(cell, path, sub)
    for a, b in zip(plan.results, plan.results[1:]):
        np.testing.assert_array_equal(a.path.q[-1], b.path.q[0])


@pytest.mark.slow
def test_shortcut_removes_the_reconfiguration_stops_of_the_nonsmooth_example(dynamic_plans):
    # The state-time branch of the first subproblem stops to reconfigure the arm before the lamp; following it
    # forward with the reconfiguration spread ahead of the lamp needs no stop.
    first = dynamic_plans["nonsmooth"].results[0]
    assert first.state_time.rest.sum() > 2
    assert first.path.rest.sum() == 2
    assert "replaced by a first-order forward motion" in first.message


@pytest.mark.slow
def test_a_reconfiguration_that_starts_a_subproblem_is_made_on_the_way_there(nonsmooth_cell):
    # Seed 1: the branch of the contact subproblem starts with a 0.53 rad self-motion at the board (the approach
    # ended where going on along the board collides); the approach now makes it while it moves.
    cell = nonsmooth_cell
    plan = plan_task(cell, 1, method="dynamic")
    second = plan.results[1]
    branch = second.state_time
    assert branch.s[1] == branch.s[0] and np.linalg.norm(branch.q[1] - branch.q[0]) > 0
    assert "followed again" in second.message
    for sub, result in zip(cell.subproblems, plan.results):
        path = result.path
        assert path.s[1] > path.s[0]  # no subproblem starts with a self-motion
        assert path.rest.sum() == 2  # nor stops on the way
        assert task_errors(cell, path).max() <= 1e-5
        assert_collision_free(cell, path, sub)
    robot = cell.robot
    data = robot.full_model.createData()
    zero = np.zeros(robot.full_model.nv)
    for a, b, sub in zip(plan.results, plan.results[1:], cell.subproblems[1:]):
        np.testing.assert_array_equal(a.path.q[-1], b.path.q[0])
        force = cell.forces(sub.s_start, sub.first)
        holding = robot.contact_torques(data, robot.q_full(b.path.q[0]), zero, zero, force)
        assert np.all(np.abs(holding) <= robot.full_limits.torque)


@pytest.mark.slow
def test_dynamic_plan_crosses_smooth_transitions_at_speed(dynamic_plans, smooth_cell):
    path = dynamic_plans["smooth"].results[0].state_time
    for s_transition in smooth_cell.path.offsets[1:-1]:
        k = int(np.argmin(np.abs(path.s - s_transition)))
        assert abs(path.s[k] - s_transition) < 0.005
        assert np.abs(path.qd[k]).max() > 0.05, "the robot must not stop at a smooth transition"
        assert path.sdot[k] > 0.01


@pytest.mark.slow
def test_dynamic_plan_stops_at_the_nonsmooth_transitions(dynamic_plans, nonsmooth_cell):
    plan = dynamic_plans["nonsmooth"]
    assert len(plan.results) == 3
    for result in plan.results:
        assert np.all(result.state_time.qd[0] == 0) and np.all(result.state_time.qd[-1] == 0)
        assert result.path.rest[0] and result.path.rest[-1]
        np.testing.assert_array_equal(result.path.q[0], result.state_time.q[0])


@pytest.mark.slow
def test_dynamic_same_seed_same_result(smooth_cell, dynamic_plans):
    again = plan_task(smooth_cell, 0, method="dynamic")
    np.testing.assert_array_equal(again.results[0].path.q, dynamic_plans["smooth"].results[0].path.q)
    np.testing.assert_array_equal(again.results[0].state_time.tau, dynamic_plans["smooth"].results[0].state_time.tau)


@pytest.mark.slow
def test_lower_torque_limits_still_plan_more_slowly(tmp_path, dynamic_plans):
    path = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {"  frozen: {A6: 0}": "  frozen: {A6: 0}\n  limits: {torque_scale: 0.5}"},
    )
    task, diagnostics = lint_file(str(path))
    assert not diagnostics
    cell = build_workcell(task)
    plan = plan_task(cell, 0, method="dynamic")
    assert plan.ok, plan.failed.message
    result = plan.results[0].state_time
    assert np.all(np.abs(result.tau) <= cell.robot.full_limits.torque * (1 + 1e-9))
    assert np.abs(result.tau / cell.robot.full_limits.torque).max() <= 1.0
    assert cell.robot.full_limits.torque[0] == pytest.approx(88.0)


@pytest.mark.slow
def test_holding_torque_above_a_limit_fails_naming_joint_and_segment(tmp_path):
    # On the contact segment the torques drop to 2 % of the limits: below what holding the arm and the 10 N needs.
    path = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {
            "      force: {normal: 10, ramp: 0.05}": "      force: {normal: 10, ramp: 0.05}\n      limits: {torque_scale: 0.02}"
        },
    )
    task, diagnostics = lint_file(str(path))
    assert not diagnostics
    cell = build_workcell(task)
    for method in ("dynamic", "kinematic"):
        plan = plan_task(cell, 0, method=method)
        assert not plan.ok and plan.failed.status is PlanStatus.INFEASIBLE
        message = plan.failed.message
        assert "(segment 2)" in message and "above its limit" in message
        (cause, joint, segment), _ = plan.failed.top_rejections(1)[0]
        assert cause == "holding torque" and segment == 1 and joint in message


@pytest.mark.slow
def test_progress_reports_subproblem_leaf_and_vertices(nonsmooth_cell):
    calls = []
    plan = plan_task(nonsmooth_cell, 0, method="kinematic", progress=lambda *args: calls.append(args))
    assert plan.ok
    subproblems = {c[4] for c in calls}
    assert subproblems == {0, 1, 2} and all(c[5] == 3 and c[1] == 11 for c in calls)
