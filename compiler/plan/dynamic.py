"""The motion-force planner: an RRT-like tree in the task-constrained state-time space (section 4).

Vertices are (q, q-dot, t) on the leaves, with s-dot and q' = dq/ds. An extension picks a leaf (biased to the
frontier), the vertex on it nearest to a random configuration, a constant s-ddot in [-c_max, c_max] and a
null-space input a, and integrates the second-order scheme (`second_order`) until the subtrajectory lands on the
next or the previous leaf; any violation of a limit, a singularity or a collision discards it. The first edge
starts from rest; an edge into the last leaf chooses the s-ddot that brings s-dot to zero exactly there, so the
task ends at rest (method.md). With moving obstacles a vertex at rest may also wait. A vertex at rest may
reconfigure the arm in the null space, on a leaf where going on has failed often enough to need it.

Among static obstacles the time law re-times the found path anyway, so its stops are shortcut (`shortcut`): the
result's `path` is the branch with as many stops as possible replaced by one smooth forward motion, and
`state_time` the branch itself with the planner's own timing.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace

import numpy as np

from tcmpc.model.kinematics import Kinematics

from .checks import Rejection, SampleChecker
from .motion import Edge, loop_closure, self_motion_edge, wait_edge
from .problem import Problem
from .result import PlannedPath, PlanResult, PlanStatus
from .second_order import DynamicState, rest_velocity, second_order_edge, timed_self_motion
from .shortcut import shortcut
from .tcmp import Frontier, Goals, Progress, choose_leaf, failure, joint_weights, preflight
from .tree import Tree, Vertex

#: How s-ddot is drawn when the motion may go on past the next leaf: uniformly in [-c_max, c_max], to reach a random
#: speed at the next leaf, to brake to rest at the end of the subproblem, or to brake to rest at the next leaf
#: (where the arm may then reconfigure in the null space or wait).
SDDOT_CHOICES = {"uniform": 0.4, "target speed": 0.33, "brake to end": 0.2, "brake to next": 0.07}
#: At a leaf next to an end of the subproblem, the motion must land there at rest or turn back before it:
#: probability of the exact braking value (else a stronger deceleration, which turns the motion around).
BRAKE_AT_END = 0.7
#: From rest: probability of starting forwards (else backwards, where there is a leaf behind).
FORWARD_FROM_REST = 0.85
#: From a vertex a forward edge braked to rest on, probability of going on with the same q' (no corner there).
KEEP_DIRECTION = 0.7
#: Probability that a vertex at rest waits (moving obstacles only), and for how long [s].
WAIT_PROBABILITY = 0.25
WAIT_DURATION = (0.05, 1.0)
#: Probability that a vertex at rest reconfigures the arm in the null space, and the length of that motion [rad].
#: Self-motions are tried on a leaf only once this many extensions from it have been rejected: each one is a stop
#: the time law pays for, so the tree reconfigures only where going on is hard.
SELF_MOTION_PROBABILITY = 0.2
SELF_MOTION_AFTER = 30
SELF_MOTION_LENGTH = (0.05, 0.8)


def _braking(sdot: float, distance: float) -> float:
    """The constant s-ddot that brings s-dot to zero after `distance` [m] (signed like the motion)."""
    return -sdot * abs(sdot) / (2.0 * distance)


def choose_sddot(problem: Problem, vertex: Vertex, rng: np.random.Generator) -> float | None:
    """s-ddot for an extension from `vertex`, or None when no admissible value exists.

    Motions that turn back along the path (backwards from rest, or a deceleration that reverses the motion) are
    drawn only when obstacles move: among static obstacles they come back where the tree has been, and every
    reversal is a stop.
    """
    c = problem.options.sddot_max
    n = problem.n_leaves
    leaf, sdot = vertex.leaf, vertex.sdot
    leaves = problem.leaves
    reversals = problem.scene.moving
    if sdot == 0.0:
        forward = leaf == 0 or (leaf < n - 1 and (not reversals or rng.random() < FORWARD_FROM_REST))
        return float(rng.uniform(0.05 * c, c)) * (1.0 if forward else -1.0)
    sign = 1 if sdot > 0 else -1
    ahead = leaf + sign
    spacing = abs(leaves[ahead] - leaves[leaf])
    if ahead in (0, n - 1):
        # The next leaf ends the subproblem: land there at rest, or decelerate harder and turn back before it.
        brake = _braking(sdot, spacing)
        if abs(brake) > c:
            return None
        if not reversals or rng.random() < BRAKE_AT_END:
            return brake
        return float(rng.uniform(-c, brake)) if sign > 0 else float(rng.uniform(brake, c))
    if not reversals:
        # At most braking to rest at the next leaf.
        lowest = max(-c, _braking(sdot, spacing)) if sign > 0 else -c
        highest = c if sign > 0 else min(c, _braking(sdot, spacing))
        value = _draw(problem, vertex, rng, c, sign, spacing)
        return float(np.clip(value, lowest, highest)) if value is not None else None
    return _draw(problem, vertex, rng, c, sign, spacing)


def _draw(
    problem: Problem, vertex: Vertex, rng: np.random.Generator, c: float, sign: int, spacing: float
) -> float | None:
    """One of the SDDOT_CHOICES for a vertex in motion that is not next to an end of the subproblem."""
    leaf, sdot = vertex.leaf, vertex.sdot
    leaves = problem.leaves
    kinds = list(SDDOT_CHOICES)
    kind = kinds[int(rng.choice(len(kinds), p=np.array(list(SDDOT_CHOICES.values()))))]
    if kind == "brake to end":
        brake = _braking(sdot, abs((leaves[-1] if sign > 0 else leaves[0]) - leaves[leaf]))
        if abs(brake) <= c:
            return brake
    elif kind == "brake to next":
        brake = _braking(sdot, spacing)
        if abs(brake) <= c:
            return brake
    elif kind == "target speed":
        top = float(np.sqrt(sdot * sdot + 2 * c * spacing))
        target = float(rng.uniform(0.0, top))
        return float(np.clip((target * target - sdot * sdot) / (2 * spacing) * sign, -c, c))
    return float(rng.uniform(-c, c))


def _null_input(problem: Problem, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A null-space input pointing towards a random configuration (the cap in the scheme bounds its effect)."""
    target = rng.uniform(problem.robot.limits.lower, problem.robot.limits.upper)
    direction = target - q
    return direction / max(np.linalg.norm(direction), 1e-12) * float(rng.uniform(0.0, 50.0))


