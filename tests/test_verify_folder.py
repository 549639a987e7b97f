"""`tcmpc verify` as a gate: every tampering of a built plan folder exits 4 naming the file and what changed.

The plan is built once (whiteboard_smooth, session fixture) and copied for each case. A tampering that also
rewrites plan.json's sha256 of the edited file (as a careful forger would) must still be caught by the check that
reads the numbers back; one that does not is caught by the sha256 itself.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import shutil
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest
from click.testing import CliRunner

from tcmpc.cli import cli

pytestmark = pytest.mark.slow


def run_verify(folder: Path):
    return CliRunner().invoke(cli, ["verify", str(folder)])


def _manifest(folder: Path) -> dict:
    return json.loads((folder / "plan.json").read_text())


def _write_manifest(folder: Path, content: dict) -> None:
    (folder / "plan.json").write_text(json.dumps(content, indent=2) + "\n")


def rehash(folder: Path, name: str) -> None:
    """Record a file's new sha256 and size in plan.json (or the task's sha256 for task.yaml)."""
    content = _manifest(folder)
    data = (folder / name).read_bytes()
    if name == "task.yaml":
        content["task"]["sha256"] = hashlib.sha256(data).hexdigest()
    else:
        content["files"][name] = {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
    _write_manifest(folder, content)


def edit_table(folder: Path, edit: Callable[[list[str], list[list[str]]], None], rehashed: bool = True) -> None:
    """Edit trajectory.csv as text: `edit(header, rows)` changes the lists in place."""
    lines = (folder / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    edit(header, rows)
    (folder / "trajectory.csv").write_text("\n".join([",".join(header)] + [",".join(r) for r in rows]) + "\n")
    if rehashed:
        rehash(folder, "trajectory.csv")


def column(header: list[str], name: str) -> int:
    return header.index(f'"{name}"')


def set_value(name: str, row: int, value: Callable[[float], float]):
    def edit(header, rows):
        j = column(header, name)
        rows[row][j] = repr(value(float(rows[row][j])))

    return edit


def edit_manifest(change: Callable[[dict], None]):
    def tamper(folder: Path) -> None:
        content = _manifest(folder)
        change(content)
        _write_manifest(folder, content)

    return tamper


def edit_text(name: str, old: str, new: str, rehashed: bool = True):
    def tamper(folder: Path) -> None:
        text = (folder / name).read_text()
        assert old in text, old
        (folder / name).write_text(text.replace(old, new, 1))
        if rehashed:
            rehash(folder, name)

    return tamper


def first_value(folder: Path, k: int = 1) -> str:
    """The text of the k-th number of the table's second row (the same number in every export, as a double)."""
    return (folder / "trajectory.csv").read_text().splitlines()[2].split(",")[k]


def edit_c(folder: Path) -> None:
    text = (folder / "plan.c").read_text()
    lines = text.split("\n")
    row = next(k for k, line in enumerate(lines) if line.startswith("    {"))
    values = lines[row + 5].strip().lstrip("{").split(", ")
    values[3] = "1.5f"
    lines[row + 5] = "    {" + ", ".join(values)
    (folder / "plan.c").write_text("\n".join(lines))
    rehash(folder, "plan.c")


def edit_modelica(folder: Path) -> None:
    lines = (folder / "references.txt").read_text().splitlines()
    row = next(k for k, line in enumerate(lines) if line.startswith("double ")) + 7
    values = lines[row].split(" ")
    values[4] = repr(float(values[4]) + 1e-6)
    lines[row] = " ".join(values)
    (folder / "references.txt").write_text("\n".join(lines) + "\n")
    rehash(folder, "references.txt")


def edit_fmu(folder: Path) -> None:
    path = folder / "references.fmu"
    with zipfile.ZipFile(path) as archive:
        files = {info.filename: archive.read(info) for info in archive.infolist()}
    table = files["sources/table.h"].decode()
    start = table.index("TCMPC_TABLE[")
    row = table.index("    {", start)
    end = table.index(",", row)
    number = table[row + 5 : end]
    files["sources/table.h"] = (table[: row + 5] + repr(float(number) + 0.25) + table[end:]).encode()
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    path.write_bytes(buffer.getvalue())
    rehash(folder, "references.fmu")


def _halve_task_error(content: dict) -> None:
    content["certificate"]["task_error_max"]["value"] /= 2


def _zero_hash(name: str):
    def change(content: dict) -> None:
        content["files"][name]["sha256"] = "0" * 64

    return change


def _segment_runs(content: dict) -> None:
    content["segments"][1][2] = 2


def _reverse_time(header, rows):
    times = [r[0] for r in rows]
    for r, t in zip(rows, reversed(times)):
        r[0] = t


def _shift_time(header, rows):
    for r in rows:
        r[0] = repr(float(r[0]) + 1.0)


def _extra_column(header, rows):
    header.append('"extra"')
    for r in rows:
        r.append("0.0")


def _drop_column(header, rows):
    j = column(header, "tau_A3")
    del header[j]
    for r in rows:
        del r[j]


def _header_only(header, rows):
    rows.clear()


def _time_repeats(header, rows):
    rows[100][0] = rows[99][0]


def _remove_obstacle(folder: Path) -> None:
    edit_text(
        "task.yaml",
        "    - name: lamp\n      cylinder: {radius: 0.06, length: 0.6}\n      pose: {xyz: [0.40, 0.05, 0.965]}\n",
        "",
        rehashed=False,
    )(folder)


def _table(edit, rehashed: bool = True):
    return lambda folder: edit_table(folder, edit, rehashed)


