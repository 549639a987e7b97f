"""Timing one joint path between two rests: grid, toppra's reference, the rate-limited law, sampled and checked.

The grid is placed evenly in time along toppra's time-optimal law; the rate-limited law (`rated`) is solved on it
and sampled at the output rate through a moving average of a width in seconds (so the law does not depend on the
output rate but for the rounding of its end to a whole period). Every sample is then measured against every
limit: where one exceeds a torque, velocity, tool-speed or separation bound the limits of the grid points that
shape it are lowered, where one exceeds an acceleration, jerk or torque-rate limit the law's fraction of those
limits is lowered, and the law solved again; the law is slowed down uniformly as a last resort.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from tcmpc.model.split import Subproblem
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import TrajectoryPart

from .coefficients import PathDynamics, path_dynamics, segment_limits, segments_of, static_torque_violation
from .geometric import JointPath
from .rated import RatedLaw, TimeWindows, rate_limited_law, safe_fraction
from .reference import TimeLawInfeasible, TimeOptimal, time_optimal
from .sampling import node_times, periods, sample_at, sample_law
from .separation import separation_ratios
from .speed import speed_ratio
from .windows import free_windows

#: Grid sizes used (one solver each): the smallest whose spacing is at most GRID_SPACING [rad] is chosen.
GRID_SIZES = (50, 100, 200, 400)
GRID_SPACING = 0.01
#: Relative slack on the limits when checking the sampled law (round-off only).
CHECK_SLACK = 1e-9
#: The moving average the law is sampled through [s]: at least MIN_WIDTH, and WIDTH_INTERVALS of the grid's longest
#: interval in time along toppra's law, so that the law may use a good part of each rate limit (`rated.safe_fraction`:
#: 1/3 of it per interval at 4 intervals). Sized in seconds, never in output periods.
MIN_WIDTH = 0.008
WIDTH_INTERVALS = 4
#: Where the sampled law exceeds a limit, the limits of the grid points that shape it (torque, velocity, tool
#: speed, separation) or the fraction of the rate limits (acceleration, jerk, torque rate) are lowered by the
#: excess and this safety factor, and the law solved again, at most this many times.
TIGHTEN_TRIES = 8
TIGHTEN_SAFETY = 0.99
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
#: time-optimal law. IPOPT's time grows faster than the grid's size (1.2 s at 200 points against 2.9 s at 400 on
#: cyclic_circle's piece), and a coarser grid widens the moving average (WIDTH_INTERVALS spacings, 16 ms here).
GRID_TIME_STEP = 0.004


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
    mu = cell.forces.mu(segments)
    tau = np.array([robot.contact_torques(data, qf[k], vf[k], af[k], force[k], mu[k]) for k in range(len(times))])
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


def _ratios(cell: Workcell, part: TrajectoryPart, start: float = 0.0) -> np.ndarray:
    """Per sample, the largest |tau| / tau_M and |q-dot| / q-dot_M over the joints, the tool speed over its bound and
    the speeds towards the people over their bounds (`separation`; the part starts at absolute time `start` [s])."""
    velocity, torque = segment_limits(cell.task, cell.robot, part.segment)
    active = cell.robot.active_index
    joints = np.maximum(
        np.max(np.abs(part.tau) / torque, axis=1), np.max(np.abs(part.qd[:, active]) / velocity, axis=1)
    )
    return np.maximum.reduce([joints, _speed_ratio(cell, part), separation_ratios(cell, part, start)])


def _planned_speed(joint_path: JointPath, lam: np.ndarray) -> np.ndarray:
    """lambda-dot^2 of the planner's own timing at the grid points (0 at the ends)."""
    t = joint_path.planned_time(lam)
    rate = np.diff(lam) / np.maximum(np.diff(t), 1e-9)
    x = np.concatenate([[0.0], (0.5 * (rate[:-1] + rate[1:])) ** 2, [0.0]])
    return x


@dataclass(frozen=True)
class PreparedPiece:
    """A joint path's grid, path dynamics and toppra's law on it, and that law sampled at the output rate."""

    lam: np.ndarray
    dynamics: PathDynamics
    reference: TimeOptimal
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
    return PreparedPiece(lam, dynamics, reference, part)


