"""The build's quality figures: the time law's stops are the rests the certificate counts in the exported
trajectory, plan.json records them and the per-obstacle clearances, and the summary names them all."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from conftest import EXAMPLES

from tcmpc.model.robot import body_labels
from tcmpc.summary import summary_lines
from tcmpc.timelaw.stops import StopReason
from tcmpc.verify.tool_tilt import tool_tilt

pytestmark = pytest.mark.slow


@pytest.fixture(params=["smooth", "nonsmooth"])
def built(request):
    return request.getfixturevalue(f"built_{request.param}")


def test_the_time_laws_stops_are_the_rests_the_certificate_counts(built):
    result, _ = built
    stops, rests, period = result.timed.stops, result.certificate.rests, result.trajectory.period
    assert len(stops) == len(rests)
    for stop, rest in zip(stops, rests):
        assert abs(stop.time - rest.start) <= 2 * period
        # the same point: within what the tip covers in the two periods the times may differ by, coming to rest
        assert stop.s == pytest.approx(rest.s, abs=1e-6)


def test_every_stop_the_task_sets_is_a_stop_asked_for_at_its_point(built_nonsmooth):
    result, _ = built_nonsmooth
    asked = [s for s in result.timed.stops if s.reason is StopReason.STOP]
    assert [s.s for s in asked] == pytest.approx([sub.s_end for sub in result.cell.subproblems[:-1]])
    assert all(s.asked for s in asked)


def test_plan_json_records_the_stops_and_the_clearance_to_each_obstacle(built):
    result, folder = built
    content = json.loads((folder / "plan.json").read_text())
    stops = content["stops"]
    assert stops["asked"] + stops["added"] == len(stops["list"]) == len(result.timed.stops)
    assert {s["reason"] for s in stops["list"]} <= {r.value for r in StopReason}
    certificate = content["certificate"]
    by_obstacle = certificate["clearance_by_obstacle"]
    assert set(by_obstacle) == {o.name for o in result.cell.scene.obstacles}
    # the global minimum also covers the pairs of bodies: no obstacle's is below it
    assert min(v["value"] for v in by_obstacle.values()) >= certificate["clearance_min"]["value"]
    bodies = set(body_labels(result.cell.robot)) | {"tool shaft"}
    assert all(v["subject"] in bodies and 0 <= v["time"] <= content["duration"] for v in by_obstacle.values())
    assert len(certificate["rests"]) == len(stops["list"])


def test_the_largest_tilt_is_on_a_contact_segment_and_the_tilt_from_the_outward_normal_its_supplement(built):
    result, _ = built
    cell, tr = result.cell, result.trajectory
    tilt = tool_tilt(cell.robot, cell.scene, cell.task, tr)
    on_contact = np.array([k >= 0 and cell.task.task.path[k].contact is not None for k in tr.segment])
    assert np.array_equal(~np.isnan(tilt), on_contact)
    largest = result.certificate.tool_tilt_max
    assert largest is not None and largest.value == pytest.approx(np.nanmax(tilt)) and 0 <= largest.value <= math.pi
    flipped = {n: dataclasses.replace(s, normal=-s.normal) for n, s in cell.scene.surfaces.items()}
    other = tool_tilt(cell.robot, dataclasses.replace(cell.scene, surfaces=flipped), cell.task, tr)
    assert np.allclose((tilt + other)[on_contact], math.pi)


def test_the_summary_names_the_stops_every_obstacle_the_ratios_and_the_tilt(built):
    result, _ = built
    lines = summary_lines(result.timed, result.certificate, result.cell.scene.clearance)
    text = "\n".join(lines)
    assert lines[0] == "quality:" and all(line.startswith("  ") for line in lines[1:])
    assert f"stops asked for: {sum(s.asked for s in result.timed.stops)}" in text
    assert f"stops added: {sum(not s.asked for s in result.timed.stops)}" in text
    for obstacle in result.cell.scene.obstacles:
        assert any(line.split()[0] == obstacle.name for line in lines)
    assert "torque" in text and "velocity" in text and "tool tilt" in text
    depth = result.certificate.contact_depth_max
    assert depth is not None and f"deepest tool in its contact obstacle: {depth.value * 1000:.2f} mm of 0.5 mm" in text


def test_progress_does_not_change_the_plan(built_smooth, tmp_path):
    from tcmpc.build import build

    _, folder = built_smooth
    calls = []
    build(EXAMPLES / "whiteboard_smooth.yaml", tmp_path / "plan", progress=lambda *a: calls.append(a))
    assert calls
    assert (tmp_path / "plan" / "plan.json").read_bytes() == (folder / "plan.json").read_bytes()
