"""T*_smooth: the reference minimum time of one joint path between two rests under every limit, by direct
transcription in time.

Not the build law on a finer grid: the law here is a function of time. N uniform intervals of free duration h
(T = N h); at the N+1 nodes the states lambda, lambda-dot, lambda-ddot; on each interval a constant lambda-jerk
u_k, integrated exactly (a triple integrator):

    lambda_k+1 = lambda_k + h lambda-dot_k + h^2/2 lambda-ddot_k + h^3/6 u_k, and so on for lambda-dot, lambda-ddot.

The path functions q'(lambda), q''(lambda), q'''(lambda) and the path dynamics A, B, C (`coefficients`, on a
fine grid of DYNAMICS_POINTS points, every joint) are CasADi B-spline interpolants in lambda; the limits linear
interpolants. The limits are those the benchmark measures the law against (`checked_dynamics`): velocity and
torque less the task's margins; the acceleration, jerk and torque-rate limits themselves (the time law also keeps
its margins on these, and a reserve on the velocity limits: a yardstick of the law is measured against the limits,
not against the law's own reserves); the tool speed bounds and the people's separation (in xmax). At every node:
joint velocity and tool speed (lambda-dot^2 <= xmax), torque A lambda-ddot + B lambda-dot^2 + C, acceleration
q' lambda-ddot + q'' lambda-dot^2; at both ends of every interval (where its jerk applies): jerk
q' u + 3 q'' lambda-dot lambda-ddot + q''' lambda-dot^3 and torque rate A' lambda-dot lambda-ddot + A u +
B' lambda-dot^3 + 2 B lambda-dot lambda-ddot + C' lambda-dot (' = d/d lambda, the interpolants' own derivatives).
Rest at both ends (lambda-dot = lambda-ddot = 0, so the torques leave and reach the holding torques C).

Solved by IPOPT to TOLERANCE (1e-9, also on the constraint violation, the limits scaled to 1). IPOPT finds a local
minimum near its start, so the start matters: given the time law's own motion of the piece (`law_start`: its
samples projected back onto the joint path), IPOPT starts from a motion that already holds the limits and
improves on it (up to the constant-jerk discretisation); toppra's law (through a moving average, stretched to the
acceleration limits) is the start without it, or when IPOPT fails from it. N starts at one interval per
FIRST_STEP (20 ms) of toppra's duration, at least MIN_GRID (100), and is doubled from the last solution (at most
GRIDS_SOLVED grids, up to MAX_GRID intervals) until T changes by less than CONVERGED (0.1 %); where a refined
grid's solve ends slower than that (IPOPT in a worse local minimum) it is solved again from the law's start and
the faster kept. `SmoothReference.converged` says whether T settled. The limits hold at the nodes; between them
the law is the exact constant-jerk motion. Slow: it is the yardstick of the benchmark and of
`tcmpc build --reference`, not part of a build's law.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from tcmpc.errors import TcmpcError
from tcmpc.model.split import Subproblem
from tcmpc.model.workcell import Workcell
from tcmpc.plan.driver import TaskPlan
from tcmpc.trajectory import TrajectoryPart

from .coefficients import PathDynamics, path_dynamics, segments_of
from .geometric import JointPath, split_pieces
from .law import TimedTask, piece_label
from .piece import PreparedPiece, prepare_piece
from .reference import TimeOptimal
from .sampling import node_times, sample_at
from .separation import separation_xmax
from .speed import speed_xmax

#: The first grid has intervals of about FIRST_STEP [s] along the warm start (at least MIN_GRID of them); N is
#: doubled up to MAX_GRID until two consecutive grids agree on T within CONVERGED.
FIRST_STEP = 0.02
MIN_GRID, MAX_GRID = 100, 1600
#: At most this many grids are solved (the first and its refinements).
GRIDS_SOLVED = 3
CONVERGED = 1e-3
#: IPOPT's tolerance (and constraint violation tolerance, on limits scaled to 1).
TOLERANCE = 1e-9
#: Points of the fine grid in lambda on which the path functions and dynamics are tabulated (at least two per
#: interval between the joint path's own samples, where q''' jumps).
DYNAMICS_POINTS = 801
#: When the law's samples are projected back onto the joint path, each lies within this many points of the table
#: (at least 4001 points over the path) after the one before.
PROJECTION_WINDOW = 400
#: Bounds at or beyond this count as none [in the limit's unit].
_NO_BOUND = 1e8


class ReferenceFailed(TcmpcError):
    """IPOPT found no minimum-time law for the transcription (the yardstick has no value on this piece)."""

    def __init__(self, message: str, *, status: str) -> None:
        self.status = status
        super().__init__(message)


@dataclass(frozen=True)
class SmoothReference:
    """T*_smooth of one piece [s], on the finest grid `grid` (intervals), with T on every grid tried (`history`:
    (N, T [s])), IPOPT's last status, its iterations, the CPU time of all solves [s] and the law at the nodes."""

    duration: float
    grid: int
    history: tuple[tuple[int, float], ...]
    status: str
    iterations: int
    cpu_time: float
    law: NodeLaw

    @property
    def converged(self) -> bool:
        """Whether the last two grids agree on T within CONVERGED."""
        if len(self.history) < 2:
            return False
        (_, before), (_, last) = self.history[-2:]
        return abs(last - before) <= CONVERGED * last


