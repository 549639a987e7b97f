"""The command line: exit statuses, output formats, --explain, schema."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from click.testing import CliRunner
from conftest import EXAMPLES, ROOT, TASKS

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
    assert "1. line   s 0.0000 .. 0.3536 m (0.3536 m), free, stop at end" in out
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
    stops = [line for line in lines if "stop(s) on the way" in line]
    assert len(stops) == 3
    # the first subproblem's branch stops to reconfigure before the lamp; its shortcut does not
    assert stops[0].strip().startswith("0 stop(s)") and "the path follows it forward" in stops[0]
    assert lines[-1].startswith("dynamic planner, seed 0: plan found")
