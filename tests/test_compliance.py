"""The compliant-contact stage: references offset f_d / k_s into the surface, friction in the feed-forward."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from tcmpc.constants import FRICTION_SPEED
from tcmpc.join import join
from tcmpc.model.forces import coulomb_direction, friction_force
from tcmpc.verify import certify
from tcmpc.verify.task_error import NAME as TASK_ERROR
from tcmpc.verify.torque_consistency import NAME as TORQUE_CONSISTENCY


def _failed(certificate) -> set[str]:
    return {r.name for r in certificate.results if r.failures}


def test_friction_opposes_the_sliding_and_fades_at_rest():
    rng = np.random.default_rng(3)
    force = np.array([10.0, 0.0, 0.0])  # pressing along +x: the surface is the y-z plane
    for _ in range(50):
        velocity = rng.normal(size=3) * rng.choice([1e-4, 1e-2, 1.0])
        f = friction_force(0.2, force, velocity)
        tangential = velocity - np.array([velocity[0], 0.0, 0.0])
        assert f[0] == 0.0  # along the surface only
        assert f @ tangential < 0.0
        assert np.linalg.norm(f) < 0.2 * 10.0
        speed = np.linalg.norm(tangential)
        assert np.linalg.norm(f) == pytest.approx(2.0 * speed / np.hypot(speed, FRICTION_SPEED))
    assert not friction_force(0.2, force, np.array([3.0, 0.0, 0.0])).any()  # moving along the normal: no sliding
    assert not friction_force(0.2, np.zeros(3), np.array([0.0, 1.0, 0.0])).any()
    assert not friction_force(0.0, force, np.array([0.0, 1.0, 0.0])).any()
    assert coulomb_direction(force, np.array([5.0, 0.0, 2.0])) == pytest.approx([0.0, 0.0, -1.0])


def _inside(cell, tr) -> tuple[np.ndarray, np.ndarray]:
    """(depth of the reference's tip inside the pressed surface [m], f_d / k_s [m]) at every pressing sample."""
    surfaces = {s.name: s for s in cell.task.scene.surfaces}
    pressing = np.flatnonzero(np.linalg.norm(tr.force, axis=1) > 0)
    depth, expected = np.empty(len(pressing)), np.empty(len(pressing))
    for i, k in enumerate(pressing):
        surface = surfaces[cell.task.task.path[tr.segment[k]].contact]
        normal = np.asarray(surface.normal) / np.linalg.norm(surface.normal)
        depth[i] = -(tr.tip[k] - np.asarray(surface.point)) @ normal
        expected[i] = np.linalg.norm(tr.force[k]) / surface.stiffness
    return depth, expected


@pytest.mark.slow
@pytest.mark.parametrize("built", ["built_smooth", "built_nonsmooth"])
def test_every_pressing_sample_reference_lies_f_over_k_inside_the_surface(built, request):
    result, folder = request.getfixturevalue(built)
    tr = result.trajectory
    depth, expected = _inside(result.cell, tr)
    assert len(depth) > 100
    assert np.abs(depth - expected).max() < 1e-6
    assert expected.max() > 1e-4  # 10 N on 3e4 N/m
    free = np.linalg.norm(tr.force, axis=1) == 0
    assert np.abs(tr.tip[free] - tr.tip_d[free]).max() < 1e-5  # off contact the reference is the path
    record = json.loads((folder / "plan.json").read_text())["references"]
    assert record["offset"] is True
    assert record["max_offset"] == pytest.approx(expected.max())


@pytest.mark.slow
def test_certificate_fails_references_not_offset_or_offset_wrongly(built_smooth):
    result, _ = built_smooth
    cell = result.cell
    on_path = join(result.timed, cell.robot)
    assert TASK_ERROR in _failed(certify(cell, on_path))
    # The same references against a surface twice as stiff: offset by twice what the task's board needs.
    stiffer = replace(
        cell.task,
        scene=replace(
            cell.task.scene,
            surfaces=tuple(replace(s, stiffness=2.0 * s.stiffness) for s in cell.task.scene.surfaces),
        ),
    )
    assert TASK_ERROR in _failed(certify(replace(cell, task=stiffer), result.trajectory))
    assert TASK_ERROR not in _failed(certify(cell, result.trajectory))


def _friction_of(robot, tr, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(the friction f_mu [N] that tau overcomes beyond RNEA + J^T f_d (tau = ... + J^T (f_d - f_mu)), the tip's
    velocity [m/s]) at sample k."""
    model, data = robot.full_model, robot.full_model.createData()
    rest = pin.rnea(model, data, tr.q[k], tr.qd[k], tr.qdd[k])
    J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    extra = np.linalg.lstsq(J.T, tr.tau[k] - rest - J.T @ tr.force[k], rcond=None)[0]
    return -extra, J @ tr.qd[k]


@pytest.mark.slow
def test_feed_forward_holds_the_friction_against_the_tips_sliding(built_nonsmooth):
    result, _ = built_nonsmooth
    tr, robot = result.trajectory, result.cell.robot
    mu = result.cell.task.scene.surfaces[0].friction
    inward = -np.asarray(result.cell.task.scene.surfaces[0].normal, dtype=float)
    sliding = []
    for k in np.flatnonzero(np.linalg.norm(tr.force, axis=1) > 1.0)[::10]:
        friction, velocity = _friction_of(robot, tr, k)
        tangential = velocity - inward * (inward @ velocity)
        speed = np.linalg.norm(tangential)
        if speed > 10 * FRICTION_SPEED:
            sliding.append(k)
            assert friction @ tangential / speed == pytest.approx(-mu * np.linalg.norm(tr.force[k]), rel=0.01)
    assert len(sliding) > 10
    # Without the friction in tau the certificate's own inverse dynamics disagree.
    stripped = replace(tr, tau=tr.tau.copy())
    for k in sliding:
        friction, _ = _friction_of(robot, tr, k)
        model, data = robot.full_model, robot.full_model.createData()
        J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        stripped.tau[k] += J.T @ friction
    assert TORQUE_CONSISTENCY in _failed(certify(result.cell, stripped))
