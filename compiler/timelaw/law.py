"""The time law of a whole task: every planned piece timed, force build-ups at rest and moves, as parts in order.

toppra first times every joint path between rests; the largest torque step of those time-optimal laws sets how
long each piece's moving average must be (`piece.STEP_REDUCTION`); then each piece gets its smoothed law
(`piece.time_piece`), with waits at rest where moving obstacles need them. The parts, all sampled on one output
period (approach, force build-up, the pieces with their dwells, force release, retract), are joined into the
task's trajectory by the next stage, `tcmpc.join`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from tcmpc.model.split import Subproblem
from tcmpc.model.workcell import Workcell
from tcmpc.plan.driver import TaskPlan
from tcmpc.trajectory import TrajectoryPart

from .coefficients import segments_of
from .dwell import force_dwell
from .geometric import Dwell, split_pieces
from .moves import joint_move
from .piece import MAX_FILTER_WIDTH, STEP_REDUCTION, PieceTiming, PreparedPiece, prepare_piece, time_piece
from .sampling import periods


@dataclass(frozen=True)
class SubproblemTiming:
    """The timing of one subproblem: its pieces, its duration and the time-optimal duration of the same paths."""

    index: int
    s_start: float
    s_end: float
    duration: float
    time_optimal: float
    pieces: tuple[PieceTiming, ...]


@dataclass(frozen=True)
class TimedTask:
    """The timed parts of a task, in order, each sampled every 1/rate seconds from 0 (a part's first sample repeats
    the last of the part before, both at rest), and how each subproblem was timed; `tcmpc.join` joins the parts
    into the task's trajectory."""

    parts: tuple[TrajectoryPart, ...]
    rate: float
    subproblems: tuple[SubproblemTiming, ...]
    notes: tuple[str, ...] = field(default=())

    @property
    def period(self) -> float:
        return 1.0 / self.rate

    @property
    def duration(self) -> float:
        """From the first part's first sample to the last part's last [s]."""
        return sum(len(p.t) - 1 for p in self.parts) * self.period

    @property
    def time_optimal_duration(self) -> float:
        """toppra's T* for every planned path, plus the same dwells and moves [s]."""
        motion = sum(sp.duration for sp in self.subproblems)
        optimal = sum(sp.time_optimal for sp in self.subproblems)
        return self.duration - motion + optimal


def _dwell_part(cell: Workcell, sub: Subproblem, dwell: Dwell, period: float, lag: float) -> TrajectoryPart:
    duration = dwell.t1 - dwell.t0
    n = periods(duration, period)
    segment = int(segments_of(cell.path, sub, np.array([dwell.s]))[0])
    force = cell.forces(dwell.s, segment)
    return force_dwell(cell, dwell.q, dwell.s, segment, force, force, period, "wait", duration=n * period, lag=lag)


def _piece_label(sub: Subproblem, k: int, pieces: int) -> str:
    return f"subproblem {sub.index + 1}" + (f" piece {k + 1}" if pieces > 1 else "")


def _forces_at_end(cell: Workcell, sub: Subproblem) -> tuple[np.ndarray, np.ndarray]:
    """The desired force just before and just after the end of `sub` [N]; after the task's last subproblem, none."""
    f_in = cell.forces(sub.s_end, sub.last)
    if sub is cell.subproblems[-1]:
        return f_in, np.zeros(3)
    return f_in, cell.forces(sub.s_end, cell.subproblems[sub.index + 1].first)


def _continue_rest(piece: TrajectoryPart, dwell: TrajectoryPart) -> TrajectoryPart:
    """The piece's last sample, at rest, already belongs to the dwell that began between it and the sample before
    (same configuration): the piece with the dwell's force and holding torque there, so the joined samples agree."""
    force, tau = piece.force.copy(), piece.tau.copy()
    force[-1] = dwell.force[0]
    tau[-1] = dwell.tau[0]
    return replace(piece, force=force, tau=tau)


