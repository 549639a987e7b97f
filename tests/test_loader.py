"""The task file loader: strict, located, and safe on hostile input."""

from __future__ import annotations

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


#: Keys of the original design's format that the format has since dropped (the time law holds every limit itself).
DROPPED_KEYS = ("smoothing",)


def test_format_page_example_is_a_valid_task():
    from conftest import TASKS

    copy = (TASKS / "format_page_example.yaml").read_text()
    task, diagnostics = parse_task(copy, "format-page.yaml")
    assert diagnostics == [] and task is not None
    assert task.task.path[1].force.normal == 10.0 and task.robot.frozen["A6"] == 0.0
    page = ROOT.parent / "shared" / "design" / "task-format.md"
    if page.exists():  # the copy must stay the original design page's example, less the keys the format dropped
        text = page.read_text().split("```yaml")[1].split("```")[0]
        kept = [line for line in text.splitlines(keepends=True) if line.split(":")[0].strip() not in DROPPED_KEYS]
        assert copy.split("\n", 2)[2] == "".join(kept).lstrip("\n")


def test_unknown_key_suggests_the_known_one():
    task, diagnostics = parse_task(MINIMAL.replace("start:", "strat:"), "m.yaml")
    assert task is None
    [d] = diagnostics
    assert (d.code, d.line, d.column) == ("TC002", 4, 3)
    assert "strat" in d.message and d.hint == "did you mean `start`?"


@pytest.mark.parametrize("key", ["smoothing: 1.0", "law: smoothed"])
def test_a_key_the_format_dropped_says_why_and_what_to_do(key):
    _, diagnostics = parse_task(MINIMAL + f"time_law:\n  {key}\n", "m.yaml")
    [d] = diagnostics
    assert d.code == "TC002" and d.hint.startswith("removed: ") and "delete the key" in d.hint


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
    task, diagnostics = parse_task(text, "g.yaml")
    assert task is None and diagnostics and diagnostics[0].code == code


def test_alias_bomb_is_stopped_after_a_bounded_number_of_nodes(monkeypatch):
    from tcmpc.constants import MAX_TASK_NODES
    from tcmpc.task import yamlsource

    visited = []
    convert = yamlsource._Conversion.convert
    monkeypatch.setattr(
        yamlsource._Conversion, "convert", lambda self, node, depth: visited.append(1) or convert(self, node, depth)
    )
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 12):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    task, diagnostics = parse_task("\n".join(lines) + "\n", "bomb.yaml")
    # The document expands to 10^12 nodes; conversion stops right after the limit.
    assert len(visited) == MAX_TASK_NODES + 1
    assert task is None and diagnostics[0].code == "TC002" and "aliases" in diagnostics[0].message


def test_recursive_alias_is_rejected():
    task, diagnostics = parse_task("tcmpc: 1\nrobot: &r {model: kuka_lwr4, base: *r}\n", "r.yaml")
    assert task is None and diagnostics[0].code == "TC002" and "recursive" in diagnostics[0].message


def test_huge_file_is_refused_before_parsing(tmp_path, monkeypatch):
    from tcmpc.task import loader

    big = tmp_path / "big.yaml"
    big.write_text("tcmpc: 1\nx: [" + ", ".join(["1.0"] * 2_500_000) + "]\n")
    assert big.stat().st_size > 10e6
    monkeypatch.setattr(loader, "parse_yaml", lambda *args: pytest.fail("a file over the size limit was parsed"))
    task, diagnostics = load_task(big)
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


def only(text: str):
    """The one diagnostic of a task text."""
    task, diagnostics = parse_task(text, "m.yaml")
    assert task is None and len(diagnostics) == 1, diagnostics
    return diagnostics[0]


