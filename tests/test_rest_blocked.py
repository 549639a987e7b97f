"""A failed search where the robot must come to rest: the message names the obstacle over the point, its window,
the point and what to change."""

from __future__ import annotations

from collections import Counter

import pytest
from conftest import TASKS

from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.rest_blocked import CANNOT_BRAKE, rest_blocked_note
from tcmpc.plan.result import PlanResult, PlanStatus


@pytest.fixture(scope="module")
def swept_cell():
    """A part crosses the path's end from t = 0.8 to 1.2 s (lint's TC205 example)."""
    task, _ = lint_file(str(TASKS / "bad" / "TC205_rest_point_swept.yaml"))
    return build_workcell(task)


def failed(rejections: Counter, status: PlanStatus = PlanStatus.TIMEOUT) -> PlanResult:
    return PlanResult(status, "dynamic", 0, None, 10, 10, 11, 9, 1.0, rejections, "time limit reached")


def test_braking_at_a_swept_end_names_the_obstacle_its_window_the_point_and_the_fix(swept_cell):
    sub = swept_cell.subproblems[-1]
    note = rest_blocked_note(swept_cell, sub, failed(Counter({(CANNOT_BRAKE, "", 0): 10090})))
    assert note is not None
    assert "'part' from t = 0.8" in note and "to 1.2" in note
    assert "the task's end (s = 0.6000 m, [0.4500, 0.3000, 0.5000])" in note
    assert "planner.sddot_max" in note and "change the obstacle's motion" in note


def test_a_failure_for_other_causes_still_names_the_obstacle_over_the_end(swept_cell):
    note = rest_blocked_note(swept_cell, swept_cell.subproblems[-1], failed(Counter({("collision", "x", 0): 3})))
    assert note is not None and "'part'" in note and CANNOT_BRAKE not in note


def test_nothing_is_added_to_a_success_or_where_no_obstacle_nor_braking_is_at_fault(smooth_cell):
    sub = smooth_cell.subproblems[-1]
    assert rest_blocked_note(smooth_cell, sub, failed(Counter({("collision", "lamp", 0): 3}))) is None
    ok = PlanResult(PlanStatus.EXACT, "dynamic", 0, None, 1, 1, 11, 10, 1.0)
    assert rest_blocked_note(smooth_cell, sub, ok) is None


def test_a_single_braking_rejection_cut_short_by_the_time_limit_is_not_explained(smooth_cell):
    sub = smooth_cell.subproblems[-1]
    assert rest_blocked_note(smooth_cell, sub, failed(Counter({(CANNOT_BRAKE, "", 2): 1}))) is None
    assert rest_blocked_note(smooth_cell, sub, failed(Counter({(CANNOT_BRAKE, "", 2): 50}))) is not None
