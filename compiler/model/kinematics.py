"""Task kinematics and joint torques for the planners, with their own scratch data (not thread-safe)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from tcmpc.constants import SINGULARITY_THRESHOLD

from .robot import Robot

_LWA = pin.LOCAL_WORLD_ALIGNED


def _smallest_eigenvalue_3(a: float, b: float, c: float, d: float, e: float, f: float) -> float:
    """The smallest eigenvalue (clipped at 0) of the symmetric positive semi-definite [[a b c] [b d e] [c e f]].

    The two largest come from the trigonometric closed form (accurate relative to the trace); the smallest is
    det / (their product), accurate relative to itself, where the closed form would lose it to cancellation.
    """
    mean = (a + d + f) / 3.0
    off = b * b + c * c + e * e
    spread = math.sqrt(((a - mean) ** 2 + (d - mean) ** 2 + (f - mean) ** 2 + 2.0 * off) / 6.0)
    det = a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c)
    if spread == 0.0:
        return max(mean, 0.0)
    ba, bd, bf, bb, bc, be = (
        (a - mean) / spread,
        (d - mean) / spread,
        (f - mean) / spread,
        b / spread,
        c / spread,
        e / spread,
    )
    half_det_b = (ba * (bd * bf - be * be) - bb * (bb * bf - be * bc) + bc * (bb * be - bd * bc)) / 2.0
    phi = math.acos(max(-1.0, min(1.0, half_det_b))) / 3.0
    largest = mean + 2.0 * spread * math.cos(phi)
    smallest = mean + 2.0 * spread * math.cos(phi + 2.0 * math.pi / 3.0)
    middle = 3.0 * mean - largest - smallest
    if middle <= 0.0 or largest <= 0.0:
        return max(smallest, 0.0)
    return max(det / (largest * middle), 0.0)


def _pseudoinverse_general(J: np.ndarray) -> tuple[np.ndarray, float]:
    """J^+ and the smallest singular value of J for any task dimension (numpy's Cholesky and eigvalsh)."""
    A = J @ J.T
    sigma_min = float(np.sqrt(max(np.linalg.eigvalsh(A)[0], 0.0)))
    if sigma_min < 1e-12:
        return np.zeros(J.T.shape), sigma_min
    try:
        L = np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        return np.zeros(J.T.shape), sigma_min
    M = np.linalg.inv(L)
    return J.T @ (M.T @ M), sigma_min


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
        weights = robot.joint_weights
        self._scale = None if weights is None else 1.0 / np.sqrt(np.asarray(weights, dtype=float))
        self._zero = np.zeros(self.nq)
        # Full-model q, v and a for the torques, frozen joints at their value and at rest: the active joints are
        # written into them in place (a slice when they are consecutive), cheaper than new vectors per call.
        index = robot.active_index
        first = int(index[0]) if len(index) else 0
        consecutive = bool(np.array_equal(index, np.arange(first, first + len(index))))
        self._active: slice | np.ndarray = slice(first, first + len(index)) if consecutive else index
        self._q_full = robot.q_full(np.zeros(self.nq))
        self._v_full = robot.v_full(np.zeros(self.nq))
        self._a_full = robot.v_full(np.zeros(self.nq))

    def tip_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip position [m] and its world-aligned linear Jacobian, shape (3, nq)."""
        J = pin.computeFrameJacobian(self.model, self.data, q, self.tip, _LWA)[:3]
        return self.data.oMf[self.tip].translation.copy(), J

    def tip_position(self, q: np.ndarray) -> np.ndarray:
        """k(q): the tip position alone [m] (forward kinematics, no Jacobian)."""
        pin.forwardKinematics(self.model, self.data, q)
        tip: np.ndarray = pin.updateFramePlacement(self.model, self.data, self.tip).translation.copy()
        return tip

    def pseudoinverse(self, J: np.ndarray) -> tuple[np.ndarray, float]:
        """J^+ and the smallest singular value of J [m/rad] (see `plain_pseudoinverse`). With joint weights W (a
        mobile base's), the weighted J^+ = W^-1 J^T (J W^-1 J^T)^-1, the joint velocity of least q'^T W q' that
        follows the task: the pseudoinverse of J W^-1/2, scaled back by W^-1/2 (and its singular value)."""
        if self._scale is None:
            return self.plain_pseudoinverse(J)
        J_pinv, sigma_min = self.plain_pseudoinverse(J * self._scale)
        return self._scale[:, None] * J_pinv, sigma_min

    @staticmethod
    def plain_pseudoinverse(J: np.ndarray) -> tuple[np.ndarray, float]:
        """J^+ = J^T (J J^T)^-1 and the smallest singular value of J [m/rad]; J^+ is zero when J J^T is singular.

        J J^T is the small task-space matrix (3 x 3 for the tip position): its Cholesky factor gives the inverse,
        and its eigenvalues (closed form for 3 x 3) the singular values of J. Both in plain floats, which is several
        times cheaper than numpy's LAPACK calls at this size.
        """
        if J.shape[0] != 3:
            return _pseudoinverse_general(J)
        (a, b, c), (_, d, e), (_, _, f) = (J @ J.T).tolist()
        sigma_min = math.sqrt(_smallest_eigenvalue_3(a, b, c, d, e, f))
        if sigma_min < 1e-12 or a <= 0.0:
            return np.zeros(J.T.shape), sigma_min
        # A = L L^T, then A^-1 = L^-T L^-1 with M = L^-1 lower triangular.
        l11 = math.sqrt(a)
        l21, l31 = b / l11, c / l11
        p = d - l21 * l21
        if p <= 0.0:
            return np.zeros(J.T.shape), sigma_min
        l22 = math.sqrt(p)
        l32 = (e - l31 * l21) / l22
        r = f - l31 * l31 - l32 * l32
        if r <= 0.0:
            return np.zeros(J.T.shape), sigma_min
        l33 = math.sqrt(r)
        m11, m22, m33 = 1.0 / l11, 1.0 / l22, 1.0 / l33
        m21 = -l21 * m11 * m22
        m32 = -l32 * m22 * m33
        m31 = -(l31 * m11 + l32 * m21) * m33
        i12, i13, i23 = m21 * m22 + m31 * m32, m31 * m33, m32 * m33
        inverse = np.array(
            [
                [m11 * m11 + m21 * m21 + m31 * m31, i12, i13],
                [i12, m22 * m22 + m32 * m32, i23],
                [i13, i23, m33 * m33],
            ]
        )
        return J.T @ inverse, sigma_min

    @staticmethod
    def singular(sigma_min: float) -> bool:
        return sigma_min < SINGULARITY_THRESHOLD

    def drift(self, q: np.ndarray, q_prime: np.ndarray) -> np.ndarray:
        """J'(q) q' (the tip acceleration at q'' = 0 along the path) [1/m]."""
        pin.forwardKinematics(self.model, self.data, q, q_prime, self._zero)
        drift: np.ndarray = pin.getFrameClassicalAcceleration(self.model, self.data, self.tip, _LWA).linear.copy()
        return drift

    def torques(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, force: np.ndarray, mu: float = 0.0) -> np.ndarray:
        """tau = B(q) qdd + n(q, qd) + J^T(q) (f_d - f_mu) for every joint of the full model [Nm]; q, qd, qdd active,
        f_mu the friction (coefficient mu) of the pressed surface on the sliding tip (`Robot.contact_torques`)."""
        active = self._active
        self._q_full[active], self._v_full[active], self._a_full[active] = q, qd, qdd
        return self.robot.contact_torques(self.full_data, self._q_full, self._v_full, self._a_full, force, mu)

    def holding_torques(self, q: np.ndarray, force: np.ndarray) -> np.ndarray:
        """g(q) + J^T(q) f_d: the torque to stand still at q pressing f_d [Nm], every joint of the full model."""
        return self.torques(q, self._zero, self._zero, force)
