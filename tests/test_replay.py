"""plots/replay.html: what it embeds agrees with the robot's kinematics and the task, it is one file with nothing to
fetch, and headless Chromium draws the robot and the contact surface from it (without a network)."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import EXAMPLES

from tcmpc.backends import replay

CHROMIUM = Path("/usr/bin/chromium")
#: The page's colours of the robot and of a contact surface's obstacle (templates/replay.html), as RGB.
ROBOT_RGB = (0xF2, 0x8C, 0x28)
SURFACE_RGB = (0x3B, 0xB3, 0xA0)


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    """The cyclic example (the fastest to build) with the replay: (BuildResult, folder)."""
    from tcmpc.build import build

    folder = tmp_path_factory.mktemp("replay") / "plan"
    return build(EXAMPLES / "cyclic_circle.yaml", folder, formats=("csv", "replay")), folder


def _embedded(page: str) -> dict:
    [data] = re.findall(r'<script id="replay-data" type="application/json">(.*?)</script>', page, re.S)
    return json.loads(data)


@pytest.mark.slow
def test_page_embeds_the_robot_where_pinocchio_puts_it(plan):
    result, folder = plan
    assert result.files == ("trajectory.csv", "plots/replay.html")
    data = _embedded((folder / "plots" / "replay.html").read_text())
    cell, tr = result.cell, result.trajectory
    rows = replay.replay_rows(tr)
    assert data["times"] == pytest.approx(tr.t[rows].tolist(), abs=1e-5)
    assert np.all(np.diff(tr.t[rows][:-1]) == pytest.approx(1 / replay.REPLAY_RATE)) and rows[-1] == len(tr) - 1
    robot = cell.robot
    names = [o.name for o in robot.geometry.geometryObjects]
    assert [b["name"] for b in data["bodies"]] == names  # every body of the LWR-IV is a primitive: all are drawn
    assert {b["kind"] for b in data["bodies"]} >= {"capsule"} and [b["part"] for b in data["bodies"]].count("tool") == 1
    model, geometry = robot.model, robot.geometry
    mdata, gdata = model.createData(), pin.GeometryData(geometry)
    for frame in (0, len(rows) // 2, len(rows) - 1):
        pin.framesForwardKinematics(model, mdata, tr.q[rows[frame], robot.active_index])
        pin.updateGeometryPlacements(model, mdata, geometry, gdata)
        for k, pose in enumerate(data["poses"][frame]):
            expected = gdata.oMg[k]
            assert np.abs(np.array(pose[:3]) - expected.translation).max() <= 1e-5
            drawn = pin.Quaternion(np.array(pose[3:])).normalized().toRotationMatrix()
            assert np.abs(drawn - expected.rotation).max() <= 1e-4
    assert np.abs(np.array(data["tip"]) - tr.tip[rows]).max() <= 1e-5


@pytest.mark.slow
def test_page_embeds_the_scene_and_the_path_with_its_contact_segments(plan):
    result, folder = plan
    cell = result.cell
    data = _embedded((folder / "plots" / "replay.html").read_text())
    assert [o["name"] for o in data["obstacles"]] == [o.name for o in cell.scene.obstacles]
    carriers = {s.obstacle for s in cell.scene.surfaces.values()}
    assert {o["name"] for o in data["obstacles"] if o["surface"]} == carriers and carriers
    assert [s["name"] for s in data["surfaces"]] == list(cell.scene.surfaces)
    segments = cell.task.task.path
    assert [p["contact"] for p in data["path"]] == [s.contact is not None for s in segments]
    for piece in data["path"]:
        points = np.array(piece["points"])
        assert np.linalg.norm(np.diff(points, axis=0), axis=1).max() <= replay.PATH_STEP + 1e-9
        if piece["contact"]:  # on the contact surface's plane
            surface = cell.scene.surfaces[segments[piece["segment"] - 1].contact]
            assert np.abs((points - surface.point) @ surface.normal).max() <= 1e-5


@pytest.mark.slow
def test_page_is_one_file_that_fetches_nothing_and_the_same_plan_gives_the_same_bytes(plan):
    result, folder = plan
    page = (folder / "plots" / "replay.html").read_text()
    outside_scripts = re.sub(r"<script\b[^>]*>.*?</script>", "", page, flags=re.S)
    assert not re.search(r"\b(src|href)\s*=", outside_scripts)
    assert re.findall(r"<script\b[^>]*>", page) == [
        '<script id="three-module" type="text/plain">',
        '<script id="orbit-controls" type="text/plain">',
        '<script id="replay-data" type="application/json">',
        '<script type="module">',
    ]
    viewer = page[page.rindex('<script type="module">') :]
    assert "http" not in viewer and "import(" in viewer  # the viewer imports only what the page carries
    assert page == replay.replay_html(result.cell, result.trajectory)


def _chromium(url: str, profile: Path, *extra: str) -> subprocess.CompletedProcess:
    # --host-resolver-rules makes every host name unresolvable: the page must draw without a network.
    return subprocess.run(
        [
            str(CHROMIUM),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--host-resolver-rules=MAP * ~NOTFOUND",
            f"--user-data-dir={profile}",
            "--window-size=1000,700",
            "--virtual-time-budget=10000",
            *extra,
            url,
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )


def _pixels_near(image: np.ndarray, rgb: tuple[int, int, int]) -> np.ndarray:
    """Pixels whose colour is the given one under the page's lighting: the same hue and saturation, any shade."""
    import matplotlib.colors as mc

    hsv = mc.rgb_to_hsv(image[..., :3] / 255.0)
    target = mc.rgb_to_hsv(np.array(rgb) / 255.0)
    hue = np.abs((hsv[..., 0] - target[0] + 0.5) % 1.0 - 0.5)
    return (hue < 0.03) & (np.abs(hsv[..., 1] - target[1]) < 0.2) & (hsv[..., 2] > 0.3)


