"""TC221 person-at-rest-point: a moving person comes closer to a rest point of the path (its start, its end, a
stop) than the protective separation distance at rest, and says when.

At a rest point the robot stands on the path: if it is there while the person passes, nothing it can do keeps
the separation (it can only wait elsewhere). Whether it is there then depends on the timing, so this is a
warning with the time window in which the rest point is too close; at the start the robot is there from t = 0
unless an approach move comes first. The person's motion is sampled every REST_POINT_TIME_STEP.

Warns (a walker crosses the start at t = 1 s):
    humans: [{name: walker, motion: [{t: 0, xyz: [0.45, -1.3, -0.75]}, {t: 2, xyz: [0.45, 0.7, -0.75]}]}]
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.scene import Person

CODE = "TC221"
#: Sampling step of a person's motion when its distance to a rest point is checked [s].
REST_POINT_TIME_STEP = 0.01


def _rest_points(context: LintContext) -> list[tuple[str, float]]:
    """The rest points of the path, named, with their s [m]."""
    path, segments = context.path, context.task.task.path
    assert path is not None
    points = [("the start", 0.0)]
    for i, segment in enumerate(segments[:-1]):
        if segment.stop:
            points.append((f"the stop after segment {i + 1}", float(path.offsets[i + 1])))
    points.append(("the end", path.length))
    return points


def _windows(close: np.ndarray, times: np.ndarray) -> list[tuple[float, float]]:
    """The [first, last] times of each run of True in `close`."""
    out = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], close.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        out.append((float(times[a]), float(times[b - 1])))
    return out


def _distances(person: Person, point: np.ndarray, times: np.ndarray) -> np.ndarray:
    return np.array([min(float(p.signed_distance(point, t)[0]) for p in person.parts) for t in times])


def check(context: LintContext) -> Iterator[Finding]:
    scene, path = context.scene, context.path
    if scene is None or path is None:
        return
    rest = _rest_points(context)
    for i, person in enumerate(scene.people):
        if not person.moving:
            continue
        first = min(p.waypoint_times[0] for p in person.parts)
        last = max(p.waypoint_times[-1] for p in person.parts)
        times = np.linspace(first, last, max(2, int(np.ceil((last - first) / REST_POINT_TIME_STEP)) + 1))
        for name, s in rest:
            point = path(np.array([s]))
            close = _distances(person, point, times) < person.rest_distance
            for t0, t1 in _windows(close, times):
                after = " and after" if t1 >= last else ""
                before = " and before" if t0 <= first else ""
                yield Finding(
                    CODE,
                    ("scene", "humans", i, "motion"),
                    f"person {person.name!r} is closer to {name} of the path (s = {s:.3f} m) than the "
                    f"{person.rest_distance:.3f} m the robot must keep at rest from t = {t0:.2f} to {t1:.2f} s"
                    f"{before}{after}: a robot at rest there then breaks the separation",
                    "let the person pass elsewhere, or at a time the robot is not at that point",
                )
