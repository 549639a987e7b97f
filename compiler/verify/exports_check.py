"""The export gate: plan.h / plan.c, references.txt and the FMU's table hold the numbers of trajectory.csv.

Each file is parsed back (the C initializer, the Modelica table text, the table.h and modelDescription.xml inside
the FMU's zip), not only hashed, and compared value by value: exactly for doubles, after rounding the table to
single precision for `float` C arrays.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from .gate import Gate, GateFailure
from .manifest_check import Declared

C_HEADER, C_SOURCE, MODELICA, FMU = "plan.h", "plan.c", "references.txt", "references.fmu"
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


class _Unreadable(Exception):
    def __init__(self, where: str, detail: str) -> None:
        self.where, self.detail = where, detail


def _numbers(text: str, where: str, suffix: str = "") -> list[float]:
    out = []
    for k, item in enumerate(part.strip() for part in text.split(",")):
        literal = item[: -len(suffix)] if suffix and item.endswith(suffix) else item
        if not _NUMBER.match(literal):
            raise _Unreadable(f"{where}, value {k + 1}", f"{item!r} is not a number literal")
        out.append(float(literal))
    return out


def _compare(file: str, table: np.ndarray, values: np.ndarray, columns: tuple[str, ...], single: bool = False):
    if values.shape != table.shape:
        return [
            GateFailure(
                file,
                Gate.EXPORT,
                "size",
                f"{values.shape[0]} x {values.shape[1]} values, the table has {table.shape[0]} x {table.shape[1]}",
            )
        ]
    expected = table.astype(np.float32) if single else table
    got = values.astype(np.float32) if single else values
    wrong = np.argwhere(got != expected)
    if not len(wrong):
        return []
    k, j = (int(x) for x in wrong[0])
    return [
        GateFailure(
            file,
            Gate.EXPORT,
            f"sample {k} (trajectory.csv row {k + 2}), column {columns[j]}",
            f"{float(values[k, j])!r} where trajectory.csv has {float(table[k, j])!r}",
        )
    ]


def _define(text: str, name: str, file: str) -> int:
    found = re.search(rf"^#define {name} \((\d+)u\)", text, re.MULTILINE)
    if found is None:
        raise _Unreadable(name, "the #define is missing")
    return int(found.group(1))


def check_c(folder: Path, declared: Declared, table: np.ndarray) -> list[GateFailure]:
    """plan.h's sizes, period and column indices; plan.c's initializer, row by row."""
    file = C_HEADER
    try:
        header = (folder / C_HEADER).read_text(encoding="ascii")
        typedef = re.search(r"^typedef (float|double) tcmpc_f(32|64)_t;", header, re.MULTILINE)
        if typedef is None:
            raise _Unreadable("typedef", "no typedef of tcmpc_f32_t or tcmpc_f64_t")
        single = typedef.group(1) == "float"
        for name, value in (
            ("TCMPC_N_SAMPLES", table.shape[0]),
            ("TCMPC_N_COLUMNS", table.shape[1]),
            ("TCMPC_N_JOINTS", len(declared.joints)),
            ("TCMPC_PERIOD_US", int(round(declared.period * 1e6))),
        ):
            if _define(header, name, file) != value:
                raise _Unreadable(name, f"is {_define(header, name, file)}, the table gives {value}")
        for k, column in enumerate(declared.columns):
            name = "TCMPC_COL_" + re.sub(r"[^A-Za-z0-9]", "_", column).upper()
            if _define(header, name, file) != k:
                raise _Unreadable(name, f"is {_define(header, name, file)}, column {column} is {k}")
        file = C_SOURCE
        source = (folder / C_SOURCE).read_text(encoding="ascii")
        body = re.search(r"tcmpc_plan\[TCMPC_N_SAMPLES\]\[TCMPC_N_COLUMNS\] = \{\n(.*)\n\};", source, re.DOTALL)
        if body is None:
            raise _Unreadable("tcmpc_plan", "no initializer of tcmpc_plan")
        rows = body.group(1).split("\n")
        suffix = "f" if single else ""
        values = []
        for k, line in enumerate(rows):
            row = re.fullmatch(r"\s*\{(.*)\},?", line)
            if row is None:
                raise _Unreadable(f"row {k} of tcmpc_plan", "is not a {...} initializer")
            values.append(_numbers(row.group(1), f"row {k} of tcmpc_plan", suffix))
        if len({len(v) for v in values}) > 1:
            raise _Unreadable("tcmpc_plan", "the rows have different lengths")
    except (OSError, UnicodeDecodeError) as exc:
        return [GateFailure(file, Gate.EXPORT, "file", f"cannot be read ({exc})")]
    except _Unreadable as bad:
        return [GateFailure(file, Gate.EXPORT, bad.where, bad.detail)]
    return _compare(C_SOURCE, table, np.array(values, dtype=float), declared.columns, single)


def check_modelica(folder: Path, declared: Declared, table: np.ndarray) -> list[GateFailure]:
    """references.txt: the CombiTimeTable text format #1, its size line and rows."""
    try:
        lines = (folder / MODELICA).read_text(encoding="ascii").splitlines()
        if not lines or lines[0] != "#1":
            raise _Unreadable("line 1", "is not the format line #1")
        start = next((k for k, line in enumerate(lines) if line.startswith("double ")), None)
        size = re.fullmatch(r"double tcmpc\((\d+),(\d+)\)", lines[start]) if start is not None else None
        if size is None:
            raise _Unreadable("table", "no 'double tcmpc(rows,columns)' line")
        rows, columns = int(size.group(1)), int(size.group(2))
        if (rows, columns) != table.shape:
            raise _Unreadable(f"line {start + 1}", f"declares {rows} x {columns}, the table is {table.shape}")
        values = []
        for k, line in enumerate(lines[start + 1 :]):
            values.append(_numbers(line.replace(" ", ","), f"line {start + k + 2}"))
    except (OSError, UnicodeDecodeError) as exc:
        return [GateFailure(MODELICA, Gate.EXPORT, "file", f"cannot be read ({exc})")]
    except _Unreadable as bad:
        return [GateFailure(MODELICA, Gate.EXPORT, bad.where, bad.detail)]
    if len({len(v) for v in values}) > 1:
        return [GateFailure(MODELICA, Gate.EXPORT, "table", "the rows have different lengths")]
    return _compare(MODELICA, table, np.array(values, dtype=float), declared.columns)


