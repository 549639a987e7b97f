"""The command line: exit statuses, output formats, --explain, schema."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys

import click
import pytest
from click.testing import CliRunner
from conftest import EXAMPLES, ROOT, TASKS, task_variant

from tcmpc.cli import cli

BAD = TASKS / "bad" / "TC104_q_init_mismatch.yaml"


def run(*args, env=None):
    return CliRunner().invoke(cli, list(args), env=env, catch_exceptions=False)


def test_examples_lint_clean():
    result = run("lint", *map(str, sorted(EXAMPLES.glob("*.yaml"))))
    assert result.exit_code == 0, result.output
    assert f"All checks passed ({len(list(EXAMPLES.glob('*.yaml')))} files)." in result.output


def test_errors_exit_1_in_concise_format():
    result = run("lint", "--format", "concise", str(BAD))
    assert result.exit_code == 1
    first = result.output.splitlines()[0]
    assert first.startswith(f"{BAD}:8:11: TC104 [error] q_init puts the tool tip at")


def test_full_format_shows_the_source_with_a_caret_and_help():
    result = run("lint", "--format", "full", str(BAD))
    lines = result.output.splitlines()
    assert lines[2].startswith("8 |   q_init: [-27.57")
    assert lines[3] == "  |           " + "^" * len("[-27.57, -12.77, -16.05, 83.3, -5.78, -62.14]")
    assert lines[4].startswith("  = help: correct q_init or task.start")


def test_json_format_parses():
    result = run("lint", "--format", "json", str(BAD), str(EXAMPLES / "whiteboard_smooth.yaml"))
    assert result.exit_code == 1
    [record] = json.loads(result.output)
    assert record["code"] == "TC104" and record["name"] == "q-init-mismatch" and record["severity"] == "error"
    assert (record["line"], record["column"]) == (8, 11) and record["file"] == str(BAD) and "hint" in record


def test_github_format_is_chosen_under_github_actions():
    result = run("lint", str(BAD), env={"GITHUB_ACTIONS": "true"})
    assert result.output.startswith(f"::error file={BAD},line=8,col=11,title=TC104 q-init-mismatch::q_init puts")


def test_missing_file_is_a_usage_error():
    result = run("lint", "no/such/task.yaml")
    assert result.exit_code == 2 and "no such file" in result.output


def test_explain_lists_segments_transitions_and_subproblems():
    result = run("lint", "--explain", str(EXAMPLES / "whiteboard_nonsmooth.yaml"))
    assert result.exit_code == 0
    out = result.output
    assert "1. line   s 0.0000 .. 0.3536 m (0.3536 m), free, tool axis within 15 deg of [1, 0, 0], stop at end" in out
    assert (
        "contact board, force up to 10 N, speed target 0.1 m/s, tool axis within 15 deg of the inward normal, stop at end"
        in out
    )
    assert "s = 0.3536 m after segment 1: nonsmooth, make contact (free -> board), crossed at rest (stop)" in out
    assert "s = 0.6036 m after segment 2: nonsmooth, break contact (board -> free), crossed at rest (stop)" in out
    assert "3. segments 3..3, s 0.6036 .. 0.9571 m" in out
    smooth = run("lint", "--explain", str(EXAMPLES / "whiteboard_smooth.yaml")).output
    assert "smooth, make contact (free -> board), crossed at speed, force 0 N" in smooth
    assert "1. segments 1..3, s 0.0000 .. 1.0354 m" in smooth


def test_schema_command_prints_the_committed_schema():
    result = run("schema")
    assert result.exit_code == 0
    assert json.loads(result.output) == json.loads((ROOT / "schemas" / "task.schema.json").read_text())


@pytest.mark.parametrize("content", ["", "tcmpc: [", "\x00\x01\x02", "a: *b\n"])
def test_console_script_never_shows_a_traceback(tmp_path, content):
    path = tmp_path / "t.yaml"
    path.write_text(content)
    done = subprocess.run(
        [sys.executable, "-m", "tcmpc", "lint", str(path)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
        timeout=60,
    )
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stdout + done.stderr
    assert ":1:" in done.stdout


@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.stem)
def test_explain_matches_the_golden_file_beside_the_example(example):
    golden = example.with_suffix(".explain.txt")
    result = run("lint", "--explain", "--format", "concise", str(example))
    assert result.exit_code == 0
    produced = "\n".join(line for line in result.output.splitlines() if not line.startswith("All checks")) + "\n"
    assert produced == golden.read_text(), f"regenerate {golden.name} if the change is intended"


@pytest.mark.slow
def test_plan_reports_each_subproblem_and_its_stops():
    result = run("plan", str(EXAMPLES / "whiteboard_nonsmooth.yaml"))
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert sum(line.startswith("subproblem ") for line in lines) == 3
    at = [k for k, line in enumerate(lines) if "stop(s) on the way" in line]
    assert len(at) == 3
    for k in at:
        # each count is the number of stops listed under it; a branch the path was made from stopped no less often
        count = int(lines[k].split()[0])
        listed = itertools.takewhile(lambda line: line.startswith("    "), lines[k + 1 :])
        assert count == len(list(listed))
        if "the branch found had" in lines[k]:
            assert int(lines[k].split("the branch found had ")[1].split(";")[0]) >= count
    assert lines[-1].startswith("dynamic planner, seed 0: plan found")


@pytest.mark.slow
def test_plan_shows_its_progress_on_stderr_with_the_option_and_nothing_without_a_terminal():
    # a time limit far above the search's: the test must not depend on the machine's load
    shown = run("plan", str(EXAMPLES / "whiteboard_smooth.yaml"), "--progress", "--time-limit", "900")
    assert shown.exit_code == 0, shown.output
    progress = [line for line in shown.stderr.splitlines() if line.startswith("planning subproblem 1/1: leaf ")]
    assert progress and all("vertices" in line and line.endswith(" s") for line in progress)
    assert "planning subproblem" not in shown.stdout
    quiet = run("plan", str(EXAMPLES / "whiteboard_smooth.yaml"), "--time-limit", "900")  # stderr: no terminal
    assert quiet.exit_code == 0 and "planning subproblem" not in quiet.stderr + quiet.stdout


def test_the_build_reporter_writes_progress_lines_to_stderr_only_when_asked_without_a_terminal(capsys):
    from tcmpc.cli import _Reporter

    _Reporter(quiet=False).progress(3, 11, 66, 4.0, 0, 2)  # stderr is not a terminal here: nothing
    assert capsys.readouterr().err == ""
    shown = _Reporter(quiet=False, show_progress=True)
    shown.progress(3, 11, 66, 4.0, 0, 2)
    shown.progress(0, 11, 0, 0.0, 1, 2)  # a subproblem's first report always shows
    assert capsys.readouterr().err.splitlines() == [
        "planning subproblem 1/2: leaf 4/11 reached, 66 vertices, 4.0 s",
        "planning subproblem 2/2: leaf 1/11 reached, 0 vertices, 0.0 s",
    ]


# --- options: the task format's ranges, exit 2 naming the option ----------------------------------------------------

SMOOTH = EXAMPLES / "whiteboard_smooth.yaml"


@pytest.mark.parametrize("rate", ["-5", "0", "20000", "nan", "fast"])
def test_a_rate_outside_the_schema_range_is_a_usage_error_naming_the_option(tmp_path, rate):
    from tcmpc.options import RATE

    result = run("build", str(SMOOTH), "-o", str(tmp_path / "plan"), "--rate", rate)
    assert result.exit_code == 2
    assert "'--rate'" in result.output and rate in result.output
    if rate not in ("nan", "fast"):
        assert RATE.describe() in result.output  # the range as the task model declares it
    assert not (tmp_path / "plan").exists()


def test_a_rate_the_time_law_cannot_be_sampled_at_is_refused_before_planning(tmp_path):
    from tcmpc.build import MIN_RATE

    result = run("build", str(SMOOTH), "-o", str(tmp_path / "plan"), "--rate", "30")
    assert result.exit_code == 2
    assert "'--rate'" in result.output and f"{MIN_RATE:g} Hz" in result.output and "ramp" in result.output
    assert "planned" not in result.output


@pytest.mark.parametrize(
    ("command", "option", "value"),
    [
        ("build", "--time-limit", "0"),
        ("build", "--time-limit", "-1"),
        ("build", "--seed", "-1"),
        ("build", "--seed", "1.5"),
        ("build", "--formats", "csv,pdf"),
        ("build", "--formats", ","),
        ("plan", "--time-limit", "inf"),
        ("plan", "--seed", "-3"),
        ("ik", "--seed", "-3"),
    ],
)
def test_every_option_is_checked_and_named(tmp_path, command, option, value):
    args = [command, str(SMOOTH), option, value] + (["-o", str(tmp_path / "plan")] if command == "build" else [])
    result = run(*args)
    assert result.exit_code == 2
    assert f"'{option}'" in result.output


def test_ik_refuses_an_s_off_the_path():
    result = run("ik", str(SMOOTH), "--s", "5")
    assert result.exit_code == 2 and "'--s'" in result.output and "1.0354 m" in result.output


# --- no traceback: tcmpc's own errors, Ctrl-C, internal errors -------------------------------------------------------


def shoulder_in_box(tmp_path):
    """The minimal task without q_init, its robot's shoulder inside a crate (the base just below it, which is
    lint's TC207): no start configuration exists."""
    return task_variant(
        TASKS / "good_minimal.yaml",
        tmp_path,
        {
            "  q_init: [-17.57, -12.77, -16.05, 83.3, -5.78, -62.14]\n": "",
            "  obstacles:\n": "  obstacles:\n    - {name: crate, box: [0.5, 0.5, 0.5], pose: {xyz: [0, 0, 0.45]}}\n",
        },
        "shoulder_in_box.yaml",
    )


