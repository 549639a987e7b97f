"""The table gate: trajectory.csv has exactly the declared columns, finite numbers, and time on the declared grid.

Read here with the standard library (not with the backend that wrote it), so that a writer's mistake is not read
back the same way.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .gate import Gate, GateFailure
from .manifest_check import Declared

CSV = "trajectory.csv"
#: Largest difference between a sample's time and k / rate [s] (the times are written as exact doubles).
TIME_TOLERANCE = 1e-9


def read_table(folder: Path, declared: Declared) -> tuple[np.ndarray | None, list[GateFailure]]:
    """The table's values, shape (samples, columns), or the first thing wrong with it."""
    try:
        with open(folder / CSV, encoding="ascii", newline="") as file:
            text = file.read()
    except (OSError, UnicodeDecodeError) as exc:
        return None, [GateFailure(CSV, Gate.COLUMNS, "file", f"cannot be read as ASCII text ({exc})")]
    if "\r" in text:
        row = text[: text.index("\r")].count("\n") + 1
        return None, [GateFailure(CSV, Gate.COLUMNS, f"row {row}", "a carriage return: lines end with a newline only")]
    lines = text.split("\n")
    if lines[-1] == "":
        lines.pop()
    if not lines:
        return None, [GateFailure(CSV, Gate.COLUMNS, "row 1", "the file is empty, no header")]
    header = [name.strip().strip('"') for name in lines[0].split(",")]
    if tuple(header) == declared.columns and lines[0] != ",".join(f'"{name}"' for name in header):
        return None, [
            GateFailure(CSV, Gate.COLUMNS, "header", "each column name is written in double quotes, no spaces")
        ]
    if tuple(header) != declared.columns:
        missing = [c for c in declared.columns if c not in header]
        extra = [c for c in header if c not in declared.columns]
        detail = "; ".join(
            part
            for part in (
                f"missing {', '.join(missing)}" if missing else "",
                f"not declared: {', '.join(extra)}" if extra else "",
            )
            if part
        )
        return None, [GateFailure(CSV, Gate.COLUMNS, "header", detail or "the columns are not in the declared order")]
    rows = lines[1:]
    if len(rows) != declared.samples:
        return None, [
            GateFailure(
                CSV, Gate.ROWS, f"row {len(rows) + 1}", f"{len(rows)} rows, plan.json declares {declared.samples}"
            )
        ]
    values = np.empty((len(rows), len(header)))
    for k, line in enumerate(rows):
        fields = line.split(",")
        where = f"row {k + 2}"
        if len(fields) != len(header):
            return None, [GateFailure(CSV, Gate.COLUMNS, where, f"{len(fields)} fields, the header has {len(header)}")]
        for j, text in enumerate(fields):
            try:
                value = float(text)
            except ValueError:
                return None, [
                    GateFailure(CSV, Gate.VALUES, f"{where}, column {header[j]}", f"{text!r} is not a number")
                ]
            if not math.isfinite(value):
                return None, [GateFailure(CSV, Gate.VALUES, f"{where}, column {header[j]}", f"{text} is not finite")]
            values[k, j] = value
    return values, check_time(values[:, 0], declared)


def check_time(t: np.ndarray, declared: Declared) -> list[GateFailure]:
    """Time 0 at the first row, then strictly increasing by exactly 1 / rate per row."""
    grid = np.arange(len(t)) * declared.period
    wrong = np.flatnonzero(~(np.abs(t - grid) <= TIME_TOLERANCE))
    if not len(wrong):
        return []
    k = int(wrong[0])
    if k == 0:
        detail = f"the first time is {float(t[0])!r} s, not 0"
    elif not t[k] > t[k - 1]:
        detail = f"time {float(t[k])!r} s does not increase from {float(t[k - 1])!r} s"
    else:
        detail = f"time {float(t[k])!r} s is not {float(grid[k])!r} s = {k} / {declared.rate!r} Hz"
    return [GateFailure(CSV, Gate.TIME, f"row {k + 2}", detail)]
