"""Shortcuts: fewer stops on a found path.

Every self-motion and every change between forward and backward motion in a tree branch is a point where the
robot must stop (the joint path turns a corner there). Once a branch reaches the last leaf, forward-only subpaths
try to follow it from one of its stops to the end, the residual input steering the null space towards the branch's
configurations (q' = J^+ y_d' + (I - J^+ J) (q_ref'(s) + K (q_ref(s) - q)), filtered along s, without the
planner's cap on the null-space part: the reference bounds it); the first that gets through smoothly, from the
earliest stop, replaces the rest of the branch. The reference is the branch smoothed along s by a Gaussian, so its
corners at the stops become curves. A reconfiguration the branch made at rest
(a self-motion at s_k, from q_b to q_a) is spread over the path before s_k in the reference: q_ref(s) gains
smoothstep((s - s_k + L) / L) (q_a - q_b), so the forward motion is already reconfigured where the branch needed
it, for each lead L of LEADS in turn. The result is checked like any planned subpath, and it still tracks the task
path exactly; only its stops go.

Across subproblems (`across_subproblems`): a subproblem that starts with a self-motion at rest has the one before
it make that reconfiguration on its way (spread over the end of its reference the same way), and the later ones
are followed again from where the one before now ends.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import gaussian_filter1d

from tcmpc.model.forces import smoothstep
from tcmpc.model.geometry import turn_cosines
from tcmpc.model.kinematics import Kinematics

from .budget import CHECK_EVERY
from .checks import Rejection, SampleChecker
from .edges import Edge
from .motion import Steering, check_step, evaluate, first_order_edge, project, reference_rate
from .problem import Problem
from .result import PlannedPath

#: Gain of the null-space feedback towards the branch's configurations [1/m].
GAIN = 30.0
#: A shortcut whose joint path turns by more than this between two steps is not taken [rad]: it would replace a
#: stop by a kink the time law must crawl through.
MAX_TURN = 0.1
#: Path lengths over which a reconfiguration at rest is spread ahead of where the branch made it [m]; 0 follows the
#: branch as it is (the jump smoothed by the feedback's filter only), math.inf spreads it from the stop on.
LEADS = (0.0, 0.05, 0.1, 0.2, math.inf)
#: Fractions of the joint velocity limits a forward motion among moving obstacles is timed at by the planner, in
#: the order tried (the time law times it again, around the obstacles' windows).
SPEEDS = (1.0, 0.5, 0.25)
#: Path length over which a subproblem followed from where the one before it ended returns to its own path [m].
RETURN = 0.1
#: Width (standard deviation) of the Gaussian the reference is smoothed with along s [m]: the branch's corners at
#: its stops become curves the forward motion can follow at speed without a kink in its curvature (a torque step).
SMOOTHING = 0.05
#: Path length over which a cyclic task's followed path is pulled onto the configuration it must end at [m], the
#: largest number of null-space sweeps that takes, and how close its end must come [rad] (then it is snapped: the
#: sweeps stall at the Newton correction's round-off, ~1e-10 rad).
CLOSING = 0.1
CLOSING_ITERATIONS = 30
CLOSING_TOLERANCE = 1e-8


def _largest_turn(q: np.ndarray) -> tuple[float, int]:
    """The largest turn of the joint path between two steps [rad] and the sample where it turns."""
    cos, _ = turn_cosines(q)
    if not len(cos):
        return 0.0, 0
    k = int(np.argmin(cos))
    return float(np.arccos(np.clip(cos[k], -1.0, 1.0))), k + 1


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


def _reconfigurations(path: PlannedPath) -> list[tuple[float, np.ndarray]]:
    """Each run of the branch's steps at one s (a self-motion, or a wait): its s [m] and q_a - q_b [rad]."""
    still = np.flatnonzero(np.diff(path.s) == 0.0)
    if not len(still):
        return []
    breaks = np.flatnonzero(np.diff(still) > 1)
    firsts = np.concatenate([[still[0]], still[breaks + 1]])
    lasts = np.concatenate([still[breaks], [still[-1]]])
    return [(float(path.s[a]), path.q[b + 1] - path.q[a]) for a, b in zip(firsts, lasts)]