#: (case, tampering, the words the failure must contain)
CASES = [
    ("time not increasing", _table(_time_repeats), ["trajectory.csv", "time", "row 102", "does not increase"]),
    ("time shifted by 1 s", _table(_shift_time), ["trajectory.csv", "row 2", "not 0"]),
    ("time non-uniform", _table(set_value("time", 300, lambda t: t + 3e-4)), ["trajectory.csv", "row 302", "rate"]),
    ("time reversed", _table(_reverse_time), ["trajectory.csv", "row 2", "not 0"]),
    ("time NaN", _table(set_value("time", 50, lambda t: math.nan)), ["trajectory.csv", "row 52", "column time", "nan"]),
    (
        "torque NaN",
        _table(set_value("tau_A2", 10, lambda v: math.nan)),
        ["trajectory.csv", "row 12", "tau_A2", "finite"],
    ),
    (
        "velocity NaN",
        _table(set_value("qd_A1", 10, lambda v: math.nan)),
        ["trajectory.csv", "row 12", "qd_A1", "finite"],
    ),
    ("q NaN", _table(set_value("q_A3", 20, lambda v: math.nan)), ["trajectory.csv", "row 22", "q_A3", "finite"]),
    ("extra column", _table(_extra_column), ["trajectory.csv", "columns", "not declared: extra"]),
    ("missing column", _table(_drop_column), ["trajectory.csv", "columns", "missing tau_A3"]),
    (
        "tip edited",
        _table(set_value("tip_x", 200, lambda v: v + 1e-3)),
        ["trajectory.csv", "row 202", "tip_x", "forward kinematics"],
    ),
    (
        "desired tip edited",
        _table(set_value("tip_d_y", 200, lambda v: v + 1e-3)),
        ["trajectory.csv", "row 202", "tip_d_y", "path"],
    ),
    (
        "table edited, sha256 kept",
        _table(set_value("q_A1", 5, lambda v: v + 1e-3), rehashed=False),
        ["trajectory.csv", "files.trajectory.csv.sha256", "differs"],
    ),
    (
        "certificate figures",
        edit_manifest(_halve_task_error),
        ["plan.json", "certificate.task_error_max.value", "recomputed"],
    ),
    (
        "task sha256",
        edit_manifest(lambda c: c["task"].update(sha256="0" * 64)),
        ["task.yaml", "task.sha256", "differs"],
    ),
    ("file sha256", edit_manifest(_zero_hash("plan.h")), ["plan.h", "files.plan.h.sha256", "differs"]),
    ("segment runs", edit_manifest(_segment_runs), ["plan.json", "segments rows", "not on segment 2"]),
    ("obstacle removed from task.yaml", _remove_obstacle, ["task.yaml", "task.sha256", "differs"]),
    (
        "force changed in task.yaml",
        edit_text("task.yaml", "normal: 10,", "normal: 12,", rehashed=False),
        ["task.yaml", "task.sha256"],
    ),
    (
        "force changed in task.yaml, sha256 rewritten",
        edit_text("task.yaml", "normal: 10,", "normal: 12,"),
        ["trajectory.csv", "force profile", "force_x..z"],
    ),
    (
        "plan.c edited, sha256 kept",
        edit_text("plan.c", "    {", "    {1.0f, ", rehashed=False),
        ["plan.c", "files.plan.c.sha256"],
    ),
    ("plan.c edited", edit_c, ["plan.c", "exported copy", "sample 5", "column q_A2"]),
    ("references.txt edited", edit_modelica, ["references.txt", "exported copy", "sample 6", "column q_E1"]),
    ("FMU edited", edit_fmu, ["references.fmu", "exported copy", "sample 0", "column s"]),
    ("plan.c deleted", lambda folder: (folder / "plan.c").unlink(), ["plan.c", "listed but missing"]),
    ("header-only table", _table(_header_only), ["trajectory.csv", "0 rows"]),
    ("rate 0", edit_manifest(lambda c: c.update(rate=0)), ["plan.json", "rate", "positive"]),
    ("phases missing", edit_manifest(lambda c: c.pop("phases")), ["plan.json", "phases", "missing"]),
    (
        "a file's listing removed",
        edit_manifest(lambda c: c["files"].pop("references.txt")),
        ["references.txt", "not listed"],
    ),
    (
        "active joints edited",
        edit_manifest(lambda c: c["robot"]["active_joints"].pop()),
        ["plan.json", "robot.active_joints"],
    ),
    (
        "format changed",
        edit_manifest(lambda c: c.update(format=2)),
        ["plan.json", "format", "reads plan.json format 1"],
    ),
    ("plan.json not JSON", lambda folder: (folder / "plan.json").write_text("{"), ["plan.json", "not JSON"]),
    (
        "table with CRLF lines",
        edit_text("trajectory.csv", "\n", "\r\n"),
        ["trajectory.csv", "row 1", "carriage return"],
    ),
]


@pytest.fixture(scope="module")
def plan_folder(built_smooth) -> Path:
    return built_smooth[1]


def test_the_untouched_plan_passes(plan_folder):
    result = run_verify(plan_folder)
    assert result.exit_code == 0, result.output
    assert "certificate passed" in result.output


@pytest.mark.parametrize(("case", "tamper", "words"), CASES, ids=[c[0] for c in CASES])
def test_a_tampered_plan_exits_4_naming_what_changed(plan_folder, tmp_path, case, tamper, words):
    folder = tmp_path / "plan"
    shutil.copytree(plan_folder, folder)
    tamper(folder)
    result = run_verify(folder)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert result.exit_code == 4, result.output
    for word in words:
        assert word in result.output, (word, result.output)
