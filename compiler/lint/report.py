"""Diagnostics as text: concise, full (source snippet with carets and a hint), JSON and GitHub annotations."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping

from tcmpc.task.diagnostics import Diagnostic

FORMATS = ("concise", "full", "json", "github")


def full(d: Diagnostic, text: str | None) -> str:
    lines = [str(d)]
    source = text.splitlines() if text else []
    if 1 <= d.line <= len(source):
        number = str(d.line)
        pad = " " * len(number)
        line = source[d.line - 1]
        end = d.end_column if d.end_line == d.line and d.end_column and d.end_column > d.column else d.column + 1
        end = min(max(end, d.column + 1), len(line) + 2)
        lines += [f"{pad} |", f"{number} | {line}", f"{pad} | {' ' * (d.column - 1)}{'^' * (end - d.column)}"]
        if d.hint:
            lines.append(f"{pad} = help: {d.hint}")
    elif d.hint:
        lines.append(f"  = help: {d.hint}")
    return "\n".join(lines)


def record(d: Diagnostic) -> dict:
    """A diagnostic as a JSON object (the `hint` only when it has one)."""
    out = {
        "code": d.code,
        "name": d.name,
        "severity": d.severity,
        "message": d.message,
        "file": d.file,
        "line": d.line,
        "column": d.column,
        "end_line": d.end_line,
        "end_column": d.end_column,
    }
    if d.hint:
        out["hint"] = d.hint
    return out


def as_json(diagnostics: Iterable[Diagnostic], explained: Mapping[str, dict | None] | None = None) -> str:
    """The diagnostics as a JSON list; with `explained` (file -> explanation, None where the file did not load),
    an object {"diagnostics": [...], "explain": {file: explanation}}."""
    records = [record(d) for d in diagnostics]
    if explained is None:
        return json.dumps(records, indent=2)
    return json.dumps({"diagnostics": records, "explain": dict(explained)}, indent=2)


def _escape_github(text: str, property_: bool = False) -> str:
    text = text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
    if property_:
        text = text.replace(":", "%3A").replace(",", "%2C")
    return text


def github(d: Diagnostic) -> str:
    message = d.message + (f" ({d.hint})" if d.hint else "")
    return (
        f"::{d.severity} file={_escape_github(d.file, True)},line={d.line},col={d.column},"
        f"title={_escape_github(d.code + ' ' + d.name, True)}::{_escape_github(message)}"
    )


def summary(diagnostics: list[Diagnostic], files: int) -> str:
    errors = sum(d.severity == "error" for d in diagnostics)
    warnings = len(diagnostics) - errors
    if not diagnostics:
        return f"All checks passed ({files} file{'s' if files != 1 else ''})."
    parts = [f"{errors} error{'s' if errors != 1 else ''}"]
    if warnings:
        parts.append(f"{warnings} warning{'s' if warnings != 1 else ''}")
    return f"Found {' and '.join(parts)} in {files} file{'s' if files != 1 else ''}."
