"""The compliant-contact stage: references offset f_d / k_s into the surface, friction in the feed-forward."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from tcmpc import compliance
from tcmpc.compliance import compliant_references, standoff_height, standoffs
from tcmpc.constants import CONTACT_FORCE, FRICTION_SPEED, REFERENCE_STANDOFF
from tcmpc.join import join
from tcmpc.model.forces import coulomb_direction, friction_force
from tcmpc.model.standoff import StandoffTimes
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
    # (where the references no longer stand off the board: they close the stand-off as the force makes the contact)
    standoff = np.linalg.norm(standoffs(result.cell, tr), axis=1)
    inside &= (standoff == 0.0) & np.roll(standoff == 0.0, 1) & np.roll(standoff == 0.0, -1)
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
    # Off the board the reference is the path (the depth relaxes within 30 time constants after contact), or stands
    # off the board along its normal where the path arrives at it.
    far = np.flatnonzero(~contact)
    after = np.array([np.all(~contact[max(0, k - 30 * window // 20) : k + 1]) for k in far])
    off = (tr.tip - tr.tip_d)[far[after]]
    normal = np.asarray(board.normal) / np.linalg.norm(board.normal)
    assert np.abs(off - np.outer(off @ normal, normal)).max() < 1e-5
    assert (off @ normal).min() > -1e-5 and (off @ normal).max() < REFERENCE_STANDOFF + 1e-5
    assert np.abs(standoff[far[after]] - off @ normal).max() < 1e-5
    record = json.loads((folder / "plan.json").read_text())["references"]
    assert record["offset"] is True
    assert record["max_offset"] == pytest.approx((depth - planned)[contact].max(), rel=1e-6)
    # Up to REFERENCE_STANDOFF: less where the force builds up while sliding on, too fast to close it all within
    # the limits' share.
    assert 0.0 < standoff.max() <= REFERENCE_STANDOFF
    assert record["max_standoff"] == pytest.approx(standoff.max())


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


def _touch(x_free: np.ndarray, depth: np.ndarray, x_leave: np.ndarray) -> np.ndarray:
    """The path's distance off a surface minus the depth [m]: free, then touching (-depth), then free."""
    return np.concatenate([x_free, -depth, x_leave])


#: A stand-off's durations as `model.standoff` derives them: 40 ms for the acceleration share, shorter for the rest.
_TIMES = StandoffTimes(REFERENCE_STANDOFF, 0.04, 0.03, 0.02)


def test_references_stand_off_until_the_force_makes_the_contact():
    period = 1e-3
    closed = CONTACT_FORCE / 3e4  # the depth that returns CONTACT_FORCE from a board of 3e4 N/m [m]
    u = np.linspace(0.0, 1.0, 300)
    arrive = 0.02 * (1.0 - u) ** 2  # from 2 cm off the surface to it, slowing down
    build_up = 10.0 / 3e4 * (3 * u**2 - 2 * u**3)  # 10 N built up at rest
    x = _touch(arrive, np.concatenate([build_up, build_up[::-1]]), 0.02 * u[1:] ** 2)
    t = period * np.arange(len(x))
    height = standoff_height(t, x, np.ones(len(x), dtype=bool), closed, lambda k: _TIMES)
    touching = np.flatnonzero(x <= 0.0)
    first, deep = touching[0], np.flatnonzero(x <= -closed)[0]
    assert height[0] == height[-1] == 0.0
    assert height[first] == pytest.approx(REFERENCE_STANDOFF)
    # The reference (x + height off the surface) stays off it until the depth returns CONTACT_FORCE, and is on
    # it there; then it closes the rest of the stand-off and stays closed through the release and the leaving.
    reference = x + height
    assert reference[:deep].min() > 0.0
    assert height[deep] == pytest.approx(closed, rel=1e-9)  # on the surface at the first sample that deep
    assert abs(reference[deep]) <= abs(x[deep] - x[deep - 1])
    closed_at = deep + np.flatnonzero(height[deep:] == 0.0)[0]
    assert np.all(height[closed_at:] == 0.0)
    assert t[closed_at] - t[first] < 1.5 * (t[deep] - t[first])
    # Continuous (a smoothstep's slope is at most 15/8), and faded in over the durations' longest with a bounded
    # acceleration along the normal [m/s^2].
    shortest = min(_TIMES.duration, t[deep] - t[first])
    assert np.abs(np.diff(height)).max() <= 15 / 8 * REFERENCE_STANDOFF * period / shortest
    assert np.flatnonzero(height > 0.0)[0] == pytest.approx(first - _TIMES.duration / period, abs=1)
    accel = np.diff(height[:first], 2) / period**2
    assert np.abs(accel).max() <= 5.78 * REFERENCE_STANDOFF / _TIMES.duration**2
    # A plan that starts (or ends) on the surface has no stand-off there.
    starts_on = _touch(np.array([]), np.concatenate([build_up, build_up[::-1]]), 0.02 * u[1:] ** 2)
    t = period * np.arange(len(starts_on))
    assert not standoff_height(t, starts_on, np.ones(len(t), dtype=bool), closed, lambda k: _TIMES).any()


