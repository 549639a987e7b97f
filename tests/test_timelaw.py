"""The time law on planned paths: limits at every output sample, rest where it must be, T* as the reference."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import EXAMPLES, task_variant

from tcmpc.join import join
from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.timelaw.geometric import split_pieces
from tcmpc.timelaw.law import time_task
from tcmpc.timelaw.piece import LawOptions, PieceRequest, time_piece
from tcmpc.timelaw.reference import TimeLawInfeasible
from tcmpc.timelaw.stops import StopReason, between_pieces
from tcmpc.verify.contact import coulomb_friction, surface_properties
from tcmpc.verify.rests import rests_inside


@pytest.fixture(scope="module")
def smooth_plan(smooth_kinematic_plan):
    return smooth_kinematic_plan


@pytest.fixture(scope="module")
def timed(smooth_cell, smooth_plan):
    return time_task(smooth_cell, smooth_plan)


def within_rates(cell, tr) -> None:
    """Every sample's acceleration, and the jerk and torque rate between every two consecutive samples (under the
    stricter limit of the two), are within the robot's limits (with the segments' scales)."""
    acceleration, jerk, torque_rate = cell.limits.rates_along(np.maximum(tr.segment, 0))
    active, dt = cell.robot.active_index, np.diff(tr.t)[:, None]
    qdd = tr.qdd[:, active]
    assert np.all(np.abs(qdd) <= acceleration * (1 + 1e-9))
    assert np.all(np.abs(np.diff(qdd, axis=0)) / dt <= np.minimum(jerk[1:], jerk[:-1]) * (1 + 1e-9))
    assert np.all(np.abs(np.diff(tr.tau, axis=0)) / dt <= np.minimum(torque_rate[1:], torque_rate[:-1]) * (1 + 1e-9))


def independent_torques(cell, tr) -> np.ndarray:
    robot = cell.robot
    model, data = robot.full_model, robot.full_model.createData()
    out = np.empty_like(tr.tau)
    _, mu = surface_properties(cell.task, tr.segment)
    for k in range(len(tr)):
        out[k] = pin.rnea(model, data, tr.q[k], tr.qd[k], tr.qdd[k])
        J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        # The arm overcomes the surface's friction on the sliding tip.
        out[k] += J.T @ (tr.force[k] - coulomb_friction(mu[k], tr.force[k], J @ tr.qd[k]))
    return out


def within_limits(cell, tr) -> None:
    """Every sample's torques (recomputed by inverse dynamics with the contact term), velocities and positions are
    within the robot's limits; the samples are one output period apart."""
    robot = cell.robot
    tau = independent_torques(cell, tr)
    np.testing.assert_allclose(tau, tr.tau, atol=1e-8)
    assert np.all(np.abs(tau) <= robot.full_limits.torque * (1 + 1e-9))
    assert np.all(np.abs(tr.qd) <= robot.full_limits.velocity * (1 + 1e-9))
    assert np.all(tr.q >= robot.full_limits.lower) and np.all(tr.q <= robot.full_limits.upper)
    assert np.allclose(np.diff(tr.t), tr.period)


def pieces_of(timed) -> list:
    return [p for sp in timed.subproblems for p in sp.pieces]


@pytest.mark.slow
def test_every_output_sample_is_within_the_limits(smooth_cell, timed):
    tr = join(timed, smooth_cell.robot)
    within_limits(smooth_cell, tr)
    assert tr.period == pytest.approx(1e-3)


@pytest.mark.slow
def test_rest_at_the_ends_and_at_every_rest_point(smooth_cell, timed):
    tr = join(timed, smooth_cell.robot)
    assert np.all(tr.qd[0] == 0) and np.all(tr.qd[-1] == 0)
    assert np.all(tr.qd[tr.rest] == 0)
    assert tr.rest[0] and tr.rest[-1]