def _anticipating(
    problem: Problem,
    reference: np.ndarray,
    reconfigurations: list[tuple[float, np.ndarray]],
    lead: float,
    s_from: float,
) -> np.ndarray:
    """The reference with every reconfiguration at rest after s_from [m] spread over `lead` [m] of path before it
    (no further back than s_from, where the shortcut starts on the branch)."""
    if lead <= 0.0:
        return reference
    out = reference.copy()
    grid = problem.grid
    for s_k, displacement in reconfigurations:
        if s_k <= s_from:
            continue
        length = min(lead, s_k - s_from)
        before = (grid < s_k) & (grid >= s_k - length)
        out[before] += smoothstep((grid[before] - (s_k - length)) / length)[:, None] * displacement
    return out


def shortcut(
    problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath, q_end: np.ndarray | None = None
) -> tuple[PlannedPath, dict[float, Rejection]]:
    """The branch with as many of its stops replaced by one forward motion as the checks allow, and for each stop
    kept (by its s [m]) the rejection of the attempt through it that got furthest.

    The forward motion starts from a stop at rest, with the configuration the branch has there before any
    reconfiguration it makes at that s: the reference blends from it to the branch over the lead. With moving
    obstacles it is tried at each speed of SPEEDS (when it passes an obstacle matters). With `q_end` [rad] (a
    cyclic task's last subproblem) it must end exactly there: its end is pulled onto q_end in the null space
    (`closed_at`).
    """
    blocked: dict[float, Rejection] = {}
    stops = np.flatnonzero(path.rest)[:-1]
    if len(stops) <= 1:
        return path, blocked
    base = _reference(problem, path)
    reconfigurations = _reconfigurations(path)
    leaf_of = {float(s): k for k, s in enumerate(problem.leaves)}
    speeds = SPEEDS if problem.scene.moving else SPEEDS[:1]
    furthest: Rejection | None = None
    for stop in stops:
        s_stop = float(path.s[stop])
        leaf = leaf_of.get(s_stop)
        if leaf is None:
            continue
        if leaf >= problem.n_leaves - 1:
            # No stretch of path follows it to spread the reconfiguration over.
            g = int(np.clip(np.searchsorted(problem.grid, s_stop - 1e-12), 0, len(problem.segment) - 1))
            blocked.setdefault(s_stop, Rejection("path end", "", int(problem.segment[g]), float("nan")))
            continue
        own: Rejection | None = None
        for lead in LEADS:
            anticipated = _anticipating(problem, base, reconfigurations, lead, s_stop)
            reference = _smoothed(problem, _from_start(problem, anticipated, path.q[stop], s_stop, lead))
            for speed in speeds:
                followed = _follow(problem, kin, checker, path.q[stop], float(path.t[stop]), leaf, reference, speed)
                if not isinstance(followed, Rejection):
                    joined = _joined(path, stop, followed)
                    followed = joined if q_end is None else closed_at(problem, kin, checker, joined, stop, q_end)
                if not isinstance(followed, Rejection):
                    if furthest is not None:
                        # The stop it starts from is kept because the motions through the stops before it fail.
                        blocked.setdefault(s_stop, furthest)
                    return _without_corner(followed, stop), blocked
                if own is None or followed.s >= own.s:
                    own = followed
        if own is not None:
            blocked.setdefault(s_stop, own)
            furthest = own if furthest is None or own.s >= furthest.s else furthest
    return path, blocked


def between_stops(problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath) -> PlannedPath:
    """The path with the stops between two of its stops replaced by one forward motion, where no forward motion
    from a stop reaches the end (`shortcut` kept them): from each stop in turn, the furthest later stop that a
    forward motion reaches, ending on the branch in the configuration the branch leaves that stop with (its end
    pulled onto it in the null space, `closed_at`); the stops between the two go, the later one stays. Static
    scenes only: among moving obstacles the branch after that stop was checked at its own times.
    """
    if problem.scene.moving:
        return path
    leaf_of = {float(s): k for k, s in enumerate(problem.leaves)}
    i = 0
    while True:
        runs = _rest_runs(path)
        if i >= len(runs) - 3:
            return path
        joined = _bridged(problem, kin, checker, path, runs, i, leaf_of)
        if joined is None:
            i += 1
            continue
        path, i = joined


