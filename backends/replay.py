"""plots/replay.html: the motion in 3-D, one self-contained HTML file that a browser opens without a network.

The page draws the robot's collision bodies (the capsules of the built-in LWR-IV, a URDF's primitives, the tool),
the obstacles (moving ones at their time), the contact surfaces (their obstacle in the surface colour, an arrow
along the outward normal), the path y_d(s) with its contact segments in red and its free segments in blue, and
plays the motion (a play button and a time slider). The drawing is three.js (vendored under
backends/vendor/three, MIT licence, inlined into the page); the poses are computed here with Pinocchio at
REPLAY_RATE and embedded as JSON, so the page does no kinematics of its own.

Written by the `replay` format (not part of `plots`, whose PNG files stay as they are): the page carries about
0.7 MB of three.js.
"""

from __future__ import annotations

import html
import json
import re
from importlib import resources
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from tcmpc.model.robot import TOOL_BODY
from tcmpc.model.scene import SceneObstacle
from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory

FOLDER = "plots"
FILE = "replay.html"
#: Poses per second embedded in the page; the page interpolates between them [Hz].
REPLAY_RATE = 50.0
#: Largest distance between two drawn points of the path [m].
PATH_STEP = 0.005
#: Decimals kept of every coordinate [m] and quaternion component: 10 um is below what a screen shows.
DECIMALS = 5


def replay_rows(trajectory: Trajectory) -> np.ndarray:
    """The sample indices drawn: REPLAY_RATE per second from the first, and the last."""
    stride = max(1, round(trajectory.rate / REPLAY_RATE))
    rows = np.arange(0, len(trajectory), stride)
    return rows if rows[-1] == len(trajectory) - 1 else np.append(rows, len(trajectory) - 1)


def _round(values) -> list:
    return np.round(np.asarray(values, dtype=float), DECIMALS).tolist()


def _pose(m: pin.SE3) -> list[float]:
    """[x, y, z, qx, qy, qz, qw] of a placement."""
    return _round(pin.SE3ToXYZQUAT(m))


def _body_shape(geometry: coal.CollisionGeometry) -> tuple[str, list[float]] | None:
    """(kind, size) of a primitive as the page draws it: box [x, y, z] full lengths, sphere [r], cylinder and
    capsule [r, length] along z. None for anything else (meshes are not drawn)."""
    if isinstance(geometry, coal.Capsule):
        return "capsule", _round([geometry.radius, 2 * geometry.halfLength])
    if isinstance(geometry, coal.Cylinder):
        return "cylinder", _round([geometry.radius, 2 * geometry.halfLength])
    if isinstance(geometry, coal.Sphere):
        return "sphere", _round([geometry.radius])
    if isinstance(geometry, coal.Box):
        return "box", _round(2 * np.asarray(geometry.halfSide))
    return None


def _obstacle_shape(obstacle: SceneObstacle) -> tuple[str, list[float]]:
    s = obstacle.shape
    if s.kind == "box":
        return "box", _round(2 * np.asarray(s.half_extents))
    if s.kind == "sphere":
        return "sphere", _round([s.radius])
    return s.kind, _round([s.radius, 2 * s.half_length])


def _robot(cell: Workcell, trajectory: Trajectory, rows: np.ndarray) -> tuple[list[dict], list[list[list[float]]]]:
    """The robot's drawn bodies and their poses per drawn sample (shape (frames, bodies, 7))."""
    robot = cell.robot
    model, geometry = robot.model, robot.geometry
    data, gdata = model.createData(), pin.GeometryData(geometry)
    drawn = [(k, _body_shape(o.geometry)) for k, o in enumerate(geometry.geometryObjects)]
    drawn = [(k, shape) for k, shape in drawn if shape is not None]
    bodies = [
        {
            "name": geometry.geometryObjects[k].name,
            "kind": kind,
            "size": size,
            "part": "tool" if geometry.geometryObjects[k].name == TOOL_BODY else "robot",
        }
        for k, (kind, size) in drawn
    ]
    poses = []
    for q in trajectory.q[rows][:, robot.active_index]:
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geometry, gdata)
        poses.append([_pose(gdata.oMg[k]) for k, _ in drawn])
    return bodies, poses