@dataclass(frozen=True)
class NodeLaw:
    """A law on N uniform intervals: lambda [rad], lambda-dot [rad/s], lambda-ddot [rad/s^2] at the nodes, shape
    (N+1,), lambda-jerk on each interval [rad/s^3], shape (N,), and the interval h [s]."""

    lam: np.ndarray
    lamd: np.ndarray
    lamdd: np.ndarray
    jerk: np.ndarray
    h: float

    @property
    def n(self) -> int:
        return len(self.jerk)

    def resampled(self, n: int) -> NodeLaw:
        """The same law on n intervals (states interpolated in time, jerks from their differences)."""
        t_old = np.arange(self.n + 1) * self.h
        h = self.h * self.n / n
        t = np.arange(n + 1) * h
        lamdd = np.interp(t, t_old, self.lamdd)
        return NodeLaw(np.interp(t, t_old, self.lam), np.interp(t, t_old, self.lamd), lamdd, np.diff(lamdd) / h, h)


def _tables(dynamics: PathDynamics, q3: np.ndarray) -> tuple[ca.Function, ca.Function, ca.Function, dict]:
    """The smooth path functions [q', q'', q''', A, B, C] stacked in one B-spline interpolant of lambda, its
    derivative, and the limits in one linear interpolant; the column ranges of each quantity."""
    lam = dynamics.lam
    assert dynamics.q_second is not None
    nq, nv = dynamics.q_prime.shape[1], dynamics.A.shape[1]
    smooth = np.hstack([dynamics.q_prime, dynamics.q_second, q3, dynamics.A, dynamics.B, dynamics.C])
    inf_q, inf_v = np.full((len(lam), nq), np.inf), np.full((len(lam), nv), np.inf)
    acceleration = inf_q if dynamics.acceleration_max is None else dynamics.acceleration_max
    jerk = inf_q if dynamics.jerk_max is None else dynamics.jerk_max
    rate = inf_v if dynamics.torque_rate_max is None else dynamics.torque_rate_max
    limits = np.hstack([dynamics.tau_max, dynamics.xmax[:, None], acceleration, jerk, rate])
    limits = np.minimum(limits, _NO_BOUND)
    # CasADi takes the values with the output index running fastest.
    f = ca.interpolant("path", "bspline", [lam], smooth.ravel(order="C"))
    g = ca.interpolant("limits", "linear", [lam], limits.ravel(order="C"))
    s = ca.MX.sym("lam")
    df = ca.Function("dpath", [s], [ca.jacobian(f(s), s)])
    columns = {
        "q1": slice(0, nq),
        "q2": slice(nq, 2 * nq),
        "q3": slice(2 * nq, 3 * nq),
        "A": slice(3 * nq, 3 * nq + nv),
        "B": slice(3 * nq + nv, 3 * nq + 2 * nv),
        "C": slice(3 * nq + 2 * nv, 3 * nq + 3 * nv),
        "tau": slice(0, nv),
        "xmax": slice(nv, nv + 1),
        "acc": slice(nv + 1, nv + 1 + nq),
        "jerk": slice(nv + 1 + nq, nv + 1 + 2 * nq),
        "rate": slice(nv + 1 + 2 * nq, nv + 1 + 2 * nq + nv),
    }
    return f, df, g, columns