def _dynamic_path(edges: list[Edge], t_start: float) -> PlannedPath:
    """The dense state-time path of a branch: samples of every edge, each vertex once."""
    keys = ("sdot", "sddot", "qd", "qdd", "tau")
    s = [edges[0].s[:1]]
    q = [edges[0].q[:1]]
    t = [edges[0].t[:1]]
    extra = {k: [edges[0].extra[k][:1]] for k in keys}
    for edge in edges:
        s.append(edge.s[1:])
        q.append(edge.q[1:])
        t.append(edge.t[1:])
        for k in keys:
            extra[k].append(edge.extra[k][1:])
    sdot = np.concatenate(extra["sdot"])
    qd = np.concatenate(extra["qd"])
    # At rest: the tip stands still and so do the joints (a self-motion at rest keeps s-dot = 0 but moves them).
    rest = (sdot == 0.0) & np.all(qd == 0.0, axis=1)
    # ... except where an edge goes on the way the one before it came (q' continuous there): the planner's own
    # timing stops there, the path need not.
    junction = 0
    for edge in edges:
        if edge.extra.get("continues"):
            rest[junction] = False
        junction += len(edge.s) - 1
    rest[0] = rest[-1] = True
    t_all = np.concatenate(t)
    return PlannedPath(
        np.concatenate(s),
        np.concatenate(q),
        t_all - t_all[0] + t_start,
        rest,
        sdot=sdot,
        sddot=np.concatenate(extra["sddot"]),
        qd=qd,
        qdd=np.concatenate(extra["qdd"]),
        tau=np.concatenate(extra["tau"]),
    )


