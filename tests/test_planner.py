"""The planners on the two whiteboard experiments: exact tracking, limits, collisions, determinism, failures; the
typed planner core: motion kinds, frozen edges, the registry, the refine step and the deadline inside an edge."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, replace

import numpy as np
import pinocchio as pin
import pytest
from conftest import EXAMPLES, task_variant

from tcmpc.errors import TcmpcError
from tcmpc.lint.driver import lint_file
from tcmpc.model.kinematics import Kinematics
from tcmpc.model.workcell import build_workcell, start_configuration
from tcmpc.plan.budget import NEVER, Budget, Deadline, TimeLimitReached
from tcmpc.plan.checks import SampleChecker
from tcmpc.plan.driver import plan_task
from tcmpc.plan.dynamic import DynamicSearch
from tcmpc.plan.edges import Edge, MotionKind, SecondOrderEdge
from tcmpc.plan.motion import Steering, first_order_edge, loop_closure, self_motion_edge, wait_edge
from tcmpc.plan.problem import build_problem
from tcmpc.plan.refine import Refinement, refine, refine_across
from tcmpc.plan.registry import METHODS, PLANNERS, PlanRequest, UnknownPlanner, planner
from tcmpc.plan.result import PlannedPath, PlanStatus
from tcmpc.plan.search import Goals, grow
from tcmpc.plan.tcmp import KinematicSearch
from tcmpc.verify.certificate import _Clearance
from tcmpc.verify.contact import coulomb_friction, surface_properties

#: A time limit no test run reaches [s]: what a seed plans must not depend on how loaded the machine is.
UNHURRIED = 1e6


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
        name: [plan_task(cell, seed, method="kinematic", time_limit=UNHURRIED) for seed in (0, 1)]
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
    again = plan_task(smooth_cell, 0, method="kinematic", time_limit=UNHURRIED)
    first = kinematic_plans["smooth"][0]
    for a, b in zip(first.results, again.results):
        np.testing.assert_array_equal(a.path.q, b.path.q)
        np.testing.assert_array_equal(a.path.s, b.path.s)
    other = kinematic_plans["smooth"][1]
    assert not np.array_equal(other.results[0].path.q[-1], first.results[0].path.q[-1])


@pytest.mark.slow
@pytest.mark.parametrize("example", ["whiteboard_smooth", "whiteboard_nonsmooth"])
def test_naive_baseline_fails_on_the_lamp(example, tmp_path):
    # The nonsmooth example hangs its lamp 5.5 cm higher than the smooth one, out of its forearm's way (with the
    # marker held towards the board, the lamp of the smooth example makes its planning several times slower).
    high, low = "      pose: {xyz: [0.40, 0.05, 1.02]}\n", "      pose: {xyz: [0.40, 0.05, 0.965]}\n"
    path = task_variant(
        EXAMPLES / f"{example}.yaml", tmp_path, {high: low} if example == "whiteboard_nonsmooth" else {}
    )
    task, diagnostics = lint_file(str(path))
    assert task is not None and not diagnostics
    plan = plan_task(build_workcell(task), 0, method="naive")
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
        "smooth": plan_task(smooth_cell, 0, method="dynamic", time_limit=UNHURRIED),
        "nonsmooth": plan_task(nonsmooth_cell, 0, method="dynamic", time_limit=UNHURRIED),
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
            mu = float(surface_properties(cell.task, np.array([segments[k]]))[1][0])
            out[k] += J.T @ (f - coulomb_friction(mu, f, J @ v))  # the arm overcomes the surface's friction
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
def test_shortcut_never_adds_stops_and_says_when_it_removes_some(dynamic_plans):
    replaced = 0
    for plan in dynamic_plans.values():
        for result in plan.results:
            assert result.path.rest.sum() <= result.state_time.rest.sum()
            fewer = result.path.rest.sum() < result.state_time.rest.sum()
            assert fewer == ("replaced by a first-order forward motion" in result.message)
            replaced += fewer
    # the branches of the two examples stop on the way (to reconfigure the arm before the lamp)
    assert replaced > 0


def _joined(*paths: PlannedPath) -> PlannedPath:
    """Paths run one after the other (each starts where the one before ends)."""
    return PlannedPath(
        *(
            np.concatenate([getattr(paths[0], f)] + [getattr(p, f)[1:] for p in paths[1:]])
            for f in ("s", "q", "t", "rest")
        )
    )


@pytest.mark.slow
def test_a_reconfiguration_that_starts_a_subproblem_is_made_on_the_way_there(nonsmooth_cell, kinematic_plans):
    # Constructed: the approach (subproblem 1) of a found plan ends with a self-motion at the board, from q_a to
    # q_c, and the contact subproblem starts with the self-motion back to q_a, then runs as planned. Refined across
    # the subproblems, the approach makes that reconfiguration while it moves: neither subproblem stops on the way.
    cell = nonsmooth_cell
    found = kinematic_plans["nonsmooth"][0]
    first, second = found.results[0], found.results[1]
    sub1, sub2 = cell.subproblems[0], cell.subproblems[1]
    q_a, t_a = first.path.q[-1], float(first.path.t[-1])
    at_the_board = build_problem(cell, sub2, q_a, t_a)
    kin, checker = Kinematics(cell.robot), SampleChecker(at_the_board)
    for joint in range(cell.robot.nq):  # the first joint direction whose null-space motion passes the checks
        edge = self_motion_edge(at_the_board, kin, checker, q_a, t_a, 0, np.eye(cell.robot.nq)[joint], 0.3)
        if isinstance(edge, Edge):
            break
    assert isinstance(edge, Edge) and edge.kind is MotionKind.SELF_MOTION
    ends = np.zeros(len(edge.s), dtype=bool)
    ends[[0, -1]] = True
    there = PlannedPath(edge.s.copy(), edge.q.copy(), edge.t.copy(), ends)
    back = PlannedPath(edge.s.copy(), edge.q[::-1].copy(), edge.t.copy(), ends)
    problems = [build_problem(cell, sub1, first.path.q[0]), build_problem(cell, sub2, edge.q[-1])]
    results = [replace(first, path=_joined(first.path, there)), replace(second, path=_joined(back, second.path))]
    assert results[1].path.s[1] == results[1].path.s[0]  # the contact subproblem starts with a self-motion

    refined = refine_across(problems, results, (Refinement.SHORTCUT, Refinement.RELAX), NEVER)

    assert "followed again" in refined[1].message
    for sub, result in zip((sub1, sub2), refined):
        path = result.path
        assert path.s[1] > path.s[0]  # no subproblem starts with a self-motion
        assert path.rest.sum() == 2  # nor stops on the way
        assert task_errors(cell, path).max() <= 1e-5
        assert_collision_free(cell, path, sub)
    np.testing.assert_array_equal(refined[0].path.q[-1], refined[1].path.q[0])
    robot = cell.robot
    data = robot.full_model.createData()
    zero = np.zeros(robot.full_model.nv)
    holding = robot.contact_torques(
        data, robot.q_full(refined[1].path.q[0]), zero, zero, cell.forces(sub2.s_start, sub2.first)
    )
    assert np.all(np.abs(holding) <= robot.full_limits.torque)


@pytest.mark.slow
def test_dynamic_plan_crosses_smooth_transitions_at_speed(dynamic_plans, smooth_cell):
    path = dynamic_plans["smooth"].results[0].state_time
    for s_transition in smooth_cell.path.offsets[1:-1]:
        k = int(np.argmin(np.abs(path.s - s_transition)))
        assert abs(path.s[k] - s_transition) <= smooth_cell.task.planner.step  # the grid point at the transition
        # the robot must not stop at a smooth transition: the tip moves along the path, and so do the joints
        assert path.sdot[k] > 0.0 and np.any(path.qd[k] != 0.0)
        assert not path.rest[k]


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
    again = plan_task(smooth_cell, 0, method="dynamic", time_limit=UNHURRIED)
    np.testing.assert_array_equal(again.results[0].path.q, dynamic_plans["smooth"].results[0].path.q)
    np.testing.assert_array_equal(again.results[0].state_time.tau, dynamic_plans["smooth"].results[0].state_time.tau)


@pytest.mark.slow
def test_a_segments_torque_scale_is_the_planners_limit_there_and_the_plan_keeps_it(tmp_path):
    path = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {
            "      force: {normal: 10, ramp: 0.05}": "      force: {normal: 10, ramp: 0.05}\n      limits: {torque_scale: 0.5}"
        },
    )
    task, diagnostics = lint_file(str(path))
    assert not diagnostics
    cell = build_workcell(task)
    nominal = cell.robot.full_limits.torque
    for k in range(cell.limits.segments):
        np.testing.assert_array_equal(cell.limits.on_segment(k).torque, 0.5 * nominal if k == 1 else nominal)
        np.testing.assert_array_equal(cell.limits.on_segment(k).velocity, cell.robot.limits.velocity)
    q0 = start_configuration(cell, np.random.default_rng(0))
    problem = build_problem(cell, cell.subproblems[0], q0)
    for g, segment in enumerate(problem.segment):
        np.testing.assert_array_equal(problem.torque_limit[g], cell.limits.on_segment(int(segment)).torque)
    plan = plan_task(cell, 0, method="dynamic")
    assert plan.ok, plan.failed.message
    branch = plan.results[0].state_time
    segments = np.minimum(cell.path.segment_index(branch.s), cell.subproblems[0].last)
    limit = np.array([cell.limits.on_segment(int(k)).torque for k in segments])
    assert np.all(np.abs(branch.tau) <= limit * (1 + 1e-9))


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


# --- the typed planner core -------------------------------------------------------------------------------------


def _start(cell, sub: int = 0):
    """The problem of subproblem `sub` from the task's start configuration, its kinematics and checker."""
    problem = build_problem(cell, cell.subproblems[sub], start_configuration(cell, np.random.default_rng(0)))
    return problem, Kinematics(cell.robot), SampleChecker(problem)


