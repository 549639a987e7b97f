"""The join stage: timed parts, in order, become one trajectory on one period with the tip from the joints."""

from __future__ import annotations

import numpy as np
import pytest

from tcmpc.join import join
from tcmpc.timelaw.law import TimedTask
from tcmpc.trajectory import TrajectoryPart

RATE = 500.0


def _part(robot, label: str, q_active: np.ndarray, first_segment: int) -> TrajectoryPart:
    """A part through the given active configurations (shape (n, nq)), at rest at both ends, with every column
    distinct from sample to sample so that a misplaced sample shows."""
    n = len(q_active)
    rows = np.arange(n, dtype=float)
    q = robot.q_full(q_active)
    qd = np.zeros_like(q)
    qd[1:-1] = 0.1 * (1 + rows[1:-1, None])
    rest = np.zeros(n, dtype=bool)
    rest[[0, -1]] = True
    return TrajectoryPart(
        label,
        rows / RATE,
        0.01 * rows + first_segment,
        q,
        qd,
        -qd,
        np.tile(rows[:, None], (1, q.shape[1])) + first_segment,
        np.column_stack([rows, -rows, rows + first_segment]),
        np.column_stack([rows, rows, -rows]) * 0.5,
        np.full(n, first_segment),
        rest,
    )


@pytest.fixture(scope="module")
def timed(lwr):
    rng = np.random.default_rng(3)
    limits = lwr.limits
    nodes = [limits.lower + rng.random(lwr.nq) * (limits.upper - limits.lower) for _ in range(4)]
    parts = []
    for k, n in enumerate((6, 2, 9)):
        # Each part starts at rest where the one before it ended: the repeated sample is the join's to drop.
        q = np.linspace(nodes[k], nodes[k + 1], n)
        parts.append(_part(lwr, f"part {k + 1}", q, 10 * k))
    return TimedTask(tuple(parts), RATE, ())


def test_one_sample_per_period_from_time_zero(lwr, timed):
    tr = join(timed, lwr)
    assert len(tr) == sum(len(p.t) for p in timed.parts) - (len(timed.parts) - 1)
    np.testing.assert_array_equal(tr.t, np.arange(len(tr)) * (1.0 / RATE))
    assert tr.rate == RATE and tr.joint_names == lwr.joint_names
    assert tr.duration == timed.duration  # the time law's duration is the joined trajectory's, to the bit


def test_the_parts_samples_in_order(lwr, timed):
    tr = join(timed, lwr)
    assert tr.phases == tuple(p.label for p in timed.parts)
    row = 0
    for index, part in enumerate(timed.parts):
        start = 0 if index == 0 else 1
        rows = np.arange(row, row + len(part.t) - start)
        np.testing.assert_array_equal(np.flatnonzero(tr.phase == index), rows)
        for column in ("s", "q", "qd", "qdd", "tau", "tip_d", "force", "segment", "rest"):
            np.testing.assert_array_equal(getattr(tr, column)[rows], getattr(part, column)[start:], err_msg=column)
        # Where two parts meet, the sample they share is the earlier part's last: the later part starts there.
        if index > 0:
            np.testing.assert_array_equal(tr.q[row - 1], part.q[0])
        row = rows[-1] + 1
    assert row == len(tr)
    assert tr.segment.dtype.kind == "i" and tr.rest.dtype == bool


def test_tip_is_the_forward_kinematics_of_q(lwr, timed):
    tr = join(timed, lwr)
    active = tr.q[:, lwr.active_index]
    expected = np.array([lwr.tip_position(q) for q in active])
    np.testing.assert_allclose(tr.tip, expected, atol=1e-12)