@pytest.mark.slow
def test_task_is_tracked_at_the_output_rate(smooth_cell, timed):
    tr = join(timed, smooth_cell.robot)
    assert np.linalg.norm(tr.tip - tr.tip_d, axis=1).max() < 1e-6


@pytest.mark.slow
def test_the_law_is_never_faster_than_toppra_on_the_same_path(smooth_cell, smooth_plan, timed):
    reference = time_task(smooth_cell, smooth_plan, reference_only=True)
    for law, optimal in zip(pieces_of(timed), pieces_of(reference), strict=True):
        # toppra's law alone is T* itself; the law under every limit is never faster.
        assert optimal.law == "toppra" and optimal.duration == optimal.time_optimal
        assert law.time_optimal == pytest.approx(optimal.time_optimal) and law.time_optimal < law.duration, law
        assert law.law == "casadi", law


@pytest.mark.slow
def test_the_time_law_says_which_joint_and_where_no_timing_exists(smooth_cell, smooth_plan, tmp_path):
    path = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {"  frozen: {A6: 0}": "  frozen: {A6: 0}\n  limits: {joints: {A2: {torque: 5}}}"},
    )
    task, _ = lint_file(str(path))
    weak = build_workcell(task)
    piece = split_pieces(smooth_plan.results[0].path)[0]
    with pytest.raises(TimeLawInfeasible) as info:
        time_piece(weak, PieceRequest(weak.subproblems[0], piece, "piece"), LawOptions(1e-3))
    assert info.value.joint == "A2" and info.value.s is not None
    assert "A2" in str(info.value) and "s = " in str(info.value) and "no timing can be feasible" in str(info.value)


@pytest.fixture(scope="module")
def nonsmooth_plan(nonsmooth_cell):
    return plan_task(nonsmooth_cell, 0, method="kinematic")


@pytest.fixture(scope="module")
def nonsmooth_timed(nonsmooth_cell, nonsmooth_plan):
    return time_task(nonsmooth_cell, nonsmooth_plan)


@pytest.mark.slow
def test_force_is_built_up_and_released_at_rest(nonsmooth_cell, nonsmooth_timed):
    from tcmpc.timelaw.dwell import _closing_time

    tr = join(nonsmooth_timed, nonsmooth_cell.robot)
    labels = tr.phases
    build_up = [k for k, label in enumerate(labels) if label.startswith("force 0 -> 10 N")]
    release = [k for k, label in enumerate(labels) if label.startswith("force 10 -> 0 N")]
    assert len(build_up) == 1 and len(release) == 1
    rate = nonsmooth_cell.task.time_law.force_rate
    for k, (f0, f1) in ((build_up[0], (0, 10)), (release[0], (10, 0))):
        rows = np.flatnonzero(tr.phase == k)
        force = np.linalg.norm(tr.force[rows], axis=1)
        assert force[-1] == pytest.approx(f1) and abs(force[0] - f0) < 0.01
        assert np.all(tr.qd[rows] == 0)  # at rest all along
        assert np.abs(np.diff(force)).max() / tr.period <= rate * (1 + 1e-9)  # never faster than force_rate
        # As long as the force rate needs; the build-up on arriving, as long as the references' stand-off needs to
        # close within the limits' share, which is longer here.
        closing = _closing_time(
            nonsmooth_cell, tr.q[rows[-1]], int(tr.segment[rows[-1]]), np.zeros(3), tr.force[rows[-1]]
        )
        expected = max(1.875 * 10 / rate, closing) if f0 == 0 else 1.875 * 10 / rate
        assert len(rows) * tr.period == pytest.approx(expected, abs=2 * tr.period)
        assert (closing > 1.875 * 10 / rate) == (f0 == 0)