_STEP = {MotionKind.FORWARD: 1, MotionKind.BACKWARD: -1}


def assert_edge_follows_its_kind(edge: Edge) -> None:
    assert isinstance(edge.kind, MotionKind)
    if edge.kind.on_one_leaf:
        assert edge.leaf_to == edge.leaf_from and np.all(edge.s == edge.s[0])
    elif edge.kind in _STEP:
        assert edge.leaf_to - edge.leaf_from == _STEP[edge.kind]
        assert np.all(np.diff(edge.s) * _STEP[edge.kind] > 0)
    else:
        assert edge.kind is MotionKind.SECOND_ORDER and abs(edge.leaf_to - edge.leaf_from) == 1


@pytest.mark.slow
def test_the_edges_of_a_grown_tree_have_the_kinds_their_motion_has(smooth_cell):
    problem, kin, checker = _start(smooth_cell)
    search = KinematicSearch(problem, kin, checker, np.random.default_rng(0))
    for tried in range(1, 201):
        search.extend(tried)
    edges = [v.edge for v in search.tree.vertices[1:]]
    assert edges and {e.kind for e in edges} <= {MotionKind.FORWARD, MotionKind.BACKWARD, MotionKind.SELF_MOTION}
    for edge in edges:
        assert_edge_follows_its_kind(edge)
        assert type(edge) is Edge


