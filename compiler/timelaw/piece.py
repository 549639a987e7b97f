"""Timing one joint path between two rests: grid, toppra's reference, the CasADi law, sampled and checked.

The grid is placed evenly in time along toppra's time-optimal law (so the smoothed law can ramp torques over
several grid points wherever it needs to, rest ends included); the law is sampled at the output rate through a
moving average, and wherever a sample exceeds a torque or velocity limit (between grid points, or where the
average weighs the law's terms differently) the limits of the grid points that shape it are lowered and the law
solved again, the grid refined if that does not settle it, and the law slowed down uniformly as a last resort.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from tcmpc.model.split import Subproblem
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import TrajectoryPart

from .coefficients import PathDynamics, path_dynamics, segment_limits, segments_of, static_torque_violation
from .geometric import JointPath
from .rated import rate_limited_law
from .reference import TimeLawInfeasible, TimeOptimal, time_optimal
from .sampling import node_times, periods, sample_at, sample_law
from .smoothing import SmoothLaw, TimeWindows, smooth_law
from .speed import speed_ratio
from .windows import free_windows

#: Grid sizes used (one solver each): the smallest whose spacing is at most GRID_SPACING [rad] is chosen.
GRID_SIZES = (50, 100, 200, 400)
GRID_SPACING = 0.01
#: Relative slack on the limits when checking the sampled law (round-off only).
CHECK_SLACK = 1e-9
#: Width of the moving average in time applied to the smoothed law at smoothing = 1 [s] when a piece is timed alone
#: (proportional to `time_law.smoothing`): it turns every step of the law's acceleration into a ramp, so torques
#: are continuous.
FILTER_WIDTH = 0.006
#: In a whole task each piece's average spreads its steps over enough output periods that the largest is this many
#: times smaller than the largest step of the time-optimal laws (times `time_law.smoothing`), at most
#: MAX_FILTER_WIDTH: a piece whose steps are already small gets a short average, and loses less time. The width is
#: not rounded to whole periods; rounding the piece's end up to a sample widens the average instead.
STEP_REDUCTION = 5.2
MAX_FILTER_WIDTH = 0.008
#: Where the smoothed law's own torque steps exceed that target, its average is widened in proportion (times this
#: safety factor), at most this many times.
WIDEN_TRIES, WIDEN_SAFETY = 4, 1.01
#: Between the rests the law's torques change by at most this fraction of the step target per output period.
RATE_SAFETY = 0.9
#: Where the sampled law exceeds a limit (between grid points, or where the moving average weighs the law's
#: terms differently), the limits of the grid points that shape it are lowered by the excess (and this safety
#: factor) and the law solved again, at most this many times.
TIGHTEN_TRIES = 8
TIGHTEN_SAFETY = 0.995
#: Attempts at which the grid is refined (doubled) before solving again: only after the corrections on the grid
#: have had their tries (a refined grid inherits them, interpolated, and over-corrects: up to 2 % slower).
REFINE_AT = (4, 6)
#: When the corrections do not settle, the law is slowed down uniformly in steps of this factor, up to MAX_STRETCH.
STRETCH_STEP, MAX_STRETCH = 1.01, 3.0


@dataclass(frozen=True)
class PieceTiming:
    """How one joint path was timed: durations [s], the law used, solver figures."""

    duration: float
    time_optimal: float
    law: str
    grid: int
    toppra_time: float
    casadi_time: float
    casadi_build_time: float
    iterations: int
    status: str


#: Target time between grid points of the time law [s]: the grid is placed evenly in time along toppra's
#: time-optimal law, so the law can ramp torques over several grid points wherever it needs to, rest ends included.
GRID_TIME_STEP = 0.002


def time_uniform_grid(lam: np.ndarray, x: np.ndarray, n: int) -> np.ndarray:
    """n+1 grid points on the path spaced evenly in time along the law x = lambda-dot^2 given on `lam`."""
    t_nodes = node_times(lam, x)
    times = np.linspace(0.0, t_nodes[-1], n + 1)
    _, value, _, _ = sample_at(lam, x, times)
    value[0], value[-1] = lam[0], lam[-1]
    return np.maximum.accumulate(value)


def _grid_size(length: float, requested: int | None) -> int:
    if requested is not None:
        return requested
    return next((n for n in GRID_SIZES if length / n <= GRID_SPACING), GRID_SIZES[-1])


def _grid_size_for(duration: float) -> int:
    return next((n for n in GRID_SIZES if duration / n <= GRID_TIME_STEP), GRID_SIZES[-1])


def _finer(n: int) -> int | None:
    larger = [g for g in GRID_SIZES if g > n]
    return larger[0] if larger else None


def _sample(
    cell: Workcell,
    sub: Subproblem,
    joint_path: JointPath,
    lam_t: np.ndarray,
    lamd: np.ndarray,
    lamdd: np.ndarray,
    label: str,
    times: np.ndarray,
) -> TrajectoryPart:
    robot = cell.robot
    data = robot.full_model.createData()
    q = joint_path.q(lam_t)
    q1, q2 = joint_path.q(lam_t, 1), joint_path.q(lam_t, 2)
    s = joint_path.s(lam_t)
    segments = segments_of(cell.path, sub, s)
    qd = q1 * lamd[:, None]
    qdd = q2 * (lamd**2)[:, None] + q1 * lamdd[:, None]
    force = cell.forces(s, segments)
    qf, vf, af = robot.q_full(q), robot.v_full(qd), robot.v_full(qdd)
    tau = np.array([robot.contact_torques(data, qf[k], vf[k], af[k], force[k]) for k in range(len(times))])
    rest = lamd == 0.0
    return TrajectoryPart(label, times, s, qf, vf, af, tau, cell.path(s), force, segments, rest)


def _violation(cell: Workcell, part: TrajectoryPart) -> str | None:
    velocity, torque = segment_limits(cell.task, cell.robot, part.segment)
    active = cell.robot.active_index
    over_v = np.abs(part.qd[:, active]) > velocity * (1 + CHECK_SLACK)
    over_t = np.abs(part.tau) > torque * (1 + CHECK_SLACK)
    if over_t.any():
        k, j = np.argwhere(over_t)[0]
        return (
            f"torque of {cell.robot.joint_names[j]} {abs(part.tau[k, j]):.2f} Nm > {torque[k, j]:.2f} Nm "
            f"at s = {part.s[k]:.4f} m"
        )
    if over_v.any():
        k, j = np.argwhere(over_v)[0]
        return f"velocity of {cell.robot.active_joints[j]} at s = {part.s[k]:.4f} m"
    over_speed = np.flatnonzero(_speed_ratio(cell, part) > 1 + CHECK_SLACK)
    if len(over_speed):
        return f"tool speed bound of segment {part.segment[over_speed[0]] + 1} at s = {part.s[over_speed[0]]:.4f} m"
    return None


def _speed_ratio(cell: Workcell, part: TrajectoryPart) -> np.ndarray:
    """Per sample, the tool tip's speed over its segment's bound (0 where none)."""
    return speed_ratio(cell.task, cell.robot, part.q, part.qd, part.segment)


def _ratios(cell: Workcell, part: TrajectoryPart) -> np.ndarray:
    """Per sample, the largest |tau| / tau_M and |q-dot| / q-dot_M over the joints, and the tool speed over its
    bound."""
    velocity, torque = segment_limits(cell.task, cell.robot, part.segment)
    active = cell.robot.active_index
    joints = np.maximum(
        np.max(np.abs(part.tau) / torque, axis=1), np.max(np.abs(part.qd[:, active]) / velocity, axis=1)
    )
    return np.maximum(joints, _speed_ratio(cell, part))


def _planned_speed(joint_path: JointPath, lam: np.ndarray) -> np.ndarray:
    """lambda-dot^2 of the planner's own timing at the grid points (0 at the ends)."""
    t = joint_path.planned_time(lam)
    rate = np.diff(lam) / np.maximum(np.diff(t), 1e-9)
    x = np.concatenate([[0.0], (0.5 * (rate[:-1] + rate[1:])) ** 2, [0.0]])
    return x


