"""Time windows: when each configuration of a joint path is free of the moving obstacles.

A planner that avoids moving obstacles passes each configuration at a time when it is free; a new timing must do
the same. Around the planner's time, each grid point's window is widened in steps as long as the configuration
stays free (the obstacles move at most half the check resolution per step), outside the obstacles' motion it is
open-ended (they rest there). Where the configuration is farther from every moving obstacle than it must be, the
step is as long as the obstacles need to use that distance up (conservative advancement: a walker far away is
passed over in a few steps rather than thousands).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from tcmpc.model.collision import CollisionWorld

from .rated import TimeWindows


def free_windows(
    world: CollisionWorld, q: np.ndarray, segments: np.ndarray, planned: np.ndarray, start: float
) -> TimeWindows:
    """Windows [lo, hi] of absolute time [s] around the planned times of configurations q (shape (n, nq))."""
    obstacles = [o for o in world.scene.obstacles if o.moving]
    if not obstacles:
        return TimeWindows(np.full(len(q), -np.inf), np.full(len(q), np.inf), start)
    first = min(o.waypoint_times[0] for o in obstacles)
    last = max(o.waypoint_times[-1] for o in obstacles)
    speed = max(o.max_speed(o.bounding_radius()) for o in obstacles)
    step = world.resolution / (2 * max(speed, 1e-9))
    data = world.model.createData()
    lo, hi = np.empty(len(q)), np.empty(len(q))

    def free(k: int, t: float) -> bool:
        return world.first_collision(q[k], int(segments[k]), t, data) is None

    def leap(k: int, t: float) -> float:
        """How long [s] configuration k stays free of the moving obstacles from time t on, or before it."""
        segment = int(segments[k])
        moving = world.distance_profile(segment).moving
        if not moving.any():
            return math.inf
        # Less the slack the collision query adds, and a micrometre so that the end of a leap is not a touch.
        margin = float(np.min(world.free_distances(q[k], segment, t, data)[moving])) - world.slack - 1e-6
        return max(margin, 0.0) / max(speed, 1e-9)

    for k in range(len(q)):
        t0 = float(planned[k])
        is_free: Callable[[float], bool] = functools.partial(free, k)
        stays: Callable[[float], float] = functools.partial(leap, k)
        hi[k] = _widen(t0, last, step, is_free, stays, 1.0)
        lo[k] = _widen(t0, first, step, is_free, stays, -1.0)
    return TimeWindows(lo, hi, start)


def _widen(
    t0: float, end: float, step: float, free: Callable[[float], bool], leap: Callable[[float], float], sense: float
) -> float:
    """The farthest time [s] from t0 towards `end` (sense +1: later, -1: earlier) up to which the configuration was
    found free, in steps of at least `step` (longer where `leap` shows it stays free longer); infinite (with the
    sign of `sense`) once `end` is passed, where the obstacles rest."""
    t = t0
    while sense * (end - t) > 0:
        advance = max(step, leap(t))
        if advance > step:
            t += sense * advance
            continue
        if not free(t + sense * step):
            return t
        t += sense * step
    return sense * math.inf
