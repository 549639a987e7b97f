"""The certificate's own reading of the pressed surfaces: per sample, the contact stiffness k_s and friction mu.

Read from the task here (segment -> its `contact` -> the surface), not from the force profile the planner and the
time law use, so that the offset of the references and the friction in tau are recomputed, not repeated:
the reference's tip sits inside the surface as deep as it returns f_d (f_d / k_s at a steady force), and tau
holds J^T (f_d - f_mu) with the Coulomb friction f_mu = -mu |f_d| v_t / sqrt(|v_t|^2 + FRICTION_SPEED^2) against
the tip's sliding velocity v_t.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tcmpc.constants import END_SAMPLES_AT_REST, FRICTION_SPEED, SETTLE_TIME_CONSTANTS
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


def reference_offset(task: tm.Task, segment: np.ndarray, force: np.ndarray, period: float) -> np.ndarray:
    """Where the reference's tip sits relative to the path [m], shape (n, 3): along each pressed surface's inward
    normal, as deep as the surface (k_s p + b_s p' = f) returns f_d's component along it (f_d / k_s at a steady
    force); samples `period` [s] apart."""
    out = np.zeros((len(segment), 3))
    for surface in task.scene.surfaces:
        mine = np.zeros(len(segment), dtype=bool)
        for k, seg in enumerate(task.task.path):
            if seg.contact == surface.name and seg.force is not None:
                mine |= segment == k
        if not mine.any():
            continue
        inward = -np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
        depth = _kelvin_voigt_depth(np.where(mine, force @ inward, 0.0), surface.stiffness, surface.damping, period)
        out += np.outer(depth, inward)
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