def _rest_runs(path: PlannedPath) -> list[tuple[int, int]]:
    """The runs of rest samples at one s (first, last index), the path's ends included."""
    runs: list[list[int]] = []
    for k in np.flatnonzero(path.rest):
        if runs and np.abs(np.diff(path.s[runs[-1][1] : k + 1])).max(initial=0.0) == 0.0:
            runs[-1][1] = int(k)
        else:
            runs.append([int(k), int(k)])
    return [(a, b) for a, b in runs]


def _bridged(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    path: PlannedPath,
    runs: list[tuple[int, int]],
    i: int,
    leaf_of: dict[float, int],
) -> tuple[PlannedPath, int] | None:
    """The path with a forward motion from rest run i to the furthest later run it reaches (not the next, not the
    path's end), and the index that run then has; None when none is reached."""
    start = runs[i][0]
    leaf = leaf_of.get(float(path.s[start]))
    if leaf is None:
        return None
    base = _reference(problem, path)
    reconfigurations = _reconfigurations(path)
    for j in range(len(runs) - 2, i + 1, -1):
        target = runs[j][1]
        to_leaf = leaf_of.get(float(path.s[target]))
        if to_leaf is None or to_leaf <= leaf:
            continue
        for lead in LEADS[1:]:
            anticipated = _anticipating(problem, base, reconfigurations, lead, float(path.s[start]))
            reference = _smoothed(problem, _from_start(problem, anticipated, path.q[start], float(path.s[start]), lead))
            edges = _follow(problem, kin, checker, path.q[start], float(path.t[start]), leaf, reference, 1.0, to_leaf)
            if isinstance(edges, Rejection):
                continue
            closed = closed_at(problem, kin, checker, _joined(path, start, edges), start, path.q[target])
            if isinstance(closed, Rejection):
                continue
            shift = float(closed.t[-1]) - float(path.t[target])
            rest = path.rest[target + 1 :]
            joined = PlannedPath(
                np.concatenate([closed.s, path.s[target + 1 :]]),
                np.concatenate([closed.q, path.q[target + 1 :]]),
                np.concatenate([closed.t, path.t[target + 1 :] + shift]),
                np.concatenate([closed.rest, rest]),
            )
            return _without_corner(joined, len(closed.s) - 1), i + 1
    return None


def _from_start(problem: Problem, reference: np.ndarray, q: np.ndarray, s_from: float, lead: float) -> np.ndarray:
    """The reference blended from q [rad] at s_from [m] to itself over `lead` [m] of path after s_from (no blend
    with lead 0): a reconfiguration the branch made at rest at s_from is spread over the path after it."""
    if lead <= 0.0:
        return reference
    grid = problem.grid
    length = min(lead, float(grid[-1]) - s_from)
    g = int(np.clip(np.searchsorted(grid, s_from - 1e-12), 0, len(grid) - 1))
    after = grid >= s_from - 1e-12
    back = 1.0 - smoothstep(np.clip((grid[after] - s_from) / max(length, 1e-12), 0.0, 1.0))
    out = reference.copy()
    out[after] += back[:, None] * (q - reference[g])
    return out


def _without_corner(path: PlannedPath, stop: int) -> PlannedPath:
    """The path with its rest at sample `stop` (where a forward motion replaced the rest of it) dropped when the
    motion only goes on there: forwards before and after it, turning by no more than the motions' own steps."""
    if stop == 0 or stop >= len(path) - 1 or not path.s[stop - 1] < path.s[stop] < path.s[stop + 1]:
        return path
    if _largest_turn(path.q[stop - 1 : stop + 2])[0] > MAX_TURN:
        return path
    rest = path.rest.copy()
    rest[stop] = False
    return PlannedPath(path.s, path.q, path.t, rest)