def _path(cell: Workcell) -> list[dict]:
    """The path y_d(s), one polyline per segment, with whether the segment is in contact."""
    path = cell.path
    out = []
    for k, segment in enumerate(cell.task.task.path):
        a, b = path.offsets[k], path.offsets[k + 1]
        s = np.linspace(a, b, max(2, int(np.ceil((b - a) / PATH_STEP)) + 1))
        out.append({"segment": k + 1, "contact": segment.contact is not None, "points": _round(path(s))})
    return out


def _camera(path: list[dict], poses: list) -> dict:
    """Where the camera starts: looking at the box around the path and the robot, from the front left above."""
    points = np.array([p for piece in path for p in piece["points"]] + [b[:3] for frame in poses for b in frame])
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.2)
    direction = np.array([-1.0, -1.4, 0.9]) / np.linalg.norm([-1.0, -1.4, 0.9])
    # 45 degrees of vertical field of view: the bounding sphere fits at radius / sin(22.5 deg).
    return {"target": _round(target), "position": _round(target + direction * radius / np.sin(np.pi / 8) * 1.5)}


def replay_data(cell: Workcell, trajectory: Trajectory) -> dict:
    """Everything the page draws, in SI units and the world frame."""
    rows = replay_rows(trajectory)
    times = trajectory.t[rows]
    bodies, poses = _robot(cell, trajectory, rows)
    surfaces_of = {s.obstacle for s in cell.scene.surfaces.values()}
    obstacles = []
    for o in cell.scene.obstacles:
        kind, size = _obstacle_shape(o)
        placements = [o.placement(float(t)) for t in times] if o.moving else [o.placement()]
        obstacles.append(
            {
                "name": o.name,
                "kind": kind,
                "size": size,
                "surface": o.name in surfaces_of,
                "poses": [_pose(m) for m in placements],
            }
        )
    surfaces = [
        {"name": s.name, "obstacle": s.obstacle, "point": _round(s.point), "normal": _round(s.normal)}
        for s in cell.scene.surfaces.values()
    ]
    path = _path(cell)
    return {
        "title": cell.task.title,
        "times": _round(times),
        "tip": _round(trajectory.tip[rows]),
        "bodies": bodies,
        "poses": poses,
        "obstacles": obstacles,
        "surfaces": surfaces,
        "path": path,
        "camera": _camera(path, poses),
    }


def _asset(*parts: str) -> str:
    return resources.files("tcmpc.backends").joinpath(*parts).read_text(encoding="utf-8")


def _script_text(text: str) -> str:
    """Text that can stand inside a <script> element (which ends at the first `</script`)."""
    if "</script" in text.lower() or "<!--" in text:
        raise ValueError("a replay asset holds '</script' or '<!--'; it cannot be inlined as it is")
    return text


def replay_html(cell: Workcell, trajectory: Trajectory) -> str:
    """The page's text."""
    data = json.dumps(replay_data(cell, trajectory), separators=(",", ":"), ensure_ascii=True)
    # In JSON a "<" may be written \u003c: the embedded data can then never end its <script> element.
    data = data.replace("<", "\\u003c")
    page = _asset("templates", "replay.html")
    values = {
        "/*TITLE*/": html.escape(f"{cell.task.title}: replay"),
        "/*THREE*/": _script_text(_asset("vendor", "three", "three.module.min.js")),
        "/*ORBIT*/": _script_text(_asset("vendor", "three", "OrbitControls.js")),
        "/*DATA*/": data,
    }
    for placeholder in values:
        if page.count(placeholder) != 1:
            raise ValueError(f"templates/replay.html must hold {placeholder} once")
    # One pass, so that a placeholder's text inside an inserted asset is left alone.
    return re.sub("|".join(re.escape(p) for p in values), lambda m: values[m.group()], page)


def write_replay(cell: Workcell, trajectory: Trajectory, folder: Path) -> list[str]:
    """Write plots/replay.html into `folder`; returns the file name written (relative to `folder`)."""
    out = folder / FOLDER
    out.mkdir(exist_ok=True)
    (out / FILE).write_text(replay_html(cell, trajectory), encoding="utf-8", newline="\n")
    return [f"{FOLDER}/{FILE}"]