@pytest.mark.slow
def test_every_row_that_presses_a_force_is_labelled_with_a_contact_segment(nonsmooth_cell, nonsmooth_timed):
    # The release at rest at the end of the contact segment belongs to that segment, not to the free one after it.
    tr = join(nonsmooth_timed, nonsmooth_cell.robot)
    path = nonsmooth_cell.task.task.path
    pressing = np.flatnonzero(np.linalg.norm(tr.force, axis=1) > 0)
    assert len(pressing) > 0
    for k in pressing:
        segment = int(tr.segment[k])
        assert path[segment].contact is not None, (k, tr.t[k], segment)
        offsets = nonsmooth_cell.path.offsets
        assert offsets[segment] - 1e-9 <= tr.s[k] <= offsets[segment + 1] + 1e-9, (k, tr.s[k], segment)


@pytest.mark.slow
def test_approach_and_retract_moves(tmp_path):
    path = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {
            "  start: [0.45, -0.30, 0.50]": "  start: [0.45, -0.30, 0.50]\n"
            "  approach: {q: [-40, -10, 0, 90, 0, -60]}\n"
            "  retract: {q: [40, -10, 0, 90, 0, -60], acceleration: 60}"
        },
    )
    task, diagnostics = lint_file(str(path))
    assert not diagnostics, diagnostics
    cell = build_workcell(task)
    plan = plan_task(cell, 0, method="kinematic")
    timed = time_task(cell, plan)
    tr = join(timed, cell.robot)
    assert tr.phases[0] == "approach" and tr.phases[-1] == "retract"
    # the task's start and end are rests inside the trajectory now, the task's own; the certificate counts them too
    assert timed.stops[0].reason is StopReason.TASK_START and timed.stops[-1].reason is StopReason.TASK_END
    assert timed.stops[0].asked and timed.stops[-1].asked
    assert len(timed.stops) == len(rests_inside(tr))
    home = cell.robot.q_full(cell.robot.to_model_units([-40, -10, 0, 90, 0, -60]))
    away = cell.robot.q_full(cell.robot.to_model_units([40, -10, 0, 90, 0, -60]))
    np.testing.assert_allclose(tr.q[0], home, atol=1e-12)
    np.testing.assert_allclose(tr.q[-1], away, atol=1e-12)
    approach = np.flatnonzero(tr.phase == 0)
    np.testing.assert_allclose(tr.q[approach[-1]], cell.robot.q_full(plan.q_start), atol=1e-9)
    assert np.all(tr.qd[[0, -1]] == 0)
    assert np.all(np.abs(tr.tau) <= cell.robot.full_limits.torque)


def test_round_off_does_not_split_a_path():
    from tcmpc.plan.result import PlannedPath
    from tcmpc.timelaw.geometric import JointPath

    q = np.linspace(0.0, 1.0, 101)[:, None] * np.ones((1, 6))
    q[50] += 5e-9 * np.array([1, -1, 1, -1, 1, -1])  # a wobble of round-off size
    q = np.insert(q, 51, q[50] + 1e-9, axis=0)  # and a near-duplicate sample
    s = np.linspace(0.0, 0.5, len(q))
    rest = np.zeros(len(q), dtype=bool)
    rest[[0, -1]] = True
    pieces = split_pieces(PlannedPath(s, q, s.copy(), rest))
    assert len(pieces) == 1 and isinstance(pieces[0], JointPath)
    assert pieces[0].length == pytest.approx(np.sqrt(6), rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["whiteboard_smooth", "whiteboard_nonsmooth"])
def test_on_the_examples_own_plans_the_law_holds_every_limit_at_every_sample(name):
    # The examples as they are built (their own method and seed): torques, velocities, accelerations, jerks and
    # torque rates at every output sample, the samples leaving and reaching rest and the force build-ups included.
    task, _ = lint_file(str(EXAMPLES / f"{name}.yaml"))
    cell = build_workcell(task)
    plan = plan_task(cell)
    timed = time_task(cell, plan)
    pieces = pieces_of(timed)
    assert all(p.time_optimal < p.duration for p in pieces)  # never faster than toppra's T*
    tr = join(timed, cell.robot)
    within_rates(cell, tr)
    # A force build-up may start between two samples, where a piece came to rest: wherever the robot moves the
    # force is still the task's f_d(s); it departs from it only at rest.
    moving = np.abs(tr.qd).max(axis=1) > 0.0
    np.testing.assert_allclose(tr.force[moving], cell.forces(tr.s[moving], tr.segment[moving]), atol=1e-12)
    within_limits(cell, tr)
    assert np.all(tr.qd[tr.rest] == 0)


