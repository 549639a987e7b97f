"""How far a planned path keeps from the people in the cell, and the cost that makes the tree prefer distance.

A branch's separation from a person is the smallest distance between any robot body and the person's capsules
over the branch's configurations, each at its planned time (coal, through the collision world's distance
queries). Among the branches found, `Goals` prefers the one with the fewest stops, then the lowest cost: its
joint-space length [rad] less SEPARATION_WEIGHT times the separation from each person, counted up to
SEPARATION_HORIZON (farther than that, a person does not care). The cost is a plain function of the branch, so
the choice stays deterministic.
"""

from __future__ import annotations

import numpy as np

from .problem import Problem
from .result import PlannedPath

#: Joint-space length [rad] a branch may add for each metre farther it keeps from a person: 10 cm farther is
#: worth half a radian more joint motion.
SEPARATION_WEIGHT = 5.0
#: Separation [m] beyond which a person adds nothing more to a branch's cost (ISO 13855's 1.6 m/s walker covers
#: it in about a second).
SEPARATION_HORIZON = 1.5


#: How far along a candidate null-space direction the configuration is probed for its separation [rad].
PROBE = 0.05


def configuration_separation(problem: Problem, q: np.ndarray, segment: int, t: float) -> dict[str, float]:
    """Per person of the scene, the smallest distance [m] of any robot body at q (active joints) and time t [s]."""
    world = problem.world
    owner = {world.obstacle_index[part.name]: person.name for person in problem.scene.people for part in person.parts}
    out = {person.name: float("inf") for person in problem.scene.people}
    profile = world.distance_profile(segment)
    distances = world.free_distances(q, segment, t) + world.required[profile.indices]
    for k, index in enumerate(profile.indices):
        name = owner.get(world.pairs[int(index)].second)
        if name is not None and distances[k] < out[name]:
            out[name] = float(distances[k])
    return out


def path_separation(problem: Problem, path: PlannedPath) -> dict[str, float]:
    """Per person of the scene, the smallest distance [m] from any robot body along the path (at its times)."""
    if not problem.scene.people:
        return {}
    out = {person.name: float("inf") for person in problem.scene.people}
    at = np.searchsorted(problem.grid, path.s, side="right") - 1
    segments = problem.segment[np.clip(at, 0, len(problem.segment) - 1)]
    for q, t, segment in zip(path.q, path.t, segments):
        for name, d in configuration_separation(problem, q, int(segment), float(t)).items():
            out[name] = min(out[name], d)
    return out


def separation_cost(separation: dict[str, float]) -> float:
    """The part of a branch's cost its separations from the people make [rad] (0 without people)."""
    return -SEPARATION_WEIGHT * sum(min(d, SEPARATION_HORIZON) for d in separation.values())


def farthest_direction(problem: Problem, q: np.ndarray, segment: int, t: float, directions: list[np.ndarray]) -> int:
    """Which of the unit joint-space directions leads, PROBE along it, to the configuration of lowest separation
    cost (the first of equals)."""
    costs = [separation_cost(configuration_separation(problem, q + PROBE * d, segment, t)) for d in directions]
    return int(np.argmin(costs))
