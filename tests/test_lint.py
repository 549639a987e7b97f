"""`tcmpc lint`: every code fires at the node at fault; the transition and corner checks on both sides of their
thresholds; the examples are clean."""

from __future__ import annotations

import re

import pytest
from conftest import EXAMPLES, TASKS

from tcmpc.constants import CORNER_ANGLE_TOLERANCE, TRANSITION_FORCE_TOLERANCE, TRANSITION_TANGENT_TOLERANCE
from tcmpc.lint.driver import lint_file, lint_text
from tcmpc.task.diagnostics import CODES

BAD = sorted((TASKS / "bad").glob("*.yaml"))


def expected(path) -> set[tuple[str, int, int]]:
    header = re.search(r"^# expect: (.*)$", path.read_text(), re.M).group(1)
    found = set()
    for item in header.split(", "):
        code, where = item.split("@")
        line, column = where.split(":")
        found.add((code, int(line), int(column)))
    return found


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.stem)
def test_bad_task_fires_its_code_at_the_node_at_fault(path):
    _, diagnostics = lint_file(str(path))
    assert {(d.code, d.line, d.column) for d in diagnostics} == expected(path)
    assert path.stem.split("_")[0] in {d.code for d in diagnostics}
    for d in diagnostics:
        assert d.message and d.severity == CODES[d.code].severity


def test_every_code_has_a_bad_task():
    covered = {p.stem.split("_")[0] for p in BAD}
    assert covered == set(CODES)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")) + [TASKS / "good_minimal.yaml"], ids=lambda p: p.name)
def test_examples_lint_clean(path):
    task, diagnostics = lint_file(str(path))
    assert task is not None and diagnostics == []


BASE = (TASKS / "good_minimal.yaml").read_text()


def lint_with_path(path_yaml: str) -> set[str]:
    head, _ = BASE.split("  path:\n")
    return {d.code for d in lint_text(head + "  path:\n" + path_yaml, "t.yaml")}


@pytest.mark.parametrize("factor, fires", [(0.5, False), (2.0, True)])
def test_transition_force_threshold(factor, fires):
    f0 = factor * TRANSITION_FORCE_TOLERANCE
    codes = lint_with_path(f"""    - arc: {{to: [0.70, -0.05, 0.50], center: [0.45, -0.05, 0.50]}}
    - line: {{to: [0.70, 0.20, 0.50]}}
      contact: board
      force: {{profile: [[0, {f0!r}], [0.1, 10], [0.25, 0]]}}
""")
    assert ("HM001" in codes) == fires
    assert codes <= {"HM001"}


def _approach(angle: float) -> str:
    """A free line that meets the board at `angle` [rad] to its plane, then a contact line along it."""
    import math

    length = 0.2
    start = (0.70 - length * math.sin(angle), -0.05 - length * math.cos(angle), 0.5)
    return (
        """    - line: {to: [0.70, -0.05, 0.50]}
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      force: {normal: 10, ramp: 0.05}
""",
        start,
    )


@pytest.mark.parametrize("factor, fires", [(0.9, False), (1.1, True)])
def test_transition_tangent_threshold(factor, fires):
    import math

    angle = math.asin(factor * TRANSITION_TANGENT_TOLERANCE)
    path_yaml, start = _approach(angle)
    text = BASE.replace("start: [0.45, -0.30, 0.50]", f"start: [{start[0]!r}, {start[1]!r}, 0.5]")
    text = text.replace("q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]", "")
    head, _ = text.split("  path:\n")
    codes = {d.code for d in lint_text(head + "  path:\n" + path_yaml, "t.yaml")}
    assert ("HM002" in codes) == fires
    # For planar surfaces a tangent off the plane is also a corner between the free and the contact segment.
    assert codes <= {"HM002", "TC302"}


@pytest.mark.parametrize("factor, fires", [(0.9, False), (1.1, True)])
def test_corner_threshold(factor, fires):
    import math

    a = factor * CORNER_ANGLE_TOLERANCE
    end = (0.55 + 0.1 * math.cos(a), -0.30 + 0.1 * math.sin(a), 0.5)
    codes = lint_with_path(f"""    - line: {{to: [0.55, -0.30, 0.50]}}
    - line: {{to: [{end[0]!r}, {end[1]!r}, 0.5]}}
""")
    assert ("TC302" in codes) == fires
    assert codes <= {"TC302"}


def test_a_stop_allows_corners_and_nonsmooth_transitions():
    codes = lint_with_path("""    - line: {to: [0.70, -0.05, 0.50]}
      stop: true
    - line: {to: [0.70, 0.20, 0.50]}
      contact: board
      force: {normal: 10}
""")
    assert codes == set()


@pytest.fixture
def ik_work(monkeypatch):
    """Counts the inverse-kinematics iterations and the points tracked while linting."""
    from tcmpc.model import ik

    work = {"iterations": 0, "points": 0}
    solve, track = ik._solve, ik.track_points

    def counted_solve(*args):
        result = solve(*args)
        work["iterations"] += result[2]
        return result

    def counted_track(robot, points, *args, **kwargs):
        work["points"] += len(points)
        return track(robot, points, *args, **kwargs)

    monkeypatch.setattr(ik, "_solve", counted_solve)
    monkeypatch.setattr("tcmpc.lint.rules.unreachable.track_points", counted_track)
    return work


