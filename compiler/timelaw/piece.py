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

from .coefficients import path_dynamics, segment_limits, segments_of, static_torque_violation
from .geometric import JointPath
from .reference import TimeLawInfeasible, time_optimal
from .sampling import node_times, periods, sample_at, sample_law
from .smoothing import TimeWindows, smooth_law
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
    return None


def _ratios(cell: Workcell, part: TrajectoryPart) -> np.ndarray:
    """Per sample, the largest |tau| / tau_M and |q-dot| / q-dot_M over the joints."""
    velocity, torque = segment_limits(cell.task, cell.robot, part.segment)
    active = cell.robot.active_index
    return np.maximum(np.max(np.abs(part.tau) / torque, axis=1), np.max(np.abs(part.qd[:, active]) / velocity, axis=1))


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
    dynamics: object
    reference: object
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


def time_piece(  # noqa: C901, PLR0915 -- to be split up
    cell: Workcell,
    sub: Subproblem,
    joint_path: JointPath,
    label: str,
    smoothing: float,
    period: float,
    *,
    reference_only: bool = False,
    start_time: float = 0.0,
    prepared: PreparedPiece | None = None,
    width: float | None = None,
    dwell_after: bool = False,
    largest_step: float | None = None,
) -> tuple[TrajectoryPart, PieceTiming, float]:
    """Time one joint path between two rests and sample it (with toppra's law alone if `reference_only`).

    `width` is the moving average's [s] (default FILTER_WIDTH * smoothing). With moving obstacles the piece may
    start no earlier than `start_time` [s] (absolute), each grid point is passed while its configuration is free of
    them, and the returned delay [s] is the wait at rest before the piece. With `dwell_after` (a dwell at rest
    follows, which can start between two samples) the piece ends when its law does; otherwise its end is rounded
    up to a whole output period. The part's samples always run to a whole period, at rest at the last. Where the
    sampled law steps its torques by more than `largest_step` [Nm] between two samples, the average is widened
    (up to MAX_FILTER_WIDTH; not with moving obstacles, whose windows were set for `width`).

    Raises:
        TimeLawInfeasible: no timing satisfies the limits (standing still on the path already exceeds a torque
            limit, or toppra finds the path uncontrollable).
    """
    task, robot = cell.task, cell.robot
    prepared = prepared or prepare_piece(cell, sub, joint_path, label, period)
    lam, dynamics, reference = prepared.lam, prepared.dynamics, prepared.reference
    if reference_only:
        return (
            prepared.part,
            PieceTiming(
                reference.duration,
                reference.duration,
                "toppra",
                len(lam) - 1,
                reference.solve_time,
                0.0,
                0.0,
                0,
                "not run",
            ),
            0.0,
        )
    width = FILTER_WIDTH * smoothing if width is None else width
    windows, delay0 = None, 0.0
    if cell.scene.moving:
        q_grid = joint_path.q(lam)
        segments = segments_of(cell.path, sub, joint_path.s(lam))
        windows = free_windows(cell.world, q_grid, segments, joint_path.planned_time(lam), start_time)
        # The moving average passes each grid point up to `width` later than the law does: keep that inside too.
        windows = TimeWindows(windows.lo, windows.hi - width, start_time)
        delay0 = max(float(joint_path.planned_t[0]) - start_time, 0.0)
    tighten = np.ones(len(lam))
    x = reference.x
    # Between the rests the law itself keeps its torque rate within the step target (the average then has only
    # the rest ends to ramp). Not with moving obstacles, whose windows set the times: with both, the moving-obstacle
    # example's law came out 210 s long instead of 1.8 s.
    torque_rate = None if largest_step is None or windows is not None else RATE_SAFETY * largest_step / period
    solve_time = build_time = 0.0
    for attempt in range(TIGHTEN_TRIES):
        if attempt in REFINE_AT and task.time_law.grid is None and _finer(len(lam) - 1) is not None:
            # Still over a limit: the grid does not resolve the path dynamics there; refine it and keep the
            # corrections made so far.
            finer = time_uniform_grid(lam, x, _finer(len(lam) - 1))
            tighten = np.interp(finer, lam, tighten)
            lam = finer
            dynamics = path_dynamics(robot, task, cell.path, cell.forces, sub, joint_path, lam)
            reference = time_optimal(dynamics, joint_path)
        tightened = replace(dynamics, tau_max=dynamics.tau_max * tighten[:, None], xmax=dynamics.xmax * tighten**2)
        warm = np.minimum(reference.x if windows is None else _planned_speed(joint_path, lam), tightened.xmax)
        # The penalty counts the steps as an average of FILTER_WIDTH would spread them, whatever this piece's own
        # width: with the piece's (which grows with `smoothing`) the penalty's weight would fall as smoothing rises.
        smooth = smooth_law(
            tightened,
            smoothing,
            reference.duration,
            robot.full_limits.torque,
            warm,
            period,
            FILTER_WIDTH / period,
            windows,
            delay0,
            torque_rate,
        )
        if not smooth.ok:  # IPOPT sometimes stalls from toppra's extreme law; a slower start usually converges
            smooth = smooth_law(
                tightened,
                smoothing,
                reference.duration,
                robot.full_limits.torque,
                0.25 * warm,
                period,
                FILTER_WIDTH / period,
                windows,
                delay0,
                torque_rate,
            )
        if windows is not None and not smooth.ok:
            raise TimeLawInfeasible(
                f"{label}: no timing keeps the planned path clear of the moving obstacles within "
                f"the limits (IPOPT: {smooth.status})"
            )
        solve_time += smooth.solve_time
        build_time += smooth.build_time
        if smooth.ok:
            x, law, duration = smooth.x, "casadi", smooth.duration
        else:
            fallback = time_optimal(tightened, joint_path)
            x, law, duration = fallback.x, f"toppra (IPOPT: {smooth.status})", fallback.duration
        # The piece ends at rest after the law's duration plus the average's width. Unless a dwell follows (which
        # starts where the piece comes to rest, between two samples) or moving obstacles set the times (their
        # windows allow for `width` exactly), the end is rounded up to a whole period by widening the average
        # rather than by a wait at the end.
        rounded = windows is None and not dwell_after
        for widened in range(WIDEN_TRIES + 1):
            spread = periods(duration + width, period) * period - duration if rounded else width
            times, lam_t, lamd, lamdd = sample_law(lam, x, period, spread)
            part = _sample(cell, sub, joint_path, lam_t, lamd, lamdd, label, times)
            if largest_step is None or windows is not None or width >= MAX_FILTER_WIDTH or widened == WIDEN_TRIES:
                break
            # The width was chosen for toppra's steps; the smoothed law's own can be larger (its acceleration
            # steps elsewhere, or the corrections moved them): widen the average until they are not.
            step = float(np.abs(np.diff(part.tau, axis=0)).max())
            if step <= largest_step:
                break
            width = min(width * WIDEN_SAFETY * step / largest_step, MAX_FILTER_WIDTH)
        ratio = _ratios(cell, part)
        over = np.flatnonzero(ratio > 1.0 + CHECK_SLACK)
        if not len(over):
            timing = PieceTiming(
                duration + spread,
                reference.duration,
                law,
                len(lam) - 1,
                reference.solve_time,
                solve_time,
                build_time,
                smooth.iterations,
                smooth.status,
            )
            return part, timing, smooth.delay
        # The filtered sample at t depends on the law over [t - width, t]: lower the limits at the grid points
        # there (and one beyond on each side) by the excess, and solve again.
        t_nodes = node_times(lam, x)
        spacing = float(np.max(np.diff(t_nodes)))
        for k in over:
            near = (t_nodes >= times[k] - spread - spacing) & (t_nodes <= times[k] + spacing)
            tighten[near] = np.minimum(tighten[near], TIGHTEN_SAFETY / ratio[k])
    # Last resort: slow the whole law down (velocities scale with 1 / stretch, the dynamic part of the torques with
    # 1 / stretch^2, the holding torques not at all, and those are within the limits).
    stretch = 1.0
    while stretch < MAX_STRETCH:
        stretch *= STRETCH_STEP
        times, lam_t, lamd, lamdd = sample_law(lam, x / stretch**2, period, width)
        part = _sample(cell, sub, joint_path, lam_t, lamd, lamdd, label, times)
        if np.all(_ratios(cell, part) <= 1.0 + CHECK_SLACK):
            duration = float(node_times(lam, x / stretch**2)[-1])
            if windows is not None:
                break  # slowing down would move the grid points out of their windows
            ends = duration + width
            if not dwell_after:
                ends = periods(ends, period) * period  # the samples at rest to the next whole period belong to it
            timing = PieceTiming(
                ends,
                reference.duration,
                law + f", slowed by {stretch:.3f}",
                len(lam) - 1,
                reference.solve_time,
                solve_time,
                build_time,
                smooth.iterations,
                smooth.status,
            )
            return part, timing, 0.0
    raise TimeLawInfeasible(
        f"{label}: the sampled time law still exceeds a limit after {TIGHTEN_TRIES} corrections: "
        f"{_violation(cell, part)}"
    )