@dataclass(frozen=True)
class PreparedPiece:
    """A joint path's grid, path dynamics and toppra law, the largest torque step of that law sampled at the
    output rate [Nm], and the larger of its two steps at the rests [Nm] (the ones the moving average ramps). The
    sampled law starts and ends at rest on a sample, so its first and last steps are those from and to the
    holding torque."""

    lam: np.ndarray
    dynamics: PathDynamics
    reference: TimeOptimal
    step: float
    rest_step: float
    part: TrajectoryPart


def prepare_piece(cell: Workcell, sub: Subproblem, joint_path: JointPath, label: str, period: float) -> PreparedPiece:
    """Grid, path dynamics and toppra's time-optimal law of one joint path.

    Raises:
        TimeLawInfeasible: standing still on the path already exceeds a torque limit, or toppra fails.
    """
    task, robot = cell.task, cell.robot
    n = _grid_size(joint_path.length, task.time_law.grid)
    lam = np.linspace(0.0, joint_path.length, n + 1)
    dynamics = path_dynamics(robot, task, cell.path, cell.forces, sub, joint_path, lam)
    violation = static_torque_violation(dynamics, robot.joint_names)
    if violation is not None:
        k, j, value, limit = violation
        s = float(joint_path.s(lam[k]))
        raise TimeLawInfeasible(
            f"holding the path needs {value:.1f} Nm on {robot.joint_names[j]} at s = {s:.4f} m, above its limit "
            f"{limit:.1f} Nm (|g + J^T f_d| with the torque margin): no timing can be feasible",
            joint=robot.joint_names[j],
            s=s,
        )
    reference = time_optimal(dynamics, joint_path)
    if task.time_law.grid is None:
        # Re-grid evenly in time along the time-optimal law, and solve again on that grid.
        lam = time_uniform_grid(lam, reference.x, _grid_size_for(reference.duration))
        dynamics = path_dynamics(robot, task, cell.path, cell.forces, sub, joint_path, lam)
        reference = time_optimal(dynamics, joint_path)
    times, lam_t, lamd, lamdd = sample_law(lam, reference.x, period)
    part = _sample(cell, sub, joint_path, lam_t, lamd, lamdd, label, times)
    steps = np.abs(np.diff(part.tau, axis=0)).max(axis=1)
    step = float(steps.max()) if len(steps) else 0.0
    rest_step = max(float(steps[0]), float(steps[-1])) if len(steps) else 0.0
    return PreparedPiece(lam, dynamics, reference, step, rest_step, part)


