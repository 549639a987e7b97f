"""Time windows: when each configuration of a joint path is free of the moving obstacles.

A planner that avoids moving obstacles passes each configuration at a time when it is free; a new timing must do
the same. Around the planner's time, each grid point's window is widened in steps as long as the configuration
stays free (the obstacles move at most half the check resolution per step), outside the obstacles' motion it is
open-ended (they rest there).
"""

from __future__ import annotations

import math

import numpy as np

from tcmpc.model.collision import CollisionWorld

from .smoothing import TimeWindows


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

    for k in range(len(q)):
        t0 = float(planned[k])
        t = t0
        while t < last and free(k, t + step):
            t += step
        hi[k] = math.inf if t >= last else t
        t = t0
        while t > first and free(k, t - step):
            t -= step
        lo[k] = -math.inf if t <= first else t
    return TimeWindows(lo, hi, start)