@pytest.mark.slow
def test_the_edges_of_the_state_time_tree_carry_their_state(smooth_cell):
    problem, kin, checker = _start(smooth_cell)
    search = DynamicSearch(problem, kin, checker, np.random.default_rng(0))
    for tried in range(1, 201):
        search.extend(tried)
    edges = [v.edge for v in search.tree.vertices[1:]]
    assert any(e.kind is MotionKind.SECOND_ORDER for e in edges)
    nq, nv = smooth_cell.robot.nq, smooth_cell.robot.full_model.nv
    for edge in edges:
        assert isinstance(edge, SecondOrderEdge)
        assert_edge_follows_its_kind(edge)
        m = len(edge.s)
        assert edge.sdot.shape == edge.sddot.shape == (m,)
        assert edge.qd.shape == edge.qdd.shape == edge.q_prime.shape == (m, nq) and edge.tau.shape == (m, nv)
        if edge.kind is MotionKind.SECOND_ORDER:  # q-dot = q' s-dot (eq. 12)
            np.testing.assert_allclose(edge.qd, edge.q_prime * edge.sdot[:, None])
        assert isinstance(edge.reversal, bool) and isinstance(edge.continues, bool)


def test_each_motion_generator_makes_its_kind(smooth_cell):
    problem, kin, checker = _start(smooth_cell)
    q0, nq = problem.q_start, smooth_cell.robot.nq
    zero = np.zeros(nq)
    forward = first_order_edge(problem, kin, checker, q0, 0.0, 0, 1, Steering(zero, zero))
    self_motion = self_motion_edge(problem, kin, checker, q0, 0.0, 0, np.eye(nq)[0], 0.05)
    wait = wait_edge(problem, checker, q0, 0.0, 0, 0.1)
    closure = loop_closure(problem, kin, checker, q0, self_motion.end.copy(), 0)
    kinds = [MotionKind.FORWARD, MotionKind.SELF_MOTION, MotionKind.WAIT, MotionKind.CLOSURE]
    for edge, kind in zip((forward, self_motion, wait, closure), kinds):
        assert isinstance(edge, Edge), edge
        assert edge.kind is kind
        assert_edge_follows_its_kind(edge)
    np.testing.assert_array_equal(closure.end, self_motion.end)


