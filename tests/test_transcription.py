"""T*_smooth by direct transcription: its law holds every limit at its nodes, is never faster than toppra's nor
slower than the time law it starts from, settles as its grid is refined, is slower under a stricter limit, and
`tcmpc build --reference` records it."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from tcmpc.plan.result import PlannedPath
from tcmpc.timelaw.coefficients import path_dynamics
from tcmpc.timelaw.geometric import JointPath, split_pieces
from tcmpc.timelaw.piece import LawOptions, PieceRequest, prepare_piece, time_piece
from tcmpc.timelaw.reference import TimeOptimal
from tcmpc.timelaw.transcription import (
    CONVERGED,
    checked_dynamics,
    law_start,
    piece_reference,
    smooth_reference,
)

pytestmark = pytest.mark.slow


def _piece(turn: float = 1.0) -> JointPath:
    """A short joint path on the board example's first segment: two joints turn by 0.5 and -0.3 rad (times `turn`)
    as s runs over 0.1 m."""
    fraction = np.linspace(0.0, 1.0, 20)
    q = turn * fraction[:, None] * np.array([[0.5, -0.3, 0.0, 0.0, 0.0, 0.0]]) + np.array(
        [[0.0, 0.6, 0.0, -1.2, 0.0, 0.3]]
    )
    rest = np.zeros(len(q), dtype=bool)
    rest[[0, -1]] = True
    (piece,) = split_pieces(PlannedPath(0.1 * fraction, q, fraction, rest))
    assert isinstance(piece, JointPath)
    return piece


@pytest.fixture(scope="module")
def timed(smooth_cell):
    """The short piece, its toppra law, and the time law's samples of it and timing."""
    piece = _piece()
    sub = smooth_cell.subproblems[0]
    prepared = prepare_piece(smooth_cell, sub, piece, "piece", 1e-3)
    part, timing, _ = time_piece(smooth_cell, PieceRequest(sub, piece, "piece", prepared), LawOptions(1e-3))
    return piece, prepared, part, timing


@pytest.fixture(scope="module")
def solved(smooth_cell, timed):
    piece, prepared, part, _ = timed
    return piece, prepared, piece_reference(smooth_cell, smooth_cell.subproblems[0], piece, prepared, part)


def test_the_minimum_time_holds_every_limit_at_its_nodes_and_is_no_faster_than_toppra(smooth_cell, solved):
    piece, prepared, reference = solved
    law = reference.law
    assert reference.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert reference.duration >= prepared.reference.duration * (1 - 1e-6)
    assert law.lam[0] == pytest.approx(0.0, abs=1e-9) and law.lam[-1] == pytest.approx(piece.length, rel=1e-9)
    assert np.abs(law.lamd[[0, -1]]).max() < 1e-9 and np.abs(law.lamdd[[0, -1]]).max() < 1e-6
    # The limits recomputed at the nodes from the joint path and the path dynamics, not from the interpolants.
    lam = np.clip(law.lam, 0.0, piece.length)
    dynamics = checked_dynamics(smooth_cell, smooth_cell.subproblems[0], piece, lam)
    tau = dynamics.A * law.lamdd[:, None] + dynamics.B * (law.lamd**2)[:, None] + dynamics.C
    assert np.all(np.abs(tau) <= dynamics.tau_max * (1 + 1e-3))
    assert np.all(law.lamd**2 <= dynamics.xmax * (1 + 1e-3))
    q1, q2, q3 = (piece.q(lam, k) for k in (1, 2, 3))
    qdd = q1 * law.lamdd[:, None] + q2 * (law.lamd**2)[:, None]
    assert np.all(np.abs(qdd) <= dynamics.acceleration_max * (1 + 1e-3))
    for ends in (slice(0, -1), slice(1, None)):
        ld, ldd = law.lamd[ends, None], law.lamdd[ends, None]
        jerk = q1[ends] * law.jerk[:, None] + 3 * q2[ends] * ld * ldd + q3[ends] * ld**3
        assert np.all(np.abs(jerk) <= dynamics.jerk_max[ends] * (1 + 1e-2))
    # Between two nodes the torques change at a rate the limit bounds somewhere between them.
    rates = np.abs(np.diff(tau, axis=0)) / law.h
    assert np.all(rates <= np.minimum(dynamics.torque_rate_max[1:], dynamics.torque_rate_max[:-1]) * (1 + 1e-2))