@pytest.mark.slow
@pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium (Debian: apt-get install -y chromium)")
def test_headless_chromium_draws_the_robot_and_the_board(plan, tmp_path):
    import matplotlib.image as mpimg

    result, folder = plan
    url = (folder / "plots" / "replay.html").as_uri()
    dom = _chromium(url, tmp_path / "dom", "--dump-dom")
    assert 'data-ready="true"' in dom.stdout, dom.stderr[-2000:]
    assert 'id="error"></div>' in dom.stdout  # the page reported no error
    shots = {}
    for name, fragment in (("start", ""), ("end", f"#t={result.trajectory.t[-1] / 2}")):
        shot = tmp_path / f"{name}.png"
        done = _chromium(url + fragment, tmp_path / name, f"--screenshot={shot}")
        assert shot.is_file(), done.stderr[-2000:]
        image = (mpimg.imread(shot) * 255).round()
        shots[name] = image
        below_legend = image[100:-60]  # the legend's swatches carry the same colours: leave them out
        total = below_legend.shape[0] * below_legend.shape[1]
        assert _pixels_near(below_legend, ROBOT_RGB).sum() > 0.02 * total, name
        assert _pixels_near(below_legend, SURFACE_RGB).sum() > 0.02 * total, name
    moved = _pixels_near(shots["start"], ROBOT_RGB) != _pixels_near(shots["end"], ROBOT_RGB)
    assert moved.sum() > 500  # half-way through, the arm is drawn elsewhere


def test_moving_obstacles_are_embedded_at_every_drawn_time():
    """Without planning: the moving-obstacle example's workcell and the robot held at q_init for 2 s."""
    from tcmpc.model.workcell import build_workcell
    from tcmpc.task.loader import load_task
    from tcmpc.trajectory import Trajectory

    task, diagnostics = load_task(EXAMPLES / "moving_obstacle.yaml")
    assert task is not None, diagnostics
    cell = build_workcell(task)
    robot = cell.robot
    rate, n = 1000.0, 2001
    q = np.tile(robot.q_full(robot.to_model_units(task.robot.q_init)), (n, 1))
    zeros = np.zeros((n, 3))
    held = Trajectory(
        robot.joint_names, rate, np.arange(n) / rate, np.zeros(n), q, 0 * q, 0 * q, 0 * q, zeros, zeros, zeros,
        np.zeros(n, dtype=int), np.zeros(n, dtype=int), ("hold",), np.ones(n, dtype=bool),
    )  # fmt: skip
    data = replay.replay_data(cell, held)
    times = np.array(data["times"])
    assert len(times) == 2.0 * replay.REPLAY_RATE + 1
    assert any(o.moving for o in cell.scene.obstacles)
    for o, drawn in zip(cell.scene.obstacles, data["obstacles"]):
        assert drawn["name"] == o.name
        expected = [o.placement(float(t)) for t in times] if o.moving else [o.placement()]
        assert len(drawn["poses"]) == len(expected)
        for pose, m in zip(drawn["poses"], expected):
            assert np.abs(np.array(pose[:3]) - m.translation).max() <= 1e-5
    moving = next(d for o, d in zip(cell.scene.obstacles, data["obstacles"]) if o.moving)
    assert np.ptp(np.array(moving["poses"])[:, :3], axis=0).max() > 0.05  # it does move in the page
    assert all(frame == data["poses"][0] for frame in data["poses"])  # the robot held still