@dataclass(frozen=True)
class LawOptions:
    """How every piece of a task is timed: `time_law.smoothing`, the output period [s], toppra's law alone or not,
    and the step target [Nm] the sampled law's torque steps are held to (None: a piece timed alone, no target)."""

    smoothing: float
    period: float
    reference_only: bool = False
    largest_step: float | None = None


@dataclass(frozen=True)
class PieceRequest:
    """One joint path to time, and how it meets the parts around it.

    `prepared` is its toppra law (made here if None), `width` its moving average's [s] (default FILTER_WIDTH *
    smoothing), `start_time` [s] (absolute) when the part before it ends (with moving obstacles the piece may start
    no earlier), and `dwell_after` says that a dwell at rest follows (it can start between two samples).
    """

    sub: Subproblem
    joint_path: JointPath
    label: str
    prepared: PreparedPiece | None = None
    width: float | None = None
    start_time: float = 0.0
    dwell_after: bool = False


@dataclass(frozen=True)
class _Grid:
    """The grid of the law on the joint path, its path dynamics and toppra's law on it, and the factor (<= 1) on
    the limits at each grid point that the corrections have lowered them by."""

    lam: np.ndarray
    dynamics: PathDynamics
    reference: TimeOptimal
    tighten: np.ndarray


@dataclass(frozen=True)
class _Solved:
    """One solve of the law on the grid: lambda-dot^2 at the grid points, which law, its duration [s], IPOPT's
    answer, and IPOPT's solve and build times so far for this piece [s]."""

    x: np.ndarray
    law: str
    duration: float
    smooth: SmoothLaw
    solve_time: float
    build_time: float


