"""When a moving obstacle covers a point: the windows bracket the times a straight, uniform motion gives."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from tcmpc.model.scene import SceneObstacle, Shape
from tcmpc.model.sweeps import SWEEP_STEP, covering_windows


def ball(radius: float, times: tuple[float, ...], ys: tuple[float, ...]) -> SceneObstacle:
    poses = tuple(pin.SE3(np.eye(3), np.array([0.0, y, 0.0])) for y in ys)
    return SceneObstacle("ball", Shape("sphere", radius=radius), poses[0], times, poses)


@pytest.mark.parametrize("distance", [0.0, 0.01, 0.05])
def test_a_ball_crossing_a_point_covers_it_while_its_centre_is_within_radius_plus_distance(distance):
    obstacle = ball(0.05, (0.0, 2.0), (1.0, -1.0))  # 1 m/s along y, through the origin at t = 1
    ((first, last),) = covering_windows(obstacle, np.zeros(3), distance)
    half = 0.05 + distance  # [s] at 1 m/s
    slack = SWEEP_STEP  # [s]: one sampled step at 1 m/s
    assert 1.0 - half <= first <= 1.0 - half + slack
    assert 1.0 + half - slack <= last <= 1.0 + half


def test_a_ball_that_stops_on_the_point_covers_it_for_good():
    ((first, last),) = covering_windows(ball(0.05, (1.0, 2.0), (1.0, 0.0)), np.zeros(3), 0.01)
    assert math.isinf(last) and 1.0 < first < 2.0


def test_a_ball_that_starts_on_the_point_covers_it_from_zero():
    ((first, last),) = covering_windows(ball(0.05, (1.0, 2.0), (0.0, 1.0)), np.zeros(3), 0.01)
    assert first == 0.0 and 1.0 < last < 2.0


def test_a_ball_that_never_comes_near_covers_nothing():
    assert covering_windows(ball(0.05, (0.0, 1.0), (1.0, 0.5)), np.zeros(3), 0.01) == ()