@pytest.mark.parametrize("command", ["plan", "ik"])
def test_a_shoulder_inside_an_obstacle_exits_3_without_a_traceback(tmp_path, command):
    done = subprocess.run(
        [sys.executable, "-m", "tcmpc", command, str(shoulder_in_box(tmp_path))],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
        timeout=300,
    )
    assert done.returncode == 3, done.stderr
    assert "Traceback" not in done.stdout + done.stderr and "internal error" not in done.stderr
    assert "task.start" in done.stderr


def test_ctrl_c_in_a_stage_exits_130_and_leaves_no_folder(tmp_path, monkeypatch):
    from tcmpc import build as build_module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(build_module, "plan_task", interrupted)
    out = tmp_path / "plan"
    result = run("build", str(SMOOTH), "-o", str(out))
    assert result.exit_code == 130 and "interrupted" in result.output
    assert list(tmp_path.iterdir()) == []


def test_an_internal_error_exits_101_with_a_one_line_summary_and_a_traceback_file(tmp_path, monkeypatch):
    import tempfile

    import tcmpc.task.schema

    def broken():
        raise RuntimeError("a deliberate\nfault")

    monkeypatch.setattr(tcmpc.task.schema, "task_schema_text", broken)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    result = run("schema")
    assert result.exit_code == 101
    [line] = result.output.splitlines()
    assert "internal error in `tcmpc schema`" in line and "RuntimeError: a deliberate fault" in line
    assert "http" not in line and "Traceback" not in line
    [written] = tmp_path.glob("tcmpc-schema-*.txt")
    assert str(written) in line
    text = written.read_text()
    assert "Traceback" in text and "a deliberate\nfault" in text and "tcmpc " in text


