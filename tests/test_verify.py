"""The certificate: passes on a built plan, and names requirement, time, joint or obstacle when it does not."""

from __future__ import annotations

import dataclasses

import pytest
from conftest import EXAMPLES, task_variant

from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.verify import certify


@pytest.mark.slow
def test_built_plan_passes_with_its_figures(built_smooth):
    result, _ = built_smooth
    certificate = result.certificate
    assert certificate.passed, certificate.failures
    assert certificate.task_error_max.value < 1e-5
    assert certificate.clearance_min.value >= 0
    assert all(e.value <= 1.0 for e in certificate.torque_ratio_max.values())
    assert all(e.value <= 1.0 for e in certificate.velocity_ratio_max.values())
    assert certificate.duration == pytest.approx(result.trajectory.duration)
    assert len(certificate.checks) >= 9


@pytest.mark.slow
def test_a_torque_past_its_limit_is_named_with_joint_and_time(built_smooth):
    result, _ = built_smooth
    tr = result.trajectory
    tau = tr.tau.copy()
    k = len(tr) // 2
    tau[k, 1] = 1.5 * result.cell.robot.full_limits.torque[1]
    certificate = certify(result.cell, dataclasses.replace(tr, tau=tau))
    assert not certificate.passed
    failure = next(f for f in certificate.failures if f.requirement == "torque limit")
    assert failure.subject == "A2" and failure.time == pytest.approx(tr.t[k])
    assert "A2" in failure.message and f"t = {tr.t[k]:.3f} s" in failure.message


@pytest.mark.slow
def test_a_tip_off_the_path_is_a_task_error(built_smooth):
    result, _ = built_smooth
    tr = result.trajectory
    q = tr.q.copy()
    k = len(tr) // 3
    q[k, 0] += 1e-3
    certificate = certify(result.cell, dataclasses.replace(tr, q=q))
    requirements = {f.requirement for f in certificate.failures}
    assert "task error |k(q) - y_d(s)|" in requirements
    assert "continuity of q" in requirements


@pytest.mark.slow
def test_an_obstacle_in_the_way_is_named(built_smooth, tmp_path):
    result, _ = built_smooth
    tr = result.trajectory
    k = len(tr) // 2
    robot = result.cell.robot
    elbow = robot.model.getJointId("A3")
    data = robot.model.createData()
    import pinocchio as pin

    pin.forwardKinematics(robot.model, data, tr.q[k, robot.active_index])
    x, y, z = (float(v) for v in data.oMi[elbow].translation)
    path = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {
            "  surfaces:": f"    - name: intruder\n      sphere: {{radius: 0.05}}\n      pose: {{xyz: [{x!r}, {y!r}, {z!r}]}}\n"
            "  surfaces:"
        },
    )
    task, _ = lint_file(str(path))
    certificate = certify(build_workcell(task), tr)
    failure = next(f for f in certificate.failures if f.requirement == "clearance")
    assert "intruder" in failure.subject and failure.value > 0
