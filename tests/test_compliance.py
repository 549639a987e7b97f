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
from tcmpc.verify.tolerances import TASK_ERROR_TOLERANCE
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


def _depth(cell, tr) -> tuple[np.ndarray, object]:
    """The depth of the references' tip inside the (single) pressed surface at every sample [m], and the surface."""
    (surface,) = cell.task.scene.surfaces
    normal = np.asarray(surface.normal) / np.linalg.norm(surface.normal)
    return -(tr.tip - np.asarray(surface.point)) @ normal, surface


@pytest.mark.slow
@pytest.mark.parametrize("built", ["built_smooth", "built_nonsmooth"])
def test_references_sit_as_deep_in_the_surface_as_returns_the_force(built, request):
    result, folder = request.getfixturevalue(built)
    tr = result.trajectory
    depth, board = _depth(result.cell, tr)
    pressing = np.linalg.norm(tr.force, axis=1)
    # The board, penetrated that deep, returns k_s p + b_s p' = f_d at every sample (p' by central differences).
    returned = board.stiffness * depth + board.damping * np.gradient(depth, tr.period)
    contact = pressing > 0
    inside = contact & np.roll(contact, 1) & np.roll(contact, -1)  # p' from samples on the board
    assert inside.sum() > 100
    assert np.abs(returned - pressing)[inside].max() < 0.01 * pressing.max()
    # Where the force has been steady for 20 time constants b_s / k_s, the depth is f_d / k_s below the timed tip
    # (which keeps the planner's own task error, well inside the certificate's tolerance, off the board's plane).
    window = int(np.ceil(20 * board.damping / board.stiffness / tr.period))
    steady = [k for k in range(window, len(tr)) if contact[k] and np.ptp(pressing[k - window : k + 1]) == 0.0]
    assert len(steady) > 10
    planned, _ = _depth(result.cell, join(result.timed, result.cell.robot))
    assert np.abs(depth[steady] - planned[steady] - pressing[steady] / board.stiffness).max() < 1e-9
    assert np.abs(planned[steady]).max() < TASK_ERROR_TOLERANCE
    assert pressing.max() / board.stiffness > 1e-4  # 10 N on 3e4 N/m: 0.33 mm
    # Off the board the reference is the path (the depth relaxes within 30 time constants after contact).
    far = np.flatnonzero(~contact)
    after = np.array([np.all(~contact[max(0, k - 30 * window // 20) : k + 1]) for k in far])
    assert np.abs(tr.tip[far[after]] - tr.tip_d[far[after]]).max() < 1e-5
    record = json.loads((folder / "plan.json").read_text())["references"]
    assert record["offset"] is True
    assert record["max_offset"] == pytest.approx((depth - planned)[contact].max(), rel=1e-6)


@pytest.mark.slow
def test_certificate_fails_references_not_offset_or_offset_wrongly(built_smooth):
    result, _ = built_smooth
    cell = result.cell
    (board,) = cell.task.scene.surfaces
    on_path = join(result.timed, cell.robot)
    assert TASK_ERROR in _failed(certify(cell, on_path))
    # The same references against a board twice as stiff (offset twice too deep), or twenty times as damped (the
    # depth trailing the force by 20 b_s / k_s; at the example's writing speed the force ramps over 0.5 s, and the
    # board's own damping term, about 2 um, is below the certificate's tolerance).
    for change in ({"stiffness": 2.0 * board.stiffness}, {"damping": 20.0 * board.damping}):
        task = replace(cell.task, scene=replace(cell.task.scene, surfaces=(replace(board, **change),)))
        assert TASK_ERROR in _failed(certify(replace(cell, task=task), result.trajectory)), change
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
        # Fast enough that the regularized friction is within 1 % of Coulomb's (0.994 of it at 9 FRICTION_SPEED;
        # the board is written on at 0.1 m/s).
        if speed > 9 * FRICTION_SPEED:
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
