"""People in the cell: the task format's `scene.humans`, the default figure, S_p and the people's obstacles."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXAMPLES

from tcmpc.lint.driver import lint_text
from tcmpc.model.people import (
    DEFAULT_STOPPING_TIME,
    build_people,
    default_figure,
    people_with,
    robot_stopping_time,
)
from tcmpc.model.scene import build_scene
from tcmpc.model.workcell import build_workcell
from tcmpc.task.loader import parse_task
from tcmpc.timelaw.moves import joint_move
from tcmpc.timelaw.separation import (
    SEPARATION_RESERVE,
    SeparationMonitor,
    separation_ratios,
    separation_xmax,
    walker_xmax,
)

BASE = (EXAMPLES / "whiteboard_smooth.yaml").read_text()
SCENE_END = "      normal: [-1, 0, 0]\n"


def with_humans(block: str) -> str:
    """The smooth whiteboard task with a `humans:` block (indented under `scene:`)."""
    assert SCENE_END in BASE
    return BASE.replace(SCENE_END, SCENE_END + "  humans:\n" + block, 1)


STANDING = "    - {name: guest, pose: {xyz: [0.45, 1.5, -0.75]}}\n"


def loaded(text: str):
    task, diagnostics = parse_task(text, "people.yaml")
    assert task is not None, diagnostics
    return task


def test_a_person_loads_with_the_documented_defaults():
    human = loaded(with_humans(STANDING)).scene.humans[0]
    sep = human.separation
    assert human.height == 1.75 and human.parts is None and human.motion is None
    assert (sep.approach_speed, sep.reaction_time, sep.stopping_time) == (1.6, 0.1, None)
    assert (sep.intrusion, sep.sensor_uncertainty, sep.robot_uncertainty) == (0.0, 0.05, 0.01)


def test_the_default_figure_is_a_standing_adult_of_its_height():
    for height in (1.6, 1.75, 1.9):
        parts = {p.name: p for p in default_figure(height)}
        assert set(parts) >= {"legs", "torso", "head", "left upper arm", "left lower arm", "right lower arm"}
        top = max(p.pose.xyz[2] + p.length / 2 + p.radius for p in parts.values())
        assert top == pytest.approx(height, abs=1e-6)  # the crown at the body height
        head = parts["head"]
        assert head.length == 0 and head.pose.xyz[2] - head.radius == pytest.approx(0.870 * height)  # the chin
        # The arms hang from the shoulders, half the shoulder breadth to each side.
        assert parts["left upper arm"].pose.xyz[1] == pytest.approx(0.259 / 2 * height)
        assert parts["right upper arm"].pose.xyz[1] == pytest.approx(-0.259 / 2 * height)


def test_the_protective_distance_follows_iso_ts_15066():
    task = loaded(with_humans(STANDING.replace("}}\n", "}, separation: {stopping_time: 0.3}}\n")))
    [person] = build_people(task.scene, stopping_time=99.0)
    assert person.stopping_time == 0.3  # the task's own wins over the robot's
    rest = 1.6 * (0.1 + 0.3) + 0.0 + 0.05 + 0.01
    assert person.rest_distance == pytest.approx(rest)
    # S_p = S_h + v_r T_r + v_r T_s / 2 + C + Z_d + Z_r; moving away counts as standing still.
    assert person.protective_distance(1.0) == pytest.approx(rest + 0.1 + 0.15)
    assert person.protective_distance(-1.0) == pytest.approx(rest)
    # The speed bound is where S_p meets the distance.
    for d in (0.7, 1.0, 2.0):
        assert person.protective_distance(person.speed_bound(d)) == pytest.approx(d)


def test_the_stopping_time_is_the_slowest_joint_braking_from_its_velocity_limit(lwr):
    t_s = robot_stopping_time(lwr.limits.velocity, lwr.limits.acceleration)
    assert t_s == pytest.approx(float(np.max(lwr.limits.velocity / lwr.limits.acceleration)))
    assert robot_stopping_time(np.ones(3), np.full(3, np.inf)) == DEFAULT_STOPPING_TIME


def test_people_are_obstacles_with_their_own_clearance(lwr):
    task = loaded(with_humans(STANDING))
    scene = build_scene(task.scene, people_with(task.scene, lwr))
    [person] = scene.people
    parts = [o for o in scene.obstacles if o.name.startswith("guest/")]
    assert len(parts) == len(person.parts) == 7
    assert all(scene.clearance_of(o) == person.rest_distance for o in parts)
    assert scene.clearance_of(scene.obstacle("table")) == task.scene.clearance
    # The torso stands where the pose puts the person's frame, 0.53 H to 0.818 H above the floor.
    torso = scene.obstacle("guest/torso").placement(0.0).translation
    assert torso == pytest.approx([0.45, 1.5, -0.75 + (0.530 + 0.818) / 2 * 1.75])


def test_a_walking_person_moves_its_parts_with_its_waypoints(lwr):
    walk = "    - name: walker\n      motion: [{t: 0, xyz: [-1, -1, -0.75]}, {t: 2, xyz: [-1, 1, -0.75], rpy: [0, 0, 90]}]\n"
    task = loaded(with_humans(walk))
    scene = build_scene(task.scene, people_with(task.scene, lwr))
    arm = scene.obstacle("walker/left upper arm")
    assert arm.moving and scene.moving
    # At the end the person faces +y: its left arm is on the -x side.
    assert arm.placement(2.0).translation[:2] == pytest.approx([-1 - 0.259 / 2 * 1.75, 1.0])
    assert arm.placement(5.0).translation == pytest.approx(arm.placement(2.0).translation)


@pytest.mark.parametrize(
    ("edit", "code", "words"),
    [
        ("separation: {approach_speed: -1}", "TC002", "out of range"),
        ("separation: {reaction_tme: 0.1}", "TC002", "did you mean"),
        ("parts: [{name: a, radius: 0, length: 0.5}]", "TC201", "radius"),
        ("parts: [{name: a, radius: 0.1, length: 0.5}, {name: a, radius: 0.1, length: 0.2}]", "TC202", "part name"),
        ("height: 4", "TC002", "out of range"),
        ("motion: [{t: 1, xyz: [0, 2, 0]}, {t: 1, xyz: [0, 3, 0]}]", "TC203", "not after"),
    ],
)
def test_bad_values_get_a_diagnostic_at_the_value(edit, code, words):
    diagnostics = lint_text(with_humans(f"    - {{name: guest, pose: {{xyz: [0.45, 1.5, -0.75]}}, {edit}}}\n"))
    assert any(d.code == code and words in (d.message + (d.hint or "")) for d in diagnostics), diagnostics


def test_a_person_named_like_an_obstacle_is_a_duplicate():
    diagnostics = lint_text(with_humans("    - {name: lamp, pose: {xyz: [0.45, 1.5, -0.75]}}\n"))
    assert [d.code for d in diagnostics] == ["TC202"] and "person name 'lamp'" in diagnostics[0].message


def test_a_person_on_the_path_is_an_error_and_one_beside_it_is_not():
    assert lint_text(with_humans(STANDING)) == []
    near = lint_text(with_humans("    - {name: guest, pose: {xyz: [0.45, 0.9, -0.75]}}\n"))
    assert [d.code for d in near] == ["TC220"] and "s = " in near[0].message


def test_a_walker_crossing_the_start_gets_its_time_window():
    walk = "    - name: walker\n      motion: [{t: 0, xyz: [0.45, -3, -0.75]}, {t: 6, xyz: [0.45, 3, -0.75]}]\n"
    found = lint_text(with_humans(walk))
    assert {d.code for d in found} == {"TC221"} and all(d.severity == "warning" for d in found)
    d = next(d for d in found if "the start" in d.message)
    # The walker is at y = -0.3 (the start's) at t = 2.7 s; the window is around it.
    t0, t1 = (float(x) for x in d.message.split("from t = ")[1].split(" s")[0].split(" to "))
    assert t0 < 2.7 < t1


def test_the_time_law_s_bound_keeps_each_body_within_its_speed_towards_a_standing_person(lwr):
    task = loaded(with_humans("    - {name: guest, pose: {xyz: [0.45, 1.2, -0.75]}}\n"))
    people = people_with(task.scene, lwr)
    monitor = SeparationMonitor(lwr, people)
    rng = np.random.default_rng(0)
    q_init = np.deg2rad(task.robot.q_init)[lwr.active_index]
    q = q_init + rng.normal(0.0, 0.3, (40, len(q_init)))
    q_prime = rng.normal(0.0, 1.0, q.shape)
    x = separation_xmax(task, lwr, q, q_prime, np.full(len(q), np.inf))
    assert np.all(x > 0) and np.isfinite(x).any()
    [person] = people
    ratios = []
    for k in np.flatnonzero(np.isfinite(x)):
        for d, speed in monitor.sample(q[k], q_prime[k] * np.sqrt(x[k]), 0.0)[0]:
            if speed > 0 and d > person.rest_distance:
                ratios.append(speed / float(person.speed_bound(d)))
    # Within the bound at every grid point, and at it (less its reserve) where it binds.
    assert max(ratios) <= 1.0 + 1e-9
    assert max(ratios) == pytest.approx(1.0 - SEPARATION_RESERVE, rel=1e-6)


def test_the_time_law_s_bound_leaves_moving_people_to_the_check_at_the_law_s_own_times(lwr):
    walk = "    - name: walker\n      motion: [{t: 0, xyz: [0.45, 1.2, -0.75]}, {t: 2, xyz: [0.45, 1.5, -0.75]}]\n"
    task = loaded(with_humans(walk))
    q = np.deg2rad(task.robot.q_init)[lwr.active_index][None, :]
    xmax = np.array([4.0])
    assert separation_xmax(task, lwr, q, np.ones_like(q), xmax) is xmax


def test_the_walker_s_bound_at_the_law_s_times_is_a_standing_person_s_where_the_walker_is_then(lwr):
    walk = "    - name: walker\n      motion: [{t: 0, xyz: [0.45, 1.2, -0.75]}, {t: 2, xyz: [0.45, 1.6, -0.75]}]\n"
    cell = build_workcell(loaded(with_humans(walk)))
    rng = np.random.default_rng(1)
    q_init = np.deg2rad(cell.task.robot.q_init)[cell.robot.active_index]
    q = q_init + rng.normal(0.0, 0.2, (12, len(q_init)))
    q_prime = rng.normal(0.0, 1.0, q.shape)
    xmax = np.full(len(q), np.inf)
    bounds = {}
    for t, y in ((0.0, 1.2), (1.0, 1.4), (2.0, 1.6)):
        bound = walker_xmax(cell, q, q_prime, np.full(len(q), t), xmax)
        standing = loaded(with_humans(f"    - {{name: walker, pose: {{xyz: [0.45, {y}, -0.75]}}}}\n"))
        np.testing.assert_allclose(bound, separation_xmax(standing, cell.robot, q, q_prime, xmax), rtol=1e-9)
        bounds[t] = bound
    # Walking away, the walker allows the robot more at every grid point.
    assert np.all(bounds[0.0] <= bounds[1.0]) and np.all(bounds[1.0] <= bounds[2.0])
    assert np.any(bounds[0.0] < bounds[2.0])
    assert walker_xmax(build_workcell(loaded(with_humans(STANDING))), q, q_prime, np.zeros(len(q)), xmax) is None


def test_a_move_towards_a_person_is_slowed_down_until_every_sample_keeps_its_bound():
    text = BASE.replace(
        "  start: [0.45, -0.30, 0.50]", "  start: [0.45, -0.30, 0.50]\n  retract: {q: [-40, -10, 0, 90, 0, -60]}"
    )
    alone = build_workcell(loaded(text))
    near = build_workcell(
        loaded(
            with_humans("    - {name: guest, pose: {xyz: [0.3, -1.34, -0.75]}}\n").replace(
                "  start: [0.45, -0.30, 0.50]",
                "  start: [0.45, -0.30, 0.50]\n  retract: {q: [-40, -10, 0, 90, 0, -60]}",
            )
        )
    )
    robot, move = alone.robot, alone.task.task.retract
    assert move is not None
    q_from, q_home = robot.to_model_units(alone.task.robot.q_init), robot.to_model_units(move.q)
    fast = joint_move(alone, q_from, q_home, move, 0.004, "retract", s=0.0, segment=0)
    slowed = joint_move(near, q_from, q_home, move, 0.004, "retract", s=0.0, segment=0)
    # Timed without the guest, the move goes faster towards them than their separation allows; with them, it is
    # slowed down until no sample does.
    assert separation_ratios(near, fast, 0.0).max() > 1.0
    assert separation_ratios(near, slowed, 0.0).max() <= 1.0
    assert slowed.t[-1] > fast.t[-1]
    np.testing.assert_allclose(slowed.q[-1], fast.q[-1], atol=1e-12)
