"""The ranges of the settings a command-line option overrides, read from the task model's own field metadata.

`tcmpc build --rate` and `output.rate` in a task file accept the same values because both are checked against the
same declaration (`tcmpc.task.model`, `tcmpc.task.fields`); nothing here repeats a number.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from tcmpc.errors import OptionOutOfRange
from tcmpc.task.fields import yaml_key
from tcmpc.task.model import OutputOptions, PlannerOptions


@dataclass(frozen=True)
class FieldRange:
    """The values a task-model field allows, read from its metadata (the range the loader and the schema use)."""

    key: str
    default: Any
    unit: str | None
    minimum: float | None
    exclusive_minimum: float | None
    maximum: float | None
    exclusive_maximum: float | None

    def admits(self, value: float) -> bool:
        """Whether `value` is finite and within the bounds (a task file cannot give NaN or infinity either)."""
        checks = (
            (self.minimum, lambda b: value >= b),
            (self.exclusive_minimum, lambda b: value > b),
            (self.maximum, lambda b: value <= b),
            (self.exclusive_maximum, lambda b: value < b),
        )
        return math.isfinite(value) and all(bound is None or ok(bound) for bound, ok in checks)

    def words(self) -> str:
        """The bounds in words, e.g. "greater than 0 and at most 10000 Hz"."""
        unit = f" {self.unit}" if self.unit else ""
        words = [
            f"{word} {bound:g}{unit}"
            for bound, word in (
                (self.minimum, "at least"),
                (self.exclusive_minimum, "greater than"),
                (self.maximum, "at most"),
                (self.exclusive_maximum, "less than"),
            )
            if bound is not None
        ]
        return " and ".join(words) or "any finite number"

    def describe(self) -> str:
        """What a value must be, e.g. "must be greater than 0 and at most 10000 Hz (output.rate)"."""
        return f"must be {self.words()} ({self.key})"


def field_range(cls: type, name: str, section: str) -> FieldRange:
    """The range of field `name` of task-model class `cls`, whose values sit under `section:` in a task file."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    meta = f.metadata
    return FieldRange(
        f"{section}.{yaml_key(f)}",
        f.default,
        meta.get("unit"),
        meta.get("minimum"),
        meta.get("exclusive_minimum"),
        meta.get("maximum"),
        meta.get("exclusive_maximum"),
    )


RATE = field_range(OutputOptions, "rate", "output")
TIME_LIMIT = field_range(PlannerOptions, "time_limit", "planner")
SEED = field_range(PlannerOptions, "seed", "planner")


def check_option(option: str, value: float | None, allowed: FieldRange) -> None:
    """Raise OptionOutOfRange when `value` (given as `option`) is outside the range of its task-file setting."""
    if value is not None and not allowed.admits(value):
        raise OptionOutOfRange(option, value, allowed.describe())