def closed_at(
    problem: Problem, kin: Kinematics, checker: SampleChecker, path: PlannedPath, first: int, q_end: np.ndarray
) -> PlannedPath | Rejection:
    """The path (followed from its sample `first` on) with its end pulled onto q_end [rad], on the last leaf.

    The samples over the last CLOSING of path before the end move by smoothstep-weighted null-space steps
    towards q_end - q(end), each corrected back onto its leaf, until the end is there; the moved samples are
    checked like any planned motion.
    """
    s, q = path.s, path.q.copy()
    s0 = max(float(s[first]), float(s[-1]) - CLOSING)
    tail = np.flatnonzero((np.arange(len(s)) > first) & (s >= s0))
    grid_of = np.clip(np.searchsorted(problem.grid, s - 1e-12), 0, len(problem.grid) - 1)
    weight = smoothstep((s[tail] - s0) / max(float(s[-1]) - s0, 1e-12))
    segment, s_end = int(problem.segment[-1]), float(s[-1])
    for _ in range(CLOSING_ITERATIONS):
        d = q_end - q[-1]
        if float(np.linalg.norm(d)) <= CLOSING_TOLERANCE:
            break
        for k, w in zip(tail, weight):
            state = evaluate(kin, q[k])
            q[k] = project(kin, q[k] + w * (d - state.J_pinv @ (state.J @ d)), problem.y[grid_of[k]]).q
    else:
        return Rejection("closure does not converge", "", segment, s_end)
    q[-1] = q_end
    for i, k in enumerate(tail):
        if i % CHECK_EVERY == 0:
            checker.deadline.check()
        g = int(grid_of[k])
        seg = int(problem.segment[min(g, len(problem.segment) - 1)])
        rejection = check_step(
            problem, kin, checker, q[k - 1], evaluate(kin, q[k]), g, path.t[k - 1], path.t[k], seg, s[k]
        )
        if rejection is not None:
            return rejection
    turn, k = _largest_turn(q[first:])
    if turn > MAX_TURN:
        return Rejection("sharp turn", "", segment, float(s[first + k]))
    return PlannedPath(s.copy(), q, path.t.copy(), path.rest.copy())


def _joined(path: PlannedPath, stop: int, edges: list[Edge]) -> PlannedPath:
    """The path up to its sample `stop`, then the edges, at rest at the end."""
    s = np.concatenate([path.s[: stop + 1]] + [e.s[1:] for e in edges])
    qs = np.concatenate([path.q[: stop + 1]] + [e.q[1:] for e in edges])
    ts = np.concatenate([path.t[: stop + 1]] + [e.t[1:] for e in edges])
    rest = np.concatenate([path.rest[: stop + 1]] + [np.zeros(len(e.s) - 1, dtype=bool) for e in edges])
    rest[-1] = True
    return PlannedPath(s, qs, ts, rest)


def _leading_reconfiguration(path: PlannedPath) -> np.ndarray | None:
    """q_a - q_b of the self-motion the path starts with at rest (before it moves along s) [rad], or None."""
    moved = np.flatnonzero(np.diff(path.s) != 0.0)
    first = int(moved[0]) if len(moved) else len(path.s) - 1
    return path.q[first] - path.q[0] if first > 0 else None


def _ahead_of_the_end(
    problem: Problem, reference: np.ndarray, displacement: np.ndarray, lead: float, s_from: float
) -> np.ndarray:
    """The reference reconfigured by `displacement` at its end, spread over `lead` [m] of path before it."""
    grid = problem.grid
    length = min(lead, grid[-1] - s_from)
    before = grid >= grid[-1] - length
    out = reference.copy()
    out[before] += smoothstep((grid[before] - (grid[-1] - length)) / max(length, 1e-12))[:, None] * displacement
    return out


def across_subproblems(
    problems: list[Problem], kins: list[Kinematics], checkers: list[SampleChecker], paths: list[PlannedPath]
) -> list[PlannedPath] | None:
    """The subproblems' paths with each reconfiguration at rest that starts a subproblem made on the way there.

    A subproblem that starts with a self-motion (the one before it ended where going on collides) costs a stop
    more than the task's own: the subproblem before it follows its path, from one of its stops (the earliest that
    gets through), with that self-motion spread over its end (for each lead of LEADS in turn), and every later one
    follows its own path from where the one before now ends. None when no subproblem starts with a self-motion, or
    nothing gets every subproblem through.
    """
    starts = [_leading_reconfiguration(p) for p in paths]
    changed = [k for k in range(1, len(paths)) if starts[k] is not None]
    if not changed:
        return None
    first = changed[0] - 1
    leaf_of = {float(s): k for k, s in enumerate(problems[first].leaves)}
    stops = [int(i) for i in np.flatnonzero(paths[first].rest[:-1]) if float(paths[first].s[i]) in leaf_of]
    for stop in stops:
        for lead in LEADS[1:]:
            followed = _follow_on(problems, kins, checkers, paths, starts, first, stop, leaf_of, lead)
            if followed is not None:
                return followed
    return None


