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
rest before it starts. IPOPT solves it: the NLP is built once per grid size (and kind), and IPOPT's solver for the
constraints in play at each solve (`rate_limited_law`).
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
#: IPOPT is given the optional constraints that reach this fraction of their bounds (`rate_limited_law`), at most
#: MAX_ROUNDS times per law (the last with every constraint). Either changes the CPU time only, not the law.
ACTIVE = 0.2
MAX_ROUNDS = 6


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
        return status_ok(self.status)


def status_ok(status: str) -> bool:
    """Whether IPOPT's return status is a solution."""
    return status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def safe_fraction(width: float, spacing: float) -> float:
    """The fraction of each rate limit per grid interval that keeps the averaged law within the limit, for a moving
    average of `width` [s] and grid intervals at most `spacing` [s] long (see the module)."""
    return width / (2.0 * (width + 2.0 * spacing))


def _interval_ends(P, Q, R0, R1, x, u):
    """P u + Q x + R at the start and at the end of every interval: two (n, cols) expressions."""
    cols = P.shape[1]
    left = P[:-1, :] * ca.repmat(u, 1, cols) + Q[:-1, :] * ca.repmat(x[:-1], 1, cols) + R0
    right = P[1:, :] * ca.repmat(u, 1, cols) + Q[1:, :] * ca.repmat(x[1:], 1, cols) + R1
    return left, right


def _rate_rows(left, right, holding, sums, n: int) -> list:
    """Each interval's own change of a value (left -> right), the step at its end and the step from rest at the
    first, each times the sum of the roots at the interval's ends (the interval lasts 2 dlam / that sum)."""
    steps = ca.vertcat(left[1:, :] - right[:-1, :], holding[1] - right[n - 1, :])
    first = (left[0, :] - holding[0]) * sums[0, :]
    return [ca.vec((right - left) * sums), ca.vec(steps * sums), ca.vec(first)]


