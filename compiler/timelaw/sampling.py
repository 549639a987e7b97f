"""Evaluating a timed joint path at the output rate.

A law from the grid (x = lambda-dot^2 at the grid points, lambda-ddot constant between them) has lambda(t)
exactly piecewise quadratic in time, and lambda-ddot jumps at every grid point: so do the torques. `sample_law`
can pass it through a moving average of `width` seconds in time first,

    lambda_f(t) = (1 / width) * integral over [t - width, t] of lambda,

evaluated exactly: lambda_f-dot = (lambda(t) - lambda(t - width)) / width and lambda_f-ddot = (lambda-dot(t) -
lambda-dot(t - width)) / width are continuous, so the torques are too (a step of the law's acceleration becomes
a ramp over `width`). The filtered law is the same path, `width` seconds longer, and starts and ends at rest with
zero acceleration (the torque leaves the holding torque continuously).
"""

from __future__ import annotations

import math

import numpy as np


def node_times(lam: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times at the grid points for lambda-dot^2 = x there (linear in lambda between them) [s], from 0."""
    roots = np.sqrt(np.maximum(x, 0.0))
    dt = 2.0 * np.diff(lam) / np.maximum(roots[:-1] + roots[1:], 1e-300)
    return np.concatenate([[0.0], np.cumsum(dt)])


class _Law:
    """lambda(t), lambda-dot, lambda-ddot and the integral of lambda, at rest before 0 and after the end."""

    def __init__(self, lam: np.ndarray, x: np.ndarray) -> None:
        self.lam = lam
        self.t_nodes = node_times(lam, x)
        self.total = float(self.t_nodes[-1])
        self.roots = np.sqrt(np.maximum(x, 0.0))
        self.u = (x[1:] - x[:-1]) / (2.0 * np.diff(lam))
        dt = np.diff(self.t_nodes)
        pieces = lam[:-1] * dt + self.roots[:-1] * dt**2 / 2 + self.u * dt**3 / 6
        self.integral_nodes = np.concatenate([[0.0], np.cumsum(pieces)])

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        lam, roots, u = self.lam, self.roots, self.u
        k = np.clip(np.searchsorted(self.t_nodes, t, side="right") - 1, 0, len(lam) - 2)
        tau = np.clip(t, 0.0, self.total) - self.t_nodes[k]
        value = lam[k] + roots[k] * tau + 0.5 * u[k] * tau * tau
        rate = roots[k] + u[k] * tau
        acceleration = u[k].copy()
        integral = self.integral_nodes[k] + lam[k] * tau + roots[k] * tau**2 / 2 + u[k] * tau**3 / 6
        # At t = 0 the law is still at rest (acceleration 0, the holding torque) as at its end: a law that starts
        # with a nonzero acceleration steps its torque between the samples at 0 and one period, not before 0.
        before, after = t <= 0.0, t >= self.total
        value[before], rate[before], acceleration[before], integral[before] = lam[0], 0.0, 0.0, 0.0
        value[after], rate[after], acceleration[after] = lam[-1], 0.0, 0.0
        integral[after] = self.integral_nodes[-1] + lam[-1] * (t[after] - self.total)
        return np.clip(value, lam[0], lam[-1]), np.maximum(rate, 0.0), acceleration, integral


def periods(duration: float, period: float) -> int:
    """How many whole output periods cover `duration` [s] (a shortfall of round-off size does not add one)."""
    return int(math.ceil(duration / period - 1e-9))


def law_duration(lam: np.ndarray, x: np.ndarray, width: float = 0.0) -> float:
    """Duration of the law, with its moving average of `width` [s]."""
    return float(node_times(lam, x)[-1]) + width


def sample_at(
    lam: np.ndarray, x: np.ndarray, times: np.ndarray, width: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """lambda, lambda-dot, lambda-ddot at the given times [s], filtered over `width` [s] if it is positive."""
    law = _Law(lam, x)
    times = np.asarray(times, dtype=float)
    value, rate, acceleration, integral = law.at(times)
    if width <= 0.0:
        return times, value, rate, acceleration
    value_b, rate_b, _, integral_b = law.at(times - width)
    filtered = np.clip((integral - integral_b) / width, lam[0], lam[-1])
    filtered_rate = np.maximum((value - value_b) / width, 0.0)
    filtered_acceleration = (rate - rate_b) / width
    return times, filtered, filtered_rate, filtered_acceleration


def sample_law(
    lam: np.ndarray, x: np.ndarray, period: float, width: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The law at t = 0, period, 2 period, ... until its end (with the filter), rounded up to a whole period so
    that it ends at rest on a sample."""
    n = periods(law_duration(lam, x, width), period)
    return sample_at(lam, x, np.arange(n + 1) * period, width)