@pytest.mark.parametrize(
    "old, new",
    [
        ("- line: {to: [0.70, 0.20, 0.50]}", "- line: {to: [10.70, 0.20, 0.50]}"),
        ("- line: {to: [0.70, 0.20, 0.50]}", "- circle: {center: [1000.0, -0.05, 0.50], normal: [0, 0, 1]}"),
        ("  model: kuka_lwr4\n", "  model: kuka_lwr4\n  base: {xyz: [10, 0, 0]}\n"),
    ],
    ids=["10 m line", "circle of radius 1000 m", "base 10 m away"],
)
def test_far_points_are_unreachable_without_inverse_kinematics(old, new, ik_work):
    text = BASE.replace(old, new).replace("      contact: board\n      force: {normal: 10, ramp: 0.05}\n", "")
    text = text.replace("  q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]\n", "")
    diagnostics = [d for d in lint_text(text, "t.yaml") if d.code == "TC303"]
    assert len(diagnostics) == 1 and "the arm reaches at most" in diagnostics[0].message
    assert ik_work["iterations"] == 0


def test_reachability_work_is_bounded_on_a_long_path(ik_work):
    from tcmpc.constants import MAX_IK_ITERATIONS, MAX_IK_POINTS

    back_and_forth = "".join(
        f"    - line: {{to: [0.55, {y}, 0.50]}}\n      stop: true\n" for _ in range(40) for y in ("0.10", "-0.30")
    )
    head = BASE.split("  path:\n")[0].replace("start: [0.45, -0.30, 0.50]", "start: [0.55, -0.30, 0.50]")
    diagnostics = lint_text(head + "  path:\n" + back_and_forth, "t.yaml")
    assert "TC303" not in {d.code for d in diagnostics}
    # 32 m of path: 6400 points 5 mm apart, of which a bounded number get inverse kinematics.
    assert ik_work["points"] <= MAX_IK_POINTS and ik_work["iterations"] <= MAX_IK_ITERATIONS


def test_an_unreachable_point_inside_the_reach_ball_is_found_by_inverse_kinematics(ik_work):
    # With A1 and E1 held within 1 deg the arm moves in its x-z plane (and the wrist a little off it): the start,
    # 0.3 m to the side and well inside the reach ball, is out of reach.
    text = BASE.replace("  q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]\n", "")
    text = text.replace(
        "  frozen: {A6: 0}\n", "  frozen: {A6: 0}\n  limits: {joints: {A1: {position: 1}, E1: {position: 1}}}\n"
    )
    diagnostics = [d for d in lint_text(text, "t.yaml") if d.code == "TC303"]
    assert len(diagnostics) == 1 and "the nearest tip position found is" in diagnostics[0].message
    assert (diagnostics[0].line, diagnostics[0].column) == (16, 10)  # task.start, a line further down for the limits
    assert 0 < ik_work["iterations"]


@pytest.mark.parametrize(
    "old, new, node",
    [
        ("box: [0.02, 1.0, 0.8]", "box: [0.02, 1e-9, 0.8]", "box extent 1e-09 m is below"),
        ("normal: [-1, 0, 0]", "normal: [-1e-12, 0, 0]", "zero normal"),
    ],
)
def test_tiny_sizes_and_directions_are_bad_geometry(old, new, node):
    diagnostics = lint_text(BASE.replace(old, new), "t.yaml")
    assert any(d.code == "TC201" and node in d.message for d in diagnostics), diagnostics


@pytest.mark.parametrize(
    "urdf, says",
    [
        ("x" * 5000 + ".urdf", "cannot be looked up"),
        ("/", "not a regular file"),
        ("/dev/zero", "not a regular file"),
        ("nowhere.urdf", "not found"),
    ],
)
def test_urdf_paths_are_checked_before_reading(urdf, says):
    text = BASE.replace("model: kuka_lwr4", f"urdf: {urdf!r}")
    diagnostics = [d for d in lint_text(text, str(TASKS / "t.yaml")) if d.code == "TC101"]
    assert len(diagnostics) == 1 and says in diagnostics[0].message


def test_a_urdf_over_the_size_bound_is_not_read(tmp_path, monkeypatch):
    import tcmpc.model.robot as robot

    big = tmp_path / "big.urdf"
    big.write_text("<robot name='x'>" + " " * 100 + "</robot>")
    monkeypatch.setattr(robot, "MAX_URDF_BYTES", 64)
    monkeypatch.setattr(robot, "_parse_urdf", lambda path: pytest.fail("an oversized URDF was read"))
    diagnostics = lint_text(BASE.replace("model: kuka_lwr4", "urdf: big.urdf"), str(tmp_path / "t.yaml"))
    assert [d.code for d in diagnostics if d.code == "TC101"] == ["TC101"]
    assert "too large" in next(d.message for d in diagnostics if d.code == "TC101")
