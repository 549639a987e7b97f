"""The compliant-contact stage: the joined trajectory's references moved into the surfaces they press on, as deep as
the surface returns f_d.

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

The plan and the time law stay on the task's path: the offset is an export-time correction of the references,
small against every margin the time law keeps; the certificate checks the exported references against the offset
path and the limits as they are.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from tcmpc.join import tip_positions
from tcmpc.model.forces import penetration
from tcmpc.model.robot import Robot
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


def offsets(cell: Workcell, tr: Trajectory) -> np.ndarray:
    """How far the reference sits inside each surface at every sample [m], along its inward normal, shape (n, 3):
    the depth at which the surface returns the force pressed on it (`forces.penetration`; f_d / k_s at a steady
    force)."""
    out = np.zeros((len(tr), 3))
    for surface in cell.task.scene.surfaces:
        pressing = [
            k for k, seg in enumerate(cell.task.task.path) if seg.contact == surface.name and seg.force is not None
        ]
        if not pressing:
            continue
        inward = -np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
        normal_force = np.where(np.isin(tr.segment, pressing), tr.force @ inward, 0.0)
        out += np.outer(penetration(normal_force, surface.stiffness, surface.damping, tr.period), inward)
    return out


def compliant_references(cell: Workcell, tr: Trajectory) -> Trajectory:
    """The joined trajectory `tr` with q, q-dot, q-ddot moved into the pressed surfaces (`offsets`), tau recomputed
    with friction, and the tip the forward kinematics of the new q (tip_d stays the task's path y_d(s))."""
    offset = offsets(cell, tr)
    q = tr.q.copy()
    for k in np.flatnonzero(np.linalg.norm(offset, axis=1) > _NEWTON_TOLERANCE):
        q[k] = _corrected(cell.robot, tr.q[k], tr.tip[k] + offset[k])
    velocity, acceleration = _derivatives(q - tr.q, tr.period)
    qd, qdd = tr.qd + velocity, tr.qdd + acceleration
    return replace(tr, q=q, qd=qd, qdd=qdd, tau=_torques(cell, tr, q, qd, qdd), tip=tip_positions(cell.robot, q))
