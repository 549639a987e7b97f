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
    "plots/time_history.png",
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
    assert run("verify", folder).exit_code == 0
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