@dataclass(frozen=True)
class LawOptions:
    """How every piece of a task is timed: the output period [s], and toppra's law alone or not."""

    period: float
    reference_only: bool = False


@dataclass(frozen=True)
class PieceRequest:
    """One joint path to time, and how it meets the parts around it.

    `prepared` is its toppra law (made here if None), `start_time` [s] (absolute) when the part before it ends
    (with moving obstacles the piece may start no earlier), and `dwell_after` says that a dwell at rest follows (it
    can start between two samples).
    """

    sub: Subproblem
    joint_path: JointPath
    label: str
    prepared: PreparedPiece | None = None
    start_time: float = 0.0
    dwell_after: bool = False


@dataclass(frozen=True)
class _Grid:
    """The grid of the law on the joint path, its path dynamics and toppra's law on it, and the factor (<= 1) on
    the torque and velocity limits at each grid point that the corrections have lowered them by."""

    lam: np.ndarray
    dynamics: PathDynamics
    reference: TimeOptimal
    tighten: np.ndarray


@dataclass(frozen=True)
class _Sampled:
    """The law sampled at the output rate: the part, its sample times [s], and the moving average's width as
    sampled (widened to round the end up to a whole period) [s]."""

    part: TrajectoryPart
    times: np.ndarray
    spread: float


def _reference_timing(prepared: PreparedPiece) -> PieceTiming:
    reference = prepared.reference
    grid = len(prepared.lam) - 1
    return PieceTiming(
        reference.duration, reference.duration, "toppra", grid, reference.solve_time, 0.0, 0.0, 0, "not run"
    )


def _timing(grid: _Grid, solved: RatedLaw, duration: float, law: str, solve_time: float) -> PieceTiming:
    return PieceTiming(
        duration,
        grid.reference.duration,
        law,
        len(grid.lam) - 1,
        grid.reference.solve_time,
        solve_time,
        solved.build_time,
        solved.iterations,
        solved.status,
    )


def average_width(grid: np.ndarray, reference: TimeOptimal) -> tuple[float, float]:
    """The moving average's width for a law on `grid` [s] (MIN_WIDTH, or WIDTH_INTERVALS of the grid's longest
    interval along toppra's law if that is longer), and that longest interval [s]."""
    spacing = float(np.max(np.diff(node_times(grid, reference.x))))
    return max(MIN_WIDTH, WIDTH_INTERVALS * spacing), spacing


def _moving_windows(cell: Workcell, request: PieceRequest, lam: np.ndarray, width: float) -> tuple[TimeWindows, float]:
    """When each grid point's configuration is free of the moving obstacles, and the planner's own wait at rest
    before the piece [s]."""
    joint_path, start_time = request.joint_path, request.start_time
    q_grid = joint_path.q(lam)
    segments = segments_of(cell.path, request.sub, joint_path.s(lam))
    windows = free_windows(cell.world, q_grid, segments, joint_path.planned_time(lam), start_time)
    # The moving average passes each grid point up to `width` later than the law does: keep that inside too.
    windows = TimeWindows(windows.lo, windows.hi - width, start_time)
    return windows, max(float(joint_path.planned_t[0]) - start_time, 0.0)


def _sample_piece(
    cell: Workcell, request: PieceRequest, law: LawOptions, lam: np.ndarray, x: np.ndarray, width: float, moving: bool
) -> _Sampled:
    """The law sampled through its moving average of `width` [s]. Unless a dwell follows (which starts where the
    piece comes to rest, between two samples) or moving obstacles set the times (their windows allow for `width`
    exactly), the end is rounded up to a whole period by widening the average (which only lowers the rates)
    rather than by a wait at the end."""
    duration, period = float(node_times(lam, x)[-1]), law.period
    rounded = not moving and not request.dwell_after
    spread = periods(duration + width, period) * period - duration if rounded else width
    times, lam_t, lamd, lamdd = sample_law(lam, x, period, spread)
    part = _sample(cell, request.sub, request.joint_path, lam_t, lamd, lamdd, request.label, times)
    return _Sampled(part, times, spread)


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


