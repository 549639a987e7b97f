"""Shortcuts: fewer stops on a found first-order path.

Every self-motion and every change between forward and backward motion in a tree branch is a point where the
robot must stop (the joint path turns a corner there). Once a branch reaches the last leaf, forward-only subpaths
try to follow it from one of its stops to the end, the residual input steering the null space towards the branch's
configurations (q' = J^+ y_d' + (I - J^+ J) K (q_ref(s) - q), the feedback filtered along s); the first that gets
through smoothly, from the earliest stop, replaces the rest of the branch. The result is checked like any planned
subpath, and it still tracks the task path exactly; only its stops go.
"""

from __future__ import annotations

import numpy as np

from .checks import SampleChecker
from .kinematics import Kinematics
from .motion import Edge, first_order_edge
from .problem import Problem
from .result import PlannedPath

#: Gain of the null-space feedback towards the branch's configurations [1/m].
GAIN = 30.0
#: A shortcut whose joint path turns by more than this between two steps is not taken [rad]: it would replace a
#: stop by a kink the time law must crawl through.
MAX_TURN = 0.1


def _largest_turn(q: np.ndarray) -> float:
    steps = np.diff(q, axis=0)
    norms = np.linalg.norm(steps, axis=1)
    cos = np.einsum("ij,ij->i", steps[:-1], steps[1:]) / np.maximum(norms[:-1] * norms[1:], 1e-300)
    return float(np.max(np.arccos(np.clip(cos, -1.0, 1.0)))) if len(cos) else 0.0


def _reference(problem: Problem, path: PlannedPath) -> np.ndarray:
    """For each grid point, the branch's last configuration at its s (after any detour there)."""
    ref = np.full((len(problem.grid), path.q.shape[1]), np.nan)
    index = np.clip(np.searchsorted(problem.grid, path.s - 1e-12), 0, len(problem.grid) - 1)
    for k, g in enumerate(index):
        ref[g] = path.q[k]
    # Grid points the branch never stood on exactly keep the nearest configuration before them.
    for g in range(1, len(ref)):
        if np.isnan(ref[g, 0]):
            ref[g] = ref[g - 1]
    return ref


def shortcut(problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath) -> PlannedPath:
    """The branch with as many of its stops replaced by one forward motion as the checks allow."""
    stops = np.flatnonzero(path.rest)[:-1]
    if len(stops) <= 1:
        return path
    reference = _reference(problem, path)
    leaf_of = {float(s): k for k, s in enumerate(problem.leaves)}
    for stop in stops:
        leaf = leaf_of.get(float(path.s[stop]))
        if leaf is None or leaf >= problem.n_leaves - 1:
            continue
        q, t, w = path.q[stop], float(path.t[stop]), np.zeros(kin.nq)
        edges: list[Edge] = []
        for k in range(leaf, problem.n_leaves - 1):
            edge = first_order_edge(problem, kin, checker, q, t, k, 1, w, w, reference=reference, gain=GAIN)
            if not isinstance(edge, Edge):
                break
            edges.append(edge)
            q, t, w = edge.end, float(edge.t[-1]), edge.w_end
        else:
            chain = np.concatenate([edges[0].q] + [e.q[1:] for e in edges[1:]])
            if _largest_turn(chain) > MAX_TURN:
                continue
            s = np.concatenate([path.s[:stop + 1]] + [e.s[1:] for e in edges])
            qs = np.concatenate([path.q[:stop + 1]] + [e.q[1:] for e in edges])
            ts = np.concatenate([path.t[:stop + 1]] + [e.t[1:] for e in edges])
            rest = np.concatenate([path.rest[:stop + 1]] + [np.zeros(len(e.s) - 1, dtype=bool) for e in edges])
            rest[-1] = True
            return PlannedPath(s, qs, ts, rest)
    return path
