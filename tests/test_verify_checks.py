"""Each check of the certificate passes on a real built trajectory and fails, naming where, on a tampered copy.

The trajectories are whiteboard_smooth (built once per session) and, for the closure of a cycle, cyclic_circle
(built once for this module); a tampering edits a copy of the real trajectory and rebuilds the check context.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tcmpc.verify import CHECKS, certify
from tcmpc.verify.clearance import check_clearance
from tcmpc.verify.closure import check_closure
from tcmpc.verify.contact_depth import check_contact_depth
from tcmpc.verify.context import check_context
from tcmpc.verify.continuity import check_continuity
from tcmpc.verify.frozen_joints import check_frozen_joints
from tcmpc.verify.joint_limits import check_joint_limits
from tcmpc.verify.rest import check_rest
from tcmpc.verify.task_error import check_task_error
from tcmpc.verify.tilt_bound import check_tilt_bound
from tcmpc.verify.tool_speed import check_tool_speed
from tcmpc.verify.torque import check_torque
from tcmpc.verify.torque_consistency import check_torque_consistency
from tcmpc.verify.transition_force import check_transition_force
from tcmpc.verify.velocity import check_velocity

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def smooth(built_smooth):
    result, _ = built_smooth
    return result.cell, result.trajectory


@pytest.fixture(scope="module")
def cyclic(built_cyclic):
    result, _ = built_cyclic
    return result.cell, result.trajectory


def tampered(trajectory, **arrays):
    """A copy of the trajectory with some arrays edited: arrays maps a field to a function editing its copy."""
    changed = {}
    for name, edit in arrays.items():
        value = getattr(trajectory, name).copy()
        edit(value)
        changed[name] = value
    return dataclasses.replace(trajectory, **changed)


def assert_passes(result):
    assert result.passed, result.failures
    assert result.within, (result.worst, result.bound, result.limit)


def only_failure(result, requirement: str):
    assert not result.passed
    failure = next(f for f in result.failures if f.requirement == requirement)
    assert requirement in failure.message
    return failure


def set_at(k: int, j: int, value: float):
    def edit(a):
        a[k, j] = value

    return edit


def add_at(k: int, j: int, delta: float):
    def edit(a):
        a[k, j] += delta

    return edit


def test_every_check_passes_on_the_built_trajectory_and_certify_lists_them_in_order(smooth):
    cell, tr = smooth
    certificate = certify(cell, tr)
    assert certificate.passed, certificate.failures
    assert certificate.checks == tuple(r.name for r in certificate.results)
    # closure applies to cyclic tasks only, separation where there are people; acceleration, jerk and torque rate
    # wherever the robot has such limits (the built-in LWR-IV has all three)
    assert len(certificate.results) == len(CHECKS) - 2
    for result in certificate.results:
        assert_passes(result)


def test_joint_limits(smooth):
    cell, tr = smooth
    ctx = check_context(cell, tr)
    assert_passes(check_joint_limits(ctx))
    k, upper = len(tr) // 2, cell.robot.full_limits.upper[3]
    result = check_joint_limits(check_context(cell, tampered(tr, q=set_at(k, 3, upper + 0.01))))
    failure = only_failure(result, "joint limit")
    assert failure.subject == "A3" and failure.time == tr.t[k] and failure.limit == upper
    assert result.where.subject == "A3" and result.worst == pytest.approx(0.01)


def test_frozen_joints(smooth):
    cell, tr = smooth
    assert_passes(check_frozen_joints(check_context(cell, tr)))
    a6 = cell.robot.joint_names.index("A6")
    k = len(tr) // 4
    result = check_frozen_joints(check_context(cell, tampered(tr, q=add_at(k, a6, 1e-6))))
    failure = only_failure(result, "frozen joint moves")
    assert failure.subject == "A6" and failure.time == tr.t[k]


def test_velocity(smooth):
    cell, tr = smooth
    ctx = check_context(cell, tr)
    assert_passes(check_velocity(ctx))
    k, limit = len(tr) // 2, cell.robot.full_limits.velocity[1]
    result = check_velocity(check_context(cell, tampered(tr, qd=set_at(k, 1, 1.5 * limit))))
    failure = only_failure(result, "velocity limit")
    assert failure.subject == "A2" and failure.time == tr.t[k] and failure.value == pytest.approx(1.5 * limit)
    assert result.worst == pytest.approx(1.5)


def test_a_nan_velocity_fails_instead_of_passing(smooth):
    cell, tr = smooth
    result = check_velocity(check_context(cell, tampered(tr, qd=set_at(10, 2, np.nan))))
    assert only_failure(result, "velocity limit").subject == "E1"


def test_torque(smooth):
    cell, tr = smooth
    assert_passes(check_torque(check_context(cell, tr)))
    k, limit = len(tr) // 3, cell.robot.full_limits.torque[0]
    result = check_torque(check_context(cell, tampered(tr, tau=set_at(k, 0, -1.2 * limit))))
    failure = only_failure(result, "torque limit")
    assert failure.subject == "A1" and failure.value == pytest.approx(1.2 * limit) and failure.time == tr.t[k]


def test_torque_consistency(smooth):
    cell, tr = smooth
    assert_passes(check_torque_consistency(check_context(cell, tr)))
    k = len(tr) // 5
    result = check_torque_consistency(check_context(cell, tampered(tr, tau=add_at(k, 4, 1e-3))))
    failure = only_failure(result, "exported torque differs from inverse dynamics")
    assert failure.subject == "A4" and failure.time == tr.t[k]
    assert result.worst == pytest.approx(1e-3, rel=1e-3)


def test_task_error(smooth):
    cell, tr = smooth
    assert_passes(check_task_error(check_context(cell, tr)))
    k = len(tr) // 3
    result = check_task_error(check_context(cell, tampered(tr, q=add_at(k, 0, 1e-3))))
    failure = only_failure(result, "task error |k(q) - y_d(s)|")
    assert failure.time == tr.t[k] and failure.value > 1e-4


def test_clearance(smooth):
    cell, tr = smooth
    ctx = check_context(cell, tr)
    result = check_clearance(ctx)
    assert_passes(result)
    assert result.worst >= 0 and "/" in result.where.subject
    # Requiring 5 cm more clearance than the task asks makes the closest pair fail, by that much at most.
    wider = dataclasses.replace(ctx, scene=dataclasses.replace(cell.scene, clearance=cell.scene.clearance + 0.05))
    failure = only_failure(check_clearance(wider), "clearance")
    assert " / " in failure.subject and 0 < failure.value <= 0.05 + 1e-9


def _tilted_at(cell, tr, k, degrees):
    """tr with sample k posed with the tip where it is and the tool's axis `degrees` [deg] from +x (the board's
    inward normal), tilted towards -z."""
    from tcmpc.model.tool_axis import solve_axis_ik

    robot = cell.robot
    a = np.radians(degrees)
    q, error, _ = solve_axis_ik(
        robot, ctx_tip(cell, tr, k), np.array([np.cos(a), 0.0, -np.sin(a)]), tr.q[k, robot.active_index]
    )
    assert error < 1e-9

    def pose(value):
        value[k, robot.active_index] = q

    return tampered(tr, q=pose)


def test_contact_depth(smooth):
    from tcmpc.constants import CONTACT_PENETRATION

    cell, tr = smooth
    result = check_contact_depth(check_context(cell, tr))
    assert_passes(result)
    assert 0 <= result.worst <= CONTACT_PENETRATION
    assert certify(cell, tr).contact_depth_max.value == result.worst
    # One contact sample posed with the tip where it is but the tool tilted 40 deg from the board's normal: its rim
    # goes into the board deeper than allowed, and the certificate fails the plan there.
    k = int(np.flatnonzero(tr.segment == 1)[len(np.flatnonzero(tr.segment == 1)) // 2])
    bad = _tilted_at(cell, tr, k, 40.0)
    failure = only_failure(check_contact_depth(check_context(cell, bad)), "tool depth in the contact obstacle")
    assert failure.time == tr.t[k] and failure.value > CONTACT_PENETRATION and "whiteboard" in failure.subject
    assert any(f.requirement == "tool depth in the contact obstacle" for f in certify(cell, bad).failures)


def test_tool_tilt(smooth):
    cell, tr = smooth
    result = check_tilt_bound(check_context(cell, tr))
    assert_passes(result)
    assert result.worst <= 0  # every bounded sample within its max_tilt [deg over it]
    largest = certify(cell, tr).tool_tilt_by_segment
    assert [d["segment"] for d in largest] == [1, 2, 3]
    assert all(d["max_tilt"] == pytest.approx(15.0) and 0 <= d["value"] <= d["max_tilt"] for d in largest)
    # One sample of the contact posed with the tool's axis 20 deg from the board's normal: the check fails there.
    contact = np.flatnonzero(tr.segment == 1)
    k = int(contact[len(contact) // 3])
    failure = only_failure(check_tilt_bound(check_context(cell, _tilted_at(cell, tr, k, 20.0))), "tool tilt")
    assert failure.time == tr.t[k] and failure.value == pytest.approx(20.0, abs=1e-4)
    assert failure.limit == pytest.approx(15.0)


def ctx_tip(cell, tr, k: int) -> np.ndarray:
    """The tool tip at sample k [m]."""
    return cell.robot.tip_position(tr.q[k, cell.robot.active_index])


def test_rest(smooth):
    cell, tr = smooth
    assert_passes(check_rest(check_context(cell, tr)))
    end = len(tr) - 1
    result = check_rest(check_context(cell, tampered(tr, qd=set_at(end, 4, 1e-3))))
    failure = only_failure(result, "rest at the end")
    assert failure.subject == "A4" and failure.time == tr.t[end]
    assert result.worst == pytest.approx(1e-3)


def test_transition_force(smooth):
    cell, tr = smooth
    assert_passes(check_transition_force(check_context(cell, tr)))
    # The path reaches the board tangentially without stopping: contact is made at speed, with no force there.
    k = int(np.flatnonzero((tr.segment[:-1] == 0) & (tr.segment[1:] == 1))[0])

    def press(force):
        force[k : k + 2] = [-5.0, 0.0, 0.0]

    failure = only_failure(
        check_transition_force(check_context(cell, tampered(tr, force=press))), "force at a transition point"
    )
    assert failure.value == pytest.approx(5.0) and failure.s == cell.path.offsets[1]


def test_closure(cyclic):
    cell, tr = cyclic
    result = check_closure(check_context(cell, tr))
    assert result is not None
    assert_passes(result)
    last = int(np.flatnonzero(tr.segment >= 0)[-1])
    result = check_closure(check_context(cell, tampered(tr, q=add_at(last, 2, 1e-4))))
    failure = only_failure(result, "cyclic closure |q(T) - q(0)|")
    assert failure.value == pytest.approx(1e-4, rel=1e-2)


def test_closure_does_not_apply_to_a_task_that_is_not_cyclic(smooth):
    cell, tr = smooth
    assert check_closure(check_context(cell, tr)) is None


def test_continuity_of_q(smooth):
    cell, tr = smooth
    assert_passes(check_continuity(check_context(cell, tr)))
    k = len(tr) // 2
    result = check_continuity(check_context(cell, tampered(tr, q=add_at(k, 1, 1e-4))))
    failure = only_failure(result, "continuity of q")
    assert failure.subject == "A2" and result.worst > 1


def test_continuity_of_qd(smooth):
    cell, tr = smooth
    k = len(tr) // 2

    def step(qd):
        qd[k:, 5] += 0.05  # q-dot jumps, q and q-ddot untouched

    result = check_continuity(check_context(cell, tampered(tr, qd=step)))
    failure = only_failure(result, "continuity of q-dot")
    assert failure.subject == "A5" and failure.time == tr.t[k - 1]


def test_rest_at_a_stop(built_nonsmooth):
    result, _ = built_nonsmooth
    cell, tr = result.cell, result.trajectory
    assert_passes(check_rest(check_context(cell, tr)))
    stop = cell.subproblems[0].s_end
    at_stop = np.isclose(tr.s, stop, atol=1e-9, rtol=0.0)

    def moving(qd):
        # Added: at the stop the references may move (into the board, and closing the stand-off) at about that speed.
        qd[at_stop, 0] += 1e-3

    failure = only_failure(check_rest(check_context(cell, tampered(tr, qd=moving))), "rest at a stop")
    assert failure.s == stop


def test_tool_speed(smooth):
    cell, tr = smooth
    target = cell.task.task.path[1].speed.target
    result = check_tool_speed(check_context(cell, tr))
    assert_passes(result)
    on_board = np.flatnonzero(tr.segment == 1)
    k = int(on_board[len(on_board) // 2])
    faster = check_tool_speed(check_context(cell, tampered(tr, qd=lambda a: a.__setitem__(k, 1.5 * a[k]))))
    failure = only_failure(faster, "tool speed target of segment 2")
    assert failure.time == tr.t[k] and failure.s == tr.s[k] and failure.value > target * 1.01

    def slower(a):
        a[on_board] *= 0.95

    short = check_tool_speed(check_context(cell, tampered(tr, qd=slower)))
    failure = only_failure(short, f"speed target {target:g} m/s of segment 2 held within 1 %")
    assert failure.value > 0.1 and tr.segment[np.searchsorted(tr.t, failure.time)] == 1
