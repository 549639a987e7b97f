"""The time law of a whole task: every planned piece timed, force build-ups at rest and moves, as parts in order.

toppra first times every joint path between rests (the grid of each piece's law, and the targets' check); then
each piece gets its rate-limited law (`piece.time_piece`), with waits at rest where moving obstacles need them.
The parts, all sampled on one output period (approach, force build-up, the pieces with their dwells, force
release, retract), are joined into the task's trajectory by the next stage, `tcmpc.join`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from tcmpc.model.split import Subproblem
from tcmpc.model.workcell import Workcell
from tcmpc.plan.driver import TaskPlan
from tcmpc.plan.result import PlannedPath
from tcmpc.trajectory import TrajectoryPart

from .coefficients import segments_of
from .dwell import force_dwell
from .geometric import Dwell, JointPath, split_pieces
from .moves import joint_move
from .piece import LawOptions, PieceRequest, PieceTiming, PreparedPiece, prepare_piece, time_piece
from .reference import TimeLawInfeasible
from .sampling import periods
from .stops import Stop, StopReason, before_piece, between_pieces, inside
from .targets import check_target_profile, check_targets_held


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
    #: The rests inside the trajectory (not at its first or last sample), each with why it is there.
    stops: tuple[Stop, ...] = field(default=())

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


#: The pieces of one subproblem in order: its joint paths between rests and the planner's dwells at rest.
Pieces = list[JointPath | Dwell]


@dataclass(frozen=True)
class _TimedSubproblem:
    """The parts of the task up to and including one subproblem's pieces, the subproblem's timing and notes, and
    how long before the end of its last part its last piece came to rest [s] (0 unless a dwell follows it)."""

    parts: list[TrajectoryPart]
    timing: SubproblemTiming
    notes: tuple[str, ...]
    lag: float
    stops: tuple[Stop, ...] = ()


def piece_label(sub: Subproblem, k: int, pieces: int) -> str:
    """The label of piece k (0-based, among the subproblem's `pieces` joint paths and dwells) of a subproblem."""
    return f"subproblem {sub.index + 1}" + (f" piece {k + 1}" if pieces > 1 else "")


def _clock(parts: list[TrajectoryPart], period: float) -> float:
    """When the last of the parts ends [s]."""
    return sum((len(p.t) - 1) * period for p in parts)


def _rest_began(parts: list[TrajectoryPart], period: float) -> float:
    """When the robot came to the rest the parts end in [s]: the end of the last part that moves."""
    moving = [k for k, p in enumerate(parts) if not p.rest.all()]
    return _clock(parts[: moving[-1] + 1], period) if moving else 0.0


def _stop_reason(sub: Subproblem, pieces: Pieces, k: int, waits: bool) -> StopReason:
    """Why the robot rests before piece k of `sub` (`waits`: the time law waits there for moving obstacles)."""
    if waits:
        return StopReason.WAIT
    before, dwell = before_piece(pieces, k)
    if before is None:
        return StopReason.TASK_START if sub.index == 0 else StopReason.STOP
    after = pieces[k]
    assert isinstance(after, JointPath), "a rest is recorded before a joint path"
    return between_pieces(before, after, dwell)


def _prepared_pieces(
    cell: Workcell, split: list[tuple[Subproblem, Pieces]], period: float
) -> dict[tuple[int, int], PreparedPiece]:
    """toppra on every joint path of the task, by (subproblem index, piece index).

    Raises:
        SpeedTargetUnreachable: holding a segment's speed target exceeds a limit on one of the paths.
    """
    prepared = {}
    for sub, pieces in split:
        for k, piece in enumerate(pieces):
            if not isinstance(piece, Dwell):
                label = piece_label(sub, k, len(pieces))
                ready = prepare_piece(cell, sub, piece, label, period)
                lam = ready.lam
                s = piece.s(lam)
                segments = segments_of(cell.path, sub, s)
                check_target_profile(cell.task, cell.robot, cell.limits, ready.dynamics, segments, s, piece.q(lam))
                prepared[(sub.index, k)] = ready
    return prepared


def _dwell_part(cell: Workcell, sub: Subproblem, dwell: Dwell, period: float, lag: float) -> TrajectoryPart:
    duration = dwell.t1 - dwell.t0
    n = periods(duration, period)
    segment = int(segments_of(cell.path, sub, np.array([dwell.s]))[0])
    force = cell.forces(dwell.s, segment)
    return force_dwell(cell, dwell.q, dwell.s, segment, force, force, period, "wait", duration=n * period, lag=lag)


def _wait_before(cell: Workcell, sub: Subproblem, piece: JointPath, delay: float, period: float) -> TrajectoryPart:
    """Standing at the start of `piece` for `delay` [s] while the moving obstacles pass."""
    s0 = float(piece.s(np.array([0.0]))[0])
    segment = int(segments_of(cell.path, sub, np.array([s0]))[0])
    f0 = cell.forces(s0, segment)
    q0 = piece.q(np.array([0.0]))[0]
    return force_dwell(cell, q0, s0, segment, f0, f0, period, f"wait at s = {s0:.4f} m", duration=delay)


def _forces_at_end(cell: Workcell, sub: Subproblem) -> tuple[np.ndarray, np.ndarray]:
    """The desired force just before and just after the end of `sub` [N]; after the task's last subproblem, none."""
    f_in = cell.forces(sub.s_end, sub.last)
    if sub is cell.subproblems[-1]:
        return f_in, np.zeros(3)
    return f_in, cell.forces(sub.s_end, cell.subproblems[sub.index + 1].first)


def _dwell_follows(cell: Workcell, sub: Subproblem, pieces: Pieces, k: int) -> bool:
    """Whether the robot stays at rest after piece k (a dwell of the planner, a force change, the task's end)."""
    if cell.scene.moving:
        return False  # with moving obstacles the next piece's wait replaces the planner's dwells
    if k + 1 < len(pieces):
        return isinstance(pieces[k + 1], Dwell)
    if sub is cell.subproblems[-1] and cell.task.task.retract is None:
        return True  # the task ends: its last samples hold the robot at rest
    f_in, f_out = _forces_at_end(cell, sub)
    return bool(np.any(f_in != f_out))


def _continue_rest(piece: TrajectoryPart, dwell: TrajectoryPart) -> TrajectoryPart:
    """The piece's last sample, at rest, already belongs to the dwell that began between it and the sample before
    (same configuration): the piece with the dwell's force, holding torque and segment there, so the joined samples
    agree."""
    force, tau, segment = piece.force.copy(), piece.tau.copy(), piece.segment.copy()
    force[-1] = dwell.force[0]
    tau[-1] = dwell.tau[0]
    segment[-1] = dwell.segment[0]
    return replace(piece, force=force, tau=tau, segment=segment)


def _followed_by(parts: list[TrajectoryPart], lag: float, dwell: TrajectoryPart) -> list[TrajectoryPart]:
    """The parts and a dwell at rest after them; a dwell that began `lag` [s] before its first sample takes over the
    last sample of the piece before it."""
    if lag > 0.0:
        return [*parts[:-1], _continue_rest(parts[-1], dwell), dwell]
    return [*parts, dwell]


def _start(cell: Workcell, q_start: np.ndarray, period: float) -> list[TrajectoryPart]:
    """The approach move to the first planned configuration, and the force build-up at s = 0 [rad, s]."""
    task, first = cell.task, cell.subproblems[0]
    parts = []
    if task.task.approach is not None:
        q_home = cell.robot.to_model_units(task.task.approach.q)
        parts.append(
            joint_move(cell, q_home, q_start, task.task.approach, period, "approach", s=0.0, segment=first.first)
        )
    start_force = cell.forces(0.0, first.first)
    if np.any(start_force):
        label = "force build-up at s = 0"
        parts.append(force_dwell(cell, q_start, 0.0, first.first, np.zeros(3), start_force, period, label))
    return parts


def _time_subproblem(
    cell: Workcell,
    sub: Subproblem,
    pieces: Pieces,
    prepared: dict[tuple[int, int], PreparedPiece],
    law: LawOptions,
    parts: list[TrajectoryPart],
    lag: float,
) -> _TimedSubproblem:
    """Every piece of one subproblem timed after `parts` (whose last piece came to rest `lag` [s] before its end),
    with the planner's dwells between them, or the waits the moving obstacles need before them."""
    period = law.period
    timings: list[PieceTiming] = []
    notes: list[str] = []
    stops: list[Stop] = []
    for k, piece in enumerate(pieces):
        if isinstance(piece, Dwell):
            if not cell.scene.moving:  # with moving obstacles the next piece's wait replaces the planner's
                parts, lag = _followed_by(parts, lag, _dwell_part(cell, sub, piece, period, lag)), 0.0
            continue
        ready = prepared[(sub.index, k)]
        dwell_after = _dwell_follows(cell, sub, pieces, k)
        label = piece_label(sub, k, len(pieces))
        request = PieceRequest(sub, piece, label, ready, _clock(parts, period), dwell_after)
        part, timing, delay = time_piece(cell, request, law)
        s0 = float(piece.s(np.array([0.0]))[0])
        segment = int(segments_of(cell.path, sub, np.array([s0]))[0])
        reason = _stop_reason(sub, pieces, k, delay >= period / 2)
        stops.append(Stop(_rest_began(parts, period), s0, segment, reason))
        if delay >= period / 2:
            parts = [*parts, _wait_before(cell, sub, piece, delay, period)]
            notes.append(f"{label}: waits {delay:.3f} s at rest for the moving obstacles")
        parts = [*parts, part]
        # A piece followed by a dwell at rest ends when its law does, between two samples; the dwell starts there
        # (`lag` before its first sample), so the two share one rounding up to a whole period instead of two.
        lag = max((len(part.t) - 1) * period - timing.duration, 0.0) if dwell_after else 0.0
        timings.append(timing)
        if timing.law == "casadi, slowed down":
            notes.append(f"{label}: the rate-limited law is slowed down uniformly to hold every limit")
    duration, time_optimal = sum(p.duration for p in timings), sum(p.time_optimal for p in timings)
    subproblem = SubproblemTiming(sub.index, sub.s_start, sub.s_end, duration, time_optimal, tuple(timings))
    return _TimedSubproblem(parts, subproblem, tuple(notes), lag, tuple(stops))


def _force_change(
    cell: Workcell, sub: Subproblem, q_end: np.ndarray, period: float, lag: float
) -> TrajectoryPart | None:
    """The change of the desired force at rest between `sub` and the next subproblem, if it changes there."""
    f_in, f_out = _forces_at_end(cell, sub)
    if not np.any(f_in != f_out):
        return None
    label = f"force {np.linalg.norm(f_in):g} -> {np.linalg.norm(f_out):g} N at s = {sub.s_end:.4f} m"
    after = cell.subproblems[sub.index + 1]
    # The rows belong to the segment whose contact presses the force: a release at the end of a contact segment is
    # that segment's, not the free segment's that follows it.
    pressing = after.first if np.any(f_out) else sub.last
    return force_dwell(cell, q_end, sub.s_end, pressing, f_in, f_out, period, label, segment_before=sub.last, lag=lag)


def _end(
    cell: Workcell, q_end: np.ndarray, period: float, parts: list[TrajectoryPart], lag: float
) -> list[TrajectoryPart]:
    """The parts followed by the force release at the task's end and the retract move [rad, s]."""
    task, last = cell.task, cell.subproblems[-1]
    end_force, _ = _forces_at_end(cell, last)
    if np.any(end_force):
        label = f"force release at s = {last.s_end:.4f} m"
        release = force_dwell(cell, q_end, last.s_end, last.last, end_force, np.zeros(3), period, label, lag=lag)
        parts = _followed_by(parts, lag, release)
    if task.task.retract is not None:
        q_home = cell.robot.to_model_units(task.task.retract.q)
        retract = joint_move(
            cell,
            q_end,
            q_home,
            task.task.retract,
            period,
            "retract",
            s=last.s_end,
            segment=last.last,
            t_offset=_clock(parts, period),  # the moving obstacles and people where they are when it starts
        )
        parts = [*parts, retract]
    return parts


def _planned_paths(cell: Workcell, plan: TaskPlan) -> list[PlannedPath]:
    """Every subproblem's planned path, in order.

    Raises:
        TimeLawInfeasible: a subproblem has no planned path (the planner failed there; plan again first).
    """
    paths = []
    for sub, result in zip(cell.subproblems, plan.results):
        if result.path is None:
            raise TimeLawInfeasible(f"subproblem {sub.index + 1} has no planned path to time; plan the task again")
        paths.append(result.path)
    return paths


def time_task(
    cell: Workcell,
    plan: TaskPlan,
    *,
    rate: float | None = None,
    reference_only: bool = False,
) -> TimedTask:
    """Time every subproblem of a planned task, with force build-ups at rest and the moves, as parts in order.

    With `reference_only`, every piece gets toppra's time-optimal law as it is (the baseline the rate-limited law
    is compared with; its torques are not checked between grid points, its rates not at all).
    """
    task = cell.task
    rate = rate or task.output.rate
    period = 1.0 / rate
    paths = _planned_paths(cell, plan)
    split = [(sub, split_pieces(path)) for sub, path in zip(cell.subproblems, paths)]
    prepared = _prepared_pieces(cell, split, period)
    law = LawOptions(period, reference_only)
    parts = _start(cell, paths[0].q[0], period)
    timings: list[SubproblemTiming] = []
    notes: list[str] = []
    stops: list[Stop] = []
    lag = 0.0
    for (sub, pieces), path in zip(split, paths):
        subproblem = _time_subproblem(cell, sub, pieces, prepared, law, parts, lag)
        parts, lag = subproblem.parts, subproblem.lag
        timings.append(subproblem.timing)
        notes += subproblem.notes
        stops += subproblem.stops
        if sub is not cell.subproblems[-1]:
            change = _force_change(cell, sub, path.q[-1], period, lag)
            if change is not None:
                parts, lag = _followed_by(parts, lag, change), 0.0
    parts = _end(cell, paths[-1].q[-1], period, parts, lag)
    if task.task.retract is not None:  # the task's end is a rest inside the trajectory, before the retract move
        last = cell.subproblems[-1]
        stops.append(Stop(_rest_began(parts[:-1], period), last.s_end, last.last, StopReason.TASK_END))
    if not reference_only:
        check_targets_held(task, cell.robot, cell.limits, tuple(parts))
    duration = _clock(parts, period)
    return TimedTask(tuple(parts), rate, tuple(timings), tuple(notes), inside(stops, duration, period))
