"""`tcmpc build` and `tcmpc verify` end to end: files, exit statuses, atomic folders, reproducible bytes."""

from __future__ import annotations

import hashlib
import json
import shutil

import pytest
from click.testing import CliRunner
from conftest import EXAMPLES, TASKS, task_variant

from tcmpc.cli import cli

EXPECTED_FILES = {
    "plan.json",
    "task.yaml",
    "trajectory.csv",
    "references.fmu",
    "references.txt",
    "plan.h",
    "plan.c",
    "plots/torques.png",
    "plots/velocities.png",
    "plots/torque_rates.png",
    "plots/time_history.png",
    "plots/tool_speed.png",
    "plots/task_error.png",
    "plots/clearance.png",
    "plots/tool_path.png",
    "plots/force.png",
}


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def digests(folder) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.mark.slow
@pytest.mark.parametrize("fixture", ["built_smooth", "built_nonsmooth"])
def test_build_writes_every_file_and_a_passing_certificate(fixture, request):
    result, folder = request.getfixturevalue(fixture)
    assert set(digests(folder)) == EXPECTED_FILES
    manifest = json.loads((folder / "plan.json").read_text())
    for key in ("duration", "time_optimal_duration", "planner", "subproblems", "certificate", "files", "columns"):
        assert key in manifest
    assert manifest["certificate"]["passed"] is True
    for key in ("task_error_max", "clearance_min", "torque_ratio_max", "velocity_ratio_max"):
        assert key in manifest["certificate"]
    assert set(manifest["planner"]) >= {"method", "seed", "planning_time", "vertices"}
    assert manifest["duration"] >= manifest["time_optimal_duration"] > 0
    for name, entry in manifest["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == entry["sha256"]
    assert str(folder) not in (folder / "plan.json").read_text()  # no absolute paths
    assert len(manifest["subproblems"]) == (1 if fixture == "built_smooth" else 3)


@pytest.mark.slow
def test_verify_passes_then_fails_on_an_edited_torque(built_smooth, tmp_path):
    _, folder = built_smooth
    passed = run("verify", folder)
    assert passed.exit_code == 0
    margins = json.loads((folder / "plan.json").read_text())["certificate"]["clearance_by_obstacle"]
    for name, margin in margins.items():  # the margin to each obstacle, not only the least of them
        rows = [line.split() for line in passed.output.splitlines()]
        assert [name, f"{margin['value'] * 1000:.1f}", "mm"] in [row[:3] for row in rows]
    copy = tmp_path / "plan"
    shutil.copytree(folder, copy)
    lines = (copy / "trajectory.csv").read_text().splitlines()
    header = [n.strip('"') for n in lines[0].split(",")]
    column = header.index("tau_A2")
    row = len(lines) // 2
    cells = lines[row].split(",")
    cells[column] = "250.0"
    lines[row] = ",".join(cells)
    (copy / "trajectory.csv").write_text("\n".join(lines) + "\n")
    result = run("verify", copy)
    assert result.exit_code == 4
    assert "trajectory.csv: every listed file exists with its sha256" in result.output
    manifest = json.loads((copy / "plan.json").read_text())
    manifest["files"]["trajectory.csv"] = {
        "sha256": hashlib.sha256((copy / "trajectory.csv").read_bytes()).hexdigest(),
        "bytes": (copy / "trajectory.csv").stat().st_size,
    }
    (copy / "plan.json").write_text(json.dumps(manifest))
    result = run("verify", copy)  # with its sha256 rewritten, the table no longer matches its exported copies
    assert result.exit_code == 4
    assert f"sample {row - 1} (trajectory.csv row {row + 1}), column tau_A2: " in result.output


def test_a_task_with_lint_errors_builds_nothing(tmp_path):
    out = tmp_path / "plan"
    result = run("build", TASKS / "bad" / "TC104_q_init_mismatch.yaml", "-o", out)
    assert result.exit_code == 1 and "TC104" in result.output
    assert not out.exists() and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_an_infeasible_task_exits_3_and_leaves_an_older_plan_untouched(built_smooth, tmp_path):
    _, folder = built_smooth
    out = tmp_path / "plan"
    shutil.copytree(folder, out)
    before = digests(out)
    infeasible = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {
            "      force: {normal: 10, ramp: 0.05}": "      force: {normal: 10, ramp: 0.05}\n      limits: {torque_scale: 0.02}"
        },
    )
    result = run("build", infeasible, "-o", out)
    assert result.exit_code == 3
    assert "infeasible" in result.output and "(segment 2)" in result.output and "above its limit" in result.output
    assert digests(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan", "variant.yaml"]  # no staging folder left


@pytest.mark.slow
def test_an_interrupted_build_leaves_no_trace(built_smooth, tmp_path, monkeypatch):
    import tcmpc.backends.csv_ as csv_backend
    from tcmpc import build as build_module

    _, folder = built_smooth
    out = tmp_path / "plan"
    shutil.copytree(folder, out)
    before = digests(out)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(csv_backend, "write_csv", interrupted)
    with pytest.raises(KeyboardInterrupt):
        build_module.build(EXAMPLES / "whiteboard_smooth.yaml", out)
    assert digests(out) == before
    assert [p.name for p in tmp_path.iterdir()] == ["plan"]


@pytest.mark.slow
def test_two_builds_with_the_same_seed_are_byte_identical(built_nonsmooth, tmp_path):
    _, folder = built_nonsmooth
    again = tmp_path / "again"
    assert run("build", EXAMPLES / "whiteboard_nonsmooth.yaml", "-o", again, "--quiet").exit_code == 0
    assert digests(again) == digests(folder)


@pytest.mark.slow
def test_build_options(tmp_path):
    out = tmp_path / "plan"
    result = run(
        "build",
        EXAMPLES / "whiteboard_smooth.yaml",
        "-o",
        out,
        "--formats",
        "csv,c",
        "--rate",
        "500",
        "--seed",
        "3",
        "--record-times",
    )
    assert result.exit_code == 0, result.output
    assert set(digests(out)) == {"plan.json", "task.yaml", "trajectory.csv", "plan.h", "plan.c"}
    manifest = json.loads((out / "plan.json").read_text())
    assert manifest["rate"] == 500 and manifest["seed"] == 3 and manifest["planner"]["planning_time"] > 0
    assert "#define TCMPC_PERIOD_US (2000u)" in (out / "plan.h").read_text()
    bad = run("build", EXAMPLES / "whiteboard_smooth.yaml", "-o", tmp_path / "x", "--formats", "csv,pdf")
    assert bad.exit_code == 2 and "pdf" in bad.output


# --- the target folder: only an empty folder or a plan folder is replaced without --force ---------------------------


def test_a_folder_with_a_foreign_file_is_refused_and_the_file_kept(tmp_path):
    out = tmp_path / "userdir"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    result = run("build", EXAMPLES / "whiteboard_smooth.yaml", "-o", out)
    assert result.exit_code == 2
    assert "--force" in result.output and "notes.txt" in result.output
    assert [p.name for p in out.iterdir()] == ["notes.txt"] and (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["userdir"]


def test_a_file_as_target_is_refused(tmp_path):
    out = tmp_path / "plan"
    out.write_text("not a folder")
    result = run("build", EXAMPLES / "whiteboard_smooth.yaml", "-o", out)
    assert result.exit_code == 2 and "is a file" in result.output and "--force" in result.output
    assert out.read_text() == "not a folder"


def test_a_plan_folder_with_a_file_of_its_own_is_refused(tmp_path):
    from tcmpc.manifest import FORMAT

    out = tmp_path / "plan"
    out.mkdir()
    (out / "plan.json").write_text(json.dumps({"format": FORMAT, "tcmpc": "0.1.0", "files": {"trajectory.csv": {}}}))
    (out / "trajectory.csv").write_text("")
    (out / "analysis.ipynb").write_text("{}")
    result = run("build", EXAMPLES / "whiteboard_smooth.yaml", "-o", out)
    assert result.exit_code == 2 and "analysis.ipynb" in result.output and "trajectory.csv" not in result.output


def test_what_the_target_is(tmp_path):
    from tcmpc.build import TargetKind, inspect_target
    from tcmpc.manifest import FORMAT

    assert inspect_target(tmp_path / "missing") == (TargetKind.MISSING, [])
    (tmp_path / "empty").mkdir()
    assert inspect_target(tmp_path / "empty") == (TargetKind.EMPTY, [])
    plan = tmp_path / "plan"
    (plan / "plots").mkdir(parents=True)
    files = {"trajectory.csv": {}, "plots/torques.png": {}}
    (plan / "plan.json").write_text(json.dumps({"format": FORMAT, "tcmpc": "0.1.0", "files": files}))
    for name in ("task.yaml", "trajectory.csv", "plots/torques.png"):
        (plan / name).write_text("")
    assert inspect_target(plan) == (TargetKind.PLAN, [])
    (plan / "plots" / "mine.png").write_text("")
    assert inspect_target(plan) == (TargetKind.FOREIGN, ["plots/mine.png"])
    other = tmp_path / "other"
    other.mkdir()
    (other / "plan.json").write_text('{"format": 1}')  # not a tcmpc manifest: no `tcmpc` field
    assert inspect_target(other) == (TargetKind.FOREIGN, ["plan.json"])


@pytest.mark.slow
def test_force_replaces_a_folder_of_other_files(tmp_path):
    out = tmp_path / "userdir"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    result = run("build", EXAMPLES / "whiteboard_smooth.yaml", "-o", out, "--formats", "csv", "--force", "--quiet")
    assert result.exit_code == 0, result.output
    assert set(digests(out)) == {"plan.json", "task.yaml", "trajectory.csv"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["userdir"]


@pytest.mark.slow
@pytest.mark.parametrize("stage", ["planning", "time law"])
def test_sigint_exits_130_and_leaves_no_partial_folder(tmp_path, stage):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "plan"
    child = subprocess.Popen(
        [sys.executable, "-m", "tcmpc", "build", str(EXAMPLES / "whiteboard_smooth.yaml"), "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    started = "subproblem(s)" if stage == "planning" else "planned in"
    for line in child.stdout:
        if started in line:
            break
    if stage == "planning":
        time.sleep(1.0)  # inside the planner's search
    child.send_signal(signal.SIGINT)
    rest = child.stdout.read()
    assert child.wait(timeout=120) == 130, rest
    assert "interrupted" in rest and "Traceback" not in rest
    assert list(tmp_path.iterdir()) == []


def test_a_task_rate_too_low_for_the_time_law_is_refused_before_planning(tmp_path):
    from tcmpc.build import MIN_RATE

    task = task_variant(EXAMPLES / "cyclic_circle.yaml", tmp_path, {"output:\n  rate: 1000": "output:\n  rate: 30"})
    out = tmp_path / "plan"
    result = run("build", task, "-o", out)
    assert result.exit_code == 2
    assert "output.rate 30" in result.output and f"{MIN_RATE:g} Hz" in result.output
    assert "planned" not in result.output and not out.exists()
