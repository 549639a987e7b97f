"""The certificate's own reading of the pressed surfaces: per sample, the contact stiffness k_s and friction mu.

Read from the task here (segment -> its `contact` -> the surface), not from the force profile the planner and the
time law use, so that the offset of the references and the friction in tau are recomputed, not repeated:
the reference's tip sits inside the surface as deep as it returns f_d (f_d / k_s at a steady force), or up to
REFERENCE_STANDOFF off it where the path arrives at it at zero force (until the depth returns CONTACT_FORCE), and
tau holds J^T (f_d - f_mu) with the Coulomb friction f_mu = -mu |f_d| v_t / sqrt(|v_t|^2 + FRICTION_SPEED^2) against
the tip's sliding velocity v_t.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tcmpc.constants import (
    CONTACT_FORCE,
    END_SAMPLES_AT_REST,
    FRICTION_SPEED,
    REFERENCE_STANDOFF,
    SETTLE_TIME_CONSTANTS,
    STANDOFF_TIME,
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


def _closing(t: np.ndarray, x: np.ndarray, closed: float) -> np.ndarray:
    """The stand-off's share over one touch: 1 - a quintic smoothstep in time from its start, REFERENCE_STANDOFF
    times it equal to `closed` (at most half the stand-off) where the depth -x first reaches `closed`; 1
    throughout if it never does; all of it lowered by (length / STANDOFF_TIME)^2 when the smoothstep's length is
    shorter than STANDOFF_TIME."""
    deep = np.flatnonzero(x <= -closed)
    if not len(deep):
        return np.ones(len(t))
    i = max(int(deep[0]), 1)
    left = 1.0 - min(closed / REFERENCE_STANDOFF, 0.5)
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if float(_quintic(np.array(mid))) < left:
            lo = mid
        else:
            hi = mid
    length = (t[i] - t[0]) / (0.5 * (lo + hi))
    # no harsher along the normal than the fade-in: a shorter closing lowers the stand-off by the ratio squared
    share: np.ndarray = min(1.0, (length / STANDOFF_TIME) ** 2) * (1.0 - _quintic((t - t[0]) / length))
    return share


def _standoff(t: np.ndarray, x: np.ndarray, on_path: np.ndarray, closed: float) -> np.ndarray:
    """The reference's stand-off off a surface [m] at times t [s] for the path's distance x [m] off it minus the
    depth: where it touches the surface REFERENCE_STANDOFF times `_closing`; off it faded in before arriving, and
    out after a touch that left some, over STANDOFF_TIME (or the time there is; held where the stretch is too
    short for both); none on a touch that holds the path's first or last sample."""
    height = np.zeros(len(t))
    path = np.flatnonzero(on_path)
    if not len(path):
        return height
    touching = on_path & (x <= SURFACE_TOUCH)
    for a, b in _stretches(touching):
        if a > path[0] and b < path[-1]:
            height[a : b + 1] = _closing(t[a : b + 1], x[a : b + 1], closed)
    for a, b in _stretches(on_path & ~touching):
        after = float(height[a - 1]) if a > path[0] else 0.0
        before = float(height[b + 1]) if b < path[-1] else 0.0
        start, end = float(t[a - 1] if after else t[a]), float(t[b + 1] if before else t[b])
        span = t[a : b + 1]
        length = min(STANDOFF_TIME, end - start)
        if after and before and end - start < 2.0 * STANDOFF_TIME:
            height[a : b + 1] = max(after, before)
        elif after or before:
            fade_out = after * (1.0 - _quintic((span - start) / length)) if after else 0.0
            fade_in = before * _quintic((span - end + length) / length) if before else 0.0
            height[a : b + 1] = np.maximum(fade_out, fade_in)
    return REFERENCE_STANDOFF * height


def reference_offset(
    task: tm.Task, segment: np.ndarray, force: np.ndarray, period: float, path: np.ndarray, time: np.ndarray
) -> np.ndarray:
    """Where the reference's tip sits relative to the path [m], shape (n, 3): along each pressed surface's inward
    normal, as deep as the surface (k_s p + b_s p' = f) returns f_d's component along it (f_d / k_s at a steady
    force), and off it where the path (points `path`, shape (n, 3)) arrives at it or leaves it at zero force;
    samples at `time` [s], `period` apart."""
    out = np.zeros((len(segment), 3))
    for surface in task.scene.surfaces:
        mine = np.zeros(len(segment), dtype=bool)
        for k, seg in enumerate(task.task.path):
            if seg.contact == surface.name and seg.force is not None:
                mine |= segment == k
        if not mine.any():
            continue
        inward = -np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
        pressed = np.where(mine, force @ inward, 0.0)
        depth = _kelvin_voigt_depth(pressed, surface.stiffness, surface.damping, period)
        out += np.outer(depth, inward)
        if pressed.max() > 0.0:
            closed = min(CONTACT_FORCE, 0.5 * float(pressed.max())) / surface.stiffness
            x = (np.asarray(surface.point, dtype=float) - path) @ inward - depth
            out -= np.outer(_standoff(time, x, segment >= 0, closed), inward)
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
