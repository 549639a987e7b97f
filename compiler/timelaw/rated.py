"""The rate-limited CasADi time law: minimum time under the torque, velocity, acceleration, jerk and torque-rate
limits, on the grid of `smoothing` (x = lambda-dot^2 at the grid points, u = lambda-ddot constant between them).

With u piecewise constant, q-ddot = q' u + q'' x and the torques A u + B x + C step at every grid point and at the
rest ends (from and to the holding torque C). The sampled law passes through a moving average of a fixed width W
in seconds (`sampling`), which turns each step into a ramp over W: the rate of an averaged value at t is its
change over [t - W, t] divided by W. So the law bounds, on each grid interval k of duration dt_k, both the change
of each torque and of each q-ddot across the interval and the step at its end (the first interval also the step
from rest) by `fraction` times the limit times dt_k: the change over any window of W is then at most 2 fraction
(W + 2 max dt) times the limit, within the limit for fraction <= W / (2 (W + 2 max dt)). The sampled law is
measured at every output sample afterwards (`piece`) and `fraction` lowered where it is not.
"""

from __future__ import annotations

import time
from functools import lru_cache

import casadi as ca
import numpy as np

from .coefficients import PathDynamics
from .reference import duration_of
from .smoothing import SmoothLaw, solve_for_x

_EPS = 1e-9
#: Bounds beyond this count as none (inf limits) [in the limit's unit].
_NO_BOUND = 1e8