def test_a_stand_off_closed_faster_than_its_durations_is_lower():
    """A force built up in a few ms (while the tip slides on) leaves the closing less time than the acceleration
    share needs: the stand-off is lowered so that its acceleration along the normal stays within the share's."""
    period = 1e-3
    closed = CONTACT_FORCE / 3e4
    u = np.linspace(0.0, 1.0, 300)
    fast = 10.0 / 3e4 * np.clip(u * 10.0, 0.0, 1.0) ** 2
    x = _touch(0.02 * (1.0 - u) ** 2, fast, 0.02 * u[1:] ** 2)
    t = period * np.arange(len(x))
    height = standoff_height(t, x, np.ones(len(x), dtype=bool), closed, lambda k: _TIMES)
    first = np.flatnonzero(x <= 0.0)[0]
    assert 0.0 < height[first] < 0.5 * REFERENCE_STANDOFF
    accel = np.diff(height, 2) / period**2
    assert np.abs(accel).max() <= 1.01 * 5.78 * REFERENCE_STANDOFF / _TIMES.acceleration**2


@pytest.mark.slow
def test_stand_off_moves_the_joints_within_the_share_of_their_limits_the_law_leaves(built_nonsmooth, monkeypatch):
    """On arriving at the board (braking into the corner, then building 10 N up at rest) the stand-off's fade-in
    and closing add to each joint's acceleration, jerk and torque rate no more than the margins' share of its
    limit (up to the terms of the arm's own motion under a moving J^+ n, which the durations leave out: 1 %)."""
    result, _ = built_nonsmooth
    cell, tr = result.cell, result.trajectory
    assert np.linalg.norm(standoffs(cell, join(result.timed, cell.robot)), axis=1).max() == pytest.approx(
        REFERENCE_STANDOFF
    )  # the build-up at rest leaves the closing room for the whole stand-off
    monkeypatch.setattr(compliance, "REFERENCE_STANDOFF", 1e-12)
    flat = compliant_references(cell, join(result.timed, cell.robot))
    active = cell.robot.active_index
    acceleration, jerk, torque_rate = cell.limits.margin_shares(tr.segment)
    added = (tr.qdd - flat.qdd)[:, active]
    assert np.abs(added).max() > 0.5 * np.min(acceleration)  # the stand-off moves the joints at all
    assert np.all(np.abs(added) <= 1.01 * acceleration)
    assert np.all(np.abs(np.diff(added, axis=0)) / tr.period <= 1.01 * jerk[1:])
    assert np.all(np.abs(np.diff(tr.tau - flat.tau, axis=0)) / tr.period <= 1.01 * torque_rate[1:])


@pytest.mark.slow
def test_certificate_fails_references_that_do_not_stand_off(built_nonsmooth, monkeypatch):
    result, _ = built_nonsmooth
    cell = result.cell
    assert TASK_ERROR not in _failed(certify(cell, result.trajectory))
    monkeypatch.setattr(compliance, "REFERENCE_STANDOFF", 1e-9)
    on_the_board = compliant_references(cell, join(result.timed, cell.robot))
    assert np.abs(on_the_board.tip - result.trajectory.tip).max() > 0.9 * REFERENCE_STANDOFF
    assert TASK_ERROR in _failed(certify(cell, on_the_board))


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