@pytest.mark.parametrize(
    "spelling, says",
    [
        ("!!int 0x", "is not an integer"),
        ("!!int '-'", "is not an integer"),
        ("!!int 0o", "is not an integer"),
        ("!!int 3.5", "is not an integer"),
        ("!!float 'x'", "is not a number"),
        ("!!bool maybe", "is not a boolean"),
        ("!!timestamp 2001-13-45", "tag `!!timestamp`"),
        ("2001-12-14", "tag `!!timestamp`"),
        ("!!binary aGVsbG8=", "tag `!!binary`"),
        ("!foo 1", "tag `!foo`"),
        ("1" * 5000, "is not an integer"),
    ],
)
def test_scalars_pyyaml_cannot_convert_are_located_diagnostics(spelling, says):
    d = only(MINIMAL.replace("[0.5, 0, 0.5]", f"[0.5, {spelling}, 0.5]"))
    assert (d.code, d.line, d.column) == ("TC002", 4, 16) and says in d.message and d.hint


@pytest.mark.parametrize("tagged", ["!foo [0.5, 0, 0.5]", "!!set {a, b}", "!!omap [{a: 1}]", "!!seq [0.5, 0, 0.5]"])
def test_tags_on_collections_are_refused(tagged):
    text = MINIMAL.replace("start: [0.5, 0, 0.5]", f"start: {tagged}")
    _, diagnostics = parse_task(text, "m.yaml")
    if tagged.startswith("!!seq"):  # the standard tag of a list, written out
        assert diagnostics == []
        return
    assert [(d.code, d.line, d.column) for d in diagnostics][:1] == [("TC002", 4, 10)]
    assert "unsupported YAML tag" in diagnostics[0].message and "remove the tag" in diagnostics[0].hint


@pytest.mark.parametrize("digits", [30, 400, 4000])
def test_integers_of_many_digits_are_out_of_range_not_an_overflow(digits):
    d = only(MINIMAL.replace("[0.5, 0, 0.5]", f"[0.5, {'9' * digits}, 0.5]"))
    assert d.code == "TC002" and "out of range" in d.message and "[-1000, 1000] m" in d.hint


@pytest.mark.parametrize(
    "old, new, node",
    [
        ("- line: {to: [0.6, 0, 0.5]}", "- line: null", "line"),
        ("robot: {model: kuka_lwr4}", "robot: {model: null}", "model"),
        ("robot: {model: kuka_lwr4}", "robot: {model: kuka_lwr4, tool: {shape: {cylinder: ~}}}", "cylinder"),
        ("- line: {to: [0.6, 0, 0.5]}", "- {line: {to: [0.6, 0, 0.5]}, contact: c, force: {normal: null}}", "normal"),
        ("task:", "scene: {obstacles: [{name: o, sphere: null}]}\ntask:", "sphere"),
    ],
)
def test_null_for_a_choice_is_an_error(old, new, node):
    d = only(MINIMAL.replace(old, new))
    assert d.code == "TC002" and f"`{node}` is null" in d.message and "give" in d.hint


