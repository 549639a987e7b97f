"""The certificate's own reading of the pressed surfaces: per sample, the contact stiffness k_s and friction mu.

Read from the task here (segment -> its `contact` -> the surface), not from the force profile the planner and the
time law use, so that the offset of the references and the friction in tau are recomputed, not repeated:
the reference's tip sits inside the surface as deep as it returns f_d (f_d / k_s at a steady force), or up to
REFERENCE_STANDOFF off it where the path arrives at it at zero force (until the depth returns CONTACT_FORCE; faded
in and closed no faster than the share of the limits the time law leaves, or lower where there is less time), and
tau holds J^T (f_d - f_mu) with the Coulomb friction f_mu = -mu |f_d| v_t / sqrt(|v_t|^2 + FRICTION_SPEED^2) against
the tip's sliding velocity v_t.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from tcmpc.constants import (
    CONTACT_FORCE,
    END_SAMPLES_AT_REST,
    FRICTION_SPEED,
    REFERENCE_STANDOFF,
    SETTLE_TIME_CONSTANTS,
    SURFACE_TOUCH,
)
from tcmpc.model.robot import Robot
from tcmpc.task import model as tm
from tcmpc.trajectory import Trajectory

from .tolerances import REST_TIP_SPEED


def surface_properties(task: tm.Task, segment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k_s [N/m], mu [-]) of the surface pressed at each sample of these segments, shape (n,) each: inf and 0 off
    contact and off the path (segment -1)."""
    surfaces = {s.name: s for s in task.scene.surfaces}
    stiffness, friction = np.full(len(segment), np.inf), np.zeros(len(segment))
    for k, seg in enumerate(task.task.path):
        surface = surfaces.get(seg.contact) if seg.contact else None
        if surface is not None and seg.force is not None:
            stiffness[segment == k] = surface.stiffness
            friction[segment == k] = surface.friction
    return stiffness, friction


def _kelvin_voigt_depth(normal_force: np.ndarray, stiffness: float, damping: float, period: float) -> np.ndarray:
    """p [m] with k_s p + b_s p' = f for f [N] linear between samples `period` [s] apart, p = 0 before the first
    and at the plan's end."""
    g = normal_force / stiffness
    tau = damping / stiffness
    a = np.exp(-period / tau) if tau > 0.0 else 0.0
    depth = g.copy()
    p, g_before = 0.0, 0.0
    for k in range(len(g) if tau > 0.0 else 0):
        slope = (g[k] - g_before) / period
        # Over one period p relaxes towards the particular solution g(t) - tau g'(t) of tau p' + p = g.
        p = g[k] - tau * slope + (p - g_before + tau * slope) * a
        depth[k] = p
        g_before = g[k]
    # Brought to 0 by a quintic smoothstep before the plan's last samples, which are on the path.
    width = max(1, int(np.ceil(SETTLE_TIME_CONSTANTS * tau / period)))
    x = np.clip((np.arange(len(g)) - (len(g) - END_SAMPLES_AT_REST - width)) / width, 0.0, 1.0)
    return depth * (1.0 - x**3 * (10.0 - 15.0 * x + 6.0 * x**2))


