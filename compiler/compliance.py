"""The compliant-contact stage: the joined trajectory's references moved into the surfaces they press on, as deep as
the surface returns f_d, and held off them where the path arrives at them.

A compliant surface (contact stiffness k_s, damping b_s) pushes back only as deep as it is penetrated, so a
reference on the surface gets a force shared between the controller's stiffness and the surface's. Here every
sample's tip target becomes k(q) + p n_in, with p the depth at which k_s p + b_s p' = |f_d| (`forces.penetration`:
f_d / k_s at a steady force, trailing it by b_s / k_s while it changes and relaxing after it), and q is corrected
to reach it by Newton
steps from the timed q with the minimum-norm solution of the active joints (J^+ e): the correction, about
|f_d| / (k_s |J|) (1e-3 rad for 10 N on 3e4 N/m), stays in the planned null-space branch. q-dot and q-ddot get the
correction's derivatives by central differences on the plan's period (the correction is smooth: the force is, and
it is zero, or constant at rest, at both ends), and tau is recomputed from the corrected q, q-dot, q-ddot with
J^T (f_d - f_mu), f_mu the surface's regularised Coulomb friction on the tip, against its sliding
(`forces.friction_force`): the arm pushes the tip along against it.

Where the path arrives at a pressed surface at zero force, a reference on the surface is touched at the slightest
tracking error along its normal: before the plan's force makes the contact (CONTACT_FORCE), the arm would bump
into it. So the references stand REFERENCE_STANDOFF off the surface there (`standoffs`): faded in before the path
arrives and closed from the arrival, each a smoothstep in time no faster than the share of the joints' limits the
time law leaves (`model.standoff`: the fade-in runs while the law may brake at (1 - margin) of a limit); the
closing is timed so that the reference reaches the surface where the depth p first returns CONTACT_FORCE, then
closes the rest and follows p. A build-up at rest is long enough for that (`timelaw.dwell`); where there is less
time (a force built up while sliding on, a short stretch before the touch) the stand-off is lower instead. A
release leaves the references on the surface as the path leaves it (the stand-off is for the arrival). A touch
that holds the path's first or last sample (a plan that starts or ends on the surface, at rest) has no stand-off.

The plan and the time law stay on the task's path: the offset is an export-time correction of the references,
small against every margin the time law keeps; the certificate checks the exported references against the offset
path and the limits as they are.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pinocchio as pin

from tcmpc.constants import CONTACT_FORCE, REFERENCE_STANDOFF, SURFACE_TOUCH
from tcmpc.join import tip_positions
from tcmpc.model.forces import penetration, smoothstep
from tcmpc.model.robot import Robot
from tcmpc.model.standoff import StandoffTimes, closing_fraction, standoff_times
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory

#: Newton steps stop when the tip is this close to its target [m] (far below the certificate's 1e-5 m).
_NEWTON_TOLERANCE = 1e-13
_NEWTON_STEPS = 20


def _corrected(robot: Robot, q: np.ndarray, target: np.ndarray) -> np.ndarray:
    """q (full model) moved by minimum-norm Newton steps of the active joints until its tip is at `target` [m]."""
    model, data = robot.full_model, robot.full_model.createData()
    active = robot.active_index
    out = q.copy()
    for _ in range(_NEWTON_STEPS):
        pin.forwardKinematics(model, data, out)
        error = target - pin.updateFramePlacement(model, data, robot.full_tip_frame).translation
        if np.linalg.norm(error) <= _NEWTON_TOLERANCE:
            break
        J = pin.computeFrameJacobian(model, data, out, robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3, active]
        out[active] += J.T @ np.linalg.solve(J @ J.T, error)
    return out


def _derivatives(delta: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second central differences [1/s, 1/s^2] of samples `delta` on `period` [s], shape like delta; the
    ends are padded with their neighbour (the correction is constant there)."""
    padded = np.vstack([delta[:1], delta, delta[-1:]])
    first = (padded[2:] - padded[:-2]) / (2.0 * period)
    second = (padded[2:] - 2.0 * padded[1:-1] + padded[:-2]) / period**2
    return first, second