def test_edges_are_frozen_and_changed_only_into_new_ones(smooth_cell):
    problem, kin, checker = _start(smooth_cell)
    zero = np.zeros(smooth_cell.robot.nq)
    edge = first_order_edge(problem, kin, checker, problem.q_start, 0.0, 0, 1, Steering(zero, zero))
    with pytest.raises(FrozenInstanceError):
        edge.kind = MotionKind.BACKWARD
    with pytest.raises(FrozenInstanceError):
        edge.t = edge.t + 1.0
    for array in (edge.s, edge.q, edge.t, edge.w_end):
        with pytest.raises(ValueError):
            array[0] = 0.0
    later = replace(edge, t=edge.t + 1.0)
    np.testing.assert_array_equal(later.t, edge.t + 1.0)
    assert edge.t[0] == 0.0 and later.kind is edge.kind


def test_the_registry_holds_every_planner_and_refuses_an_unknown_method(smooth_cell):
    assert set(PLANNERS) == {"kinematic", "dynamic", "cyclic", "naive"}
    for name in METHODS:
        assert planner(name).name == name
    assert planner("kinematic").cycle_end == "cyclic" and planner("dynamic").cycle_end is None
    with pytest.raises(UnknownPlanner) as refused:
        plan_task(smooth_cell, 0, method="rrt")
    error = refused.value
    assert isinstance(error, TcmpcError) and error.method == "rrt" and error.known == METHODS
    assert all(name in str(error) for name in METHODS) and "planner.method" in str(error)


@pytest.fixture(scope="module")
def endless_checks_cell(smooth_task):
    """The smooth whiteboard with a ball 4 m away from the robot that jumps by 1 m in the first nanosecond: a motion
    at the start may have it anywhere on the way, so its checks advance by about 4 m / (1e9 m/s x its duration)
    at a time, some 1e5 checks for the first step alone."""
    from tcmpc.task import model as tm

    ball = tm.Obstacle(
        name="ball",
        sphere=tm.Sphere(0.05),
        motion=(tm.Waypoint(0.0, (0.0, 0.0, 5.0)), tm.Waypoint(1e-9, (0.0, 0.0, 6.0))),
    )
    scene = replace(smooth_task.scene, obstacles=(*smooth_task.scene.obstacles, ball))
    return build_workcell(replace(smooth_task, scene=scene))


