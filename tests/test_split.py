"""Splitting at stops and the transition analysis."""

from __future__ import annotations

import pytest

from tcmpc.model.forces import ForceProfile
from tcmpc.model.paths import build_path
from tcmpc.model.scene import build_scene
from tcmpc.model.split import split
from tcmpc.model.transitions import junctions


def test_smooth_example_is_one_subproblem_with_two_smooth_transitions(smooth_task):
    path = build_path(smooth_task.task)
    [sub] = split(smooth_task, path)
    assert (sub.first, sub.last, sub.s_start) == (0, 2, 0.0) and sub.s_end == pytest.approx(path.length)
    found = junctions(smooth_task, path, build_scene(smooth_task.scene), ForceProfile(smooth_task, path))
    assert [j.transition for j in found] == ["make", "break"]
    assert all(j.smooth and j.force_ok and not j.stop for j in found)


def test_nonsmooth_example_is_three_subproblems_meeting_at_rest(nonsmooth_task):
    path = build_path(nonsmooth_task.task)
    subs = split(nonsmooth_task, path)
    assert [(s.first, s.last) for s in subs] == [(0, 0), (1, 1), (2, 2)]
    for a, b in zip(subs, subs[1:]):
        assert a.s_end == b.s_start
    found = junctions(nonsmooth_task, path, build_scene(nonsmooth_task.scene), ForceProfile(nonsmooth_task, path))
    assert [(j.transition, j.smooth, j.stop) for j in found] == [("make", False, True), ("break", False, True)]
    assert found[0].force_out == 10.0  # built up at rest