@dataclass(frozen=True)
class _Sampled:
    """The law sampled at the output rate: the part, its sample times [s], the moving average's width as sampled
    (widened to round the end up to a whole period) and as chosen [s]."""

    part: TrajectoryPart
    times: np.ndarray
    spread: float
    width: float


def _reference_timing(prepared: PreparedPiece) -> PieceTiming:
    reference = prepared.reference
    grid = len(prepared.lam) - 1
    return PieceTiming(
        reference.duration, reference.duration, "toppra", grid, reference.solve_time, 0.0, 0.0, 0, "not run"
    )


def _timing(grid: _Grid, solved: _Solved, duration: float, law: str) -> PieceTiming:
    return PieceTiming(
        duration,
        grid.reference.duration,
        law,
        len(grid.lam) - 1,
        grid.reference.solve_time,
        solved.solve_time,
        solved.build_time,
        solved.smooth.iterations,
        solved.smooth.status,
    )


def _moving_windows(
    cell: Workcell, request: PieceRequest, lam: np.ndarray, width: float
) -> tuple[TimeWindows | None, float]:
    """With moving obstacles, when each grid point's configuration is free of them, and the planner's own wait at
    rest before the piece [s]; without, (None, 0)."""
    if not cell.scene.moving:
        return None, 0.0
    joint_path, start_time = request.joint_path, request.start_time
    q_grid = joint_path.q(lam)
    segments = segments_of(cell.path, request.sub, joint_path.s(lam))
    windows = free_windows(cell.world, q_grid, segments, joint_path.planned_time(lam), start_time)
    # The moving average passes each grid point up to `width` later than the law does: keep that inside too.
    windows = TimeWindows(windows.lo, windows.hi - width, start_time)
    return windows, max(float(joint_path.planned_t[0]) - start_time, 0.0)


def _refined(cell: Workcell, request: PieceRequest, grid: _Grid, x: np.ndarray) -> _Grid:
    """The grid refined (doubled, evenly in time along the law x) keeping the corrections made so far; the same
    grid where the task fixes it or it is already the finest."""
    finer_size = _finer(len(grid.lam) - 1)
    if cell.task.time_law.grid is not None or finer_size is None:
        return grid
    finer = time_uniform_grid(grid.lam, x, finer_size)
    tighten = np.interp(finer, grid.lam, grid.tighten)
    dynamics = path_dynamics(cell.robot, cell.task, cell.path, cell.forces, request.sub, request.joint_path, finer)
    return _Grid(finer, dynamics, time_optimal(dynamics, request.joint_path), tighten)


def _solve(
    cell: Workcell,
    request: PieceRequest,
    law: LawOptions,
    grid: _Grid,
    windows: tuple[TimeWindows | None, float],
    torque_rate: float | None,
    before: _Solved | None,
) -> _Solved:
    """The smoothed law on the grid with its lowered limits (toppra's if IPOPT fails; not with moving obstacles)."""
    dynamics, tighten = grid.dynamics, grid.tighten
    tightened = replace(dynamics, tau_max=dynamics.tau_max * tighten[:, None], xmax=dynamics.xmax * tighten**2)
    window, delay0 = windows
    start = grid.reference.x if window is None else _planned_speed(request.joint_path, grid.lam)
    warm = np.minimum(start, tightened.xmax)
    torque = cell.robot.full_limits.torque
    # The penalty counts the steps as an average of FILTER_WIDTH would spread them, whatever this piece's own
    # width: with the piece's (which grows with `smoothing`) the penalty's weight would fall as smoothing rises.
    steps = FILTER_WIDTH / law.period
    t_ref = grid.reference.duration
    smooth = smooth_law(tightened, law.smoothing, t_ref, torque, warm, law.period, steps, window, delay0, torque_rate)
    if not smooth.ok:  # IPOPT sometimes stalls from toppra's extreme law; a slower start usually converges
        slower = 0.25 * warm
        smooth = smooth_law(
            tightened, law.smoothing, t_ref, torque, slower, law.period, steps, window, delay0, torque_rate
        )
    if window is not None and not smooth.ok:
        raise TimeLawInfeasible(
            f"{request.label}: no timing keeps the planned path clear of the moving obstacles within "
            f"the limits (IPOPT: {smooth.status})"
        )
    solve_time = (0.0 if before is None else before.solve_time) + smooth.solve_time
    build_time = (0.0 if before is None else before.build_time) + smooth.build_time
    if smooth.ok:
        return _Solved(smooth.x, "casadi", smooth.duration, smooth, solve_time, build_time)
    fallback = time_optimal(tightened, request.joint_path)
    law_name = f"toppra (IPOPT: {smooth.status})"
    return _Solved(fallback.x, law_name, fallback.duration, smooth, solve_time, build_time)