def _quintic(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    out: np.ndarray = x**3 * (10.0 - 15.0 * x + 6.0 * x**2)
    return out


def _stretches(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


#: A quintic smoothstep's largest second and third derivatives on [0, 1] (10 / sqrt(3); 60, at its ends).
_PEAK_ACCELERATION, _PEAK_JERK = 10.0 / np.sqrt(3.0), 60.0

#: A stand-off's margin shares at a sample: sample index -> (acceleration [rad/s^2], jerk [rad/s^3] of the
#: active joints, torque rate [Nm/s] of every joint), each inf where unlimited.
Shares = Callable[[int], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _shortest(coefficient: float, gain: np.ndarray, share: np.ndarray, power: float) -> float:
    gain = np.abs(gain)
    limited = np.isfinite(share) & (gain > 0.0)
    if np.any(limited & (share <= 0.0)):
        return float(np.inf)
    if not limited.any():
        return 0.0
    return float(np.max(coefficient * gain[limited] / share[limited]) ** (1.0 / power))


def standoff_durations(
    robot: Robot, q: np.ndarray, outward: np.ndarray, shares: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> tuple[float, float, float]:
    """The shortest durations [s] of a smoothstep of REFERENCE_STANDOFF along `outward` at configuration q that
    keep each joint's acceleration, jerk and torque rate within `shares`: the active joints move J^+ n per metre
    (minimum norm), the torques M J^+ n per m/s^2."""
    model, data = robot.full_model, robot.full_model.createData()
    active = robot.active_index
    J = pin.computeFrameJacobian(model, data, q, robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3, active]
    gain = J.T @ np.linalg.solve(J @ J.T, outward)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = REFERENCE_STANDOFF
    return (
        _shortest(_PEAK_ACCELERATION * h, gain, shares[0], 2.0),
        _shortest(_PEAK_JERK * h, gain, shares[1], 3.0),
        _shortest(_PEAK_JERK * h, M[:, active] @ gain, shares[2], 3.0),
    )


def _allowed(durations: tuple[float, float, float], length: float) -> float:
    """The largest share of the stand-off a smoothstep over `length` [s] may move within the limits' shares."""
    if length <= 0.0 or not np.isfinite(max(durations)):
        return 0.0
    a, j, r = durations
    return float(
        min(1.0, (length / a) ** 2 if a else 1.0, (length / j) ** 3 if j else 1.0, (length / r) ** 3 if r else 1.0)
    )


def _inverse_quintic(y: float) -> float:
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if float(_quintic(np.array(mid))) < y else (lo, mid)
    return 0.5 * (lo + hi)


def _closing(
    t: np.ndarray, x: np.ndarray, closed: float, durations: tuple[float, float, float], room: float
) -> np.ndarray:
    """The stand-off's share over one touch: 1 - a quintic smoothstep in time from its start, equal to `closed`
    (at most half the stand-off) where the depth -x first reaches `closed`; constant if it never does; the share
    the largest the limits' shares allow over the fade-in (`room` [s] before the touch) and over the closing, whose
    length depends on the share."""
    faded = _allowed(durations, min(max(durations), room))
    deep = np.flatnonzero(x <= -closed)
    if not len(deep) or faded <= 0.0:
        return np.full(len(t), faded)
    i = max(int(deep[0]), 1)

    def length(share: float) -> float:
        return float(t[i] - t[0]) / _inverse_quintic(1.0 - min(closed / (share * REFERENCE_STANDOFF), 0.5))

    lo, hi = 0.0, faded
    if _allowed(durations, length(hi)) >= hi:
        lo = hi
    else:
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _allowed(durations, length(mid)) >= mid else (lo, mid)
    if lo <= 0.0:
        return np.zeros(len(t))
    share: np.ndarray = lo * (1.0 - _quintic((t - t[0]) / length(lo)))
    return share


def _standoff(
    t: np.ndarray,
    x: np.ndarray,
    on_path: np.ndarray,
    closed: float,
    durations_at: Callable[[int], tuple[float, float, float]],
) -> np.ndarray:
    """The reference's stand-off off a surface [m] at times t [s] for the path's distance x [m] off it minus the
    depth: where it touches the surface REFERENCE_STANDOFF times `_closing`; off it faded in before arriving, and
    out after a touch that left some, over the touch's longest duration (or the time there is; held where the
    stretch is too short for both); none on a touch that holds the path's first or last sample."""
    height, fade = np.zeros(len(t)), np.zeros(len(t))
    path = np.flatnonzero(on_path)
    if not len(path):
        return height
    touching = on_path & (x <= SURFACE_TOUCH)
    previous = int(path[0])
    for a, b in _stretches(touching):
        if a > path[0] and b < path[-1]:
            durations = durations_at(a)
            height[a : b + 1] = _closing(t[a : b + 1], x[a : b + 1], closed, durations, float(t[a] - t[previous]))
            fade[a : b + 1] = max(durations)
        previous = b
    for a, b in _stretches(on_path & ~touching):
        after, after_time = (float(height[a - 1]), float(fade[a - 1])) if a > path[0] else (0.0, 0.0)
        before, before_time = (float(height[b + 1]), float(fade[b + 1])) if b < path[-1] else (0.0, 0.0)
        start, end = float(t[a - 1] if after else t[a]), float(t[b + 1] if before else t[b])
        span = t[a : b + 1]
        if after and before and end - start < after_time + before_time:
            height[a : b + 1] = max(after, before)
        elif after or before:
            fade_out = after * (1.0 - _quintic((span - start) / min(after_time, end - start))) if after else 0.0
            fade_in = (
                before * _quintic((span - end + min(before_time, end - start)) / min(before_time, end - start))
                if before
                else 0.0
            )
            height[a : b + 1] = np.maximum(fade_out, fade_in)
    return REFERENCE_STANDOFF * height


def _pressings(task: tm.Task, segment: np.ndarray, force: np.ndarray, period: float):
    """Per pressed surface: the surface, its inward normal, the force pressed along it [N] and the reference's depth
    in it [m] (k_s p + b_s p' = f) at every sample, samples `period` [s] apart."""
    for surface in task.scene.surfaces:
        mine = np.zeros(len(segment), dtype=bool)
        for k, seg in enumerate(task.task.path):
            if seg.contact == surface.name and seg.force is not None:
                mine |= segment == k
        if not mine.any():
            continue
        inward = -np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
        pressed = np.where(mine, force @ inward, 0.0)
        yield surface, inward, pressed, _kelvin_voigt_depth(pressed, surface.stiffness, surface.damping, period)


def pressed_offset(task: tm.Task, segment: np.ndarray, force: np.ndarray, period: float) -> np.ndarray:
    """How deep the reference's tip sits in each pressed surface [m], shape (n, 3), along its inward normal: as deep
    as the surface returns f_d's component along it (f_d / k_s at a steady force); the stand-off apart."""
    out = np.zeros((len(segment), 3))
    for _, inward, _, depth in _pressings(task, segment, force, period):
        out += np.outer(depth, inward)
    return out


def reference_offset(task: tm.Task, robot: Robot, tr: Trajectory, path: np.ndarray, shares: Shares) -> np.ndarray:
    """Where the reference's tip sits relative to the path [m], shape (n, 3): along each pressed surface's inward
    normal, as deep as the surface (k_s p + b_s p' = f) returns f_d's component along it (f_d / k_s at a steady
    force), and off it where the path (points `path`, shape (n, 3)) arrives at it at zero force (and after a touch
    that did not close it), as fast as the margin `shares` at the arrival's sample let the joints of the exported q
    move."""
    segment = tr.segment
    out = np.zeros((len(segment), 3))
    for surface, inward, pressed, depth in _pressings(task, segment, tr.force, tr.period):
        out += np.outer(depth, inward)
        if pressed.max() > 0.0:
            closed = min(CONTACT_FORCE, 0.5 * float(pressed.max())) / surface.stiffness
            x = (np.asarray(surface.point, dtype=float) - path) @ inward - depth

            def durations_at(k: int, outward: np.ndarray = -inward) -> tuple[float, float, float]:
                return standoff_durations(robot, tr.q[k], outward, shares(k))

            out -= np.outer(_standoff(tr.t, x, segment >= 0, closed, durations_at), inward)
    return out


def coulomb_friction(mu: float, force: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """The surface's regularised Coulomb friction [N] on a tip pressing `force` [N] while it moves at `velocity`
    [m/s] (against its sliding)."""
    magnitude = float(np.linalg.norm(force))
    if mu <= 0.0 or magnitude == 0.0:
        return np.zeros(3)
    normal = force / magnitude
    sliding = velocity - normal * float(normal @ velocity)
    friction: np.ndarray = -mu * magnitude * sliding / np.sqrt(float(sliding @ sliding) + FRICTION_SPEED**2)
    return friction


def pressing_in_place(robot: Robot, tr: Trajectory) -> np.ndarray:
    """Samples where a force is built up or released with the tool still on the path, shape (n,): the desired force
    differs from a neighbour's and the tip does not slide along the pressed surface (|J q-dot| along it at most
    REST_TIP_SPEED). There the reference moves only into the compliant surface, as the force changes."""
    step = np.linalg.norm(np.diff(tr.force, axis=0), axis=1) > 0.0
    changes = np.concatenate([[False], step]) | np.concatenate([step, [False]])
    model, data = robot.full_model, robot.full_model.createData()
    out = np.zeros(len(tr), dtype=bool)
    for k in np.flatnonzero(changes):
        # The pressed surface's normal: the force's direction here, or at the neighbour where it is not yet 0.
        pressed = max((tr.force[j] for j in (k, k - 1, k + 1) if 0 <= j < len(tr)), key=np.linalg.norm)
        normal = pressed / np.linalg.norm(pressed)
        J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        velocity = J @ tr.qd[k]
        out[k] = bool(np.linalg.norm(velocity - normal * float(normal @ velocity)) <= REST_TIP_SPEED)
    return out
