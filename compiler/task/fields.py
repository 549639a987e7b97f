"""Declaring the fields of the task model once, for the loader, the JSON Schema and the docs.

A task-model field is a dataclass field whose metadata says what the YAML key is, what it means, its unit and the
range of its value. `tcmpc.loader` enforces the ranges; `tcmpc.schema` writes them into task.schema.json, so the
schema editors complete against and the checks the compiler runs cannot drift apart.
"""

from __future__ import annotations

import dataclasses
from typing import Any

_NO_DEFAULT: Any = dataclasses.MISSING


def spec(
    doc: str,
    *,
    default: Any = _NO_DEFAULT,
    key: str | None = None,
    unit: str | None = None,
    minimum: float | None = None,
    exclusive_minimum: float | None = None,
    maximum: float | None = None,
    exclusive_maximum: float | None = None,
    minimum_unless_zero: float | None = None,
    min_items: int | None = None,
    max_items: int | None = None,
) -> Any:
    """A task-model field: `doc` is the user-facing description, `unit` is shown in brackets after it.

    A field without `default` is required in the task file. `key` is the YAML key when it is not the field name
    (`from`, a Python keyword). Bounds apply to numbers and to every number of a list; item counts to lists.
    `minimum_unless_zero`: the value is 0 or at least this (a clearance: none, or one the planner can resolve).
    """
    metadata = {
        "doc": doc,
        "key": key,
        "unit": unit,
        "minimum": minimum,
        "exclusive_minimum": exclusive_minimum,
        "maximum": maximum,
        "exclusive_maximum": exclusive_maximum,
        "minimum_unless_zero": minimum_unless_zero,
        "min_items": min_items,
        "max_items": max_items,
    }
    if default is _NO_DEFAULT:
        return dataclasses.field(metadata=metadata)
    try:
        hash(default)
    except TypeError:  # dataclasses refuse unhashable defaults; the value is never mutated, so share it
        return dataclasses.field(default_factory=lambda: default, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def yaml_key(f: dataclasses.Field[Any]) -> str:
    """The YAML key of a task-model field."""
    key: str | None = f.metadata.get("key")
    return key or f.name


def model_fields(cls: type) -> list[dataclasses.Field[Any]]:
    """The fields of a task-model dataclass that come from the task file (in declaration order)."""
    return [f for f in dataclasses.fields(cls) if "doc" in f.metadata]


def one_of_groups(cls: type) -> tuple[tuple[str, ...], ...]:
    """Groups of keys of which exactly one must be given (e.g. a segment is a line, an arc, a circle or a spline)."""
    return getattr(cls, "ONE_OF", ())


def requires(cls: type) -> dict[str, str]:
    """Keys that are only meaningful with another key (e.g. a force `ramp` only with `normal`)."""
    return getattr(cls, "REQUIRES", {})