@pytest.mark.slow
def test_the_law_bounds_each_intervals_rates_by_its_fraction_of_the_limits(smooth_cell, smooth_plan):
    from tcmpc.timelaw.piece import prepare_piece
    from tcmpc.timelaw.rated import rate_limited_law

    piece = split_pieces(smooth_plan.results[0].path)[0]
    prepared = prepare_piece(smooth_cell, smooth_cell.subproblems[0], piece, "piece", 1e-3)
    dynamics, reference = prepared.dynamics, prepared.reference
    assert dynamics.torque_rate_max is not None

    def rates(law) -> np.ndarray:
        """|change of each torque across each grid interval| / the interval's duration [Nm/s]."""
        x, dlam = law.x, np.diff(dynamics.lam)
        u = np.diff(x) / (2 * dlam)
        left = dynamics.A[:-1] * u[:, None] + dynamics.B[:-1] * x[:-1, None] + dynamics.C[:-1]
        right = dynamics.A[1:] * u[:, None] + dynamics.B[1:] * x[1:, None] + dynamics.C[1:]
        dt = 2 * dlam / (np.sqrt(x[:-1]) + np.sqrt(x[1:]))
        return np.abs(right - left) / dt[:, None]

    limit = np.minimum(dynamics.torque_rate_max[1:], dynamics.torque_rate_max[:-1])
    durations = []
    for fraction in (0.4, 0.2):
        law = rate_limited_law(dynamics, reference.duration, 0.25 * reference.x, fraction)
        assert law.ok, law.status
        assert np.all(rates(law) <= fraction * limit * (1 + 1e-6))
        durations.append(law.duration)
    # A smaller fraction costs time, and neither is faster than toppra's law under torque and velocity alone.
    assert reference.duration < durations[0] < durations[1]


@pytest.mark.slow
def test_the_law_solved_with_the_far_constraints_left_out_holds_every_one_and_is_the_full_problems(
    smooth_cell, smooth_plan, monkeypatch
):
    from tcmpc.timelaw import rated
    from tcmpc.timelaw.piece import prepare_piece

    piece = split_pieces(smooth_plan.results[0].path)[0]
    prepared = prepare_piece(smooth_cell, smooth_cell.subproblems[0], piece, "piece", 1e-3)
    dynamics, reference = prepared.dynamics, prepared.reference
    assert dynamics.q_second is not None and dynamics.acceleration_max is not None
    law = rated.rate_limited_law(dynamics, reference.duration, 0.25 * reference.x, 0.3)
    assert law.ok, law.status
    x = law.x
    u = np.diff(x) / (2 * np.diff(dynamics.lam))
    for k in (slice(None, -1), slice(1, None)):  # at both ends of every interval
        tau = dynamics.A[k] * u[:, None] + dynamics.B[k] * x[k, None] + dynamics.C[k]
        acc = dynamics.q_prime[k] * u[:, None] + dynamics.q_second[k] * x[k, None]
        assert np.all(np.abs(tau) <= dynamics.tau_max[k] * (1 + 1e-6))
        assert np.all(np.abs(acc) <= dynamics.acceleration_max[k] * (1 + 1e-6))
    assert np.all(x <= dynamics.xmax * (1 + 1e-6))
    # Every constraint given to IPOPT from the start: the same law.
    monkeypatch.setattr(rated, "ACTIVE", 0.0)
    full = rated.rate_limited_law(dynamics, reference.duration, 0.25 * reference.x, 0.3)
    assert full.ok, full.status
    assert law.duration == pytest.approx(full.duration, rel=1e-6)
    # Time windows that close before they open: no law, said so, not an exception from the solver.
    closed = rated.TimeWindows(np.full(len(x), 2.0), np.full(len(x), 1.0), 0.0)
    assert not rated.rate_limited_law(dynamics, reference.duration, x, 0.3, windows=closed).ok