def check_fmu(folder: Path, declared: Declared, table: np.ndarray) -> list[GateFailure]:
    """references.fmu: the outputs of modelDescription.xml and the table of sources/table.h."""
    try:
        with zipfile.ZipFile(folder / FMU) as archive:
            description = archive.read("modelDescription.xml")
            source = archive.read("sources/table.h").decode("ascii")
        root = ElementTree.fromstring(description)
        outputs = tuple(v.get("name") for v in root.iter("ScalarVariable") if v.get("causality") == "output")
        if outputs != declared.columns[1:]:
            k = next((k for k, (a, b) in enumerate(zip(outputs, declared.columns[1:])) if a != b), None)
            raise _Unreadable(
                "modelDescription.xml", f"the outputs differ from the table's columns (first at output {k})"
            )
        time = re.search(r"TCMPC_TIME\[TCMPC_N_ROWS\] = \{\n(.*?)\n\};", source, re.DOTALL)
        body = re.search(r"TCMPC_TABLE\[TCMPC_N_ROWS\]\[TCMPC_N_OUTPUTS\] = \{\n(.*?)\n\};", source, re.DOTALL)
        if time is None or body is None:
            raise _Unreadable("sources/table.h", "no TCMPC_TIME or TCMPC_TABLE initializer")
        times = _numbers(time.group(1), "sources/table.h TCMPC_TIME")
        rows = []
        for k, line in enumerate(body.group(1).split("\n")):
            row = re.fullmatch(r"\s*\{(.*)\},?", line)
            if row is None:
                raise _Unreadable(f"sources/table.h TCMPC_TABLE row {k}", "is not a {...} initializer")
            rows.append(_numbers(row.group(1), f"sources/table.h TCMPC_TABLE row {k}"))
        if len(rows) != len(times) or len({len(r) for r in rows}) > 1:
            raise _Unreadable("sources/table.h", "TCMPC_TIME and TCMPC_TABLE have different sizes")
    except (OSError, KeyError, zipfile.BadZipFile, UnicodeDecodeError, ElementTree.ParseError) as exc:
        return [GateFailure(FMU, Gate.EXPORT, "archive", f"cannot be read ({exc})")]
    except _Unreadable as bad:
        return [GateFailure(FMU, Gate.EXPORT, bad.where, bad.detail)]
    values = np.column_stack([np.array(times, dtype=float), np.array(rows, dtype=float)])
    return _compare(FMU, table, values, declared.columns)


#: The exported copies of the table that are read back, by the file that holds their numbers.
EXPORT_CHECKS = {C_SOURCE: check_c, MODELICA: check_modelica, FMU: check_fmu}