def test_the_deadline_stops_an_edge_inside_its_collision_checks(endless_checks_cell):
    problem, kin, _ = _start(endless_checks_cell)
    checker = SampleChecker(problem, Deadline.after(0.2))
    assert checker.max_obstacle_speed > 0.99e9  # the first step alone needs more checks than 0.2 s allow
    zero = np.zeros(endless_checks_cell.robot.nq)
    with pytest.raises(TimeLimitReached) as stopped:
        first_order_edge(problem, kin, checker, problem.q_start, 0.0, 0, 1, Steering(zero, zero))
    assert stopped.value.limit == 0.2 and "time_limit" in str(stopped.value)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["kinematic", "dynamic", "naive"])
def test_a_planner_stops_at_its_time_limit_inside_an_edge(endless_checks_cell, method):
    plan = plan_task(endless_checks_cell, 0, method=method, time_limit=2.0)
    assert not plan.ok
    failed = plan.failed
    assert failed.status is PlanStatus.TIMEOUT and failed.message.startswith(PlanStatus.TIMEOUT.value)
    # no extension completed: the first one was stopped inside
    assert failed.edges_tried == 0 and failed.furthest_leaf == 0


def test_a_search_past_its_deadline_reports_a_timeout(smooth_cell):
    problem, _, _ = _start(smooth_cell)
    passed = Deadline(0.0, 1.0)  # long gone
    request = PlanRequest(problem, Budget(passed, 100), 0, problem.q_start)
    result = PLANNERS["kinematic"].search(request, np.random.default_rng(0))
    assert result.status is PlanStatus.TIMEOUT and result.edges_tried == 0


@pytest.mark.slow
def test_a_deadline_that_passes_after_a_branch_was_found_fails_the_search(smooth_cell, kinematic_plans):
    # Returning the best branch so far would make the bytes of a build depend on the machine's speed.
    found = kinematic_plans["smooth"][0].results[0]
    problem, _, _ = _start(smooth_cell)
    goals = Goals()
    goals.add(found.path, tried=1000)  # still looking for better branches
    result = grow(
        problem,
        np.random.default_rng(0),
        Budget(Deadline(0.0, 1.0), 100),
        KinematicSearch,
        method="kinematic",
        seed=0,
        goals=goals,
    )
    assert result.status is PlanStatus.TIMEOUT
    assert "1 branch(es) had been found" in result.message and "planner.time_limit" in result.message


@pytest.mark.slow
def test_a_refinement_the_deadline_cuts_short_fails_rather_than_return_a_path_that_depends_on_the_clock(
    smooth_cell, kinematic_plans
):
    found = kinematic_plans["smooth"][0].results[0]
    problem = build_problem(smooth_cell, smooth_cell.subproblems[0], found.path.q[0])
    passed = Deadline(0.0, 1.0)
    cut = refine(problem, found, (Refinement.SHORTCUT, Refinement.RELAX), passed)
    assert cut.status is PlanStatus.TIMEOUT and "planner.time_limit" in cut.message
    assert refine(problem, found, (), passed) is found  # nothing to refine: the result itself


@pytest.mark.parametrize("cell_name", ["smooth_cell", "nonsmooth_cell"])
def test_no_pair_distance_changes_faster_than_its_motion_bound(cell_name, request):
    cell = request.getfixturevalue(cell_name)
    world, robot = cell.world, cell.robot
    rng = np.random.default_rng(5)
    data = robot.model.createData()
    for segment in range(len(cell.task.task.path)):
        profile = world.distance_profile(segment)
        for q in rng.uniform(robot.limits.lower, robot.limits.upper, size=(20, robot.nq)):
            dq = rng.normal(size=robot.nq) * 0.05
            change = world.free_distances(q + dq, segment, 0.0, data) - world.free_distances(q, segment, 0.0, data)
            # both configurations clear of each pair (a penetration depth is no distance)
            clear = (world.free_distances(q, segment, 0.0, data) > -world.required[profile.indices]) & (
                world.free_distances(q + dq, segment, 0.0, data) > -world.required[profile.indices]
            )
            bound = profile.motion @ np.abs(dq)
            assert (np.abs(change[clear]) <= bound[clear] + 1e-9).all()
            assert (bound[profile.motion.any(axis=1)] > 0).all()


