"""Small geometric helpers: rotations from the task file's roll-pitch-yaw in degrees, poses, interpolation, and how
a sampled path turns between its steps."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from tcmpc.constants import DEG
from tcmpc.task.model import Pose


def rotation_rpy_deg(rpy: tuple[float, float, float]) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) from [roll, pitch, yaw] in [deg] (the URDF convention). Shape (3, 3)."""
    rotation: np.ndarray = pin.rpy.rpyToMatrix(*(float(a) * DEG for a in rpy))
    return rotation


def se3(pose: Pose) -> pin.SE3:
    """A task-file pose as a Pinocchio placement (world frame)."""
    return pin.SE3(rotation_rpy_deg(pose.rpy), np.asarray(pose.xyz, dtype=float))


def interpolate_se3(a: pin.SE3, b: pin.SE3, alpha: float) -> pin.SE3:
    """Linear interpolation of position and geodesic (slerp) interpolation of orientation, alpha in [0, 1]."""
    rotation = a.rotation @ pin.exp3(alpha * pin.log3(a.rotation.T @ b.rotation))
    return pin.SE3(rotation, (1.0 - alpha) * a.translation + alpha * b.translation)


def turn_cosines(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For samples of a path (shape (n, d)): the cosine of the angle between each two consecutive steps (n - 2)
    and the length of every step (n - 1)."""
    steps = np.diff(points, axis=0)
    norms = np.linalg.norm(steps, axis=1)
    cos = np.einsum("ij,ij->i", steps[:-1], steps[1:]) / np.maximum(norms[:-1] * norms[1:], 1e-300)
    return cos, norms


def norm(v: np.ndarray) -> float:
    """|v| of a 1-D float vector, as numpy.linalg.norm computes it (the square root of v.v, the same bits) without
    its per-call checks, which cost several times the arithmetic at the planner's sizes (3 and nq)."""
    return math.sqrt(float(v.dot(v)))


def unit(v: npt.ArrayLike) -> np.ndarray:
    """v / |v| (v must not be zero)."""
    w = np.asarray(v, dtype=float)
    out: np.ndarray = w / np.linalg.norm(w)
    return out
