"""When a moving obstacle covers a point: the time windows in which it comes within a distance of it.

The robot's time starts at 0; a moving obstacle rests at its first waypoint before its first time and at its last
after its last time, so a window that holds its last time never ends (its end is inf). The obstacle's motion is
sampled finely enough that none of its points moves more than SWEEP_STEP between two samples.
"""

from __future__ import annotations

import math

import numpy as np

from .scene import SceneObstacle

#: Largest motion of any point of the obstacle between two sampled times [m].
SWEEP_STEP = 0.002
#: Most times sampled over one obstacle's motion (a long, fast motion is sampled more coarsely).
MAX_SWEEP_SAMPLES = 20_000


def motion_ordered(obstacle: SceneObstacle) -> bool:
    """Whether a moving obstacle's waypoint times increase strictly (lint's TC203 reports those that do not)."""
    return bool(np.all(np.diff(obstacle.waypoint_times) > 0.0))


def covering_windows(obstacle: SceneObstacle, point: np.ndarray, distance: float) -> tuple[tuple[float, float], ...]:
    """The windows (first, last) [s] from t = 0 on in which `obstacle` comes within `distance` [m] of the world
    `point` [m]; `last` is inf when the obstacle ends its motion there. A static obstacle's one window is
    (0, inf) when it is that near, else there is none."""
    point = np.asarray(point, dtype=float).reshape(1, 3)
    if not obstacle.moving:
        return ((0.0, math.inf),) if float(obstacle.signed_distance(point)[0]) < distance else ()
    end = max(obstacle.waypoint_times[-1], 0.0)
    speed = obstacle.max_speed(obstacle.bounding_radius())
    count = 2 if speed <= 0.0 else min(int(math.ceil(end * speed / SWEEP_STEP)) + 1, MAX_SWEEP_SAMPLES)
    times = np.linspace(0.0, end, max(count, 2))
    near = np.array([float(obstacle.signed_distance(point, float(t))[0]) < distance for t in times])
    windows = []
    k = 0
    while k < len(times):
        if not near[k]:
            k += 1
            continue
        first = k
        while k + 1 < len(times) and near[k + 1]:
            k += 1
        windows.append((float(times[first]), math.inf if k == len(times) - 1 else float(times[k])))
        k += 1
    return tuple(windows)


def window_text(first: float, last: float) -> str:
    """A window of covering_windows in words."""
    return f"from t = {first:.2f} s on" if math.isinf(last) else f"from t = {first:.2f} to {last:.2f} s"