@pytest.mark.slow
@pytest.mark.parametrize("lag", [0.0, 0.4e-3, 0.999e-3])
def test_a_force_build_up_that_began_between_two_samples(nonsmooth_cell, nonsmooth_plan, lag):
    from tcmpc.model.forces import smoothstep
    from tcmpc.timelaw.dwell import force_dwell

    cell = nonsmooth_cell
    sub = cell.subproblems[1]
    q = nonsmooth_plan.results[1].path.q[0]
    f_to = cell.forces(sub.s_start, sub.first)
    period, rate = 1e-3, cell.task.time_law.force_rate
    part = force_dwell(cell, q, sub.s_start, sub.first, np.zeros(3), f_to, period, "build-up", lag=lag)
    force = np.linalg.norm(part.force, axis=1)
    total = (len(part.t) - 1) * period + lag  # from where the robot came to rest
    assert total >= 1.875 * np.linalg.norm(f_to) / rate - 1e-12  # never faster than force_rate
    assert total < 1.875 * np.linalg.norm(f_to) / rate + period
    assert force[0] == pytest.approx(np.linalg.norm(f_to) * smoothstep(np.array([lag / total]))[0], abs=1e-12)
    assert force[-1] == pytest.approx(np.linalg.norm(f_to))
    assert np.abs(np.diff(force)).max() / period <= rate * (1 + 1e-9)
    assert np.all(part.qd == 0) and np.all(part.rest)


@pytest.mark.slow
def test_a_force_build_up_never_changes_a_torque_faster_than_its_limit(nonsmooth_cell, nonsmooth_plan, tmp_path):
    from tcmpc.timelaw.dwell import force_dwell

    # A torque-rate limit of 2 Nm/s on every joint: J^T f_d, not the force rate, sets the build-up's length.
    given = "".join(f"\n      {j}: {{torque_rate: 2}}" for j in nonsmooth_cell.robot.joint_names)
    text = (EXAMPLES / "whiteboard_nonsmooth.yaml").read_text()
    assert "  model: kuka_lwr4\n" in text
    path = task_variant(
        EXAMPLES / "whiteboard_nonsmooth.yaml",
        tmp_path,
        {"  model: kuka_lwr4\n": f"  model: kuka_lwr4\n  limits:\n    joints:{given}\n"},
    )
    task, diagnostics = lint_file(str(path))
    assert task is not None, diagnostics
    cell = build_workcell(task)
    sub = cell.subproblems[1]
    q = nonsmooth_plan.results[1].path.q[0]
    f_to = cell.forces(sub.s_start, sub.first)
    period = 1e-3
    part = force_dwell(cell, q, sub.s_start, sub.first, np.zeros(3), f_to, period, "build-up")
    rates = np.abs(np.diff(part.tau, axis=0)) / period
    assert rates.max() <= 2.0 * (1 + 1e-9)
    assert (len(part.t) - 1) * period > 1.875 * np.linalg.norm(f_to) / cell.task.time_law.force_rate


@pytest.mark.slow
def test_the_duration_does_not_depend_on_the_output_rate_beyond_one_sample():
    # cyclic_circle timed on one plan at 250, 500, 1000 and 4000 Hz: the law and its average are sized in seconds,
    # only each motion's end is rounded to a sample.
    task, _ = lint_file(str(EXAMPLES / "cyclic_circle.yaml"))
    cell = build_workcell(task)
    plan = plan_task(cell, 0)
    durations = []
    for rate in (250.0, 500.0, 1000.0, 4000.0):
        timed = time_task(cell, plan, rate=rate)
        durations.append(timed.duration)
        within_rates(cell, join(timed, cell.robot))
    assert max(durations) - min(durations) <= 1.0 / 250.0 + 1e-9, durations