def merge_self_motions(problem: Problem, kin: Kinematics, checker: SampleChecker, edges: list[Edge]) -> list[Edge]:
    """Replace each run of consecutive self-motions at rest on one leaf by one (a closure from the run's first
    configuration to its last), where that passes the checks: each self-motion is a stop, one is enough."""
    out: list[Edge] = []
    shift = 0.0  # the edges after a merged run start earlier (or later) by this much [s]
    k = 0
    while k < len(edges):
        j = k
        while (
            j + 1 < len(edges)
            and edges[j + 1].kind == "self"
            and edges[k].kind == "self"
            and edges[j + 1].leaf_from == edges[k].leaf_from
        ):
            j += 1
        if j > k:
            closure = loop_closure(problem, kin, checker, edges[k].q[0], edges[j].q[-1], edges[k].leaf_from)
            if isinstance(closure, Edge) and len(closure.q) > 2:
                closure.t = np.full(len(closure.q), edges[k].t[0] + shift)
                timed = timed_self_motion(problem, kin, checker, closure)
                if isinstance(timed, Edge):
                    out.append(timed)
                    shift = float(timed.t[-1] - edges[j].t[-1])
                    k = j + 1
                    continue
        out.append(edges[k] if shift == 0.0 else replace(edges[k], t=edges[k].t + shift))
        k += 1
    return out


def _wait_as_dynamic(edge: Edge, kin: Kinematics, problem: Problem) -> Edge:
    """Give a wait edge the state-time samples of standing still (q-dot = q-ddot = 0, holding torque)."""
    g = int(problem.leaf_index[edge.leaf_from])
    tau = kin.holding_torques(edge.q[0], problem.force[g])
    m = len(edge.s)
    zeros = np.zeros((m, kin.nq))
    edge.extra = {
        "sdot": np.zeros(m),
        "sddot": np.zeros(m),
        "qd": zeros,
        "qdd": zeros,
        "tau": np.tile(tau, (m, 1)),
        "q_prime": np.zeros((m, kin.nq)),
        "reversal": False,
    }
    return edge