class _RatedSolver:
    def __init__(self, n: int, m: int, nq: int) -> None:
        started = time.perf_counter()
        opti = ca.Opti()
        x = opti.variable(n + 1)
        A, B, C, tau_max, rate_max = (opti.parameter(n + 1, m) for _ in range(5))
        q1, q2, acc_max, jerk_max = (opti.parameter(n + 1, nq) for _ in range(4))
        xmax = opti.parameter(n + 1)
        dlam = opti.parameter(n)
        t_ref = opti.parameter()
        fraction = opti.parameter()
        u = (x[1:] - x[:-1]) / (2 * dlam)
        roots = ca.sqrt(ca.fmax(x, 0) + _EPS)
        opti.subject_to(x[0] == 0)
        opti.subject_to(x[n] == 0)
        opti.subject_to(opti.bounded(0, x, xmax))

        def ends(P, Q, R, k):
            """The value P u + Q x + R at the start (k = 0) or end (k = 1) of every interval."""
            if k == 0:
                return P[:-1, :] * ca.repmat(u, 1, P.shape[1]) + Q[:-1, :] * ca.repmat(x[:-1], 1, P.shape[1]) + R[0]
            return P[1:, :] * ca.repmat(u, 1, P.shape[1]) + Q[1:, :] * ca.repmat(x[1:], 1, P.shape[1]) + R[1]

        left, right = ends(A, B, (C[:-1, :], C[1:, :]), 0), ends(A, B, (C[:-1, :], C[1:, :]), 1)
        acc_left, acc_right = ends(q1, q2, (0, 0), 0), ends(q1, q2, (0, 0), 1)
        opti.subject_to(opti.bounded(ca.vec(-tau_max[:-1, :]), ca.vec(left), ca.vec(tau_max[:-1, :])))
        opti.subject_to(opti.bounded(ca.vec(-tau_max[1:, :]), ca.vec(right), ca.vec(tau_max[1:, :])))
        opti.subject_to(opti.bounded(ca.vec(-acc_max[:-1, :]), ca.vec(acc_left), ca.vec(acc_max[:-1, :])))
        opti.subject_to(opti.bounded(ca.vec(-acc_max[1:, :]), ca.vec(acc_right), ca.vec(acc_max[1:, :])))
        for start, end, holding, limit, cols in (
            (left, right, (C[0, :], C[n, :]), rate_max, m),
            (acc_left, acc_right, (ca.DM.zeros(1, nq), ca.DM.zeros(1, nq)), jerk_max, nq),
        ):
            # Each interval's own change, and the step at its end (at a rest end: from and to the holding value),
            # times the interval's duration 2 dlam / (roots_k + roots_k+1).
            sums = ca.repmat(roots[:-1] + roots[1:], 1, cols)
            allowed = 2 * fraction * ca.fmin(limit[:-1, :], limit[1:, :]) * ca.repmat(dlam, 1, cols)
            steps = ca.vertcat(start[1:, :] - end[:-1, :], holding[1] - end[n - 1, :])
            first = (start[0, :] - holding[0]) * sums[0, :]
            for change in ((end - start) * sums, steps * sums):
                opti.subject_to(opti.bounded(ca.vec(-allowed), ca.vec(change), ca.vec(allowed)))
            opti.subject_to(opti.bounded(-allowed[0, :], first, allowed[0, :]))
        duration = ca.sum1(2 * dlam / (roots[:-1] + roots[1:]))
        opti.minimize(duration / t_ref)
        opti.solver(
            "ipopt",
            {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"},
            {"tol": 1e-9, "acceptable_tol": 1e-6, "mu_strategy": "adaptive", "max_iter": 1000},
        )
        self.opti, self.x = opti, x
        self.params = (A, B, C, tau_max, rate_max, q1, q2, acc_max, jerk_max, xmax, dlam, t_ref, fraction)
        self.build_time = time.perf_counter() - started
        self._fresh = True

    def solve(
        self, dynamics: PathDynamics, t_ref: float, x0: np.ndarray, fraction: float, acceleration_factor: float
    ) -> SmoothLaw:
        A, B, C, tau_max, rate_max, q1, q2, acc_max, jerk_max, xmax, dlam, t, frac = self.params
        assert dynamics.q_second is not None and dynamics.acceleration_max is not None
        assert dynamics.jerk_max is not None and dynamics.torque_rate_max is not None
        opti = self.opti
        for parameter, value in (
            (A, dynamics.A),
            (B, dynamics.B),
            (C, dynamics.C),
            (tau_max, dynamics.tau_max),
            (rate_max, np.minimum(dynamics.torque_rate_max, _NO_BOUND)),
            (q1, dynamics.q_prime),
            (q2, dynamics.q_second),
            (acc_max, np.minimum(dynamics.acceleration_max * acceleration_factor, _NO_BOUND)),
            (jerk_max, np.minimum(dynamics.jerk_max, _NO_BOUND)),
            (xmax, np.minimum(dynamics.xmax, 1e8)),
            (dlam, np.diff(dynamics.lam)),
            (t, t_ref),
            (frac, fraction),
        ):
            opti.set_value(parameter, value)
        opti.set_initial(self.x, x0)
        x, stats, elapsed, _ = solve_for_x(opti, self.x)
        build_time, self._fresh = (self.build_time if self._fresh else 0.0), False
        status = str(stats.get("return_status", "unknown"))
        return SmoothLaw(x, duration_of(dynamics.lam, x), status, int(stats.get("iter_count", -1)), elapsed, build_time)


@lru_cache(maxsize=8)
def rated_solver(n: int, m: int, nq: int) -> _RatedSolver:
    """The rate-limited solver for grids of n intervals, m joints (nq of them active), built once and reused."""
    return _RatedSolver(n, m, nq)


def rate_limited_law(
    dynamics: PathDynamics, t_ref: float, x_warm: np.ndarray, fraction: float, acceleration_factor: float = 1.0
) -> SmoothLaw:
    """The minimum-time law on one joint path's grid under every limit, each rate bounded per grid interval by
    `fraction` of its limit (see the module), the accelerations by `acceleration_factor` of theirs."""
    nq = dynamics.q_prime.shape[1]
    solver = rated_solver(dynamics.n, dynamics.A.shape[1], nq)
    return solver.solve(dynamics, t_ref, x_warm, fraction, acceleration_factor)