@pytest.mark.slow
def test_the_parts_meet_at_rest_where_one_ends_and_the_next_begins(nonsmooth_cell, nonsmooth_timed):
    # A dwell that begins between two samples takes over the last sample of the piece before it: the two parts
    # agree there (same configuration, force and torque), so the join can drop the repeated sample.
    labels = [p.label for p in nonsmooth_timed.parts]
    assert len(set(labels)) == len(labels) and all(labels)
    for before, after in zip(nonsmooth_timed.parts, nonsmooth_timed.parts[1:]):
        assert before.rest[-1] and after.rest[0], (before.label, after.label)
        np.testing.assert_allclose(after.q[0], before.q[-1], atol=1e-12, err_msg=after.label)
        np.testing.assert_allclose(after.force[0], before.force[-1], atol=1e-12, err_msg=after.label)
        np.testing.assert_allclose(after.tau[0], before.tau[-1], atol=1e-9, err_msg=after.label)
        assert np.all(before.qd[-1] == 0) and np.all(after.qd[0] == 0)


def test_a_subproblem_without_a_planned_path_is_reported_not_timed(smooth_cell):
    from tcmpc.plan.driver import TaskPlan
    from tcmpc.plan.result import PlanResult, PlanStatus

    failed = PlanResult(PlanStatus.TIMEOUT, "kinematic", 0, None, 0, 0, 0, 0, 0.0)
    plan = TaskPlan("kinematic", 0, np.zeros(smooth_cell.robot.nq), (failed,), 0.0)
    with pytest.raises(TimeLawInfeasible, match="subproblem 1 has no planned path"):
        time_task(smooth_cell, plan)


def test_the_path_limits_carry_the_rate_limits_the_task_gives_and_the_margins(smooth_task):
    import dataclasses

    from tcmpc.constants import DEG
    from tcmpc.model.limits import GRID_VELOCITY_RESERVE, limits_record, path_limits
    from tcmpc.model.robot import BUILTINS, load_robot
    from tcmpc.task import model as tm

    joints = {"A2": tm.JointLimit(acceleration=100.0, jerk=2000.0, torque_rate=300.0)}
    limits = dataclasses.replace(smooth_task.robot.limits, joints=joints, torque_rate_scale=0.5)
    first = dataclasses.replace(smooth_task.task.path[0], limits=tm.SegmentLimits(jerk_scale=0.25))
    task = dataclasses.replace(
        smooth_task,
        robot=dataclasses.replace(smooth_task.robot, limits=limits),
        task=dataclasses.replace(smooth_task.task, path=(first, *smooth_task.task.path[1:])),
        time_law=dataclasses.replace(smooth_task.time_law, velocity_margin=0.1, torque_margin=0.2),
    )
    robot = load_robot(task.robot, EXAMPLES)
    a2 = robot.joint_names.index("A2")
    path = path_limits(task, robot)
    acceleration, jerk, torque_rate = BUILTINS["kuka_lwr4"].rate_limits
    on_first, on_second = path.on_segment(0), path.on_segment(1)
    # A given value replaces the model's, unscaled by the robot-wide scale; a segment's scale applies to both.
    assert on_second.acceleration[a2] == pytest.approx(100.0 * DEG)
    assert on_second.acceleration[0] == acceleration[0]
    assert on_first.jerk[a2] == pytest.approx(0.25 * 2000.0 * DEG) and on_second.jerk[a2] == pytest.approx(2000 * DEG)
    assert on_second.torque_rate[a2] == 300.0 and on_second.torque_rate[0] == 0.5 * torque_rate[0]
    _, rates_jerk, _ = path.rates_along(np.array([0, 1]))
    np.testing.assert_allclose(rates_jerk[:, a2], [on_first.jerk[a2], on_second.jerk[a2]])
    # The margins are the time law's: the velocity less the margin and the grid's reserve, the torque less its own.
    v = robot.limits.velocity
    np.testing.assert_allclose(path.time_law_velocity(v), v * 0.9 * (1 - GRID_VELOCITY_RESERVE))
    np.testing.assert_allclose(path.time_law_torque(path.torque), path.torque * 0.8)
    record = limits_record(task, robot)
    assert record["joints"]["A2"]["certified"] == ["acceleration", "jerk", "torque_rate"]
    assert record["joints"]["A1"]["certified"] == ["acceleration", "jerk", "torque_rate"]
    assert record["joints"]["A1"]["jerk"] == jerk[0]
    assert record["segments"][0]["jerk_scale"] == 0.25 and record["margins"] == {"velocity": 0.1, "torque": 0.2}


