"""The task file loader: strict, located, and safe on hostile input."""

from __future__ import annotations

import time

import pytest
from conftest import ROOT

from tcmpc.task.loader import load_task, parse_task
from tcmpc.task.model import Task

MINIMAL = """tcmpc: 1
robot: {model: kuka_lwr4}
task:
  start: [0.5, 0, 0.5]
  path:
    - line: {to: [0.6, 0, 0.5]}
"""


def codes(diagnostics):
    return [(d.code, d.line, d.column) for d in diagnostics]


def test_minimal_task_loads_with_defaults():
    task, diagnostics = parse_task(MINIMAL, "m.yaml")
    assert diagnostics == []
    assert isinstance(task, Task)
    assert task.planner.samples == 11 and task.planner.kp == 300.0
    assert task.scene.clearance == 0.01
    assert task.output.formats == ("csv", "fmu", "modelica", "c", "plots")
    assert task.title == "m"


def test_every_node_remembers_its_position():
    task, _ = parse_task(MINIMAL, "m.yaml")
    span = task.source.span(("task", "path", 0, "line", "to"))
    assert (span.line, span.column) == (6, 18)
    assert task.source.span(("task", "start", 1)).column == 16
    key = task.source.span(("task", "path", 0, "line"), key=True)
    assert (key.line, key.column) == (6, 7)


def test_format_page_example_is_a_valid_task():
    from conftest import TASKS

    copy = (TASKS / "format_page_example.yaml").read_text()
    task, diagnostics = parse_task(copy, "format-page.yaml")
    assert diagnostics == [] and task is not None
    assert task.task.path[1].force.normal == 10.0 and task.robot.frozen["A6"] == 0.0
    page = ROOT.parent / "shared" / "design" / "task-format.md"
    if page.exists():  # the copy must stay the page's example
        text = page.read_text().split("```yaml")[1].split("```")[0]
        assert copy.split("\n", 2)[2] == text.lstrip("\n")


def test_unknown_key_suggests_the_known_one():
    task, diagnostics = parse_task(MINIMAL.replace("start:", "strat:"), "m.yaml")
    assert task is None
    [d] = diagnostics
    assert (d.code, d.line, d.column) == ("TC002", 4, 3)
    assert "strat" in d.message and d.hint == "did you mean `start`?"


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", ".NaN"])
def test_nan_and_infinity_are_rejected(value):
    _, diagnostics = parse_task(MINIMAL.replace("[0.5, 0, 0.5]", f"[0.5, {value}, 0.5]"), "m.yaml")
    assert codes(diagnostics) == [("TC002", 4, 16)]
    assert "finite" in diagnostics[0].message


def test_wrong_types_missing_fields_and_ranges_are_all_reported():
    text = MINIMAL.replace("robot: {model: kuka_lwr4}", "robot: {model: kuka_lwr4, q_init: fast}")
    text += "planner: {samples: 1, seed: -3, method: dinamic}\nscene: {clearance: true}\n"
    text = text.replace("- line: {to: [0.6, 0, 0.5]}", "- line: {}")
    _, diagnostics = parse_task(text, "m.yaml")
    got = {(d.line, d.column): d for d in diagnostics}
    assert "expected a list of numbers" in got[(2, 35)].message
    assert "missing required key `to`" in got[(6, 13)].message
    assert "at least 2" in got[(7, 20)].message
    assert "at least 0" in got[(7, 29)].message
    assert got[(7, 41)].hint == "did you mean 'dynamic'?"
    assert "expected a number" in got[(8, 20)].message
    assert all(d.code == "TC002" for d in diagnostics) and len(diagnostics) == 6


def test_exactly_one_segment_kind():
    _, diagnostics = parse_task(
        MINIMAL.replace(
            "- line: {to: [0.6, 0, 0.5]}", "- {line: {to: [0.6, 0, 0.5]}, arc: {to: [1, 0, 0], center: [0, 0, 0]}}"
        ),
        "m.yaml",
    )
    [d] = diagnostics
    assert d.code == "TC002" and "only one of" in d.message and d.column == 35


def test_ramp_needs_normal():
    text = MINIMAL.replace(
        "- line: {to: [0.6, 0, 0.5]}",
        "- {line: {to: [0.6, 0, 0.5]}, contact: c, force: {profile: [[0, 1]], ramp: 0.1}}",
    )
    _, diagnostics = parse_task(text, "m.yaml")
    assert [d.code for d in diagnostics] == ["TC002"] and "only meaningful with `normal`" in diagnostics[0].message