def _sample_widened(
    cell: Workcell, request: PieceRequest, law: LawOptions, lam: np.ndarray, solved: _Solved, width: float, moving: bool
) -> _Sampled:
    """The solved law sampled through its moving average, the average widened where the sampled torque steps exceed
    the step target (up to MAX_FILTER_WIDTH; not with moving obstacles, whose windows were set for `width`)."""
    duration, period, target = solved.duration, law.period, law.largest_step
    # The piece ends at rest after the law's duration plus the average's width. Unless a dwell follows (which
    # starts where the piece comes to rest, between two samples) or moving obstacles set the times (their
    # windows allow for `width` exactly), the end is rounded up to a whole period by widening the average
    # rather than by a wait at the end.
    rounded = not moving and not request.dwell_after
    for widened in range(WIDEN_TRIES + 1):
        spread = periods(duration + width, period) * period - duration if rounded else width
        times, lam_t, lamd, lamdd = sample_law(lam, solved.x, period, spread)
        part = _sample(cell, request.sub, request.joint_path, lam_t, lamd, lamdd, request.label, times)
        if target is None or moving or width >= MAX_FILTER_WIDTH or widened == WIDEN_TRIES:
            break
        # The width was chosen for toppra's steps; the smoothed law's own can be larger (its acceleration
        # steps elsewhere, or the corrections moved them): widen the average until they are not.
        step = float(np.abs(np.diff(part.tau, axis=0)).max())
        if step <= target:
            break
        width = min(width * WIDEN_SAFETY * step / target, MAX_FILTER_WIDTH)
    return _Sampled(part, times, spread, width)


def _tightened(grid: _Grid, x: np.ndarray, sampled: _Sampled, ratio: np.ndarray, over: np.ndarray) -> np.ndarray:
    """The limits' factors lowered where the samples `over` exceed a limit by `ratio`.

    The filtered sample at t depends on the law over [t - width, t]: the limits at the grid points there (and one
    beyond on each side) are lowered by the excess.
    """
    t_nodes = node_times(grid.lam, x)
    spacing = float(np.max(np.diff(t_nodes)))
    times, spread = sampled.times, sampled.spread
    tighten = grid.tighten.copy()
    for k in over:
        near = (t_nodes >= times[k] - spread - spacing) & (t_nodes <= times[k] + spacing)
        tighten[near] = np.minimum(tighten[near], TIGHTEN_SAFETY / ratio[k])
    return tighten