def _follow_on(
    problems: list[Problem],
    kins: list[Kinematics],
    checkers: list[SampleChecker],
    paths: list[PlannedPath],
    starts: list[np.ndarray | None],
    first: int,
    stop: int,
    leaf_of: dict[float, int],
    lead: float,
) -> list[PlannedPath] | None:
    """Subproblem `first` followed from its sample `stop`, every later one from where the one before ends."""
    out = list(paths[:first])
    for k in range(first, len(paths)):
        problem, kin, checker, path = problems[k], kins[k], checkers[k], paths[k]
        s_from = float(path.s[stop]) if k == first else float(problem.grid[0])
        base = _anticipating(problem, _reference(problem, path), _reconfigurations(path), lead, s_from)
        if k + 1 < len(paths) and starts[k + 1] is not None:
            base = _ahead_of_the_end(problem, base, starts[k + 1], lead, s_from)
        reference = _smoothed(problem, base)
        if k == first:
            edges = _follow(problem, kin, checker, path.q[stop], float(path.t[stop]), leaf_of[s_from], reference)
            followed = None if isinstance(edges, Rejection) else _joined(path, stop, edges)
        else:
            q, t = out[-1].q[-1], float(out[-1].t[-1])
            # The subproblem before ends near, not at, this one's configuration after its self-motion (the
            # feedback lags the reconfiguration): the reference starts where it ended and returns to this path
            # smoothly, instead of the feedback turning the joint path at once.
            grid = problem.grid
            back = 1.0 - smoothstep(np.clip((grid - grid[0]) / RETURN, 0.0, 1.0))
            reference = reference + back[:, None] * (q - reference[0])
            # Where the subproblem before now ends, standing still must be possible with this one's force.
            tau = kin.holding_torques(q, problem.force[0])
            if (
                checker.holding_torque(tau, problem.torque_limit[0], int(problem.segment[0]), float(problem.grid[0]))
                is not None
            ):
                return None
            edges = _follow(problem, kin, checker, q, t, 0, reference)
            start = PlannedPath(path.s[:1], q[None, :], np.array([t]), np.ones(1, dtype=bool))
            followed = None if isinstance(edges, Rejection) else _joined(start, 0, edges)
        if followed is None:
            return None
        out.append(followed)
    return out


def _smoothed(problem: Problem, reference: np.ndarray) -> np.ndarray:
    """The reference smoothed along s by a Gaussian of SMOOTHING [m]."""
    if SMOOTHING <= 0.0 or len(reference) < 3:
        return reference
    spacing = float(np.mean(np.diff(problem.grid)))
    return gaussian_filter1d(reference, SMOOTHING / spacing, axis=0, mode="nearest")


def _follow(
    problem: Problem,
    kin: Kinematics,
    checker: SampleChecker,
    q: np.ndarray,
    t: float,
    leaf: int,
    reference: np.ndarray,
    speed: float = 1.0,
    last_leaf: int | None = None,
) -> list[Edge] | Rejection:
    """Forward edges from q at time t [s] (at rest on `leaf`) to the last leaf (or to `last_leaf`), following
    `reference`; the rejection where one is rejected or the joint path turns too sharply."""
    # The filter starts from the reference's own rate (unless the reference jumps there): starting from zero,
    # the null-space part would build up over the first steps and the joint path turn there.
    g0 = int(problem.leaf_index[leaf])
    w = reference_rate(problem, reference, g0, g0 + 1)
    edges: list[Edge] = []
    for k in range(leaf, problem.n_leaves - 1 if last_leaf is None else last_leaf):
        steering = Steering(w, w, speed, reference=reference, gain=GAIN, null_space_ratio=math.inf)
        edge = first_order_edge(problem, kin, checker, q, t, k, 1, steering)
        if not isinstance(edge, Edge):
            return edge
        edges.append(edge)
        q, t, w = edge.end, float(edge.t[-1]), edge.w_end
    chain = np.concatenate([edges[0].q] + [e.q[1:] for e in edges[1:]])
    turn, k = _largest_turn(chain)
    if turn > MAX_TURN:
        s_turn = float(np.concatenate([edges[0].s] + [e.s[1:] for e in edges[1:]])[k])
        g = int(np.clip(np.searchsorted(problem.grid, s_turn - 1e-12), 0, len(problem.segment) - 1))
        return Rejection("sharp turn", "", int(problem.segment[g]), s_turn)
    return edges