def test_the_limits_are_those_the_law_is_measured_against_not_its_own_reserves(smooth_cell, timed):
    piece, _, _, _ = timed
    cell, sub = smooth_cell, smooth_cell.subproblems[0]
    lam = np.linspace(0.0, piece.length, 51)
    checked = checked_dynamics(cell, sub, piece, lam)
    law = path_dynamics(cell.robot, cell.task, cell.path, cell.forces, sub, piece, lam, cell.limits)
    segments = np.clip(cell.path.segment_index(piece.s(lam)), sub.first, sub.last)
    acceleration, jerk, torque_rate = cell.limits.rates_along(segments)
    assert checked.acceleration_max is not None and checked.jerk_max is not None
    assert checked.torque_rate_max is not None
    np.testing.assert_allclose(checked.acceleration_max, acceleration)
    np.testing.assert_allclose(checked.jerk_max, jerk)
    np.testing.assert_allclose(checked.torque_rate_max, torque_rate)
    velocity, torque = cell.limits.along(segments)
    np.testing.assert_allclose(checked.tau_max, torque * (1 - cell.task.time_law.torque_margin))
    # Every joint's speed at lambda-dot^2 = xmax is within its limit less the margin (without the law's reserve).
    speeds = np.abs(checked.q_prime) * np.sqrt(checked.xmax)[:, None] / (velocity * (1 - cell.limits.velocity_margin))
    assert np.all(speeds <= 1 + 1e-9)
    assert np.all(checked.xmax >= law.xmax) and np.all(checked.xmax <= law.xmax * 1.01)


def test_the_time_law_is_read_back_from_its_samples(smooth_cell, timed):
    piece, _, part, _ = timed
    active = smooth_cell.robot.active_index
    start = law_start(piece, part, active)
    assert start.n == len(part.t) - 1 and start.h * start.n == pytest.approx(part.t[-1])
    assert np.all(np.diff(start.lam) >= 0) and start.lam[-1] == piece.length
    np.testing.assert_allclose(piece.q(start.lam), part.q[:, active], atol=1e-7)
    np.testing.assert_allclose(piece.q(start.lam, 1) * start.lamd[:, None], part.qd[:, active], atol=1e-6)


def test_the_minimum_time_is_no_slower_than_the_time_law_it_starts_from(timed, solved):
    _, _, _, timing = timed
    _, _, reference = solved
    assert reference.duration <= timing.duration


def test_the_grid_is_refined_until_the_minimum_time_settles(smooth_cell, timed, solved):
    piece, prepared, _, _ = timed
    _, _, reference = solved
    assert len(reference.history) >= 2
    assert reference.grid == reference.history[-1][0] and reference.duration == reference.history[-1][1]
    assert [n for n, _ in reference.history] == sorted(n for n, _ in reference.history)
    assert reference.converged
    (_, coarser), (_, finest) = reference.history[-2:]
    assert abs(finest - coarser) <= CONVERGED * finest


def test_the_minimum_time_does_not_depend_on_the_start(smooth_cell, timed, solved):
    piece, prepared, _, _ = timed
    _, _, reference = solved
    lam = np.linspace(0.0, piece.length, 801)
    dynamics = checked_dynamics(smooth_cell, smooth_cell.subproblems[0], piece, lam)
    toppra = TimeOptimal(np.interp(lam, prepared.lam, prepared.reference.x), prepared.reference.duration, 0.0)
    from_toppra = smooth_reference(dynamics, piece.q(lam, 3), toppra)
    assert abs(from_toppra.duration - reference.duration) <= CONVERGED * reference.duration


def test_stricter_rate_limits_or_a_longer_path_take_longer(smooth_cell, solved):
    piece, prepared, reference = solved
    sub = smooth_cell.subproblems[0]
    lam = np.linspace(0.0, piece.length, 801)
    cell = smooth_cell
    dynamics = checked_dynamics(cell, sub, piece, lam)
    warm = TimeOptimal(np.interp(lam, prepared.lam, prepared.reference.x), prepared.reference.duration, 0.0)
    assert dynamics.jerk_max is not None and dynamics.torque_rate_max is not None
    stricter_limits = replace(dynamics, jerk_max=dynamics.jerk_max / 4, torque_rate_max=dynamics.torque_rate_max / 4)
    stricter = smooth_reference(stricter_limits, piece.q(lam, 3), warm)
    assert stricter.duration > reference.duration * 1.01
    longer = _piece(1.5)
    longer_prepared = prepare_piece(cell, sub, longer, "piece", 1e-3)
    assert piece_reference(cell, sub, longer, longer_prepared).duration > reference.duration


def test_build_reference_records_t_smooth_in_plan_json(examples_dir, tmp_path):
    from tcmpc.build import build

    result = build(examples_dir / "cyclic_circle.yaml", tmp_path / "plan", formats=("csv",), reference=True)
    record = json.loads((tmp_path / "plan" / "plan.json").read_text())
    pieces = [p for sp in record["subproblems"] for p in sp["pieces"]]
    assert pieces and all(p["reference_duration"] >= p["time_optimal_duration"] * (1 - 1e-6) for p in pieces)
    motion = sum(p["duration"] for p in pieces)
    smooth = sum(p["reference_duration"] for p in pieces)
    assert record["reference_duration"] == pytest.approx(result.timed.duration - motion + smooth)
    assert record["time_optimal_duration"] <= record["reference_duration"] * (1 + 1e-6)