def _torques(cell: Workcell, tr: Trajectory, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    robot = cell.robot
    data = robot.full_model.createData()
    mu = cell.forces.mu(tr.segment)
    return np.array([robot.contact_torques(data, q[k], qd[k], qdd[k], tr.force[k], mu[k]) for k in range(len(tr))])


def _pressing(cell: Workcell, surface_name: str) -> list[int]:
    """The indices of the path segments that press on this surface."""
    return [k for k, seg in enumerate(cell.task.task.path) if seg.contact == surface_name and seg.force is not None]


def depths(cell: Workcell, tr: Trajectory) -> np.ndarray:
    """How far the reference sits inside each surface at every sample [m], along its inward normal, shape (n, 3):
    the depth at which the surface returns the force pressed on it (`forces.penetration`; f_d / k_s at a steady
    force)."""
    out = np.zeros((len(tr), 3))
    for surface in cell.task.scene.surfaces:
        pressing = _pressing(cell, surface.name)
        if not pressing:
            continue
        inward = -np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
        normal_force = np.where(np.isin(tr.segment, pressing), tr.force @ inward, 0.0)
        out += np.outer(penetration(normal_force, surface.stiffness, surface.damping, tr.period), inward)
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(first, last)] indices of the runs of consecutive True samples of `mask`."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def _fade(t: np.ndarray, a: int, b: int, left: tuple[float, float], right: tuple[float, float]) -> np.ndarray:
    """The stand-off's share [-] over samples a..b between two touches of the surface (`left`, `right`: the share
    of the stand-off at the sample before a, after b, 0 for none, and the duration [s] of its fade): faded out
    after the left one and in before the right one (over the time there is when the stretch is shorter: the touch's
    share was lowered for that), held throughout when both are and the stretch is too short for both fades."""
    (after, after_time), (before, before_time) = left, right
    start = float(t[a - 1]) if after else float(t[a])
    end = float(t[b + 1]) if before else float(t[b])
    share = np.zeros(b - a + 1)
    if after and before and end - start < after_time + before_time:
        return share + max(after, before)
    span = t[a : b + 1]
    if after:
        length = min(after_time, end - start)
        share = np.maximum(share, after * (1.0 - smoothstep((span - start) / length)))
    if before:
        length = min(before_time, end - start)
        share = np.maximum(share, before * smoothstep((span - (end - length)) / length))
    return share


def _closing_length(t: np.ndarray, touch: int, closed: float, scale: float) -> float:
    """The closing's duration [s] for a stand-off of `scale` REFERENCE_STANDOFF that has `closed` [m] left at
    sample `touch` (t from the touch's first sample)."""
    return float(t[touch] - t[0]) / closing_fraction(closed, scale * REFERENCE_STANDOFF)


def _closing(t: np.ndarray, x: np.ndarray, closed: float, times: StandoffTimes, room: float) -> np.ndarray:
    """The stand-off's share [-] over the samples of one touch of a surface at times t [s]: 1 - a quintic
    smoothstep in time from the first sample, timed so that the stand-off is the depth `closed` [m] where the depth
    (-x [m]) first reaches `closed`: there the reference reaches the surface (it then closes the rest of the
    stand-off, and stays closed: a release leaves the reference on the surface, as the path leaves it); constant
    when the depth never reaches `closed`. Where the surface is so soft that `closed` exceeds half the stand-off,
    half of it is left there (the reference has reached the surface before).

    The share is the largest that keeps the limits' share (`times`, `StandoffTimes.scale`) over the fade-in, which
    has `room` [s] before the touch, and over the closing, whose duration depends on the share (a lower stand-off
    has `closed` left later): found by bisection, the closing's allowed share falling as the share rises."""
    faded = times.scale(min(times.duration, room))
    deep = np.flatnonzero(x <= -closed)
    if not len(deep) or faded <= 0.0:
        return np.full(len(t), faded)
    touch = max(int(deep[0]), 1)
    lo, hi = 0.0, faded
    if times.scale(_closing_length(t, touch, closed, hi)) < hi:
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if times.scale(_closing_length(t, touch, closed, mid)) >= mid else (lo, mid)
    else:
        lo = hi
    if lo <= 0.0:
        return np.zeros(len(t))
    share: np.ndarray = lo * (1.0 - smoothstep((t - t[0]) / _closing_length(t, touch, closed, lo)))
    return share