@pytest.mark.parametrize(
    "old, new, allowed",
    [
        ("[0.5, 0, 0.5]", "[1e308, 0, 0.5]", "[-1000, 1000] m"),
        ("[0.5, 0, 0.5]", "[1e-300, 0, 1e154]", "[-1000, 1000] m"),
        ("task:", "planner: {step: 1e-300}\ntask:", "[0.0001, 0.05] m"),
        ("task:", "scene: {clearance: 1e-300}\ntask:", "0, or [0.0001, 1] m"),
        ("task:", "scene: {obstacles: [{name: o, box: [1e9, 1, 1]}]}\ntask:", "[0, 1000] m"),
        ("  path:", "  approach: {q: [0, 0, 0, 0, 0, 0, 0], acceleration: 1e-300}\n  path:", "[0.1, 100000] deg/s^2"),
        ("  path:", "  approach: {q: [0, 0, 0, 0, 0, 0, 0], jerk: 1e308}\n  path:", "[0.1, 1e+06] deg/s^3"),
        ("  path:", "  approach: {q: [0, 0, 0, 0, 0, 0, 1e308]}\n  path:", "[-360, 360] deg"),
        (
            "- line: {to: [0.6, 0, 0.5]}",
            "- {line: {to: [0.6, 0, 0.5]}, contact: c, force: {normal: 1e5}}",
            "[-10000, 10000] N",
        ),
        (
            "- line: {to: [0.6, 0, 0.5]}",
            "- circle: {center: [0.5, 0.1, 0.5], normal: [0, 0, 1], turns: 1000000}",
            "[1, 100]",
        ),
        (
            "task:",
            "scene: {obstacles: [{name: o, sphere: {radius: 1}, motion: [{t: 1e308, xyz: [0, 0, 0]}]}]}\ntask:",
            "[0, 86400] s",
        ),
        (
            "- line: {to: [0.6, 0, 0.5]}",
            "- {line: {to: [0.6, 0, 0.5]}, contact: c, force: {normal: 5, ramp: 1e-300}}",
            "0, or [1e-06, 1000] m",
        ),
    ],
)
def test_numbers_are_checked_against_the_format_bounds(old, new, allowed):
    d = only(MINIMAL.replace(old, new))
    assert d.code == "TC002" and "out of range" in d.message and d.hint == f"the allowed range is {allowed}"


def test_clearance_zero_is_allowed():
    task, diagnostics = parse_task(MINIMAL + "scene: {clearance: 0}\n", "m.yaml")
    assert diagnostics == [] and task.scene.clearance == 0.0


def test_too_many_segments_are_refused():
    from tcmpc.constants import MAX_SEGMENTS

    path = "".join(f"    - line: {{to: [0.{k % 2 + 5}, 0, 0.5]}}\n" for k in range(MAX_SEGMENTS + 1))
    d = only(MINIMAL.split("  path:")[0] + "  path:\n" + path)
    assert d.code == "TC002" and f"at most {MAX_SEGMENTS} items" in d.message


@pytest.mark.parametrize(
    "shape, form",
    [("sphere: 0.05", "sphere: {radius: ...}"), ("cylinder: [1, 2]", "cylinder: {radius: ..., length: ...}")],
)
def test_a_shape_given_as_a_number_names_the_expected_form(shape, form):
    d = only(MINIMAL.replace("robot: {model: kuka_lwr4}", f"robot: {{model: kuka_lwr4, tool: {{shape: {{{shape}}}}}}}"))
    assert d.code == "TC002" and "expected a mapping" in d.message and d.hint == f"write `{form}`"


def test_an_unconvertible_version_gets_its_own_diagnostic_only():
    d = only("tcmpc: !!int 0x\nrobot: {model: kuka_lwr4}\n")
    assert (d.code, d.line, d.column) == ("TC002", 1, 8) and "is not an integer" in d.message


@pytest.mark.parametrize(
    ("speed", "says"),
    [
        ("{target: 0}", "out of range"),
        ("{max: -0.1}", "out of range"),
        ("{max: 11}", "out of range"),
        ("{max: 0.5, target: 0.1}", "only one of"),
        ("{}", "one of"),
    ],
)
def test_a_segment_speed_is_one_positive_max_or_target(speed, says):
    text = MINIMAL.replace("- line: {to: [0.6, 0, 0.5]}", f"- {{line: {{to: [0.6, 0, 0.5]}}, speed: {speed}}}")
    _, diagnostics = parse_task(text, "m.yaml")
    assert [d.code for d in diagnostics] == ["TC002"] and says in diagnostics[0].message


def test_a_segment_speed_loads_in_metres_per_second():
    text = MINIMAL.replace("- line: {to: [0.6, 0, 0.5]}", "- {line: {to: [0.6, 0, 0.5]}, speed: {target: 0.1}}")
    task, diagnostics = parse_task(text, "m.yaml")
    assert diagnostics == [] and task.task.path[0].speed.target == 0.1 and task.task.path[0].speed.max is None
