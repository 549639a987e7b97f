"""toppra's time-optimal parametrization T* along a joint path, under the same limits as the smoother.

The constraints are given to toppra as precomputed coefficient arrays (`PathDynamics`), so that toppra and the
CasADi smoother see exactly the same problem: joint velocity limits as bounds on lambda-dot^2, and torque limits
including the contact term J^T f_d(s), enforced with toppra's Interpolation discretization (at both ends of each
grid interval). Rest at both ends.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from tcmpc.errors import TcmpcError

from .coefficients import PathDynamics

_BIG = 1e8  # an upper bound of lambda-dot^2 where the velocity limits set none [rad^2/s^2]


class TimeLawInfeasible(TcmpcError):
    """No timing satisfies the limits along a joint path (e.g. standing still there already exceeds a torque)."""

    def __init__(self, message: str, *, joint: str | None = None, s: float | None = None) -> None:
        self.joint = joint
        self.s = s
        super().__init__(message)


@dataclass(frozen=True)
class TimeOptimal:
    """toppra's answer: lambda-dot^2 at the grid points, the duration T* [s] and the solve time [s]."""

    x: np.ndarray
    duration: float
    solve_time: float


def duration_of(lam: np.ndarray, x: np.ndarray) -> float:
    """The time to run through the grid with lambda-dot^2 = x at its points (x linear in lambda between) [s]."""
    roots = np.sqrt(np.maximum(x, 0.0))
    return float(np.sum(2.0 * np.diff(lam) / np.maximum(roots[:-1] + roots[1:], 1e-300)))


def _constraints(dynamics: PathDynamics):
    import toppra
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    m = dynamics.A.shape[1]

    class Torque(LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self.set_discretization_type(DiscretizationType.Interpolation)

        def get_dof(self) -> int:
            return m

        def compute_constraint_params(self, path, gridpoints):
            F = np.tile(np.vstack([np.eye(m), -np.eye(m)]), (len(gridpoints), 1, 1))
            g = np.hstack([dynamics.tau_max, dynamics.tau_max])
            return canlinear_colloc_to_interpolate(dynamics.A, dynamics.B, dynamics.C, F, g, None, None, gridpoints)

    class Velocity(LinearConstraint):
        def compute_constraint_params(self, path, gridpoints):
            xbound = np.column_stack([np.zeros(len(gridpoints)), np.minimum(dynamics.xmax, _BIG)])
            return None, None, None, None, None, None, xbound

    return toppra, Torque(), Velocity()


class _Path:
    """The joint path as toppra's geometric path."""

    def __new__(cls, joint_path):
        from toppra.interpolator import AbstractGeometricPath

        class Adapter(AbstractGeometricPath):
            def __call__(self, positions, order=0):
                return joint_path.q(positions, order)

            @property
            def dof(self):
                return joint_path.q_spline.c.shape[-1]

            @property
            def path_interval(self):
                return np.array([0.0, joint_path.length])

        return Adapter()


def time_optimal(dynamics: PathDynamics, joint_path) -> TimeOptimal:
    """T* and lambda-dot^2 at the grid points, at rest at both ends.

    Raises:
        TimeLawInfeasible: toppra finds no feasible parametrization.
    """
    started = time.perf_counter()
    toppra, torque, velocity = _constraints(dynamics)
    algorithm = toppra.algorithm.TOPPRA(
        [velocity, torque],
        _Path(joint_path),
        gridpoints=dynamics.lam,
        solver_wrapper="seidel",
        parametrizer="ParametrizeConstAccel",
    )
    try:
        _, sd, _ = algorithm.compute_parameterization(0.0, 0.0)
    except (ValueError, RuntimeError, ArithmeticError) as exc:  # toppra's own failures (e.g. its LP solver)
        raise TimeLawInfeasible(f"toppra failed on the path: {exc}") from None
    if sd is None:
        raise TimeLawInfeasible("toppra found no feasible timing of the path (it is not controllable at rest)")
    x = np.asarray(sd, dtype=float) ** 2
    x[0] = x[-1] = 0.0
    return TimeOptimal(x, duration_of(dynamics.lam, x), time.perf_counter() - started)