def standoff_height(
    t: np.ndarray, x: np.ndarray, on_path: np.ndarray, closed: float, times_at: Callable[[int], StandoffTimes]
) -> np.ndarray:
    """How far the reference stands off a surface [m] at times t [s], shape (n,), for the path's distance x [m]
    off it minus the reference's depth in it, closed where the depth reaches `closed` [m]; `times_at(k)`: the
    `StandoffTimes` of REFERENCE_STANDOFF at sample k, where a touch begins.

    Where the path touches the surface (x <= SURFACE_TOUCH) the stand-off is REFERENCE_STANDOFF on arriving
    (lower where the limits' share leaves no room for it), closed in time as the force builds up (`_closing`); in
    the free stretch before a touch it fades in over the touch's `StandoffTimes.duration`, and after one that
    leaves it off the surface (it never pressed to `closed`) it fades out likewise (`_fade`). A touch that holds
    the path's first or last sample (the plan starts or ends there) has none."""
    height = np.zeros(len(t))
    fade_time = np.zeros(len(t))
    path = np.flatnonzero(on_path)
    if not len(path):
        return height
    touching = on_path & (x <= SURFACE_TOUCH)
    previous_end = int(path[0])
    for a, b in _runs(touching):
        if path[0] < a and b < path[-1]:
            times = times_at(a)
            height[a : b + 1] = _closing(t[a : b + 1], x[a : b + 1], closed, times, float(t[a] - t[previous_end]))
            fade_time[a : b + 1] = times.duration
        previous_end = b
    for a, b in _runs(on_path & ~touching):
        left = (float(height[a - 1]), float(fade_time[a - 1])) if a > path[0] else (0.0, 0.0)
        right = (float(height[b + 1]), float(fade_time[b + 1])) if b < path[-1] else (0.0, 0.0)
        if left[0] or right[0]:
            height[a : b + 1] = _fade(t, a, b, left, right)
    return REFERENCE_STANDOFF * height


def _times_at(cell: Workcell, tr: Trajectory, outward: np.ndarray) -> Callable[[int], StandoffTimes]:
    """`StandoffTimes` of REFERENCE_STANDOFF along `outward` at sample k of `tr`, in the limits' share of k's
    segment."""

    def at(k: int) -> StandoffTimes:
        acceleration, jerk, torque_rate = cell.limits.margin_shares(np.array([tr.segment[k]]))
        return standoff_times(
            cell.robot, tr.q[k], outward, REFERENCE_STANDOFF, acceleration[0], jerk[0], torque_rate[0]
        )

    return at


def standoffs(cell: Workcell, tr: Trajectory, depth: np.ndarray | None = None) -> np.ndarray:
    """How far the reference stands off each pressed surface at every sample [m], along its outward normal, shape
    (n, 3): `standoff_height` of the path's distance off it minus the depth (`depths`, or `depth` when given)."""
    depth = depths(cell, tr) if depth is None else depth
    out = np.zeros((len(tr), 3))
    for surface in cell.task.scene.surfaces:
        pressing = _pressing(cell, surface.name)
        if not pressing:
            continue
        outward = np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
        largest = float(np.max(np.where(np.isin(tr.segment, pressing), -(tr.force @ outward), 0.0), initial=0.0))
        if largest <= 0.0:
            continue
        # Closed where the force reaches CONTACT_FORCE, or half a smaller largest force.
        closed = min(CONTACT_FORCE, 0.5 * largest) / surface.stiffness
        x = (tr.tip_d - np.asarray(surface.point, dtype=float)) @ outward + depth @ outward
        height = standoff_height(tr.t, x, tr.segment >= 0, closed, _times_at(cell, tr, outward))
        out += np.outer(height, outward)
    return out


def offsets(cell: Workcell, tr: Trajectory) -> np.ndarray:
    """Where the reference's tip sits relative to the path at every sample [m], shape (n, 3): inside the pressed
    surfaces (`depths`) and off them where the path arrives at zero force (`standoffs`)."""
    depth = depths(cell, tr)
    return depth + standoffs(cell, tr, depth)


def compliant_references(cell: Workcell, tr: Trajectory) -> Trajectory:
    """The joined trajectory `tr` with q, q-dot, q-ddot moved into the pressed surfaces and off them (`offsets`),
    tau recomputed with friction, and the tip the forward kinematics of the new q (tip_d stays the task's path
    y_d(s))."""
    offset = offsets(cell, tr)
    q = tr.q.copy()
    for k in np.flatnonzero(np.linalg.norm(offset, axis=1) > _NEWTON_TOLERANCE):
        q[k] = _corrected(cell.robot, tr.q[k], tr.tip[k] + offset[k])
    velocity, acceleration = _derivatives(q - tr.q, tr.period)
    qd, qdd = tr.qd + velocity, tr.qdd + acceleration
    return replace(tr, q=q, qd=qd, qdd=qdd, tau=_torques(cell, tr, q, qd, qdd), tip=tip_positions(cell.robot, q))
