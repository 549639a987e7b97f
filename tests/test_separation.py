"""Speed and separation monitoring end to end: the example with people builds and verifies, the certificate's check
fails when a person comes closer than the plan allowed for, and the time law slows down for people.

The example is built once for the module. Its planned joint path is also timed in other workcells: without the
people (the same path as fast as the limits allow), and with the colleague 20 cm closer, so that what the time law
does for people is compared on one path (the planner may find another branch for another scene).
"""

from __future__ import annotations

import dataclasses

import pytest
from conftest import EXAMPLES, task_variant

from tcmpc.backends.separation import fastest_approach
from tcmpc.build import build
from tcmpc.compliance import compliant_references
from tcmpc.join import join
from tcmpc.model.workcell import build_workcell
from tcmpc.task import model as tm
from tcmpc.task.loader import load_task
from tcmpc.timelaw.law import time_task
from tcmpc.verify.context import check_context
from tcmpc.verify.separation import check_separation

pytestmark = pytest.mark.slow

EXAMPLE = EXAMPLES / "whiteboard_with_person.yaml"
COLLEAGUE = "pose: {xyz: [0.45, 1.55, -0.75], rpy: [0, 0, -90]}"
#: The colleague 20 cm closer to the path's end.
CLOSER = "pose: {xyz: [0.45, 1.35, -0.75], rpy: [0, 0, -90]}"
#: The visitor's walk 20 cm closer to the path's end and the robot's side.
VISITOR_CLOSER = {"[0.1, 1.3, -0.75]": "[0.1, 1.1, -0.75]", "[-1.1, 1.3, -0.75]": "[-1.1, 1.1, -0.75]"}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return build(EXAMPLE, tmp_path_factory.mktemp("people") / "plan")


@pytest.fixture(scope="module")
def without_people(built):
    """The example's planned path timed in the same workcell without its people."""
    task = built.cell.task
    cell = build_workcell(dataclasses.replace(task, scene=dataclasses.replace(task.scene, humans=())))
    return compliant_references(cell, join(time_task(cell, built.plan), cell.robot))


def closer_cell(tmp_path, edits=None):
    task, diagnostics = load_task(task_variant(EXAMPLE, tmp_path, edits or {COLLEAGUE: CLOSER}))
    assert task is not None, diagnostics
    return build_workcell(task)


def test_the_example_builds_and_its_certificate_checks_every_person(built):
    certificate = built.certificate
    assert certificate.passed, certificate.failures
    assert set(certificate.people) == {"colleague", "visitor"}
    for figures in certificate.people.values():
        assert figures["margin_min"] >= -1e-6
        assert figures["separation_min"] <= figures["distance"] + 1e-12
        assert figures["protective_distance"] > 0.6  # S_p is at least its value at rest, 0.63 m here


def test_moved_20_cm_closer_the_colleague_is_kept_by_the_same_path_retimed_for_them(built, tmp_path):
    cell = closer_cell(tmp_path)
    trajectory = compliant_references(cell, join(time_task(cell, built.plan), cell.robot))
    result = check_separation(check_context(cell, trajectory))
    assert result is not None and result.passed
    assert result.details["colleague"]["margin_min"] >= -1e-6


def test_a_person_far_away_passes_the_check_and_one_near_fails_it_naming_the_worst_case(built, without_people):
    task = built.cell.task
    results = {}
    for name, y in (("far", 4.0), ("near", 1.3)):
        human = tm.Human(name, tm.Pose((0.45, y, -0.75)))
        cell = build_workcell(dataclasses.replace(task, scene=dataclasses.replace(task.scene, humans=(human,))))
        results[name] = check_separation(check_context(cell, without_people))
    far, near = results["far"], results["near"]
    assert far is not None and far.passed and far.worst > 0
    assert near is not None and not near.passed and near.worst < 0
    figures = near.details["near"]
    # The worst case: where, which body, the distance and S_p, and S_p above its value at rest there.
    assert figures["margin_min"] == pytest.approx(figures["distance"] - figures["protective_distance"])
    assert figures["protective_distance"] > 0.63 and figures["body"] in near.where.subject
    assert near.where.time == figures["time"]


def test_the_plan_slows_down_where_the_visitor_walks_past(built, without_people):
    cell = built.cell
    # The same path timed without people goes faster towards the visitor than their separation allows; timed
    # with them, it keeps it, and its largest speed towards them while within 1.5 m is lower.
    result = check_separation(check_context(cell, without_people))
    assert result is not None and not result.passed
    assert any("visitor" in failure.subject for failure in result.failures)
    assert fastest_approach(cell, built.trajectory, "visitor", 1.5) < fastest_approach(
        cell, without_people, "visitor", 1.5
    )
    assert built.trajectory.duration > without_people.duration


def test_moved_20_cm_closer_the_visitor_fails_the_certificate_of_the_plan_made_for_it(built, tmp_path):
    result = check_separation(check_context(closer_cell(tmp_path, VISITOR_CLOSER), built.trajectory))
    assert result is not None and not result.passed
    assert any("visitor" in failure.subject for failure in result.failures)
