"""The time law on planned paths: limits at every output sample, rest where it must be, T* as the reference."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import EXAMPLES, task_variant

from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.timelaw.geometric import split_pieces
from tcmpc.timelaw.law import time_task
from tcmpc.timelaw.piece import time_piece
from tcmpc.timelaw.reference import TimeLawInfeasible


@pytest.fixture(scope="module")
def smooth_plan(smooth_cell):
    return plan_task(smooth_cell, 0, method="kinematic")


@pytest.fixture(scope="module")
def timed(smooth_cell, smooth_plan):
    return time_task(smooth_cell, smooth_plan)


def largest_step(timed) -> float:
    """The largest torque step between two consecutive output samples of a timed task [Nm]."""
    return float(np.abs(np.diff(timed.trajectory.tau, axis=0)).max())


def independent_torques(cell, tr) -> np.ndarray:
    robot = cell.robot
    model, data = robot.full_model, robot.full_model.createData()
    out = np.empty_like(tr.tau)
    for k in range(len(tr)):
        out[k] = pin.rnea(model, data, tr.q[k], tr.qd[k], tr.qdd[k])
        J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        out[k] += J.T @ tr.force[k]
    return out


@pytest.mark.slow
def test_every_output_sample_is_within_the_limits(smooth_cell, timed):
    tr = timed.trajectory
    robot = smooth_cell.robot
    tau = independent_torques(smooth_cell, tr)
    np.testing.assert_allclose(tau, tr.tau, atol=1e-8)
    assert np.all(np.abs(tau) <= robot.full_limits.torque * (1 + 1e-9))
    assert np.all(np.abs(tr.qd) <= robot.full_limits.velocity * (1 + 1e-9))
    assert np.all(tr.q >= robot.full_limits.lower) and np.all(tr.q <= robot.full_limits.upper)
    assert tr.period == pytest.approx(1e-3) and np.allclose(np.diff(tr.t), 1e-3)


@pytest.mark.slow
def test_rest_at_the_ends_and_at_every_rest_point(timed):
    tr = timed.trajectory
    assert np.all(tr.qd[0] == 0) and np.all(tr.qd[-1] == 0)
    assert np.all(tr.qd[tr.rest] == 0)
    assert tr.rest[0] and tr.rest[-1]


@pytest.mark.slow
def test_task_is_tracked_at_the_output_rate(timed):
    tr = timed.trajectory
    assert np.linalg.norm(tr.tip - tr.tip_d, axis=1).max() < 1e-6


@pytest.mark.slow
def test_smoothed_law_against_toppra(smooth_cell, smooth_plan, timed):
    optimal = time_task(smooth_cell, smooth_plan, smoothing=0.0)
    reference = time_task(smooth_cell, smooth_plan, reference_only=True)
    pieces = [p for sp in timed.subproblems for p in sp.pieces]
    t_star = sum(p.time_optimal for p in pieces)
    t_smooth = sum(p.duration for p in pieces)
    t_zero = sum(p.duration for sp in optimal.subproblems for p in sp.pieces)
    assert t_zero <= 1.005 * t_star and t_zero >= 0.999 * t_star  # smoothing 0: time-optimal
    assert t_star <= t_smooth <= 1.08 * t_star  # measured ~1.05; see benchmarks/bench_timelaw.py
    assert largest_step(reference) / largest_step(timed) >= 2.0  # measured 2.6-6.6 across seeds
    assert all(p.law == "casadi" for p in pieces)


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
        time_piece(weak, weak.subproblems[0], piece, "piece", 1.0, 1e-3)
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
    tr = nonsmooth_timed.trajectory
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
        assert np.abs(np.diff(force)).max() / tr.period <= rate * 1.001  # never faster than force_rate
        assert len(rows) * tr.period == pytest.approx(1.875 * 10 / rate, abs=2 * tr.period)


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
    tr = time_task(cell, plan).trajectory
    assert tr.phases[0] == "approach" and tr.phases[-1] == "retract"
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
def test_on_the_examples_own_plans_the_law_is_near_time_optimal_with_five_times_smaller_steps(name):
    # The examples as they are built (their own method and seed): the must-show of the time law.
    task, _ = lint_file(str(EXAMPLES / f"{name}.yaml"))
    cell = build_workcell(task)
    plan = plan_task(cell)
    timed = time_task(cell, plan)
    reference = time_task(cell, plan, reference_only=True)
    pieces = [p for sp in timed.subproblems for p in sp.pieces]
    t_star, t = sum(p.time_optimal for p in pieces), sum(p.duration for p in pieces)
    assert t_star < t <= 1.03 * t_star  # measured 1.009 (smooth), 1.027 (nonsmooth)
    assert largest_step(reference) / largest_step(timed) >= 5.0  # each piece's average is widened until it holds
    tr = timed.trajectory
    # A force build-up may start between two samples, where a piece came to rest: wherever the robot moves the
    # force is still the task's f_d(s); it departs from it only at rest.
    moving = np.abs(tr.qd).max(axis=1) > 0.0
    np.testing.assert_allclose(tr.force[moving], cell.forces(tr.s[moving], tr.segment[moving]), atol=1e-12)
    tau = independent_torques(cell, tr)
    np.testing.assert_allclose(tau, tr.tau, atol=1e-8)
    assert np.all(np.abs(tau) <= cell.robot.full_limits.torque * (1 + 1e-9))
    assert np.all(np.abs(tr.qd) <= cell.robot.full_limits.velocity * (1 + 1e-9))
    assert np.all(tr.qd[tr.rest] == 0)


@pytest.mark.slow
def test_a_torque_rate_bound_ramps_the_law_between_the_rests(smooth_cell, smooth_plan):
    from tcmpc.timelaw.piece import prepare_piece
    from tcmpc.timelaw.smoothing import smooth_law

    piece = split_pieces(smooth_plan.results[0].path)[0]
    prepared = prepare_piece(smooth_cell, smooth_cell.subproblems[0], piece, "piece", 1e-3)
    dynamics, reference = prepared.dynamics, prepared.reference
    limits = smooth_cell.robot.full_limits.torque

    def rates(law) -> np.ndarray:
        """|change of the torque from one grid point to the next| / the interval's duration [Nm/s]."""
        x, dlam = law.x, np.diff(dynamics.lam)
        u = np.diff(x) / (2 * dlam)
        left = dynamics.A[:-1] * u[:, None] + dynamics.B[:-1] * x[:-1, None] + dynamics.C[:-1]
        dt = 2 * dlam / (np.sqrt(x[:-1]) + np.sqrt(x[1:]))
        return np.abs(np.diff(left, axis=0)) / dt[:-1, None]

    free = smooth_law(dynamics, 1.0, reference.duration, limits, reference.x)
    bound = 0.5 * rates(free).max()
    ramped = smooth_law(dynamics, 1.0, reference.duration, limits, reference.x, torque_rate=bound)
    assert free.ok and ramped.ok
    assert rates(ramped).max() <= bound * (1 + 1e-4)
    assert free.duration < ramped.duration < 1.03 * free.duration  # measured 1.012 at half the free law's rate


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
    assert np.abs(np.diff(force)).max() / period <= rate * 1.0001
    assert np.all(part.qd == 0) and np.all(part.rest)


@pytest.mark.slow
def test_more_smoothing_is_never_faster_nor_rougher(nonsmooth_cell, nonsmooth_plan):
    reference = time_task(nonsmooth_cell, nonsmooth_plan, reference_only=True)
    durations, ratios = [], []
    for smoothing in (0.0, 0.5, 1.0, 2.0):
        timed = time_task(nonsmooth_cell, nonsmooth_plan, smoothing=smoothing)
        durations.append(sum(p.duration for sp in timed.subproblems for p in sp.pieces))
        ratios.append(largest_step(reference) / largest_step(timed))
    assert durations == sorted(durations) and ratios == sorted(ratios), (durations, ratios)
    assert ratios[2] >= 5.0 and ratios[3] >= 7.5  # measured 2.6, 5.2, 7.9 (durations 0.705, 0.712, 0.726 s)
