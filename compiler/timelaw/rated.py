"""The default CasADi time law: minimum time under the torque (with J^T f_d), velocity, tool speed, acceleration,
jerk and torque-rate limits, on a grid along the joint path (x = lambda-dot^2 at the grid points, u = lambda-ddot
constant between them).

With u piecewise constant, q-ddot = q' u + q'' x and the torques A u + B x + C step at every grid point and at the
rest ends (from and to the holding torque C). The sampled law passes through a moving average of a width W in
seconds (`sampling`), which turns each step into a ramp over W: the rate of an averaged value at t is its change
over [t - W, t] divided by W. So the law bounds, on each grid interval k of duration dt_k, both the change of each
torque and of each q-ddot across the interval and the step at its end (the first interval also the step from
rest) by `fraction` times the limit times dt_k: the change over any window of W is then at most 2 fraction
(W + 2 max dt) times the limit, within the limit for fraction <= W / (2 (W + 2 max dt)) (`safe_fraction`). The
averaged torques are not exactly averages of the law's (they are nonlinear in lambda-dot), so the sampled law is
measured at every output sample afterwards (`piece`) and `fraction` lowered where it is not within a rate limit.
With moving obstacles each grid point must also be passed inside its free time window, and the piece may wait at
rest before it starts. IPOPT solves it; one solver is built per grid size (and kind) and reused.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from .coefficients import PathDynamics
from .reference import duration_of

_EPS = 1e-9
#: Bounds beyond this count as none (inf limits) [in the limit's unit].
_NO_BOUND = 1e8
#: IPOPT's iterations per solve: it converges in 30 to 80 on the examples; one that has not by far is restarted from
#: a slower law (`piece`) rather than left to run on.
MAX_ITERATIONS = 300


@dataclass(frozen=True)
class TimeWindows:
    """When each grid point's configuration is free of the moving obstacles: absolute times lo <= t <= hi [s], and
    the earliest time the piece may start (the end of the part before it) [s]."""

    lo: np.ndarray
    hi: np.ndarray
    start: float


@dataclass(frozen=True)
class RatedLaw:
    """The solved law: lambda-dot^2 at the grid points, its duration [s], IPOPT's status, iterations and timings
    [s]; with time windows, the wait at rest before the piece starts [s]."""

    x: np.ndarray
    duration: float
    status: str
    iterations: int
    solve_time: float
    build_time: float
    delay: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def safe_fraction(width: float, spacing: float) -> float:
    """The fraction of each rate limit per grid interval that keeps the averaged law within the limit, for a moving
    average of `width` [s] and grid intervals at most `spacing` [s] long (see the module)."""
    return width / (2.0 * (width + 2.0 * spacing))


def _rate_constraints(opti: ca.Opti, start, end, holding, limit, roots, dlam, fraction, n: int) -> None:
    """Each interval's own change of a value (start -> end), the step at its end and the step from rest at the
    first, times the interval's duration 2 dlam / (roots_k + roots_k+1), within 2 fraction limit dlam."""
    cols = start.shape[1]
    sums = ca.repmat(roots[:-1] + roots[1:], 1, cols)
    allowed = 2 * fraction * ca.fmin(limit[:-1, :], limit[1:, :]) * ca.repmat(dlam, 1, cols)
    steps = ca.vertcat(start[1:, :] - end[:-1, :], holding[1] - end[n - 1, :])
    first = (start[0, :] - holding[0]) * sums[0, :]
    for change in ((end - start) * sums, steps * sums):
        opti.subject_to(opti.bounded(ca.vec(-allowed), ca.vec(change), ca.vec(allowed)))
    opti.subject_to(opti.bounded(-allowed[0, :], first, allowed[0, :]))