@pytest.mark.slow
def test_the_law_holds_every_limit_at_every_sample_rest_ends_included(smooth_cell, timed):
    tr = join(timed, smooth_cell.robot)
    within_limits(smooth_cell, tr)
    within_rates(smooth_cell, tr)
    # The first and last samples of each motion are at rest, on the holding torque: the law ramps from it.
    assert np.all(tr.qd[0] == 0) and np.all(tr.qd[-1] == 0)


def _two_pieces(s_second: np.ndarray, q_second: np.ndarray):
    """Two joint paths meeting at a rest: s forward 0 .. 0.1 m with q along one direction, then the given samples."""
    from tcmpc.plan.result import PlannedPath

    q_first = np.linspace(0.0, 0.5, 20)[:, None] * np.array([[1.0, 0, 0, 0, 0, 0]])
    s_first = np.linspace(0.0, 0.1, 20)
    q = np.concatenate([q_first, q_first[-1] + q_second])
    s = np.concatenate([s_first, s_second])
    rest = np.zeros(len(q), dtype=bool)
    rest[[0, 19, -1]] = True
    pieces = split_pieces(PlannedPath(s, q, np.linspace(0.0, 1.0, len(q)), rest))
    assert len(pieces) == 2
    return pieces


@pytest.mark.parametrize(
    "s_second, reason",
    [
        (np.full(20, 0.1), StopReason.SELF_MOTION),  # s stands still while the joints move
        (np.linspace(0.1, 0.05, 20), StopReason.REVERSAL),
        (np.linspace(0.1, 0.2, 20), StopReason.CORNER),
    ],
)
def test_a_rest_between_two_pieces_is_added_with_the_reason_the_pieces_give(s_second, reason):
    q_second = np.linspace(0.0, 0.5, 20)[:, None] * np.array([[0, 1.0, 0, 0, 0, 0]])
    first, second = _two_pieces(s_second, q_second)
    found = between_pieces(first, second, dwell_between=False)
    assert found is reason and not found.asked
    assert between_pieces(first, second, dwell_between=True) is StopReason.PLANNER_DWELL


@pytest.mark.slow
@pytest.mark.parametrize("method", ["kinematic", "dynamic"])
def test_every_sample_is_within_the_limits_less_the_time_laws_margins(smooth_cell, smooth_plan, method):
    # The law's constraints bound the velocities and torques less the task's margins: its samples hold those too,
    # not only the full limits (the dynamic planner's path brings the velocities right up to them).
    plan = smooth_plan if method == "kinematic" else plan_task(smooth_cell, 0, method=method, time_limit=600.0)
    tr = join(time_task(smooth_cell, plan), smooth_cell.robot)
    margins = smooth_cell.task.time_law
    velocity, torque = smooth_cell.limits.along(tr.segment)
    active = smooth_cell.robot.active_index
    assert margins.velocity_margin > 0 and margins.torque_margin > 0
    assert np.all(np.abs(tr.qd[:, active]) <= velocity * (1 - margins.velocity_margin) * (1 + 1e-9))
    assert np.all(np.abs(tr.tau) <= torque * (1 - margins.torque_margin) * (1 + 1e-9))
