"""trajectory.mcap and follow_joint_trajectory.yaml: the plan as ROS 2 messages, for ros2_control's controllers.

trajectory.mcap is a rosbag2 storage file (MCAP, CDR-serialized messages), written with the pure-Python `rosbags`
library, so no ROS installation is needed to write it. It holds two topics:

- `/joint_trajectory`, one `trajectory_msgs/msg/JointTrajectory` at log time 0 (header stamp 0: "start now" for
  the joint trajectory controller), a point per sample of trajectory.csv: positions q_, velocities qd_,
  accelerations qdd_, effort tau_ and time_from_start = time, for every joint of the robot (frozen ones too);
- `/desired_wrench`, a `geometry_msgs/msg/WrenchStamped` per sample, stamped and logged at the sample's own time
  (since 0, never the wall clock): the force_ columns [N] in frame `world` (tcmpc's world frame, in which
  `robot.base` places the robot's base link; they coincide when the base pose is the identity), zero torque.

follow_joint_trajectory.yaml is the goal of a `control_msgs/action/FollowJointTrajectory` action as
`ros2 action send_goal` takes it on its command line. A command-line argument is at most 128 KiB on Linux, so the
goal keeps every GOAL_STRIDE-th sample (10 ms apart at the default 1 kHz) and the last one; the controller
interpolates between points that carry positions, velocities and accelerations with quintic splines.

Both files depend only on the trajectory (and on the rosbags version, which MCAP's header names): the same task
and seed give the same bytes.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from tcmpc.errors import UsageError
from tcmpc.trajectory import Trajectory

BAG = "trajectory.mcap"
GOAL = "follow_joint_trajectory.yaml"
TRAJECTORY_TOPIC = "/joint_trajectory"
WRENCH_TOPIC = "/desired_wrench"
WRENCH_FRAME = "world"
#: Samples per goal point are chosen so that the points are GOAL_PERIOD apart [s].
GOAL_PERIOD = 0.01


class MissingRosbags(UsageError):
    """The ros2 format was asked for but the `rosbags` package is not installed."""

    def __init__(self) -> None:
        super().__init__(
            "the ros2 format needs the rosbags package: pip install 'tcmpc[ros2]' (or drop ros2 from --formats)"
        )


def require_rosbags() -> None:
    """Raise MissingRosbags unless `rosbags` can be imported (checked before planning, not after)."""
    try:
        import rosbags.rosbag2  # noqa: F401
    except ImportError:
        raise MissingRosbags() from None


def nanoseconds(t: np.ndarray) -> np.ndarray:
    """Times [s] as whole nanoseconds (int64), the resolution of builtin_interfaces Time and Duration."""
    return np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def write_ros2(trajectory: Trajectory, folder: Path) -> list[str]:
    """Write trajectory.mcap and follow_joint_trajectory.yaml into `folder`; returns the file names written."""
    if not all(np.all(np.isfinite(a)) for a in (trajectory.q, trajectory.qd, trajectory.qdd, trajectory.tau)):
        raise ValueError("the trajectory holds a non-finite value; refusing to export it")
    _write_bag(trajectory, folder / BAG)
    (folder / GOAL).write_text(goal_yaml(trajectory), encoding="ascii")
    return [BAG, GOAL]


def _write_bag(trajectory: Trajectory, path: Path) -> None:
    require_rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    # A fixed distribution, not Stores.LATEST: the message definitions stored in the file must not change with
    # the rosbags release. These two messages are the same in every ROS 2 distribution since Foxy.
    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    Time, Duration = types["builtin_interfaces/msg/Time"], types["builtin_interfaces/msg/Duration"]
    Header, Vector3 = types["std_msgs/msg/Header"], types["geometry_msgs/msg/Vector3"]
    JointTrajectory = types["trajectory_msgs/msg/JointTrajectory"]
    JointTrajectoryPoint = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    Wrench, WrenchStamped = types["geometry_msgs/msg/Wrench"], types["geometry_msgs/msg/WrenchStamped"]

    tr = trajectory
    stamps = nanoseconds(tr.t)
    points = [
        JointTrajectoryPoint(
            positions=np.array(tr.q[k], dtype=np.float64),
            velocities=np.array(tr.qd[k], dtype=np.float64),
            accelerations=np.array(tr.qdd[k], dtype=np.float64),
            effort=np.array(tr.tau[k], dtype=np.float64),
            time_from_start=Duration(sec=int(ns // 10**9), nanosec=int(ns % 10**9)),
        )
        for k, ns in enumerate(stamps)
    ]
    message = JointTrajectory(
        header=Header(stamp=Time(sec=0, nanosec=0), frame_id=""), joint_names=list(tr.joint_names), points=points
    )
    zero = Vector3(x=0.0, y=0.0, z=0.0)
    # rosbags writes a bag folder named after its file; the plan folder keeps the file alone (MCAP carries the
    # bag's metadata itself, so rosbag2 and rosbags read it without metadata.yaml).
    with tempfile.TemporaryDirectory(dir=path.parent) as scratch:
        bag = Path(scratch) / path.stem
        with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            trajectory_topic = writer.add_connection(TRAJECTORY_TOPIC, JointTrajectory.__msgtype__, typestore=store)
            wrench_topic = writer.add_connection(WRENCH_TOPIC, WrenchStamped.__msgtype__, typestore=store)
            writer.write(trajectory_topic, 0, store.serialize_cdr(message, JointTrajectory.__msgtype__))
            for ns, f in zip(stamps, tr.force):
                stamped = WrenchStamped(
                    header=Header(stamp=Time(sec=int(ns // 10**9), nanosec=int(ns % 10**9)), frame_id=WRENCH_FRAME),
                    wrench=Wrench(force=Vector3(x=float(f[0]), y=float(f[1]), z=float(f[2])), torque=zero),
                )
                writer.write(wrench_topic, int(ns), store.serialize_cdr(stamped, WrenchStamped.__msgtype__))
        shutil.move(bag / f"{bag.name}.mcap", path)


def goal_rows(trajectory: Trajectory) -> np.ndarray:
    """The sample indices the goal keeps: every GOAL_PERIOD seconds from the first, and the last."""
    stride = max(1, round(GOAL_PERIOD * trajectory.rate))
    rows = np.arange(0, len(trajectory), stride)
    return rows if rows[-1] == len(trajectory) - 1 else np.append(rows, len(trajectory) - 1)


def yaml_float(x: float) -> str:
    """A double as an exact YAML 1.1 float literal: ros2cli reads YAML with PyYAML, which takes `1e-05` for a
    string; `1.0e-05` is a float."""
    text = repr(float(x))
    if "e" in text and "." not in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def yaml_string(text: str) -> str:
    """A single-quoted YAML string (a joint named `on` or `1` stays a string)."""
    return "'" + text.replace("'", "''") + "'"


def goal_yaml(trajectory: Trajectory) -> str:
    """The FollowJointTrajectory goal (its `trajectory` field; the tolerances keep the controller's defaults)."""
    tr = trajectory

    def row(values: np.ndarray) -> str:
        return "[" + ", ".join(yaml_float(v) for v in values) + "]"

    lines = [
        "# control_msgs/action/FollowJointTrajectory goal written by tcmpc; send it with",
        "#   ros2 action send_goal /joint_trajectory_controller/follow_joint_trajectory \\",
        '#     control_msgs/action/FollowJointTrajectory "$(cat follow_joint_trajectory.yaml)"',
        "trajectory:",
        "  header: {stamp: {sec: 0, nanosec: 0}, frame_id: ''}",
        "  joint_names: [" + ", ".join(yaml_string(j) for j in tr.joint_names) + "]",
        "  points:",
    ]
    stamps = nanoseconds(tr.t)
    for k in goal_rows(tr):
        ns = int(stamps[k])
        lines += [
            f"  - positions: {row(tr.q[k])}",
            f"    velocities: {row(tr.qd[k])}",
            f"    accelerations: {row(tr.qdd[k])}",
            f"    effort: {row(tr.tau[k])}",
            f"    time_from_start: {{sec: {ns // 10**9}, nanosec: {ns % 10**9}}}",
        ]
    return "\n".join(lines) + "\n"
