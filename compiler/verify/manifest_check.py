"""The first gate: plan.json holds every key `tcmpc verify` reads, each of the right type and consistent."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import PurePosixPath

from .gate import Gate, GateFailure
from .plan_file import FILE, FORMAT


@dataclass(frozen=True)
class Declared:
    """What plan.json declares about the folder: the table's layout, its rows and the files."""

    joints: tuple[str, ...]
    columns: tuple[str, ...]
    rate: float
    period: float
    samples: int
    duration: float
    task_sha256: str
    files: dict[str, tuple[str, int]]
    phases: tuple[tuple[str, int, int], ...]
    segments: tuple[tuple[int, int, int], ...]
    rest: tuple[tuple[int, int, int], ...]
    certificate: dict


def expected_columns(joints: tuple[str, ...]) -> tuple[str, ...]:
    """The table's columns for these joints, in order (the format of trajectory.csv)."""
    out = ["time", "s"]
    for prefix in ("q", "qd", "qdd", "tau"):
        out += [f"{prefix}_{j}" for j in joints]
    for prefix in ("tip", "tip_d", "force"):
        out += [f"{prefix}_{axis}" for axis in "xyz"]
    return tuple(out)


_COLUMN_KEYS = ("name", "unit", "description")


class _Missing(Exception):
    def __init__(self, key: str, detail: str) -> None:
        self.key, self.detail = key, detail


def _get(content: object, key: str, kind: type | tuple[type, ...]):
    node = content
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise _Missing(key, "missing")
        node = node[part]
    if isinstance(node, bool) and kind is not bool or not isinstance(node, kind):
        raise _Missing(key, f"is {type(node).__name__}, not {getattr(kind, '__name__', kind)}")
    return node


def _number(content: dict, key: str) -> float:
    value = float(_get(content, key, (int, float)))
    if not math.isfinite(value):
        raise _Missing(key, f"is {value}, not a finite number")
    return value


def _runs(content: dict, key: str, n: int, labelled: bool = False) -> tuple:
    """[[first, last, value], ...] (or {label, first_row, last_row} for phases) covering rows 0..n-1 in order."""
    runs = _get(content, key, list)
    out, expect = [], 0
    for k, run in enumerate(runs):
        where = f"{key}[{k}]"
        if labelled:
            if not isinstance(run, dict):
                raise _Missing(where, "is not a {label, first_row, last_row} record")
            label, first, last = run.get("label"), run.get("first_row"), run.get("last_row")
            if not isinstance(label, str):
                raise _Missing(f"{where}.label", "missing or not text")
            value = label
        else:
            if not isinstance(run, list) or len(run) != 3:
                raise _Missing(where, "is not [first row, last row, value]")
            first, last, value = run
            if not isinstance(value, int) or isinstance(value, bool):
                raise _Missing(where, f"value {value!r} is not an integer")
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in (first, last)):
            raise _Missing(where, "rows are not integers")
        if first != expect or last < first:
            raise _Missing(where, f"rows {first}..{last} do not continue from row {expect}")
        out.append((value, first, last) if labelled else (first, last, value))
        expect = last + 1
    if expect != n:
        raise _Missing(key, f"the runs cover rows 0..{expect - 1}, not the {n} samples")
    return tuple(out)


def _files(content: dict) -> dict[str, tuple[str, int]]:
    files = _get(content, "files", dict)
    out = {}
    for name, entry in files.items():
        key = f"files.{name}"
        path = PurePosixPath(name)
        if path.is_absolute() or ".." in path.parts or not name:
            raise _Missing(key, "is not a path inside the plan folder")
        if name in (FILE,):
            raise _Missing(key, "plan.json cannot list itself")
        digest, size = _get(entry, "sha256", str), _get(entry, "bytes", int)
        out[name] = (digest, size)
    return out


def read_declared(content: object) -> tuple[Declared | None, list[GateFailure]]:
    """What plan.json declares, or the first key that is missing or malformed."""
    try:
        if _get(content, "format", int) != FORMAT:
            raise _Missing("format", f"is {content['format']!r}; this tcmpc reads plan.json format {FORMAT}")
        joints = tuple(_get(content, "robot.joints", list))
        if not joints or not all(isinstance(j, str) for j in joints):
            raise _Missing("robot.joints", "is not a list of joint names")
        columns = _get(content, "columns", list)
        names = []
        for k, column in enumerate(columns):
            if not isinstance(column, dict) or not all(isinstance(column.get(k), str) for k in _COLUMN_KEYS):
                raise _Missing(f"columns[{k}]", "is not a {name, unit, description} record")
            names.append(column["name"])
        rate = _number(content, "rate")
        if rate <= 0:
            raise _Missing("rate", f"is {rate!r}, not a positive rate [Hz]")
        samples = _get(content, "samples", int)
        if samples < 2:
            raise _Missing("samples", f"is {samples}, a plan has at least 2 samples")
        declared = Declared(
            joints,
            tuple(names),
            rate,
            _number(content, "period"),
            samples,
            _number(content, "duration"),
            _get(content, "task.sha256", str),
            _files(content),
            _runs(content, "phases", samples, labelled=True),
            _runs(content, "segments", samples),
            _runs(content, "rest", samples),
            _get(content, "certificate", dict),
        )
    except _Missing as missing:
        return None, [GateFailure(FILE, Gate.MANIFEST, missing.key, missing.detail)]
    failures = []
    if declared.columns != expected_columns(joints):
        k = next((k for k, (a, b) in enumerate(zip(declared.columns, expected_columns(joints))) if a != b), None)
        where = f"columns[{k}]" if k is not None else "columns"
        failures.append(
            GateFailure(
                FILE, Gate.MANIFEST, where, f"the columns are not those of a table of joints {', '.join(joints)}"
            )
        )
    if declared.period != 1.0 / rate:
        failures.append(GateFailure(FILE, Gate.MANIFEST, "period", f"{declared.period!r} s is not 1 / rate {rate!r}"))
    if not any(f == "trajectory.csv" for f in declared.files):
        failures.append(GateFailure(FILE, Gate.MANIFEST, "files", "trajectory.csv is not listed"))
    return (None if failures else declared), failures