def _bounded(dynamics: PathDynamics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which joints have an acceleration, jerk and torque-rate limit anywhere on the piece."""

    def some(values: np.ndarray | None, width: int) -> np.ndarray:
        if values is None:
            return np.zeros(width, dtype=bool)
        return np.asarray(np.any(values < _NO_BOUND, axis=0))

    nq, nv = dynamics.q_prime.shape[1], dynamics.A.shape[1]
    return some(dynamics.acceleration_max, nq), some(dynamics.jerk_max, nq), some(dynamics.torque_rate_max, nv)


def _solve(dynamics: PathDynamics, q3: np.ndarray, warm: NodeLaw) -> tuple[NodeLaw, str, int]:
    """The minimum-time law on warm.n intervals, from `warm`."""
    n, length = warm.n, float(dynamics.lam[-1])
    f, df, g, col = _tables(dynamics, q3)
    acc_on, jerk_on, rate_on = _bounded(dynamics)
    # Scaled variables: lambda in path lengths, time in the warm start's duration.
    t0 = warm.h * n
    scale = np.array([length, length / t0, length / t0**2, length / t0**3])
    opti = ca.Opti()
    lam_h, v_h, a_h = opti.variable(1, n + 1), opti.variable(1, n + 1), opti.variable(1, n + 1)
    u_h, h_h = opti.variable(1, n), opti.variable()
    lam, ld, ldd, u = lam_h * scale[0], v_h * scale[1], a_h * scale[2], u_h * scale[3]
    h = h_h * t0 / n
    # Exact integration of a constant jerk over each interval, in scaled units.
    hs = h_h / n
    opti.subject_to(lam_h[1:] == lam_h[:-1] + hs * v_h[:-1] + hs**2 / 2 * a_h[:-1] + hs**3 / 6 * u_h)
    opti.subject_to(v_h[1:] == v_h[:-1] + hs * a_h[:-1] + hs**2 / 2 * u_h)
    opti.subject_to(a_h[1:] == a_h[:-1] + hs * u_h)
    opti.subject_to(ca.vertcat(lam_h[0], v_h[0], a_h[0], v_h[n], a_h[n]) == 0)
    opti.subject_to(lam_h[n] == 1)
    opti.subject_to(opti.bounded(0, lam_h, 1))
    opti.subject_to(v_h >= 0)
    opti.subject_to(h_h >= 1e-3)
    lam_c = ca.fmin(ca.fmax(lam, 0), length)  # IPOPT may step outside the tables between iterations
    path = f.map(n + 1)(lam_c)
    dpath = df.map(n + 1)(lam_c)
    lim = g.map(n + 1)(lam_c)

    def rows(table, key):
        return table[col[key], :]

    def rep(row, key):
        return ca.repmat(row, col[key].stop - col[key].start, 1)

    tau = rows(path, "A") * rep(ldd, "A") + rows(path, "B") * rep(ld**2, "B") + rows(path, "C")
    opti.subject_to(opti.bounded(-1, tau / rows(lim, "tau"), 1))
    opti.subject_to(ld**2 / rows(lim, "xmax") <= 1)
    qdd = rows(path, "q1") * rep(ldd, "q1") + rows(path, "q2") * rep(ld**2, "q2")
    if acc_on.any():
        opti.subject_to(
            opti.bounded(-1, qdd[np.flatnonzero(acc_on), :] / rows(lim, "acc")[np.flatnonzero(acc_on), :], 1)
        )
    for ends, uu in ((slice(0, n), u), (slice(1, n + 1), u)):
        p, dp, lm = path[:, ends], dpath[:, ends], lim[:, ends]
        x1, x2 = ld[:, ends], ldd[:, ends]

        def r(table, key, p=p, dp=dp, lm=lm):
            return {"p": p, "dp": dp, "lm": lm}[table][col[key], :]

        if jerk_on.any():
            k = np.flatnonzero(jerk_on)
            jerk = (
                r("p", "q1") * rep(uu, "q1") + 3 * r("p", "q2") * rep(x1 * x2, "q2") + r("p", "q3") * rep(x1**3, "q3")
            )
            opti.subject_to(opti.bounded(-1, jerk[k, :] / r("lm", "jerk")[k, :], 1))
        if rate_on.any():
            k = np.flatnonzero(rate_on)
            rate = (
                r("dp", "A") * rep(x1 * x2, "A")
                + r("p", "A") * rep(uu, "A")
                + r("dp", "B") * rep(x1**3, "B")
                + 2 * r("p", "B") * rep(x1 * x2, "B")
                + r("dp", "C") * rep(x1, "C")
            )
            opti.subject_to(opti.bounded(-1, rate[k, :] / r("lm", "rate")[k, :], 1))
    opti.minimize(h_h)
    opti.set_initial(lam_h, warm.lam / scale[0])
    opti.set_initial(v_h, warm.lamd / scale[1])
    opti.set_initial(a_h, warm.lamdd / scale[2])
    opti.set_initial(u_h, warm.jerk / scale[3])
    opti.set_initial(h_h, 1.0)
    opti.solver(
        "ipopt",
        {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"},
        {"tol": TOLERANCE, "constr_viol_tol": TOLERANCE, "mu_strategy": "adaptive", "max_iter": 3000},
    )
    try:
        solution = opti.solve()
        stats = solution.stats()
        value = solution.value
    except RuntimeError:
        stats = opti.stats()
        value = opti.debug.value
    status = str(stats.get("return_status", "unknown"))
    law = NodeLaw(
        np.asarray(value(lam)).ravel(),
        np.asarray(value(ld)).ravel(),
        np.asarray(value(ldd)).ravel(),
        np.asarray(value(u)).ravel(),
        float(value(h)),
    )
    return law, status, int(stats.get("iter_count", -1))


def warm_start(dynamics: PathDynamics, reference: TimeOptimal, n: int) -> NodeLaw:
    """toppra's law through a moving average of a tenth of its duration, stretched in time until its accelerations
    are within their limits, on n uniform intervals."""
    lam, x = dynamics.lam, reference.x
    total = float(node_times(lam, x)[-1])
    width = 0.1 * total
    times = np.linspace(0.0, total + width, n + 1)
    _, value, rate, acceleration = sample_at(lam, x, times, width)
    stretch = 1.0
    if dynamics.acceleration_max is not None and dynamics.q_second is not None:
        q1 = np.array([np.interp(value, lam, c) for c in dynamics.q_prime.T]).T
        q2 = np.array([np.interp(value, lam, c) for c in dynamics.q_second.T]).T
        limit = np.array([np.interp(value, lam, c) for c in dynamics.acceleration_max.T]).T
        qdd = q1 * acceleration[:, None] + q2 * (rate**2)[:, None]
        stretch = max(1.0, float(np.sqrt(np.max(np.abs(qdd) / limit))))
    h = (total + width) * stretch / n
    rate, acceleration = rate / stretch, acceleration / stretch**2
    acceleration[0] = acceleration[-1] = 0.0
    rate[0] = rate[-1] = 0.0
    return NodeLaw(value, rate, acceleration, np.diff(acceleration) / h, h)


def law_start(joint_path: JointPath, part: TrajectoryPart, active: np.ndarray) -> NodeLaw:
    """The time law's motion of `joint_path` read back from its samples `part` (active joints `active`): each
    sample's q projected onto the path (the nearest lambda at or after the previous sample's), lambda-dot and
    lambda-ddot by least squares from q-dot = q' lambda-dot and q-ddot = q' lambda-ddot + q'' lambda-dot^2; one
    interval per sample."""
    q, qd, qdd = part.q[:, active], part.qd[:, active], part.qdd[:, active]
    length = joint_path.length
    table = np.linspace(0.0, length, max(4001, 20 * len(joint_path.lam)))
    q_table = joint_path.q(table)
    lam = np.empty(len(q))
    k = 0
    for i, qi in enumerate(q):
        # The law moves forward along the path, by less than PROJECTION_WINDOW table points per sample.
        window = slice(k, min(k + PROJECTION_WINDOW, len(table)))
        k += int(np.argmin(np.sum((q_table[window] - qi) ** 2, axis=1)))
        lam[i] = table[k]
    for _ in range(3):  # Newton on q'(lambda) . (q(lambda) - q) = 0 from the table's nearest point
        q0, q1, q2 = (joint_path.q(lam, d) for d in (0, 1, 2))
        residual = np.sum(q1 * (q0 - q), axis=1)
        slope = np.sum(q2 * (q0 - q), axis=1) + np.sum(q1 * q1, axis=1)
        lam = np.maximum.accumulate(np.clip(lam - residual / slope, 0.0, length))
    lam[0], lam[-1] = 0.0, length
    q1, q2 = joint_path.q(lam, 1), joint_path.q(lam, 2)
    norm = np.sum(q1 * q1, axis=1)
    lamd = np.maximum(np.sum(q1 * qd, axis=1) / norm, 0.0)
    lamdd = np.sum(q1 * (qdd - q2 * (lamd**2)[:, None]), axis=1) / norm
    lamd[[0, -1]] = 0.0
    lamdd[[0, -1]] = 0.0
    h = float(part.t[-1] - part.t[0]) / (len(lam) - 1)
    return NodeLaw(lam, lamd, lamdd, np.diff(lamdd) / h, h)


def _succeeded(status: str) -> bool:
    return status.startswith("Solve_Succeeded") or status == "Solved_To_Acceptable_Level"


def _improved(law: NodeLaw, status: str, before: float) -> bool:
    """Whether a refined grid's solve succeeded without getting slower than the coarser grid's T `before` [s] by
    more than CONVERGED (a finer grid checks the limits at more nodes, which may cost that much)."""
    return _succeeded(status) and law.h * law.n <= before * (1.0 + CONVERGED)


def smooth_reference(
    dynamics: PathDynamics, q3: np.ndarray, reference: TimeOptimal, start: NodeLaw | None = None
) -> SmoothReference:
    """T*_smooth of one piece: `dynamics` on a fine grid (with q_second and the rate limits), q3 = q'''(lambda) at
    its grid points (shape (N+1, active joints)), toppra's law on that grid and, if given, the time law's motion
    `start` (on any number of intervals) to start from.

    Raises:
        ReferenceFailed: IPOPT does not converge on the first grid (from either start).
    """
    started = time.process_time()
    first = int(np.clip(np.ceil(node_times(dynamics.lam, reference.x)[-1] / FIRST_STEP), MIN_GRID, MAX_GRID))
    history: list[tuple[int, float]] = []
    status, iterations = "not run", 0
    grids = [first]
    while 2 * grids[-1] <= MAX_GRID and len(grids) < GRIDS_SOLVED:
        grids.append(2 * grids[-1])
    law = start.resampled(first) if start is not None else warm_start(dynamics, reference, first)
    for n in grids:
        solved, status, iterations = _solve(dynamics, q3, law if law.n == n else law.resampled(n))
        if not history and not _succeeded(status) and start is not None:
            solved, status, iterations = _solve(dynamics, q3, warm_start(dynamics, reference, n))
        if history and start is not None and not _improved(solved, status, history[-1][1]):
            # From the coarser grid's law IPOPT can end in a slower local minimum (or fail); the time law's own
            # motion holds the limits at every node of any grid, so a second start from it keeps the better.
            again, again_status, again_iterations = _solve(dynamics, q3, start.resampled(n))
            if _succeeded(again_status) and (not _succeeded(status) or again.h < solved.h):
                solved, status, iterations = again, again_status, again_iterations
        if not _succeeded(status):
            if not history:
                raise ReferenceFailed(f"IPOPT found no minimum-time law ({status})", status=status)
            break
        law = solved
        history.append((n, law.h * n))
        if len(history) >= 2 and abs(history[-1][1] - history[-2][1]) <= CONVERGED * history[-1][1]:
            break
    cpu = time.process_time() - started
    return SmoothReference(history[-1][1], history[-1][0], tuple(history), status, iterations, cpu, law)


def checked_dynamics(cell: Workcell, sub: Subproblem, joint_path: JointPath, lam: np.ndarray) -> PathDynamics:
    """The path dynamics of a joint path at `lam` [rad] under the limits a law is measured against: velocity [rad/s]
    and torque [Nm] less the task's margins, the acceleration, jerk and torque-rate limits with the segments' scales
    and no margin, the tool speed bounds and the people's separation."""
    task, robot, limits = cell.task, cell.robot, cell.limits
    dynamics = path_dynamics(robot, task, cell.path, cell.forces, sub, joint_path, lam, limits)
    s = joint_path.s(lam)
    segments = segments_of(cell.path, sub, s)
    velocity, _ = limits.along(segments)
    q, q1 = joint_path.q(lam), dynamics.q_prime
    speed = np.abs(q1)
    with np.errstate(divide="ignore"):
        allowed = velocity * (1.0 - limits.velocity_margin) / np.maximum(speed, 1e-12)
        xmax = np.min(np.where(speed > 1e-12, allowed**2, np.inf), axis=1)
    xmax = np.minimum(xmax, speed_xmax(task, robot, cell.path.offsets, s, q, q1))
    acceleration, jerk, torque_rate = limits.rates_along(segments)
    return replace(
        dynamics,
        xmax=separation_xmax(task, robot, q, q1, xmax),
        acceleration_max=acceleration,
        jerk_max=jerk,
        torque_rate_max=torque_rate,
    )


def piece_reference(
    cell: Workcell, sub: Subproblem, joint_path: JointPath, prepared: PreparedPiece, part: TrajectoryPart | None = None
) -> SmoothReference:
    """T*_smooth of one joint path of the task, its dynamics tabulated on DYNAMICS_POINTS points in lambda; started
    from the time law's samples of it, `part`, if given.

    Raises:
        ReferenceFailed: IPOPT does not converge on the first grid.
    """
    lam = np.linspace(0.0, joint_path.length, max(DYNAMICS_POINTS, 2 * len(joint_path.lam) + 1))
    dynamics = checked_dynamics(cell, sub, joint_path, lam)
    x = np.interp(lam, prepared.lam, prepared.reference.x)
    reference = TimeOptimal(x, prepared.reference.duration, 0.0)
    start = law_start(joint_path, part, cell.robot.active_index) if part is not None else None
    return smooth_reference(dynamics, joint_path.q(lam, 3), reference, start)


@dataclass(frozen=True)
class TaskReference:
    """T*_smooth of every joint path of a timed task, by subproblem, and of the task [s]: the pieces' plus the
    dwells, force changes, waits and moves as the time law built them."""

    pieces: tuple[tuple[SmoothReference, ...], ...]
    duration: float


def task_reference(cell: Workcell, plan: TaskPlan, timed: TimedTask) -> TaskReference:
    """T*_smooth of each piece the time law timed in `timed`, started from the law's own motion of it, and of the
    task.

    Raises:
        ReferenceFailed: IPOPT does not converge on one of the pieces.
    """
    parts = {part.label: part for part in timed.parts}
    by_subproblem = []
    for sub, result in zip(cell.subproblems, plan.results):
        assert result.path is not None, "a timed task has every subproblem's path"
        pieces = split_pieces(result.path)
        references = []
        for k, joint_path in enumerate(pieces):
            if not isinstance(joint_path, JointPath):
                continue
            label = piece_label(sub, k, len(pieces))
            prepared = prepare_piece(cell, sub, joint_path, label, timed.period)
            references.append(piece_reference(cell, sub, joint_path, prepared, parts.get(label)))
        by_subproblem.append(tuple(references))
    motion = sum(sp.duration for sp in timed.subproblems)
    smooth = sum(r.duration for refs in by_subproblem for r in refs)
    return TaskReference(tuple(by_subproblem), timed.duration - motion + smooth)
