"""Each backend against a real client: numpy and fmpy read the CSV, fmpy validates and simulates the FMU, gcc
compiles the C arrays and a C program prints the CSV's values."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from tcmpc.backends.c_arrays import write_c
from tcmpc.backends.csv_ import read_csv
from tcmpc.backends.table import columns, matrix


@pytest.fixture(scope="module")
def plan(built_smooth):
    result, folder = built_smooth
    return result, folder


@pytest.mark.slow
def test_csv_is_exact_and_readable_by_numpy_and_fmpy(plan):
    result, folder = plan
    tr = result.trajectory
    names, values = read_csv(folder / "trajectory.csv")
    assert names[0] == "time" and names == [c.name for c in columns(tr)]
    np.testing.assert_array_equal(values, matrix(tr))  # repr round-trips exactly
    first = (folder / "trajectory.csv").read_text().splitlines()[0]
    assert first.startswith('"time","s","q_A1"') and "tau_A6" in first
    from fmpy.util import read_csv as fmpy_read

    table = fmpy_read(str(folder / "trajectory.csv"))
    np.testing.assert_array_equal(table["time"], tr.t)
    np.testing.assert_array_equal(table["tau_A2"], tr.tau[:, 1])


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler: the FMU ships its sources only")
def test_fmu_validates_and_reproduces_the_csv(plan, tmp_path):
    from fmpy import simulate_fmu
    from fmpy.validation import validate_fmu

    result, folder = plan
    fmu = folder / "references.fmu"
    assert validate_fmu(str(fmu)) == []
    names, values = read_csv(folder / "trajectory.csv")
    stop = float(values[-1, 0])
    outputs = ["s", "q_A2", "qd_E1", "tau_A1", "tau_A6", "tip_d_y", "force_x"]
    simulated = simulate_fmu(str(fmu), stop_time=stop, output_interval=result.trajectory.period, output=outputs)
    times = simulated["time"]
    for name in outputs:
        expected = np.interp(times, values[:, 0], values[:, names.index(name)])
        assert np.abs(simulated[name] - expected).max() <= 1e-9, name
    # between the rows: linear interpolation
    half = simulate_fmu(str(fmu), stop_time=0.0105, output_interval=0.0005, output=["q_A1"])
    np.testing.assert_allclose(
        half["q_A1"], np.interp(half["time"], values[:, 0], values[:, names.index("q_A1")]), atol=1e-12
    )


@pytest.mark.slow
def test_fmu_ships_its_sources_and_units(plan):
    import zipfile

    _, folder = plan
    with zipfile.ZipFile(folder / "references.fmu") as archive:
        listing = set(archive.namelist())
        description = archive.read("modelDescription.xml").decode()
    assert {"modelDescription.xml", "sources/model.c", "sources/table.h"} <= listing
    assert ("binaries/linux64/tcmpc_references.so" in listing) == (shutil.which("gcc") is not None)
    assert 'name="tau_A1"' in description and 'unit="N.m"' in description and 'unit="rad/s"' in description


@pytest.mark.slow
def test_modelica_table(plan):
    result, folder = plan
    lines = (folder / "references.txt").read_text().splitlines()
    tr = result.trajectory
    assert lines[0] == "#1"
    header = next(k for k, line in enumerate(lines) if line.startswith("double "))
    assert lines[header] == f"double tcmpc({len(tr)},{len(columns(tr))})"
    rows = np.array([[float(x) for x in line.split()] for line in lines[header + 1 :]])
    np.testing.assert_array_equal(rows, matrix(tr))


READER = r"""
#include <stdio.h>
#include "plan.h"
int main(void) {
    unsigned int rows[3] = {0u, TCMPC_N_SAMPLES / 2u, TCMPC_N_SAMPLES - 1u};
    unsigned int r, c;
    for (r = 0u; r < 3u; r++) {
        for (c = 0u; c < TCMPC_N_COLUMNS; c++) {
            printf("%.17g%s", (double)tcmpc_plan[rows[r]][c], c + 1u < TCMPC_N_COLUMNS ? " " : "\n");
        }
    }
    printf("%u %u %u\n", TCMPC_N_SAMPLES, TCMPC_PERIOD_US, TCMPC_COL_TAU_A2);
    return 0;
}
"""


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")
@pytest.mark.parametrize("c_type", ["float", "double"])
def test_c_arrays_compile_warning_free_and_print_the_csv(plan, tmp_path, c_type):
    result, folder = plan
    tr = result.trajectory
    if c_type == "float":
        shutil.copy(folder / "plan.h", tmp_path)
        shutil.copy(folder / "plan.c", tmp_path)
    else:
        write_c(tr, tmp_path, c_type="double")
    (tmp_path / "reader.c").write_text(READER)
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wdouble-promotion"]
    done = subprocess.run(
        ["gcc", *flags, "-o", "reader", "reader.c", "plan.c"], cwd=tmp_path, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    output = subprocess.run(["./reader"], cwd=tmp_path, capture_output=True, text=True, check=True).stdout.splitlines()
    values = matrix(tr)
    n = len(tr)
    for line, row in zip(output[:3], (0, n // 2, n - 1)):
        printed = np.array([float(x) for x in line.split()])
        expected = values[row].astype(np.float32) if c_type == "float" else values[row]
        np.testing.assert_array_equal(printed, expected)
    names = [c.name for c in columns(tr)]
    assert output[3] == f"{n} 1000 {names.index('tau_A2')}"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None, reason="arm-none-eabi-gcc is not installed")
def test_c_arrays_compile_for_a_cortex_m4(plan, tmp_path):
    _, folder = plan
    shutil.copy(folder / "plan.h", tmp_path)
    shutil.copy(folder / "plan.c", tmp_path)
    done = subprocess.run(
        [
            "arm-none-eabi-gcc",
            "-mcpu=cortex-m4",
            "-mthumb",
            "-mfloat-abi=hard",
            "-mfpu=fpv4-sp-d16",
            "-std=c99",
            "-O2",
            "-ffreestanding",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
            "-c",
            "plan.c",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr


PLOTS = (
    "torques",
    "velocities",
    "torque_rates",
    "time_history",
    "tool_speed",
    "task_error",
    "clearance",
    "tool_path",
    "force",
)


@pytest.mark.slow
def test_a_built_plan_has_every_plot_listed_in_its_manifest(plan):
    import json

    _, folder = plan
    listed = json.loads((folder / "plan.json").read_text())["files"]
    for name in PLOTS:
        data = (folder / "plots" / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name
        assert f"plots/{name}.png" in listed, name
    assert sorted(p.name for p in (folder / "plots").iterdir()) == sorted(f"{n}.png" for n in PLOTS)


@pytest.mark.slow
def test_plots_are_the_same_bytes_when_written_again(plan, smooth_cell, tmp_path):
    from tcmpc.backends.plots import write_plots

    result, folder = plan
    written = write_plots(result.trajectory, tmp_path, smooth_cell)
    assert sorted(written) == sorted(f"plots/{n}.png" for n in PLOTS)
    for name in written:
        assert (tmp_path / name).read_bytes() == (folder / name).read_bytes(), name


@pytest.mark.slow
def test_no_force_plot_for_a_task_without_contact(plan, tmp_path):
    """The smooth plan's motion as a task without the whiteboard: the same path, nothing to press on."""
    from dataclasses import replace

    from conftest import EXAMPLES, task_variant

    from tcmpc.backends.plots import write_plots
    from tcmpc.model.workcell import build_workcell
    from tcmpc.task.loader import load_task

    source = EXAMPLES / "whiteboard_smooth.yaml"
    text = source.read_text()
    board = text[text.index("    - name: whiteboard") : text.index("    - name: lamp")]
    surfaces = text[text.index("  surfaces:") : text.index("task:")]
    variant = task_variant(
        source,
        tmp_path,
        {
            board: "",
            surfaces: "\n",
            "      contact: board\n      tool_axis: {max_tilt: 15}             # the marker within 15 deg of the board's normal\n"
            "      force: {normal: 10, ramp: 0.05}\n": "",
        },
    )
    task, diagnostics = load_task(variant)
    assert task is not None, diagnostics
    cell = build_workcell(task)
    assert all(segment.contact is None for segment in task.task.path)
    result, _ = plan
    free = replace(result.trajectory, force=np.zeros_like(result.trajectory.force))
    (tmp_path / "out").mkdir()
    written = write_plots(free, tmp_path / "out", cell)
    assert "plots/force.png" not in written and not (tmp_path / "out" / "plots" / "force.png").exists()
    assert {"plots/torques.png", "plots/clearance.png", "plots/tool_path.png"} <= set(written)


