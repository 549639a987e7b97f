"""The CasADi time law: minimum time plus a torque-rate penalty, under the torque and velocity limits.

With x = lambda-dot^2 at the grid points (piecewise linear in lambda) and u = lambda-ddot constant on each grid
interval, x_{k+1} - x_k = 2 dlambda u_k and the torques A u + B x + C are linear in (u, x) (Verscheure et al.,
IEEE TAC 2009). The objective is

    T / T* + smoothing * RATE_WEIGHT * (N / joints) * sum || delta tau / (spread tau_M) ||^2,

the duration in units of toppra's T* on the same path, plus the torque steps where the acceleration steps (at each
grid point and from and to the holding torque at the rest ends) as the sampled law shows them after its moving
average (`sampling`, which spreads each over `spread` output periods), relative to the limits; the factor N makes
the penalty a discretisation of an integral, so its weight does not depend on the grid. Torques are bounded at
both ends of every interval (as toppra's Interpolation scheme); with a torque-rate bound R, the torque changes by
at most R times the interval's duration from one grid point to the next, so the law ramps its torques between
the rests by itself (the moving average then ramps the steps from and to the holding torque). IPOPT solves it,
warm started from toppra's answer; one solver is built per grid size (and kind) and reused. With moving obstacles
each grid point must also be passed inside its free time window, and the piece may wait at rest before it starts.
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

#: Weight of the torque-rate penalty at smoothing = 1 against the duration as a fraction of T* (calibrated with
#: benchmarks/bench_timelaw.py: the moving average does most of the smoothing, this term what remains).
RATE_WEIGHT = 1e-3
_EPS = 1e-9


@dataclass(frozen=True)
class TimeWindows:
    """When each grid point's configuration is free of the moving obstacles: absolute times lo <= t <= hi [s], and
    the earliest time the piece may start (the end of the part before it) [s]."""

    lo: np.ndarray
    hi: np.ndarray
    start: float


@dataclass(frozen=True)
class SmoothLaw:
    """The smoothed law: lambda-dot^2 at the grid points, its duration [s], IPOPT's status and timings [s]; with
    time windows, the wait at rest before the piece starts [s]."""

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


class _Solver:
    def __init__(self, n: int, m: int, windows: bool = False, rated: bool = False) -> None:
        started = time.perf_counter()
        opti = ca.Opti()
        x = opti.variable(n + 1)
        A, B, C = (opti.parameter(n + 1, m) for _ in range(3))
        tau_max = opti.parameter(n + 1, m)
        xmax = opti.parameter(n + 1)
        dlam = opti.parameter(n)
        weight = opti.parameter()
        t_ref = opti.parameter()
        tau_scale = opti.parameter(1, m)
        period = opti.parameter()
        spread = opti.parameter()
        rate_max = opti.parameter()
        u = (x[1:] - x[:-1]) / (2 * dlam)
        left = A[:-1, :] * ca.repmat(u, 1, m) + B[:-1, :] * ca.repmat(x[:-1], 1, m) + C[:-1, :]
        right = A[1:, :] * ca.repmat(u, 1, m) + B[1:, :] * ca.repmat(x[1:], 1, m) + C[1:, :]
        opti.subject_to(x[0] == 0)
        opti.subject_to(x[n] == 0)
        opti.subject_to(opti.bounded(0, x, xmax))
        opti.subject_to(opti.bounded(ca.vec(-tau_max[:-1, :]), ca.vec(left), ca.vec(tau_max[:-1, :])))
        opti.subject_to(opti.bounded(ca.vec(-tau_max[1:, :]), ca.vec(right), ca.vec(tau_max[1:, :])))
        roots = ca.sqrt(ca.fmax(x, 0) + _EPS)  # IPOPT may try x slightly below 0: keep the roots real
        # Between the rests, the torque may change by at most rate_max per second from one grid point to the
        # next (the interval's own change and the step at its end): a torque swung across its range at speed is
        # ramped by the law, which costs next to no time there, rather than by a wider moving average, which
        # would cost its width at the end. The steps from and to the holding torque are the average's.
        if rated:
            change = (left[1:, :] - left[:-1, :]) * ca.repmat(roots[:-2] + roots[1:-1], 1, m)
            allowed = ca.repmat(2 * rate_max * dlam[:-1], 1, m)
            opti.subject_to(opti.bounded(ca.vec(-allowed), ca.vec(change), ca.vec(allowed)))
        duration = ca.sum1(2 * dlam / (roots[:-1] + roots[1:]))
        # The torque steps where the acceleration steps (at each grid point, and from and to the holding torque at
        # the rest ends), as the sampled law will show them per output period after its moving average (which
        # spreads each over `spread` periods), relative to the limits. N / joints times their sum of squares is a
        # discretisation of an integral over the path, so its weight does not depend on the grid.
        at_points = (left[1:, :] - right[:-1, :]) / ca.repmat(tau_scale, n - 1, 1) / spread
        ends = ca.vertcat(left[0, :] - C[0, :], C[n, :] - right[n - 1, :]) / ca.repmat(tau_scale, 2, 1) / spread
        rate = (n / m) * (ca.sumsqr(at_points) + ca.sumsqr(ends))
        self.windows = None
        delay = 0
        if windows:
            # Each grid point must be passed while its configuration is free of the moving obstacles; the piece may
            # wait at rest before it starts.
            delay = opti.variable()
            lo, hi, start = opti.parameter(n + 1), opti.parameter(n + 1), opti.parameter()
            times = start + delay + ca.vertcat(0, ca.cumsum(2 * dlam / (roots[:-1] + roots[1:])))
            opti.subject_to(delay >= 0)
            opti.subject_to(opti.bounded(lo, times, hi))
            self.windows = (delay, lo, hi, start)
        opti.minimize((duration + delay) / t_ref + weight * RATE_WEIGHT * rate)
        opti.solver(
            "ipopt",
            {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"},
            {
                "tol": 1e-9,
                "acceptable_tol": 1e-6,
                "mu_strategy": "adaptive",
                "max_iter": 500,
                "bound_relax_factor": 0.0,
            },
        )
        self.opti, self.x = opti, x
        self.params = (A, B, C, tau_max, xmax, dlam, weight, t_ref, tau_scale, period, spread, rate_max)
        self.build_time = time.perf_counter() - started
        self._fresh = True

    def solve(
        self,
        dynamics: PathDynamics,
        weight: float,
        t_ref: float,
        tau_scale: np.ndarray,
        x0: np.ndarray,
        output_period: float,
        spread_periods: float,
        windows: TimeWindows | None = None,
        delay0: float = 0.0,
        torque_rate: float | None = None,
    ) -> SmoothLaw:
        A, B, C, tau_max, xmax, dlam, w, t, scale, period, spread, rate = self.params
        opti = self.opti
        for parameter, value in (
            (A, dynamics.A),
            (B, dynamics.B),
            (C, dynamics.C),
            (tau_max, dynamics.tau_max),
            (xmax, np.minimum(dynamics.xmax, 1e8)),
            (dlam, np.diff(dynamics.lam)),
            (w, weight),
            (t, t_ref),
            (scale, tau_scale.reshape(1, -1)),
            (period, output_period),
            (spread, max(spread_periods, 1.0)),
            (rate, 0.0 if torque_rate is None else torque_rate),
        ):
            opti.set_value(parameter, value)
        opti.set_initial(self.x, x0)
        if self.windows is not None:
            delay, lo, hi, start = self.windows
            opti.set_value(lo, np.maximum(windows.lo, -1e9))
            opti.set_value(hi, np.minimum(windows.hi, 1e9))
            opti.set_value(start, windows.start)
            opti.set_initial(delay, delay0)
        delay = None if self.windows is None else self.windows[0]
        x, stats, elapsed, delay_value = solve_for_x(opti, self.x, delay)
        build_time, self._fresh = (self.build_time if self._fresh else 0.0), False
        return SmoothLaw(
            x,
            duration_of(dynamics.lam, x),
            str(stats.get("return_status", "unknown")),
            int(stats.get("iter_count", -1)),
            elapsed,
            build_time,
            delay_value,
        )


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


@lru_cache(maxsize=16)
def solver(n: int, m: int, windows: bool = False, rated: bool = False) -> _Solver:
    """The solver for grids of n intervals and m joints, with time windows and a torque-rate bound or not (built on
    first use, then reused)."""
    return _Solver(n, m, windows, rated)


def smooth_law(
    dynamics: PathDynamics,
    smoothing: float,
    t_ref: float,
    tau_scale: np.ndarray,
    x_warm: np.ndarray,
    period: float = 1e-3,
    spread: float = 1.0,
    windows: TimeWindows | None = None,
    delay0: float = 0.0,
    torque_rate: float | None = None,
) -> SmoothLaw:
    """Solve the smoothed law on one joint path's grid, warm started from `x_warm` (toppra's, or the planner's).

    `period` is the output period [s] the steps are measured on, `spread` how many periods the sampler spreads an
    acceleration step over; `windows` keeps each grid point inside the times its configuration is free;
    `torque_rate` [Nm/s] bounds how fast any torque changes between the rests (None: unbounded).
    """
    warm = x_warm if windows is not None else 0.95**2 * x_warm
    return solver(dynamics.n, dynamics.A.shape[1], windows is not None, torque_rate is not None).solve(
        dynamics, smoothing, t_ref, tau_scale, warm, period, spread, windows, delay0, torque_rate
    )