class _RatedSolver:
    def __init__(self, n: int, m: int, nq: int, windows: bool) -> None:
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
        roots = ca.sqrt(ca.fmax(x, 0) + _EPS)  # IPOPT may try x slightly below 0: keep the roots real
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
        _rate_constraints(opti, left, right, (C[0, :], C[n, :]), rate_max, roots, dlam, fraction, n)
        zeros = ca.DM.zeros(1, nq)
        _rate_constraints(opti, acc_left, acc_right, (zeros, zeros), jerk_max, roots, dlam, fraction, n)
        duration = ca.sum1(2 * dlam / (roots[:-1] + roots[1:]))
        self.windows: tuple[ca.MX, ca.MX, ca.MX, ca.MX] | None = None
        objective = duration / t_ref
        if windows:
            # Each grid point must be passed while its configuration is free of the moving obstacles; the piece may
            # wait at rest before it starts.
            delay = opti.variable()
            lo, hi, start = opti.parameter(n + 1), opti.parameter(n + 1), opti.parameter()
            times = start + delay + ca.vertcat(0, ca.cumsum(2 * dlam / (roots[:-1] + roots[1:])))
            opti.subject_to(delay >= 0)
            opti.subject_to(opti.bounded(lo, times, hi))
            self.windows = (delay, lo, hi, start)
            objective = (duration + delay) / t_ref
        opti.minimize(objective)
        opti.solver(
            "ipopt",
            {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"},
            {"tol": 1e-9, "acceptable_tol": 1e-6, "mu_strategy": "adaptive", "max_iter": MAX_ITERATIONS},
        )
        self.opti, self.x = opti, x
        self.params = (A, B, C, tau_max, rate_max, q1, q2, acc_max, jerk_max, xmax, dlam, t_ref, fraction)
        self.build_time = time.perf_counter() - started
        self._fresh = True

    def solve(
        self,
        dynamics: PathDynamics,
        t_ref: float,
        x0: np.ndarray,
        fraction: float,
        acceleration_factor: float,
        windows: TimeWindows | None,
        delay0: float,
    ) -> RatedLaw:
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
        if self.windows is not None:
            assert windows is not None
            delay, lo, hi, start = self.windows
            opti.set_value(lo, np.maximum(windows.lo, -1e9))
            opti.set_value(hi, np.minimum(windows.hi, 1e9))
            opti.set_value(start, windows.start)
            opti.set_initial(delay, delay0)
        delay_var = None if self.windows is None else self.windows[0]
        x, stats, elapsed, delay_value = solve_for_x(opti, self.x, delay_var)
        build_time, self._fresh = (self.build_time if self._fresh else 0.0), False
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", -1))
        return RatedLaw(x, duration_of(dynamics.lam, x), status, iterations, elapsed, build_time, delay_value)


def solve_for_x(
    opti: ca.Opti, x_var: ca.MX, delay: ca.MX | None = None
) -> tuple[np.ndarray, dict[str, Any], float, float]:
    """Solve `opti` for the law x = s-dot^2 on its grid: x (>= 0, at rest at both ends), IPOPT's stats, the solve
    time [s] and, with `delay`, its value [s] (>= 0; 0 when IPOPT fails, which leaves x at its last iterate)."""
    started = time.perf_counter()
    delay_value = 0.0
    try:
        solution = opti.solve()
        x = np.asarray(solution.value(x_var), dtype=float).ravel()
        stats = solution.stats()
        if delay is not None:
            delay_value = max(float(solution.value(delay)), 0.0)
    except RuntimeError:
        stats = opti.stats()
        x = np.asarray(opti.debug.value(x_var), dtype=float).ravel()
    elapsed = time.perf_counter() - started
    x = np.maximum(x, 0.0)
    x[0] = x[-1] = 0.0
    return x, stats, elapsed, delay_value


@lru_cache(maxsize=8)
def rated_solver(n: int, m: int, nq: int, windows: bool = False) -> _RatedSolver:
    """The solver for grids of n intervals, m joints (nq of them active), with time windows or not (built on first
    use, then reused)."""
    return _RatedSolver(n, m, nq, windows)


def rate_limited_law(
    dynamics: PathDynamics,
    t_ref: float,
    x_warm: np.ndarray,
    fraction: float,
    acceleration_factor: float = 1.0,
    windows: TimeWindows | None = None,
    delay0: float = 0.0,
) -> RatedLaw:
    """The minimum-time law on one joint path's grid under every limit, each rate bounded per grid interval by
    `fraction` of its limit (see the module), the accelerations by `acceleration_factor` of theirs; `windows` keeps
    each grid point inside the times its configuration is free of the moving obstacles (`delay0` [s]: the wait
    before the piece to start IPOPT from)."""
    nq = dynamics.q_prime.shape[1]
    solver = rated_solver(dynamics.n, dynamics.A.shape[1], nq, windows is not None)
    return solver.solve(dynamics, t_ref, x_warm, fraction, acceleration_factor, windows, delay0)
