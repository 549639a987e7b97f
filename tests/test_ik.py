"""Position inverse kinematics: converges inside the limits, refuses degenerate input quietly, and the reach ball
holds every tip position the arm can take."""

from __future__ import annotations

import numpy as np
import pytest

from tcmpc.constants import IK_TOLERANCE
from tcmpc.model.ik import random_configurations, reach_ball, solve_position_ik, track_points


def test_reach_ball_holds_every_tip_position(lwr):
    centre, radius = reach_ball(lwr)
    qs = random_configurations(lwr, np.random.default_rng(0), 2000)
    distances = [np.linalg.norm(lwr.tip_position(q) - centre) for q in qs]
    assert max(distances) <= radius
    # and it is not a loose bound: the stretched arm comes close to it
    assert max(distances) > 0.8 * radius


def test_ik_reaches_a_reachable_point_inside_the_limits(lwr):
    q_goal = random_configurations(lwr, np.random.default_rng(1), 1)[0]
    target = lwr.tip_position(q_goal)
    q, error = solve_position_ik(lwr, target, q_goal + 0.1)
    assert error <= IK_TOLERANCE
    assert np.all(q >= lwr.limits.lower) and np.all(q <= lwr.limits.upper)


@pytest.mark.parametrize("target", [(np.nan, 0, 0), (np.inf, 0, 0), (1e308, -1e308, 1e308)])
def test_ik_on_a_degenerate_target_returns_a_failure_not_an_exception(lwr, target):
    with np.errstate(all="raise"):  # no overflow or invalid operation on the way
        q, error = solve_position_ik(lwr, np.array(target, dtype=float), np.zeros(lwr.nq))
    assert error > IK_TOLERANCE and np.all(np.isfinite(q))


def test_tracking_stops_when_its_iteration_budget_is_spent(lwr):
    far = np.array([[5.0, 0.0, 0.0]] * 10)
    solutions, errors = track_points(lwr, far, None, np.random.default_rng(0), restarts=4, max_iterations=250)
    # each failed point costs 5 starts of up to 100 iterations: the first is cut short and not reported
    assert solutions == [] and len(errors) == 0
    solutions, errors = track_points(lwr, far[:2], None, np.random.default_rng(0), restarts=4, max_iterations=10**6)
    assert solutions == [None, None] and np.all(errors > 1.0)