def _stretched(
    cell: Workcell, request: PieceRequest, law: LawOptions, grid: _Grid, solved: _Solved, width: float, moving: bool
) -> tuple[TrajectoryPart, PieceTiming, float]:
    """The last resort: the whole law slowed down until every sample is within the limits (velocities scale with
    1 / stretch, the dynamic part of the torques with 1 / stretch^2, the holding torques not at all, and those are
    within the limits).

    Raises:
        TimeLawInfeasible: not even MAX_STRETCH brings the law within the limits, or moving obstacles set the times.
    """
    lam, x, period = grid.lam, solved.x, law.period
    stretch = 1.0
    while stretch < MAX_STRETCH:
        stretch *= STRETCH_STEP
        times, lam_t, lamd, lamdd = sample_law(lam, x / stretch**2, period, width)
        part = _sample(cell, request.sub, request.joint_path, lam_t, lamd, lamdd, request.label, times)
        if np.all(_ratios(cell, part) <= 1.0 + CHECK_SLACK):
            duration = float(node_times(lam, x / stretch**2)[-1])
            if moving:
                break  # slowing down would move the grid points out of their windows
            ends = duration + width
            if not request.dwell_after:
                ends = periods(ends, period) * period  # the samples at rest to the next whole period belong to it
            return part, _timing(grid, solved, ends, solved.law + f", slowed by {stretch:.3f}"), 0.0
    raise TimeLawInfeasible(
        f"{request.label}: the sampled time law still exceeds a limit after {TIGHTEN_TRIES} corrections: "
        f"{_violation(cell, part)}"
    )


#: The rate-limited law's moving average [s] (fixed in time: the law does not depend on the output rate), the
#: fraction of each rate limit it starts from (see `rated`), and how it corrects where a sample still exceeds one.
RATED_WIDTH = 0.008
RATED_FRACTION = 0.3
RATED_TRIES, RATED_SAFETY = 8, 0.97


def rate_ratios(cell: Workcell, part: TrajectoryPart) -> tuple[float, float]:
    """The largest |acceleration| / limit, and the largest of |jerk| / limit and |torque rate| / limit, over the
    samples of a part (the rates as finite differences between consecutive samples)."""
    acceleration, jerk, torque_rate = cell.limits.rates_along(part.segment)
    active = cell.robot.active_index
    qdd = part.qdd[:, active]
    acc = float(np.max(np.abs(qdd) / acceleration)) if len(qdd) else 0.0
    if len(part.t) < 2:
        return acc, 0.0
    dt = np.diff(part.t)[:, None]
    jerks = np.abs(np.diff(qdd, axis=0)) / dt / np.minimum(jerk[1:], jerk[:-1])
    rates = np.abs(np.diff(part.tau, axis=0)) / dt / np.minimum(torque_rate[1:], torque_rate[:-1])
    return acc, float(max(jerks.max(), rates.max()))


def _time_rated(
    cell: Workcell, request: PieceRequest, law: LawOptions, prepared: PreparedPiece
) -> tuple[TrajectoryPart, PieceTiming, float]:
    """The rate-limited law of one piece, its fraction of the rate limits lowered until every sample holds them."""
    grid = _Grid(prepared.lam, prepared.dynamics, prepared.reference, np.ones(len(prepared.lam)))
    dynamics = grid.dynamics
    assert dynamics.q_second is not None and dynamics.acceleration_max is not None
    # toppra's law, slowed down until its accelerations are within their limits: a start IPOPT converges from.
    x = grid.reference.x
    u = np.diff(x) / (2 * np.diff(grid.lam))
    acc = np.abs(dynamics.q_prime[:-1] * u[:, None] + dynamics.q_second[:-1] * x[:-1, None])
    warm = 0.8 * x / max(1.0, float(np.max(acc / dynamics.acceleration_max[:-1])))
    fraction, acceleration_factor = RATED_FRACTION, 1.0
    plain = replace(law, largest_step=None)
    for _ in range(RATED_TRIES):
        tightened = replace(dynamics, tau_max=dynamics.tau_max * grid.tighten[:, None])
        smooth = rate_limited_law(tightened, grid.reference.duration, warm, fraction, acceleration_factor)
        if not smooth.ok:
            raise TimeLawInfeasible(f"{request.label}: the rate-limited time law failed (IPOPT: {smooth.status})")
        solved = _Solved(smooth.x, "casadi, rate-limited", smooth.duration, smooth, smooth.solve_time, 0.0)
        sampled = _sample_widened(cell, request, plain, grid.lam, solved, RATED_WIDTH, False)
        ratio = _ratios(cell, sampled.part)
        over = np.flatnonzero(ratio > 1.0 + CHECK_SLACK)
        acc_ratio, rate_ratio = rate_ratios(cell, sampled.part)
        if not len(over) and acc_ratio <= 1.0 and rate_ratio <= 1.0:
            return sampled.part, _timing(grid, solved, solved.duration + sampled.spread, solved.law), 0.0
        if len(over):
            grid = replace(grid, tighten=_tightened(grid, smooth.x, sampled, ratio, over))
        if acc_ratio > 1.0:
            acceleration_factor *= RATED_SAFETY / acc_ratio
        if rate_ratio > 1.0:
            fraction *= RATED_SAFETY / rate_ratio
        warm = smooth.x
    raise TimeLawInfeasible(
        f"{request.label}: the rate-limited law still exceeds a limit after {RATED_TRIES} corrections "
        f"(acceleration {acc_ratio:.3g}, jerk or torque rate {rate_ratio:.3g} times its limit)"
    )