def rate_ratios(cell: Workcell, part: TrajectoryPart) -> tuple[float, float, float]:
    """The largest |acceleration| / limit, |jerk| / limit and |torque rate| / limit over the samples of a part (the
    rates as finite differences between consecutive samples, under the stricter limit of the two)."""
    acceleration, jerk, torque_rate = cell.limits.rates_along(part.segment)
    active = cell.robot.active_index
    qdd = part.qdd[:, active]
    acc = float(np.max(np.abs(qdd) / acceleration)) if len(qdd) else 0.0
    if len(part.t) < 2:
        return acc, 0.0, 0.0
    dt = np.diff(part.t)[:, None]
    jerks = np.abs(np.diff(qdd, axis=0)) / dt / np.minimum(jerk[1:], jerk[:-1])
    rates = np.abs(np.diff(part.tau, axis=0)) / dt / np.minimum(torque_rate[1:], torque_rate[:-1])
    return acc, float(jerks.max()), float(rates.max())


def _within(cell: Workcell, part: TrajectoryPart, start: float) -> bool:
    """Whether every sample of the part holds every limit (the part starts at absolute time `start` [s])."""
    if np.any(_ratios(cell, part, start) > 1.0 + CHECK_SLACK):
        return False
    return max(rate_ratios(cell, part)) <= 1.0 + CHECK_SLACK


def _stretched(
    cell: Workcell, request: PieceRequest, law: LawOptions, grid: _Grid, solved: RatedLaw, width: float
) -> tuple[TrajectoryPart, float]:
    """The last resort: the whole law slowed down until every sample is within every limit (velocities scale with
    1 / stretch, jerks with 1 / stretch^3, the dynamic part of the torques with 1 / stretch^2 and its rate faster,
    the holding torques not at all, and those are within the limits); the part and its duration [s].

    Raises:
        TimeLawInfeasible: not even MAX_STRETCH brings the law within the limits.
    """
    lam, x = grid.lam, solved.x
    stretch = 1.0
    while stretch < MAX_STRETCH:
        stretch *= STRETCH_STEP
        sampled = _sample_piece(cell, request, law, lam, x / stretch**2, width, False)
        if _within(cell, sampled.part, request.start_time):
            return sampled.part, float(node_times(lam, x / stretch**2)[-1]) + sampled.spread
    acc, jerk, rate = rate_ratios(cell, sampled.part)
    raise TimeLawInfeasible(
        f"{request.label}: the sampled time law still exceeds a limit after {TIGHTEN_TRIES} corrections: "
        f"{_violation(cell, sampled.part) or 'a speed towards a person above what its separation allows'} "
        f"(acceleration {acc:.3g}, jerk {jerk:.3g}, torque rate {rate:.3g} times its limit)"
    )


def _warm_start(grid: _Grid) -> np.ndarray:
    """toppra's law slowed down until its accelerations are within their limits: a start IPOPT converges from."""
    dynamics, x = grid.dynamics, grid.reference.x
    assert dynamics.q_second is not None and dynamics.acceleration_max is not None
    u = np.diff(x) / (2 * np.diff(grid.lam))
    acc = np.abs(dynamics.q_prime[:-1] * u[:, None] + dynamics.q_second[:-1] * x[:-1, None])
    return 0.8 * x / max(1.0, float(np.max(acc / dynamics.acceleration_max[:-1])))


def _solve(
    request: PieceRequest,
    grid: _Grid,
    warm: np.ndarray,
    fraction: float,
    acceleration_factor: float,
    windows: tuple[TimeWindows, float] | None,
) -> RatedLaw:
    """The rate-limited law on the grid with its lowered limits; from a slower start if IPOPT fails from `warm`.

    Raises:
        TimeLawInfeasible: IPOPT fails from both starts.
    """
    dynamics = grid.dynamics
    tightened = replace(
        dynamics, tau_max=dynamics.tau_max * grid.tighten[:, None], xmax=dynamics.xmax * grid.tighten**2
    )
    window, delay0 = windows if windows is not None else (None, 0.0)
    t_ref = grid.reference.duration
    solved = rate_limited_law(
        tightened, t_ref, np.minimum(warm, tightened.xmax), fraction, acceleration_factor, window, delay0
    )
    if not solved.ok:  # IPOPT sometimes stalls from a fast law; a slower start usually converges
        slower = 0.25 * np.minimum(warm, tightened.xmax)
        solved = rate_limited_law(tightened, t_ref, slower, fraction, acceleration_factor, window, delay0)
    if not solved.ok:
        what = " and keeps the planned path clear of the moving obstacles" if window is not None else ""
        raise TimeLawInfeasible(f"{request.label}: no timing holds every limit{what} (IPOPT: {solved.status})")
    return solved


