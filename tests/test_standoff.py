"""How fast a reference may stand off a pressed surface: durations that keep the joints within the limits' share."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import example_cell

from tcmpc.compliance import _corrected
from tcmpc.join import tip_positions
from tcmpc.model.forces import smoothstep
from tcmpc.model.standoff import StandoffTimes, build_up_for_closing, standoff_times

HEIGHT = 5e-4
PERIOD = 1e-3


@pytest.fixture(scope="module")
def cell():
    return example_cell("whiteboard_nonsmooth")


def _q_init(cell) -> np.ndarray:
    """The example's q_init, full model [rad]."""
    return cell.robot.q_full(cell.robot.to_model_units(np.asarray(cell.task.robot.q_init, dtype=float)))


def _moved(cell, q, normal, height: np.ndarray) -> np.ndarray:
    """The joints' moves [rad] that put the tip `height` [m] along `normal` off where it is at q, shape (n, nq)."""
    tip = tip_positions(cell.robot, q[None, :])[0]
    return np.array([_corrected(cell.robot, q, tip + h * normal) - q for h in height])[:, cell.robot.active_index]


def test_a_smoothstep_over_the_duration_keeps_every_joint_within_its_share(cell):
    q = _q_init(cell)
    normal = np.array([-1.0, 0.0, 0.0])
    acceleration, jerk, torque_rate = cell.limits.margin_shares(np.array([0]))
    times = standoff_times(cell.robot, q, normal, HEIGHT, acceleration[0], jerk[0], torque_rate[0])
    assert 0.0 < times.duration < np.inf
    for length, height in (
        (times.duration, HEIGHT),
        (0.5 * times.duration, times.scale(0.5 * times.duration) * HEIGHT),
    ):
        t = np.arange(0.0, length + PERIOD / 2, PERIOD)
        dq = _moved(cell, q, normal, height * smoothstep(t / length))
        qdd = np.diff(dq, 2, axis=0) / PERIOD**2
        qddd = np.diff(qdd, axis=0) / PERIOD
        # Every joint within its share; the one that sets the duration (or the scale) reaches it.
        assert np.all(np.abs(qdd) <= 1.001 * acceleration[0])
        assert np.all(np.abs(qddd) <= 1.02 * jerk[0])
        model = cell.robot.full_model
        inertia = pin.crba(model, model.createData(), q)
        inertia = np.triu(inertia) + np.triu(inertia, 1).T
        tau_rate = qddd @ inertia[:, cell.robot.active_index].T  # at rest: the torque moves by M q-ddd [Nm/s]
        assert np.all(np.abs(tau_rate) <= 1.02 * torque_rate[0])
        tightest = max(
            np.abs(r / share).max() for r, share in zip((qdd, qddd, tau_rate), (acceleration, jerk, torque_rate))
        )
        assert tightest > 0.85  # the jerk peaks at the smoothstep's ends, which samples 1 ms apart average over


def test_no_share_left_means_no_stand_off(cell):
    q = _q_init(cell)
    acceleration, jerk, torque_rate = cell.limits.margin_shares(np.array([0]))
    times = standoff_times(
        cell.robot, q, np.array([-1.0, 0, 0]), HEIGHT, 0.0 * acceleration[0], jerk[0], torque_rate[0]
    )
    assert times.duration == np.inf and times.scale(1.0) == 0.0
    assert build_up_for_closing(times, 1e-5, 0.05) == 0.0


def test_a_build_up_leaves_the_closing_its_duration_before_the_force_makes_the_contact():
    times = StandoffTimes(HEIGHT, 0.1, 0.05, 0.05)
    closed, share = 0.5 / 3e4, 0.05
    length = build_up_for_closing(times, closed, share)
    # The force (a smoothstep from 0 over `length`) reaches `share` of its value where a closing over the
    # duration has `closed` left.
    x = np.linspace(0.0, 1.0, 100001)
    contact = x[np.flatnonzero(smoothstep(x) >= share)[0]] * length
    assert HEIGHT * (1.0 - smoothstep(contact / times.duration)) == pytest.approx(closed, rel=1e-3)