def plan_dynamic(  # noqa: C901, PLR0915 -- to be split up
    problem: Problem, rng: np.random.Generator, *, seed: int = 0, progress: Progress | None = None
) -> PlanResult:
    """Grow the state-time tree from (q_start, 0, t_start) until a vertex at rest on the last leaf."""
    started = time.perf_counter()
    options = problem.options
    kin = Kinematics(problem.robot)
    checker = SampleChecker(problem)
    early = preflight(problem, kin, checker, rng, "dynamic", seed, started)
    if early is not None:
        return early
    n = problem.n_leaves
    nq = problem.robot.nq
    root = Vertex(problem.q_start.copy(), 0, problem.t_start, -1, None, np.zeros(nq), None, 0.0)
    tree = Tree(root, n, joint_weights(problem))
    rejections: Counter = Counter()
    moving = problem.scene.moving
    lower, upper = problem.robot.limits.lower, problem.robot.limits.upper
    goals = Goals()
    frontier = Frontier()
    stalled = np.zeros(n, dtype=int)  # rejected extensions from each leaf

    def reject(leaf: int, key: tuple, rejection: Rejection | None = None) -> None:
        """Count a rejected extension from `leaf`: by cause, by leaf, and at the frontier when it has a Rejection."""
        rejections[key] += 1
        stalled[leaf] += 1
        if rejection is not None:
            frontier.record(tree, leaf, rejection)

    for tried in range(1, options.max_iterations + 1):
        if goals.done(tried) or (goals.paths and time.perf_counter() - started > options.time_limit):
            break
        if time.perf_counter() - started > options.time_limit:
            return failure(problem, PlanStatus.TIMEOUT, tree, tried - 1, started, rejections, seed, "dynamic", frontier)
        leaf = choose_leaf(tree, rng)
        parent = tree.nearest(leaf, rng.uniform(lower, upper))
        vertex = tree.vertices[parent]
        g = int(problem.leaf_index[leaf])
        if vertex.sdot == 0.0 and moving and rng.random() < WAIT_PROBABILITY:
            result = wait_edge(problem, checker, vertex.q, vertex.t, leaf, float(rng.uniform(*WAIT_DURATION)))
            if isinstance(result, Rejection):
                reject(leaf, result.key, result)
                continue
            result = _wait_as_dynamic(result, kin, problem)
            tree.add(
                Vertex(vertex.q.copy(), leaf, float(result.t[-1]), parent, result, np.zeros(nq), vertex.q_prime, 0.0)
            )
            continue
        if vertex.sdot == 0.0 and stalled[leaf] >= SELF_MOTION_AFTER and rng.random() < SELF_MOTION_PROBABILITY:
            direction = _null_input(problem, vertex.q, rng)
            geometric = self_motion_edge(
                problem, kin, checker, vertex.q, vertex.t, leaf, direction, float(rng.uniform(*SELF_MOTION_LENGTH))
            )
            if not isinstance(geometric, Rejection):
                geometric = timed_self_motion(problem, kin, checker, geometric)
            if isinstance(geometric, Rejection):
                reject(leaf, geometric.key, geometric)
                continue
            tree.add(
                Vertex(geometric.end.copy(), leaf, float(geometric.t[-1]), parent, geometric, np.zeros(nq), None, 0.0)
            )
            continue
        sddot = choose_sddot(problem, vertex, rng)
        if sddot is None or (sddot == 0.0 and vertex.sdot == 0.0):
            rejection = Rejection("cannot brake", "", int(problem.segment[g]), float(problem.leaves[leaf]))
            reject(leaf, rejection.key, rejection)
            continue
        q_prime = vertex.q_prime
        continues = False
        if vertex.sdot == 0.0 or q_prime is None:
            came_forward = (
                vertex.edge is not None
                and vertex.edge.kind == "dynamic"
                and vertex.edge.leaf_to > vertex.edge.leaf_from
                and not vertex.edge.extra["reversal"]
            )
            if came_forward and q_prime is not None and sddot > 0 and rng.random() < KEEP_DIRECTION:
                # Go on the way the braking edge came: the joint path stays smooth (C1) through this rest, so the
                # time law need not stop here.
                continues = True
            else:
                # At rest q' is free (q-dot = 0 whatever it is): start along the task, random null-space part.
                w = _null_input(problem, vertex.q, rng) * 0.02
                q_prime = rest_velocity(kin, vertex.q, problem.dy[g], w)
        start = DynamicState(vertex.q, q_prime, float(problem.leaves[leaf]), vertex.sdot, vertex.t)
        result = second_order_edge(
            problem,
            kin,
            checker,
            start,
            leaf,
            sddot,
            _null_input(problem, vertex.q, rng),
            _null_input(problem, vertex.q, rng),
        )
        if isinstance(result, Rejection):
            reject(leaf, result.key, result)
            continue
        result.extra["continues"] = continues
        end_sdot = float(result.extra["sdot"][-1])
        if result.leaf_to in (0, n - 1) and end_sdot != 0.0:
            # Past the first or the last leaf there is no path: an edge may only land there at rest.
            reject(leaf, ("not at rest at an end", "", int(problem.segment[problem.leaf_index[result.leaf_to]])))
            continue
        index = tree.add(
            Vertex(
                result.end.copy(),
                result.leaf_to,
                float(result.t[-1]),
                parent,
                result,
                np.zeros(nq),
                result.extra["q_prime"][-1].copy(),
                end_sdot,
            )
        )
        if progress is not None and tried % 50 == 0:
            progress(tree.leaves_reached[-1], n, len(tree), time.perf_counter() - started)
        if result.leaf_to == n - 1:
            edges = [v.edge for v in tree.branch(index)[1:]]
            if not moving:  # with moving obstacles the timing of each self-motion matters
                edges = merge_self_motions(problem, kin, checker, edges)
            goals.add(_dynamic_path(edges, problem.t_start), tried)
    if goals.paths:
        best = goals.best()
        path, message = best, f"exact solution (best of {len(goals.paths)})"
        if not moving:
            # Among static obstacles the time law re-times the path anyway: every stop a forward motion can replace
            # is time the robot need not spend braking and starting again.
            path = shortcut(problem, kin, checker, best)
            if path is not best:
                message += (
                    f"; {int(best.rest.sum() - path.rest.sum())} of its stops replaced by a first-order forward motion"
                )
        return PlanResult(
            PlanStatus.EXACT,
            "dynamic",
            seed,
            path,
            len(tree),
            tried,
            n,
            n - 1,
            time.perf_counter() - started,
            rejections,
            message,
            state_time=best,
        )
    return failure(
        problem, PlanStatus.EXHAUSTED, tree, options.max_iterations, started, rejections, seed, "dynamic", frontier
    )