def time_piece(cell: Workcell, request: PieceRequest, law: LawOptions) -> tuple[TrajectoryPart, PieceTiming, float]:
    """Time one joint path between two rests and sample it (with toppra's law alone if `law.reference_only`).

    Every output sample holds every limit: torque (with J^T f_d and the torque margin), velocity (with its margin),
    the tool speed bounds, the people's separation, and the acceleration, jerk and torque-rate limits. With moving
    obstacles the piece may start no earlier than `request.start_time` [s], each grid point is passed while its
    configuration is free of them, and the returned delay [s] is the wait at rest before the piece. With
    `request.dwell_after` the piece ends when its law does; otherwise its end is rounded up to a whole output
    period. The part's samples always run to a whole period, at rest at the last.

    Raises:
        TimeLawInfeasible: no timing satisfies the limits (standing still on the path already exceeds a torque
            limit, toppra finds the path uncontrollable, or IPOPT finds no law).
    """
    prepared = request.prepared or prepare_piece(cell, request.sub, request.joint_path, request.label, law.period)
    if law.reference_only:
        return prepared.part, _reference_timing(prepared), 0.0
    grid = _Grid(prepared.lam, prepared.dynamics, prepared.reference, np.ones(len(prepared.lam)))
    width, spacing = average_width(grid.lam, grid.reference)
    fraction, acceleration_factor = safe_fraction(width, spacing), 1.0
    moving = bool(cell.scene.moving)
    windows = _moving_windows(cell, request, grid.lam, width) if moving else None
    warm = _planned_speed(request.joint_path, grid.lam) if moving else _warm_start(grid)
    solve_time = 0.0
    for _ in range(TIGHTEN_TRIES):
        solved = _solve(request, grid, warm, fraction, acceleration_factor, windows)
        solve_time += solved.solve_time
        sampled = _sample_piece(cell, request, law, grid.lam, solved.x, width, moving)
        ratio = _ratios(cell, sampled.part, request.start_time + solved.delay)
        over = np.flatnonzero(ratio > 1.0 + CHECK_SLACK)
        acc_ratio, jerk_ratio, rate_ratio = rate_ratios(cell, sampled.part)
        if not len(over) and max(acc_ratio, jerk_ratio, rate_ratio) <= 1.0 + CHECK_SLACK:
            duration = solved.duration + sampled.spread
            return sampled.part, _timing(grid, solved, duration, "casadi", solve_time), solved.delay
        # IPOPT restarts from the law slowed down about as much as the lowered limits ask (accelerations and the
        # dynamic torques scale with x, jerks and torque rates about with x^1.5): a start near the new optimum.
        shrink = 1.0
        if len(over):
            grid = replace(grid, tighten=_tightened(grid, solved.x, sampled, ratio, over))
            shrink = min(shrink, float(np.min(grid.tighten)) ** 2)
        if acc_ratio > 1.0:
            acceleration_factor *= TIGHTEN_SAFETY / acc_ratio
            shrink = min(shrink, TIGHTEN_SAFETY / acc_ratio)
        if max(jerk_ratio, rate_ratio) > 1.0:
            fraction *= TIGHTEN_SAFETY / max(jerk_ratio, rate_ratio)
            shrink = min(shrink, (TIGHTEN_SAFETY / max(jerk_ratio, rate_ratio)) ** (2 / 3))
        warm = solved.x * shrink
    if moving:
        raise TimeLawInfeasible(
            f"{request.label}: the sampled time law still exceeds a limit after {TIGHTEN_TRIES} corrections "
            f"(acceleration {acc_ratio:.3g}, jerk {jerk_ratio:.3g}, torque rate {rate_ratio:.3g} times its limit; "
            f"{_violation(cell, sampled.part) or 'torques and speeds within'}); slowing down would move the grid "
            "points out of their windows"
        )
    part, duration = _stretched(cell, request, law, grid, solved, width)
    return part, _timing(grid, solved, duration, "casadi, slowed down", solve_time), 0.0