# --- help: options with defaults and units, the exit codes, an example ---------------------------------------------


@pytest.mark.parametrize("command", ["lint", "build", "verify", "plan", "ik", "schema"])
def test_every_command_help_lists_the_exit_codes_and_an_example(command):
    from tcmpc.cli import EXIT_MEANINGS

    result = run(command, "--help")
    assert result.exit_code == 0
    text = " ".join(result.output.split())
    for code, meaning in EXIT_MEANINGS.items():
        assert f"{int(code)} {' '.join(meaning.split())}" in text
    assert f"Examples: tcmpc {command}" in text


def test_build_help_gives_defaults_and_units():
    text = " ".join(run("build", "--help").output.split())
    assert "[Hz]" in text and "else 1000 Hz" in text and "[s]" in text and "else 60 s" in text
    assert "--force" in text


# --- --explain in every format, and for files with errors -----------------------------------------------------------


def test_explain_in_json_is_an_object_per_file():
    bad = TASKS / "bad" / "TC001_yaml_syntax.yaml"
    result = run("lint", "--explain", "--format", "json", str(SMOOTH), str(bad))
    assert result.exit_code == 1
    out = json.loads(result.output)
    assert {d["file"] for d in out["diagnostics"]} == {str(bad)}
    smooth = out["explain"][str(SMOOTH)]
    assert [s["kind"] for s in smooth["segments"]] == ["arc", "line", "arc"]
    assert [t["kind"] for t in smooth["transitions"]] == ["make", "break"]
    assert len(smooth["subproblems"]) == 1 and smooth["not_explained"] == []
    assert out["explain"][str(bad)] is None  # the file does not load: nothing to explain


