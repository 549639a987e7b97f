"""The ros2 format against its real readers: rosbags reads trajectory.mcap back, PyYAML (what ros2cli parses a goal
with) reads follow_joint_trajectory.yaml, and both agree with trajectory.csv."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import yaml
from conftest import EXAMPLES
from hypothesis import given
from hypothesis import strategies as st

from tcmpc.backends import ros2
from tcmpc.backends.csv_ import read_csv

TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    """The cyclic example (the fastest to build) with the CSV and the ros2 files: (BuildResult, folder)."""
    from tcmpc.build import build

    folder = tmp_path_factory.mktemp("ros2") / "plan"
    return build(EXAMPLES / "cyclic_circle.yaml", folder, formats=("csv", "ros2")), folder


@pytest.fixture(scope="module")
def table(plan):
    _, folder = plan
    names, values = read_csv(folder / "trajectory.csv")
    joints = json.loads((folder / "plan.json").read_text())["robot"]["joints"]

    def column(name: str) -> np.ndarray:
        return values[:, names.index(name)]

    def block(prefix: str) -> np.ndarray:
        return np.column_stack([column(f"{prefix}_{j}") for j in joints])

    return joints, column, block


def _messages(folder):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(folder / ros2.BAG) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        messages = [(c.topic, t, store.deserialize_cdr(raw, c.msgtype)) for c, t, raw in reader.messages()]
    return topics, messages


def _seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


@pytest.mark.slow
def test_bag_holds_the_joint_trajectory_of_the_csv(plan, table):
    result, folder = plan
    joints, column, block = table
    assert result.files == ("trajectory.csv", ros2.BAG, ros2.GOAL)
    topics, messages = _messages(folder)
    assert topics == {
        ros2.TRAJECTORY_TOPIC: "trajectory_msgs/msg/JointTrajectory",
        ros2.WRENCH_TOPIC: "geometry_msgs/msg/WrenchStamped",
    }
    [(_, logged, trajectory)] = [m for m in messages if m[0] == ros2.TRAJECTORY_TOPIC]
    assert logged == 0 and _seconds(trajectory.header.stamp) == 0.0
    assert list(trajectory.joint_names) == joints == list(result.trajectory.joint_names)
    points = trajectory.points
    assert len(points) == len(column("time"))
    for field, prefix in (("positions", "q"), ("velocities", "qd"), ("accelerations", "qdd"), ("effort", "tau")):
        bag = np.array([getattr(p, field) for p in points])
        assert bag.shape == block(prefix).shape
        assert np.abs(bag - block(prefix)).max() <= TOLERANCE, field
    times = np.array([_seconds(p.time_from_start) for p in points])
    assert np.abs(times - column("time")).max() <= TOLERANCE


@pytest.mark.slow
def test_bag_holds_the_desired_wrench_at_every_sample(plan, table):
    _, folder = plan
    _, column, _ = table
    _, messages = _messages(folder)
    wrenches = [(t, m) for topic, t, m in messages if topic == ros2.WRENCH_TOPIC]
    assert len(wrenches) == len(column("time"))
    logged = np.array([t for t, _ in wrenches]) * 1e-9
    stamped = np.array([_seconds(m.header.stamp) for _, m in wrenches])
    assert np.abs(logged - column("time")).max() <= TOLERANCE
    assert np.abs(stamped - column("time")).max() <= TOLERANCE
    assert {m.header.frame_id for _, m in wrenches} == {ros2.WRENCH_FRAME}
    for axis in "xyz":
        force = np.array([getattr(m.wrench.force, axis) for _, m in wrenches])
        assert np.abs(force - column(f"force_{axis}")).max() <= TOLERANCE, axis
        assert all(getattr(m.wrench.torque, axis) == 0.0 for _, m in wrenches)
    assert np.abs(column("force_x")).max() > 1.0  # the cyclic task presses on the board: the check has content


@pytest.mark.slow
def test_goal_is_what_ros2_action_send_goal_reads(plan, table):
    _, folder = plan
    joints, column, block = table
    text = (folder / ros2.GOAL).read_text()
    assert len(text.encode()) < 128 * 1024  # one command-line argument on Linux
    goal = yaml.safe_load(text)
    assert set(goal) == {"trajectory"}
    assert goal["trajectory"]["joint_names"] == joints
    points = goal["trajectory"]["points"]
    rows = ros2.goal_rows(plan[0].trajectory)
    assert len(points) == len(rows) and rows[0] == 0 and rows[-1] == len(column("time")) - 1
    spacing = np.diff(column("time")[rows])
    assert spacing[:-1] == pytest.approx(ros2.GOAL_PERIOD, abs=1e-9) and 0 < spacing[-1] <= ros2.GOAL_PERIOD + 1e-9
    for field, prefix in (("positions", "q"), ("velocities", "qd"), ("accelerations", "qdd"), ("effort", "tau")):
        values = [p[field] for p in points]
        assert all(isinstance(v, float) for row in values for v in row), field  # not strings such as '1e-05'
        np.testing.assert_array_equal(np.array(values), block(prefix)[rows])
    times = np.array([p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points])
    assert np.abs(times - column("time")[rows]).max() <= TOLERANCE


@pytest.mark.slow
def test_same_trajectory_same_bytes(plan, tmp_path):
    result, folder = plan
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        ros2.write_ros2(result.trajectory, tmp_path / name)
    for file in (ros2.BAG, ros2.GOAL):
        assert (
            (tmp_path / "a" / file).read_bytes() == (tmp_path / "b" / file).read_bytes() == (folder / file).read_bytes()
        )
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted([ros2.BAG, ros2.GOAL])  # no scratch left


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_goal_numbers_read_back_exactly_as_floats(x):
    value = yaml.safe_load(ros2.yaml_float(x))
    assert isinstance(value, float) and value == x


def test_joint_names_stay_strings():
    names = ["on", "1", "it's", "A1"]
    assert yaml.safe_load("[" + ", ".join(ros2.yaml_string(n) for n in names) + "]") == names


def test_without_rosbags_the_build_stops_before_planning_and_names_the_fix(monkeypatch, tmp_path):
    from tcmpc.build import build

    monkeypatch.setitem(sys.modules, "rosbags.rosbag2", None)  # import fails as when rosbags is not installed
    with pytest.raises(ros2.MissingRosbags, match=r"pip install 'tcmpc\[ros2\]'"):
        build(EXAMPLES / "cyclic_circle.yaml", tmp_path / "plan", formats=("csv", "ros2"))
    assert not (tmp_path / "plan").exists()
