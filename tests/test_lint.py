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
        assert d.message and d.severity == "error"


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


def test_lint_is_quick_on_the_examples():
    import time

    started = time.perf_counter()
    for path in EXAMPLES.glob("*.yaml"):
        lint_file(str(path))
    assert time.perf_counter() - started < 5.0
