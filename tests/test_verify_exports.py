"""The export gate reads back what the backends write: plan.c in float and in double, references.txt and the FMU's
table equal the table; one edited number is found with its sample and column."""

from __future__ import annotations

import numpy as np
import pytest

from tcmpc.backends.c_arrays import write_c
from tcmpc.backends.fmu import write_fmu
from tcmpc.backends.modelica import write_modelica
from tcmpc.backends.table import columns, matrix
from tcmpc.verify.exports_check import check_c, check_fmu, check_modelica
from tcmpc.verify.manifest_check import Declared

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def table(built_smooth):
    tr = built_smooth[0].trajectory
    declared = Declared(
        tr.joint_names,
        tuple(c.name for c in columns(tr)),
        tr.rate,
        tr.period,
        len(tr),
        tr.duration,
        "",
        {},
        (),
        (),
        (),
        {},
    )
    return tr, declared, matrix(tr)


@pytest.mark.parametrize("c_type", ["float", "double"])
def test_plan_c_is_read_back_in_either_type(table, tmp_path, c_type):
    tr, declared, values = table
    write_c(tr, tmp_path, c_type=c_type)
    assert check_c(tmp_path, declared, values) == []
    edited = values.copy()
    edited[7, 3] += 1e-3
    (failure,) = check_c(tmp_path, declared, edited)
    assert (
        failure.file == "plan.c" and f"sample 7 (trajectory.csv row 9), column {declared.columns[3]}" in failure.message
    )


def test_plan_h_with_a_wrong_column_index_is_named(table, tmp_path):
    tr, declared, values = table
    write_c(tr, tmp_path)
    header = (tmp_path / "plan.h").read_text()
    (tmp_path / "plan.h").write_text(header.replace("#define TCMPC_COL_S (1u)", "#define TCMPC_COL_S (2u)"))
    (failure,) = check_c(tmp_path, declared, values)
    assert failure.file == "plan.h" and "TCMPC_COL_S" in failure.message


def test_references_txt_is_read_back(table, tmp_path):
    tr, declared, values = table
    write_modelica(tr, tmp_path)
    assert check_modelica(tmp_path, declared, values) == []
    edited = values.copy()
    edited[-1, -1] = 1.0
    (failure,) = check_modelica(tmp_path, declared, edited)
    assert failure.file == "references.txt" and f"sample {len(values) - 1}" in failure.message


def test_the_fmus_table_is_read_back(table, tmp_path):
    tr, declared, values = table
    write_fmu(tr, tmp_path, name="probe", compile=False)
    assert check_fmu(tmp_path, declared, values) == []
    edited = values.copy()
    edited[3, 0] = np.nextafter(edited[3, 0], 1.0)  # one ulp of time
    (failure,) = check_fmu(tmp_path, declared, edited)
    assert failure.file == "references.fmu" and "sample 3 (trajectory.csv row 5), column time" in failure.message


def test_an_fmu_that_is_not_a_zip_is_a_failure_not_a_traceback(table, tmp_path):
    _, declared, values = table
    (tmp_path / "references.fmu").write_bytes(b"not a zip")
    (failure,) = check_fmu(tmp_path, declared, values)
    assert failure.file == "references.fmu" and "cannot be read" in failure.message
