"""The acceleration, jerk and torque-rate checks of the certificate, on trajectories whose rates are known.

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
    """A context for the rate checks, which read the task, the robot and the trajectory only."""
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


def test_no_rate_check_applies_where_the_task_sets_no_such_limit(smooth_task, robot):
    ctx = context(smooth_task, robot, sine_trajectory(robot, "tau", 1))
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
def test_a_build_under_the_rate_limited_law_passes_the_rate_checks_the_task_asks_for(tmp_path):
    from conftest import EXAMPLES, task_variant

    from tcmpc.build import build

    # The LWR-IV's assumed rate limits, given in the task (so certified), and the law that holds them.
    given = "\n".join(
        f"      {joint}: {{acceleration: {a / DEG:.6g}, jerk: {j / DEG:.6g}, torque_rate: 1000}}"
        for joint, a, j in zip(
            ("A1", "A2", "E1", "A3", "A4", "A5"), (15, 7.5, 10, 12.5, 15, 20), (7500, 3750, 5000, 6250, 7500, 10000)
        )
    )
    variant = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {"  model: kuka_lwr4\n": f"  model: kuka_lwr4\n  limits:\n    joints:\n{given}\n"},
    )
    text = variant.read_text() + "\ntime_law:\n  law: rate_limited\n"
    assert "\ntime_law:" not in variant.read_text()
    variant.write_text(text)
    result = build(variant, tmp_path / "plan")
    names = result.certificate.checks
    assert result.certificate.passed, result.certificate.failures
    assert {"acceleration", "jerk", "torque rate"} <= {name.split(" limits")[0] for name in names}