def test_a_checked_motion_keeps_every_pair_clear_between_its_checks(smooth_cell):
    problem, _, checker = _start(smooth_cell)
    world, robot = smooth_cell.world, smooth_cell.robot
    rng = np.random.default_rng(6)
    segment = int(problem.segment[0])
    accepted = 0
    for _ in range(20):
        q_to = problem.q_start + rng.normal(size=robot.nq) * 0.3
        if checker.collision(problem.q_start, q_to, 0.0, 0.0, segment, 0.0) is not None:
            continue
        accepted += 1
        assert world.first_collision(q_to, segment, 0.0) is None  # its end keeps the margin of a single check
        for a in np.linspace(0.0, 1.0, 201):
            free = world.free_distances(problem.q_start + a * (q_to - problem.q_start), segment, 0.0)
            assert free.min() >= -1e-12
    assert accepted > 0


class _CountingWorld:
    """The cell's collision world with its distance queries counted."""

    def __init__(self, world):
        self.world, self.queries = world, 0

    def __getattr__(self, name):
        return getattr(self.world, name)

    def free_distances(self, *args):
        self.queries += 1
        return self.world.free_distances(*args)


def test_motions_from_a_checked_configuration_start_from_its_remembered_distances(smooth_cell):
    problem, _, checker = _start(smooth_cell)
    checker.world = counting = _CountingWorld(smooth_cell.world)
    segment, q0 = int(problem.segment[0]), problem.q_start
    rng = np.random.default_rng(7)
    ends = [q0 + rng.normal(size=q0.shape) * 1e-3 for _ in range(3)]
    assert checker.collision(q0, ends[0], 0.0, 0.0, segment, 0.0) is None
    assert checker.collision(q0, ends[1], 0.0, 0.0, segment, 0.0) is None  # q0 was checked: no query for it
    for end in ends[:2]:  # and every tree vertex reached stays remembered, not only the last one
        assert checker.collision(end, ends[2], 0.0, 0.0, segment, 0.0) is None
    assert counting.queries == 1


def test_a_motion_checked_again_gives_the_same_answer_without_a_query(smooth_cell):
    problem, _, checker = _start(smooth_cell)
    checker.world = counting = _CountingWorld(smooth_cell.world)
    segment, q0 = int(problem.segment[0]), problem.q_start
    rng = np.random.default_rng(9)
    for _ in range(50):  # a motion into an obstacle
        far = q0 + rng.normal(size=q0.shape) * 1.0
        first = checker.collision(q0, far, 0.0, 0.0, segment, 0.1)
        if first is not None:
            break
    assert first is not None
    queries = counting.queries
    again = checker.collision(q0, far, 0.0, 0.0, segment, 0.2)
    assert again is not None and again == replace(first, s=0.2) and counting.queries == queries


def test_chained_checked_motions_keep_every_pair_clear_all_along(smooth_cell):
    problem, _, checker = _start(smooth_cell)
    world = smooth_cell.world
    segment = int(problem.segment[0])
    rng = np.random.default_rng(8)
    vertices, accepted = [problem.q_start], 0
    for _ in range(60):
        q_from = vertices[int(rng.integers(len(vertices)))]  # extend from any vertex, as a tree does
        q_to = q_from + rng.normal(size=q_from.shape) * 0.05
        if checker.collision(q_from, q_to, 0.0, 0.0, segment, 0.0) is not None:
            continue
        vertices.append(q_to)
        accepted += 1
        for a in np.linspace(0.0, 1.0, 41):
            assert world.free_distances(q_from + a * (q_to - q_from), segment, 0.0).min() >= -1e-12
    assert accepted > 10