def test_explain_on_a_file_with_errors_tells_what_could_be_built():
    scene_error = run("lint", "--explain", "--format", "concise", str(TASKS / "bad" / "TC201_bad_geometry.yaml"))
    assert scene_error.exit_code == 1
    assert "segments:" in scene_error.output and "subproblems (each starts and ends at rest):" in scene_error.output
    assert "transition points:\n  not worked out" in scene_error.output
    path_error = run("lint", "--explain", str(TASKS / "bad" / "TC301_degenerate_segment.yaml"))
    assert path_error.exit_code == 1 and "the path could not be built: segment 1" in path_error.output


def test_build_shows_lint_errors_with_their_source_and_hint(tmp_path):
    result = run("build", str(BAD), "-o", str(tmp_path / "plan"))
    assert result.exit_code == 1
    assert "TC104" in result.output and "8 |   q_init:" in result.output and "= help: correct q_init" in result.output


# --- slow: planning ------------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_the_naive_planner_on_a_cyclic_task_reports_the_closure_it_misses():
    from tcmpc.verify.tolerances import CLOSURE_TOLERANCE

    result = run("plan", str(EXAMPLES / "cyclic_circle.yaml"), "--method", "naive")
    assert result.exit_code == 3, result.output
    [line] = [line for line in result.output.splitlines() if line.startswith("joint-space closure")]
    closure = float(line.split("= ")[1].split(" rad")[0])
    assert closure > CLOSURE_TOLERANCE and f"{CLOSURE_TOLERANCE:g} rad" in line
    assert result.output.splitlines()[-1].startswith("naive planner, seed 0: no plan")


@pytest.mark.slow
@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.stem)
def test_ik_output_pasted_as_q_init_lints_clean(example, tmp_path):
    result = run("ik", str(example))
    assert result.exit_code == 0, result.output
    comment, line = result.output.splitlines()
    from tcmpc.model.robot import load_robot
    from tcmpc.task.loader import load_task

    task, _ = load_task(example)
    joints = " ".join(load_robot(task.robot, EXAMPLES).active_joints)
    assert comment.startswith(f"# {joints} [deg") and line.startswith("q_init: [")
    text = example.read_text()
    if "  q_init:" in text:
        text = "\n".join(f"  {line}" if row.startswith("  q_init:") else row for row in text.splitlines()) + "\n"
    else:
        text = text.replace("\nrobot:\n", f"\nrobot:\n  {line}\n", 1)
    assert f"  {line}\n" in text
    pasted = tmp_path / example.name
    pasted.write_text(text)
    linted = run("lint", "--format", "concise", str(pasted))
    assert linted.exit_code == 0, linted.output
    assert "TC104" not in linted.output


@pytest.mark.parametrize("document", ["README.md", "docs/cli.md"])
def test_the_documents_list_the_exit_codes_of_the_command_line(document):
    from tcmpc.cli import EXIT_MEANINGS

    text = (ROOT / document).read_text()
    rows = [f"| {int(code)} | {meaning} |" for code, meaning in EXIT_MEANINGS.items()]
    table = "| code | meaning |\n| --- | --- |\n" + "\n".join(rows) + "\n"
    assert table in text
    assert "docs/cli.md" in text or document == "docs/cli.md"


def test_every_command_is_documented():
    text = (ROOT / "docs" / "cli.md").read_text()
    for name, command in cli.commands.items():
        assert f"## `tcmpc {name}" in text
        for param in command.params:
            if isinstance(param, click.Option) and param.name != "help":
                assert any(f"`{opt}" in text for opt in param.opts), (name, param.opts)


def test_explain_with_the_github_format_follows_the_annotations():
    result = run("lint", "--explain", "--format", "github", str(BAD))
    assert result.exit_code == 1
    lines = result.output.splitlines()
    assert lines[0].startswith("::error ") and "TC104" in lines[0]
    assert lines[1].startswith("task TC104_q_init_mismatch: path of 2 segment(s)")


def test_ik_prints_the_start_configuration_the_planner_uses_without_q_init():
    import numpy as np

    from tcmpc.model.workcell import build_workcell, start_configuration
    from tcmpc.task.loader import load_task

    example = EXAMPLES / "cyclic_circle.yaml"  # a task without q_init
    task, _ = load_task(example)
    cell = build_workcell(task)
    q = start_configuration(cell, np.random.default_rng(task.planner.seed))
    result = run("ik", str(example))
    assert result.exit_code == 0, result.output
    printed = [float(v) for v in result.output.splitlines()[1].removeprefix("q_init: [").rstrip("]").split(",")]
    assert np.allclose(printed, np.degrees(q), atol=0.005, rtol=0)
    assert result.output.splitlines()[0].startswith(f"# {' '.join(cell.robot.active_joints)} [deg]")
