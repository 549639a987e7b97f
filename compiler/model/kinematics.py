"""Task kinematics and joint torques for the planners, with their own scratch data (not thread-safe)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tcmpc.constants import SINGULARITY_THRESHOLD

from .robot import Robot

_LWA = pin.LOCAL_WORLD_ALIGNED


class Kinematics:
    """k(q), J(q), its pseudoinverse, J'q' and the torques of eq. (16) for one robot.

    The task kinematics use the reduced model (active joints); torques use the full model, so frozen joints get the
    torque that holds them.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.full_data = robot.full_model.createData()
        self.tip = robot.tip_frame
        self.nq = robot.nq

    def tip_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip position [m] and its world-aligned linear Jacobian, shape (3, nq)."""
        J = pin.computeFrameJacobian(self.model, self.data, q, self.tip, _LWA)[:3]
        return self.data.oMf[self.tip].translation.copy(), J

    @staticmethod
    def pseudoinverse(J: np.ndarray) -> tuple[np.ndarray, float]:
        """J^+ = J^T (J J^T)^-1 and the smallest singular value of J [m/rad]; J^+ is None-free only when regular."""
        values, vectors = np.linalg.eigh(J @ J.T)
        sigma_min = float(np.sqrt(max(values[0], 0.0)))
        if sigma_min < 1e-12:
            return np.zeros(J.T.shape), sigma_min
        inverse = (vectors / values) @ vectors.T
        return J.T @ inverse, sigma_min

    @staticmethod
    def singular(sigma_min: float) -> bool:
        return sigma_min < SINGULARITY_THRESHOLD

    def drift(self, q: np.ndarray, q_prime: np.ndarray) -> np.ndarray:
        """J'(q) q' (the tip acceleration at q'' = 0 along the path) [1/m]."""
        pin.forwardKinematics(self.model, self.data, q, q_prime, np.zeros(self.nq))
        drift: np.ndarray = pin.getFrameClassicalAcceleration(self.model, self.data, self.tip, _LWA).linear.copy()
        return drift

    def torques(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, force: np.ndarray) -> np.ndarray:
        """tau = B(q) qdd + n(q, qd) + J^T(q) f_d for every joint of the full model [Nm]; q, qd, qdd active."""
        robot = self.robot
        return robot.contact_torques(self.full_data, robot.q_full(q), robot.v_full(qd), robot.v_full(qdd), force)

    def holding_torques(self, q: np.ndarray, force: np.ndarray) -> np.ndarray:
        """g(q) + J^T(q) f_d: the torque to stand still at q pressing f_d [Nm], every joint of the full model."""
        return self.torques(q, np.zeros(self.nq), np.zeros(self.nq), force)