class _Problem:
    """The law's NLP on grids of n intervals, m joints (nq of them active), every constraint in one vector g(w, p)
    whose bounds depend on the limits alone (`_bounds`): w = x (and the wait before the piece with time windows),
    p = (A, B, C, q', q'', dlam, t_ref and with windows the piece's earliest start). Symbolic (CasADi MX); the
    solvers for subsets of its constraints are built from it."""

    def __init__(self, n: int, m: int, nq: int, windows: bool) -> None:
        x = ca.MX.sym("x", n + 1)
        A, B, C = (ca.MX.sym(name, n + 1, m) for name in "ABC")
        q1, q2 = ca.MX.sym("q1", n + 1, nq), ca.MX.sym("q2", n + 1, nq)
        dlam, t_ref = ca.MX.sym("dlam", n), ca.MX.sym("t_ref")
        u = (x[1:] - x[:-1]) / (2 * dlam)
        roots = ca.sqrt(ca.fmax(x, 0) + _EPS)  # IPOPT may try x slightly below 0: keep the roots real
        left, right = _interval_ends(A, B, C[:-1, :], C[1:, :], x, u)
        acc_left, acc_right = _interval_ends(q1, q2, 0, 0, x, u)
        pair = roots[:-1] + roots[1:]
        zeros = ca.DM.zeros(1, nq)
        rows = [ca.vec(left), ca.vec(right), ca.vec(acc_left), ca.vec(acc_right)]
        rows += _rate_rows(left, right, (C[0, :], C[n, :]), ca.repmat(pair, 1, m), n)
        rows += _rate_rows(acc_left, acc_right, (zeros, zeros), ca.repmat(pair, 1, nq), n)
        duration = ca.sum1(2 * dlam / pair)
        params = [ca.vec(A), ca.vec(B), ca.vec(C), ca.vec(q1), ca.vec(q2), dlam, t_ref]
        w, objective = x, duration / t_ref
        if windows:
            # Each grid point must be passed while its configuration is free of the moving obstacles; the piece may
            # wait at rest before it starts.
            delay, start = ca.MX.sym("delay"), ca.MX.sym("start")
            rows.append(start + delay + ca.vertcat(0, ca.cumsum(2 * dlam / pair)))
            params.append(start)
            w, objective = ca.vertcat(x, delay), (duration + delay) / t_ref
        self.n, self.m, self.nq, self.windows = n, m, nq, windows
        self.w, self.p, self.f = w, ca.vertcat(*params), objective
        self.g = ca.vertcat(*rows)
        self.constraints = ca.Function("g", [self.w, self.p], [self.g])
        # The torques' and the jerks' rows may be left out while far from their bounds (`rate_limited_law`); the
        # accelerations and torque rates bound the law's shape from one interval to the next and are always in.
        sizes = [(n * m, True)] * 2 + [(n * nq, False)] * 2 + [(n * m, False)] * 2 + [(m, False)]
        sizes += [(n * nq, True)] * 2 + [(nq, True)]
        self.optional = np.concatenate([np.full(size, optional) for size, optional in sizes])
        #: The time windows' rows (last in g) are always in, and are not ratios to a limit.
        self.windows_rows = np.arange(len(self.optional), self.g.shape[0])

    def parameters(self, dynamics: PathDynamics, t_ref: float, windows: TimeWindows | None) -> np.ndarray:
        """p for `dynamics` (in `__init__`'s order)."""
        assert dynamics.q_second is not None
        matrices = (dynamics.A, dynamics.B, dynamics.C, dynamics.q_prime, dynamics.q_second)
        parts = [np.ravel(a, order="F") for a in matrices] + [np.diff(dynamics.lam), np.array([t_ref])]
        if windows is not None:
            parts.append(np.array([windows.start]))
        return np.concatenate(parts)

    def solver(self, rows: np.ndarray) -> Any:
        """IPOPT on the constraints `rows` of g alone."""
        nlp = {"x": self.w, "p": self.p, "f": self.f, "g": self.g[rows.tolist()] if len(rows) else ca.MX(0, 1)}
        return ca.nlpsol(
            "rated",
            "ipopt",
            nlp,
            {
                "print_time": False,
                "ipopt": {
                    "print_level": 0,
                    "sb": "yes",
                    "tol": 1e-9,
                    "acceptable_tol": 1e-6,
                    "mu_strategy": "adaptive",
                    "max_iter": MAX_ITERATIONS,
                },
            },
        )


def _bounds(
    dynamics: PathDynamics, fraction: float, acceleration_factor: float, windows: TimeWindows | None
) -> np.ndarray:
    """The bound of every row of g: each row within +- its bound (the time windows' rows, last, are not in it)."""
    assert dynamics.acceleration_max is not None and dynamics.jerk_max is not None
    assert dynamics.torque_rate_max is not None
    dlam = np.diff(dynamics.lam)[:, None]

    def ends(limit: np.ndarray) -> list[np.ndarray]:
        return [np.ravel(limit[:-1], order="F"), np.ravel(limit[1:], order="F")]

    def rates(limit: np.ndarray) -> list[np.ndarray]:
        allowed = 2 * fraction * np.minimum(limit[:-1], limit[1:]) * dlam
        return [np.ravel(allowed, order="F"), np.ravel(allowed, order="F"), allowed[0]]

    acceleration = np.minimum(dynamics.acceleration_max * acceleration_factor, _NO_BOUND)
    parts = ends(dynamics.tau_max) + ends(acceleration)
    parts += rates(np.minimum(dynamics.torque_rate_max, _NO_BOUND)) + rates(np.minimum(dynamics.jerk_max, _NO_BOUND))
    return np.concatenate(parts)


@lru_cache(maxsize=8)
def _problem(n: int, m: int, nq: int, windows: bool) -> _Problem:
    """The NLP for grids of n intervals, m joints (nq of them active), with time windows or not (built on first
    use, then reused)."""
    return _Problem(n, m, nq, windows)


