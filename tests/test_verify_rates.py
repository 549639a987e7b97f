"""The acceleration, jerk and torque-rate checks of the certificate, on trajectories whose rates are known.

The limits are the robot's (the model's, after the task's robot.limits), checked whether or not the task states them.

A joint follows x(t) = a sin(w t) in its torque or its acceleration, so its largest rate a w is known exactly: a
limit of a w holds at every sample (a difference quotient never exceeds the largest derivative), a limit below it
fails, naming the joint, the time and s.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tcmpc.constants import DEG
from tcmpc.task import model as tm
from tcmpc.trajectory import Trajectory
from tcmpc.verify.acceleration import check_acceleration
from tcmpc.verify.context import CheckContext
from tcmpc.verify.jerk import check_jerk
from tcmpc.verify.torque_rate import check_torque_rate

AMPLITUDE, OMEGA, RATE = 30.0, 2 * np.pi * 2.0, 1000.0


def sine_trajectory(robot, column: str, joint: int, segment: int = 0) -> Trajectory:
    """One second at RATE of every joint at rest but `joint`, whose `column` (qdd or tau) is AMPLITUDE sin(OMEGA t)."""
    t = np.arange(int(RATE) + 1) / RATE
    n, nv = len(t), len(robot.joint_names)
    arrays = {name: np.zeros((n, nv)) for name in ("q", "qd", "qdd", "tau")}
    arrays[column][:, joint] = AMPLITUDE * np.sin(OMEGA * t)
    zeros3 = np.zeros((n, 3))
    return Trajectory(
        robot.joint_names,
        RATE,
        t,
        t * 0.1,
        **arrays,
        tip=zeros3,
        tip_d=zeros3,
        force=zeros3,
        segment=np.full(n, segment),
        phase=np.zeros(n, dtype=int),
        phases=("sine",),
        rest=np.zeros(n, dtype=bool),
    )


def with_limit(task: tm.Task, joint: str, scale: float | None = None, **limit: float) -> tm.Task:
    """The task with `limit` given for `joint` in robot.limits.joints and, with `scale`, every rate scale of the
    first path segment set to it."""
    limits = dataclasses.replace(task.robot.limits, joints={joint: tm.JointLimit(**limit)})
    task = dataclasses.replace(task, robot=dataclasses.replace(task.robot, limits=limits))
    if scale is not None:
        first = dataclasses.replace(
            task.task.path[0],
            limits=tm.SegmentLimits(acceleration_scale=scale, jerk_scale=scale, torque_rate_scale=scale),
        )
        path = (first, *task.task.path[1:])
        task = dataclasses.replace(task, task=dataclasses.replace(task.task, path=path))
    return task


def context(task: tm.Task, robot, trajectory: Trajectory) -> CheckContext:
    """A context for the rate checks, which read the task, the robot (loaded from the task, so that its
    robot.limits apply) and the trajectory only."""
    from conftest import EXAMPLES

    from tcmpc.model.robot import load_robot

    robot = load_robot(task.robot, EXAMPLES)
    n, nv = len(trajectory), len(robot.joint_names)
    ones = np.ones((n, nv))
    return CheckContext(task, robot, None, None, (), trajectory, ones, ones, trajectory.tau, np.zeros((n, 3)))


@pytest.fixture(scope="module")
def robot(lwr):
    return lwr


CASES = [
    (check_torque_rate, "tau", "torque_rate", 1.0, "torque rate limit"),
    (check_jerk, "qdd", "jerk", DEG, "jerk limit"),
]


def test_the_models_own_limits_are_checked_where_the_task_states_none(smooth_task, robot):
    # The LWR-IV's torque-rate limit is 1000 Nm/s on every joint: a sine of 30 Nm at 2 Hz (377 Nm/s) holds it, one
    # of 100 Nm at 2 Hz (1257 Nm/s) does not.
    tr = sine_trajectory(robot, "tau", 1)
    result = check_torque_rate(context(smooth_task, robot, tr))
    assert result is not None and result.passed and result.worst == pytest.approx(AMPLITUDE * OMEGA / 1000, rel=1e-3)
    tr.tau[:, 1] *= 100 / AMPLITUDE
    failed = check_torque_rate(context(smooth_task, robot, tr))
    assert not failed.passed and failed.failures[0].subject == "A2" and failed.failures[0].limit == 1000.0
    assert check_acceleration(context(smooth_task, robot, tr)) is not None


def test_no_rate_check_applies_to_a_robot_without_such_limits(smooth_task, robot):
    no_limits = dataclasses.replace(
        robot.full_limits,
        acceleration=np.full(len(robot.joint_names), np.inf),
        jerk=np.full(len(robot.joint_names), np.inf),
        torque_rate=np.full(len(robot.joint_names), np.inf),
    )
    bare = dataclasses.replace(robot, full_limits=no_limits)
    tr = sine_trajectory(robot, "tau", 1)
    n, nv = len(tr), len(robot.joint_names)
    ones = np.ones((n, nv))
    ctx = CheckContext(smooth_task, bare, None, None, (), tr, ones, ones, tr.tau, np.zeros((n, 3)))
    assert check_acceleration(ctx) is None and check_jerk(ctx) is None and check_torque_rate(ctx) is None


@pytest.mark.parametrize(("check", "column", "key", "unit", "requirement"), CASES)
def test_a_rate_at_its_limit_passes_at_every_sample(smooth_task, robot, check, column, key, unit, requirement):
    largest = AMPLITUDE * OMEGA  # [Nm/s] or [rad/s^3]
    task = with_limit(smooth_task, "A2", **{key: largest / unit})
    result = check(context(task, robot, sine_trajectory(robot, column, 1)))
    assert result.passed and result.within
    assert 0.99 < result.worst <= 1.0 and result.where.subject == "A2"


@pytest.mark.parametrize(("check", "column", "key", "unit", "requirement"), CASES)
def test_a_rate_beyond_its_limit_fails_naming_the_joint_time_and_s(
    smooth_task, robot, check, column, key, unit, requirement
):
    limit = 0.9 * AMPLITUDE * OMEGA
    tr = sine_trajectory(robot, column, 1)
    result = check(context(with_limit(smooth_task, "A2", **{key: limit / unit}), robot, tr))
    assert not result.passed and not result.within
    failure = result.failures[0]
    assert failure.requirement == requirement and failure.subject == "A2"
    assert failure.value > failure.limit == pytest.approx(limit)
    # The largest rate of a sine is where it crosses zero: t = 0, 1/4, 1/2 ... of a second.
    assert min(abs(failure.time - k / (2 * OMEGA / (2 * np.pi))) for k in range(5)) < 2 / RATE
    assert failure.s == pytest.approx(0.1 * failure.time)
    assert "A2" in failure.message and "t = " in failure.message


@pytest.mark.parametrize(("check", "column", "key", "unit", "requirement"), CASES)
def test_a_segment_scale_lowers_the_limit_the_task_gives(smooth_task, robot, check, column, key, unit, requirement):
    task = with_limit(smooth_task, "A2", scale=0.5, **{key: AMPLITUDE * OMEGA / unit})
    assert not check(context(task, robot, sine_trajectory(robot, column, 1, segment=0))).passed
    assert check(context(task, robot, sine_trajectory(robot, column, 1, segment=-1))).passed  # off the path


def test_acceleration_is_checked_on_the_exported_acceleration(smooth_task, robot):
    tr = sine_trajectory(robot, "qdd", 2)
    joint = robot.joint_names[2]
    assert check_acceleration(context(with_limit(smooth_task, joint, acceleration=AMPLITUDE / DEG), robot, tr)).passed
    result = check_acceleration(context(with_limit(smooth_task, joint, acceleration=0.5 * AMPLITUDE / DEG), robot, tr))
    failure = result.failures[0]
    assert failure.requirement == "acceleration limit" and failure.subject == joint
    assert failure.value == pytest.approx(AMPLITUDE, rel=1e-3) and failure.limit == pytest.approx(0.5 * AMPLITUDE)


def test_a_nan_fails(smooth_task, robot):
    tr = sine_trajectory(robot, "tau", 1)
    tr.tau[500, 1] = np.nan
    result = check_torque_rate(context(with_limit(smooth_task, "A2", torque_rate=1e6), robot, tr))
    assert not result.passed


@pytest.mark.slow
def test_a_build_of_an_example_passes_the_rate_checks_of_the_robots_own_limits(built_smooth):
    # whiteboard_smooth states no rate limit: the LWR-IV's assumed ones are checked, and the time law holds them.
    result, _ = built_smooth
    names = result.certificate.checks
    assert result.certificate.passed, result.certificate.failures
    assert {"acceleration", "jerk", "torque rate"} <= {name.split(" limits")[0] for name in names}