def time_piece(cell: Workcell, request: PieceRequest, law: LawOptions) -> tuple[TrajectoryPart, PieceTiming, float]:
    """Time one joint path between two rests and sample it (with toppra's law alone if `law.reference_only`).

    With moving obstacles the piece may start no earlier than `request.start_time` [s], each grid point is passed
    while its configuration is free of them, and the returned delay [s] is the wait at rest before the piece. With
    `request.dwell_after` the piece ends when its law does; otherwise its end is rounded up to a whole output
    period. The part's samples always run to a whole period, at rest at the last. Where the sampled law steps its
    torques by more than `law.largest_step` [Nm] between two samples, the average is widened (up to
    MAX_FILTER_WIDTH; not with moving obstacles, whose windows were set for the width they started with).

    Raises:
        TimeLawInfeasible: no timing satisfies the limits (standing still on the path already exceeds a torque
            limit, or toppra finds the path uncontrollable).
    """
    prepared = request.prepared or prepare_piece(cell, request.sub, request.joint_path, request.label, law.period)
    if law.reference_only:
        return prepared.part, _reference_timing(prepared), 0.0
    if cell.task.time_law.law == "rate_limited" and not cell.scene.moving:
        return _time_rated(cell, request, law, prepared)
    width = FILTER_WIDTH * law.smoothing if request.width is None else request.width
    windows = _moving_windows(cell, request, prepared.lam, width)
    moving = windows[0] is not None
    # Between the rests the law itself keeps its torque rate within the step target (the average then has only
    # the rest ends to ramp). Not with moving obstacles, whose windows set the times: with both, the moving-obstacle
    # example's law came out 210 s long instead of 1.8 s.
    torque_rate = None if law.largest_step is None or moving else RATE_SAFETY * law.largest_step / law.period
    grid = _Grid(prepared.lam, prepared.dynamics, prepared.reference, np.ones(len(prepared.lam)))
    x = grid.reference.x
    solved: _Solved | None = None
    for attempt in range(TIGHTEN_TRIES):
        if attempt in REFINE_AT:
            # Still over a limit: the grid does not resolve the path dynamics there; refine it and keep the
            # corrections made so far.
            grid = _refined(cell, request, grid, x)
        solved = _solve(cell, request, law, grid, windows, torque_rate, solved)
        x = solved.x
        sampled = _sample_widened(cell, request, law, grid.lam, solved, width, moving)
        width = sampled.width
        ratio = _ratios(cell, sampled.part)
        over = np.flatnonzero(ratio > 1.0 + CHECK_SLACK)
        if not len(over):
            return (
                sampled.part,
                _timing(grid, solved, solved.duration + sampled.spread, solved.law),
                solved.smooth.delay,
            )
        grid = replace(grid, tighten=_tightened(grid, x, sampled, ratio, over))
    assert solved is not None  # TIGHTEN_TRIES > 0
    return _stretched(cell, request, law, grid, solved, width, moving)