def _solve_rows(
    problem: _Problem,
    rows: np.ndarray,
    p: np.ndarray,
    bounds: np.ndarray,
    xmax: np.ndarray,
    w0: np.ndarray,
    windows: TimeWindows | None,
) -> tuple[np.ndarray, dict[str, Any], float]:
    """IPOPT on the rows `rows` of g from w0: w (x >= 0, at rest at both ends), IPOPT's stats and the time building
    the solver took [s] (wall clock)."""
    started = time.perf_counter()
    solver = problem.solver(rows)
    build_time = time.perf_counter() - started
    n = problem.n
    lbx, ubx = np.zeros(len(w0)), np.concatenate([np.minimum(xmax, _NO_BOUND), [np.inf] * (len(w0) - n - 1)])
    ubx[0] = ubx[n] = 0.0
    lbg, ubg = -bounds, bounds.copy()
    if windows is not None:
        lbg = np.concatenate([lbg, np.maximum(windows.lo, -1e9)])
        ubg = np.concatenate([ubg, np.minimum(windows.hi, 1e9)])
    try:
        solution = solver(x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=lbg[rows], ubg=ubg[rows])
    except RuntimeError as exc:  # bounds no law can meet (a time window that closes before it opens)
        return np.asarray(w0, dtype=float), {"return_status": f"Invalid_Problem: {str(exc).splitlines()[-1]}"}, 0.0
    w = np.asarray(solution["x"], dtype=float).ravel()
    w[: n + 1] = np.maximum(w[: n + 1], 0.0)
    w[0] = w[n] = 0.0
    w[n + 1 :] = np.maximum(w[n + 1 :], 0.0)
    return w, solver.stats(), build_time


def _ratios(problem: _Problem, w: np.ndarray, p: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """|g| over its bound, row by row (the time windows' rows left out), at w."""
    return np.abs(np.asarray(problem.constraints(w, p), dtype=float).ravel()[: len(scale)]) * scale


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
    before the piece to start IPOPT from).

    The torques and jerks are mostly far from their limits: IPOPT is given those that reach ACTIVE of their bounds
    at its start (and every acceleration and torque-rate bound), and the law it returns is checked against all of
    them; those it exceeds, and those that reach ACTIVE of their bounds there, are added and IPOPT restarted from
    it, until it holds every one (a reduced problem that IPOPT fails on is solved again in full). A law that holds
    every constraint and is optimal with some of them left out is optimal with all of them: the law is the same,
    from a smaller problem.
    """
    nq = dynamics.q_prime.shape[1]
    problem = _problem(dynamics.n, dynamics.A.shape[1], nq, windows is not None)
    p = problem.parameters(dynamics, t_ref, windows)
    bounds = _bounds(dynamics, fraction, acceleration_factor, windows)
    scale = 1.0 / np.maximum(bounds, 1e-300)
    w = np.concatenate([x_warm, [delay0]]) if windows is not None else np.asarray(x_warm, dtype=float)
    chosen = ~problem.optional | (_ratios(problem, w, p, scale) >= ACTIVE)
    start = w.copy()
    iterations, solve_time, build_time = 0, 0.0, 0.0
    for round_ in range(MAX_ROUNDS):
        if round_ == MAX_ROUNDS - 1:
            chosen[:] = True  # the last round holds every constraint whatever the rounds before found
        rows = np.concatenate([np.flatnonzero(chosen), problem.windows_rows])
        started = time.perf_counter()
        w, stats, built = _solve_rows(problem, rows, p, bounds, dynamics.xmax, w, windows)
        solve_time += time.perf_counter() - started - built
        build_time += built
        status = str(stats.get("return_status", "unknown"))
        iterations += int(stats.get("iter_count", 0))
        if not status_ok(status):
            if chosen.all():
                break
            # A failed solve of the reduced problem is not the law's answer: the full problem is solved from the
            # same start.
            chosen[:] = True
            w = start.copy()
            continue
        ratio = _ratios(problem, w, p, scale)
        if not np.any(ratio[~chosen] > 1.0):
            break
        chosen |= ratio >= ACTIVE
    x, delay = w[: dynamics.n + 1], (float(w[-1]) if windows is not None else 0.0)
    return RatedLaw(x, duration_of(dynamics.lam, x), status, iterations, solve_time, build_time, delay)