def time_task(  # noqa: C901, PLR0915 -- to be split up
    cell: Workcell,
    plan: TaskPlan,
    *,
    rate: float | None = None,
    smoothing: float | None = None,
    reference_only: bool = False,
) -> TimedTask:
    """Time every subproblem of a planned task and join them, with force build-ups at rest and the moves.

    With `reference_only`, every piece gets toppra's time-optimal law as it is (the baseline the smoothed law is
    compared with; its torques are not checked between grid points).
    """
    task = cell.task
    rate = rate or task.output.rate
    period = 1.0 / rate
    smoothing = task.time_law.smoothing if smoothing is None else smoothing
    robot = cell.robot
    parts: list[TrajectoryPart] = []
    timings: list[SubproblemTiming] = []
    notes: list[str] = []
    first, last = cell.subproblems[0], cell.subproblems[-1]
    q_start = plan.results[0].path.q[0]
    if task.task.approach is not None:
        parts.append(
            joint_move(
                cell,
                robot.to_model_units(task.task.approach.q),
                q_start,
                task.task.approach,
                period,
                "approach",
                s=0.0,
                segment=first.first,
            )
        )
    start_force = cell.forces(0.0, first.first)
    if np.any(start_force):
        parts.append(
            force_dwell(cell, q_start, 0.0, first.first, np.zeros(3), start_force, period, "force build-up at s = 0")
        )

    def clock() -> float:
        return sum((len(p.t) - 1) * period for p in parts)

    # First toppra on every piece: the largest torque step of the time-optimal laws sets how much each piece's
    # moving average must spread its steps at the rests (a piece whose rest steps are small needs a short one; the
    # steps between the rests the law keeps small itself).
    split = [(sub, result, split_pieces(result.path)) for sub, result in zip(cell.subproblems, plan.results)]
    prepared: dict[tuple[int, int], PreparedPiece] = {}
    for sub, _, pieces in split:
        for k, piece in enumerate(pieces):
            if not isinstance(piece, Dwell):
                prepared[(sub.index, k)] = prepare_piece(cell, sub, piece, _piece_label(sub, k, len(pieces)), period)
    largest = max((p.step for p in prepared.values()), default=0.0)

    def width_of(p: PreparedPiece) -> float:
        if largest <= 0.0 or smoothing <= 0.0:
            return 0.0
        return min(max(STEP_REDUCTION * smoothing * p.rest_step / largest, 1.0) * period, MAX_FILTER_WIDTH)

    # A piece followed by a dwell at rest ends when its law does, between two samples; the dwell starts there
    # (`lag` before its first sample), so the two share one rounding up to a whole period instead of two.
    lag = 0.0

    def add_dwell(dwell: TrajectoryPart) -> None:
        nonlocal lag
        if lag > 0.0:
            parts[-1] = _continue_rest(parts[-1], dwell)
        parts.append(dwell)
        lag = 0.0

    largest_step = largest / (STEP_REDUCTION * smoothing) if largest > 0.0 and smoothing > 0.0 else None
    for sub, result, pieces in split:
        piece_timings = []
        for k, piece in enumerate(pieces):
            if isinstance(piece, Dwell):
                if not cell.scene.moving:
                    add_dwell(_dwell_part(cell, sub, piece, period, lag))
                continue  # with moving obstacles the next piece's wait replaces the planner's
            label = _piece_label(sub, k, len(pieces))
            ready = prepared[(sub.index, k)]
            if k + 1 < len(pieces):
                dwell_after = isinstance(pieces[k + 1], Dwell) and not cell.scene.moving
            elif sub is last and task.task.retract is None:
                dwell_after = not cell.scene.moving  # the task ends: its last samples hold the robot at rest
            else:
                f_in, f_out = _forces_at_end(cell, sub)
                dwell_after = bool(np.any(f_in != f_out)) and not cell.scene.moving
            part, timing, delay = time_piece(
                cell,
                sub,
                piece,
                label,
                smoothing,
                period,
                reference_only=reference_only,
                start_time=clock(),
                prepared=ready,
                width=width_of(ready),
                dwell_after=dwell_after,
                largest_step=largest_step,
            )
            if delay >= period / 2:
                s0 = float(piece.s(np.array([0.0]))[0])
                segment = int(segments_of(cell.path, sub, np.array([s0]))[0])
                f0 = cell.forces(s0, segment)
                parts.append(
                    force_dwell(
                        cell,
                        piece.q(np.array([0.0]))[0],
                        s0,
                        segment,
                        f0,
                        f0,
                        period,
                        f"wait at s = {s0:.4f} m",
                        duration=delay,
                    )
                )
                notes.append(f"{label}: waits {delay:.3f} s at rest for the moving obstacles")
            parts.append(part)
            lag = max((len(part.t) - 1) * period - timing.duration, 0.0) if dwell_after else 0.0
            piece_timings.append(timing)
            if not timing.law.startswith("casadi"):
                notes.append(f"{label}: the smoothed law failed ({timing.status}); toppra's time-optimal law is used")
        timings.append(
            SubproblemTiming(
                sub.index,
                sub.s_start,
                sub.s_end,
                sum(p.duration for p in piece_timings),
                sum(p.time_optimal for p in piece_timings),
                tuple(piece_timings),
            )
        )
        q_end = result.path.q[-1]
        if sub is not last:
            after = cell.subproblems[sub.index + 1]
            f_in, f_out = _forces_at_end(cell, sub)
            if np.any(f_in != f_out):
                add_dwell(
                    force_dwell(
                        cell,
                        q_end,
                        sub.s_end,
                        after.first,
                        f_in,
                        f_out,
                        period,
                        f"force {np.linalg.norm(f_in):g} -> {np.linalg.norm(f_out):g} N at s = {sub.s_end:.4f} m",
                        segment_before=sub.last,
                        lag=lag,
                    )
                )
    q_end = plan.results[-1].path.q[-1]
    end_force, _ = _forces_at_end(cell, last)
    if np.any(end_force):
        add_dwell(
            force_dwell(
                cell,
                q_end,
                last.s_end,
                last.last,
                end_force,
                np.zeros(3),
                period,
                f"force release at s = {last.s_end:.4f} m",
                lag=lag,
            )
        )
    if task.task.retract is not None:
        parts.append(
            joint_move(
                cell,
                q_end,
                robot.to_model_units(task.task.retract.q),
                task.task.retract,
                period,
                "retract",
                s=last.s_end,
                segment=last.last,
            )
        )
    return TimedTask(tuple(parts), rate, tuple(timings), tuple(notes))