@pytest.mark.slow
def test_contact_shading_covers_every_sample_that_presses(built_nonsmooth, nonsmooth_cell):
    """Also where the force is built up or released at rest, beside the contact segment."""
    from tcmpc.backends.plots import contact_spans

    tr = built_nonsmooth[0].trajectory
    spans = contact_spans(tr, nonsmooth_cell)
    assert spans and {s.label for s in spans} == {"board"}
    pressing = tr.t[np.linalg.norm(tr.force, axis=1) > 0]
    assert all(any(s.start <= t <= s.end for s in spans) for t in pressing)


@pytest.mark.slow
def test_clearances_keep_what_the_certificate_requires(plan, smooth_cell):
    """The certificate passed, so every plotted distance keeps its requirement; in contact, the tool touches the
    board (the tip is on it) and goes no deeper into it than CONTACT_PENETRATION."""
    from tcmpc.backends.clearance import clearances
    from tcmpc.backends.plots import contact_spans
    from tcmpc.constants import CONTACT_PENETRATION

    result, _ = plan
    tr = result.trajectory
    found = {c.name: c for c in clearances(smooth_cell, tr, 200)}
    assert sorted(found) == sorted(o.name for o in smooth_cell.scene.obstacles)
    for item in found.values():
        assert len(item.t) <= 200 and item.t[0] == tr.t[0] and item.t[-1] == tr.t[-1]
        assert np.all(item.arm >= item.required - 1e-6), item.name
        assert np.all(item.tool >= item.tool_required - 1e-6), item.name
    board = found["whiteboard"]
    [span] = contact_spans(tr, smooth_cell)
    inside = (board.t > span.start) & (board.t < span.end)
    assert inside.any() and np.all(np.abs(board.tool[inside]) <= CONTACT_PENETRATION + 1e-6)
    assert np.all(found["lamp"].tool_required == smooth_cell.scene.clearance)