def test_version_missing_or_unsupported():
    _, diagnostics = parse_task(MINIMAL.replace("tcmpc: 1\n", ""), "m.yaml")
    assert codes(diagnostics) == [("TC003", 1, 1)]
    _, diagnostics = parse_task(MINIMAL.replace("tcmpc: 1", "tcmpc: 2"), "m.yaml")
    assert codes(diagnostics) == [("TC003", 1, 8)]
    _, diagnostics = parse_task(MINIMAL.replace("tcmpc: 1", "tcmpc: true"), "m.yaml")
    assert codes(diagnostics) == [("TC003", 1, 8)]


def test_exponent_floats_are_numbers():
    task, diagnostics = parse_task(MINIMAL.replace("[0.5, 0, 0.5]", "[5e-1, 0, 5.0E-1]"), "m.yaml")
    assert diagnostics == [] and task.task.start == (0.5, 0.0, 0.5)


def test_duplicate_keys_are_errors():
    _, diagnostics = parse_task(MINIMAL + "robot: {model: kuka_lwr4}\n", "m.yaml")
    assert codes(diagnostics) == [("TC002", 7, 1)]
    assert "duplicate key 'robot' (first at line 2" in diagnostics[0].message


def test_anchors_aliases_and_merge_keys_work():
    text = """tcmpc: 1
_poses:
  high: &high {xyz: [0, 0, 1]}
robot: {model: kuka_lwr4, base: {<<: *high, rpy: [0, 0, 90]}}
task:
  start: &p [0.5, 0, 0.5]
  path: [{line: {to: [0.6, 0, 0.5]}}, {line: {to: *p}}]
"""
    task, diagnostics = parse_task(text, "m.yaml")
    assert diagnostics == []
    assert task.robot.base.xyz == (0.0, 0.0, 1.0) and task.robot.base.rpy == (0.0, 0.0, 90.0)
    assert task.task.path[1].line.to == (0.5, 0.0, 0.5)


@pytest.mark.parametrize(
    "text, code",
    [
        ("tcmpc: [1\n", "TC001"),
        ("\x00\x01binary", "TC001"),
        ("{{{{", "TC001"),
        ("", "TC002"),
        ("# only a comment\n", "TC002"),
        ("- a\n- b\n", "TC002"),
        ("tcmpc: 1\n---\ntcmpc: 1\n", "TC001"),
        ("tcmpc: 1\nrobot: !!python/object:os.system {}\n", "TC002"),
        ("[" * 5000 + "]" * 5000, "TC001"),
    ],
)
def test_garbage_gets_a_diagnostic(text, code):
    started = time.perf_counter()
    task, diagnostics = parse_task(text, "g.yaml")
    assert time.perf_counter() - started < 1.0
    assert task is None and diagnostics and diagnostics[0].code == code


def test_alias_bomb_is_stopped_quickly():
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 12):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    started = time.perf_counter()
    task, diagnostics = parse_task("\n".join(lines) + "\n", "bomb.yaml")
    assert time.perf_counter() - started < 1.0
    assert task is None and diagnostics[0].code == "TC002" and "aliases" in diagnostics[0].message


def test_recursive_alias_is_rejected():
    task, diagnostics = parse_task("tcmpc: 1\nrobot: &r {model: kuka_lwr4, base: *r}\n", "r.yaml")
    assert task is None and diagnostics[0].code == "TC002" and "recursive" in diagnostics[0].message


def test_huge_file_is_refused_before_parsing(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("tcmpc: 1\nx: [" + ", ".join(["1.0"] * 2_500_000) + "]\n")
    assert big.stat().st_size > 10e6
    started = time.perf_counter()
    task, diagnostics = load_task(big)
    assert time.perf_counter() - started < 1.0
    assert task is None and diagnostics[0].code == "TC001" and "too large" in diagnostics[0].message


def test_non_utf8_file(tmp_path):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes("tcmpc: 1\nname: caf\xe9\n".encode("latin-1"))
    task, diagnostics = load_task(bad)
    assert task is None and codes(diagnostics) == [("TC001", 2, 10)]


def test_missing_file_is_a_usage_error(tmp_path):
    from tcmpc.errors import UsageError

    with pytest.raises(UsageError):
        load_task(tmp_path / "nope.yaml")
