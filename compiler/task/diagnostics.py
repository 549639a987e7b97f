"""Diagnostic codes and the Diagnostic record that `tcmpc lint` prints.

Codes are stable: users grep for them. A new check gets a new code; an old code never changes its meaning.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Severity = Literal["error", "warning"]


@dataclass(frozen=True)
class Code:
    """One diagnostic code: `id` as printed (TC104), a kebab-case `name` and what raises it."""

    id: str
    name: str
    summary: str
    severity: Severity = "error"


_ALL = [
    Code("TC001", "yaml-syntax", "the file is not valid YAML"),
    Code("TC002", "schema", "unknown key, wrong type, missing field, value out of range, NaN or infinity"),
    Code("TC003", "version", "`tcmpc:` missing or unsupported"),
    Code("TC101", "unknown-robot", "unknown built-in model, or URDF missing or unreadable"),
    Code("TC102", "unknown-joint", "a joint named in `frozen` or `limits` that the robot does not have"),
    Code("TC103", "q-init-limits", "`q_init` has the wrong length or is outside the joint limits"),
    Code("TC104", "q-init-mismatch", "`q_init` does not put the tool tip at `task.start` (more than 1 mm off)"),
    Code("TC201", "bad-geometry", "a shape with a non-positive size, a zero normal"),
    Code("TC202", "duplicate-name", "two obstacles or surfaces with the same name"),
    Code("TC203", "motion-time-order", "moving-obstacle waypoint times not strictly increasing"),
    Code(
        "TC204", "unknown-obstacle", "a surface names an obstacle that does not exist, or a segment an unknown surface"
    ),
    Code(
        "TC205",
        "rest-point-swept",
        "a moving obstacle passes within the clearance of a point where the robot rests, in a time window",
        "warning",
    ),
    Code(
        "TC206",
        "rest-point-blocked",
        "a moving obstacle covers the task's start at t = 0, or its end or a stop when its motion ends",
    ),
    Code("TC207", "base-in-obstacle", "the robot's base is inside an obstacle"),
    Code(
        "TC220",
        "person-on-path",
        "the path comes closer to a static person than the protective separation distance at rest",
    ),
    Code(
        "TC221",
        "person-at-rest-point",
        "a moving person comes closer to a rest point (start, end, stop) than the separation at rest, in a time window",
        "warning",
    ),
    Code("TC301", "degenerate-segment", "zero-length segment, arc whose end is not on its circle, ambiguous arc"),
    Code("TC302", "corner-needs-stop", "tangent discontinuity at a junction that has no stop"),
    Code("TC303", "unreachable", "a path point the robot cannot reach"),
    Code("TC304", "off-surface", "a contact segment that does not lie on its surface"),
    Code("TC305", "path-in-obstacle", "the free-space part of the path passes through an obstacle"),
    Code("TC306", "open-cycle", "`cyclic: true` but the path does not end at its start"),
    Code(
        "TC307",
        "curvature-jump",
        "the path's curvature jumps at a junction crossed faster than the torque-rate limits allow",
        "warning",
    ),
    Code("TC330", "tool-axis-start", "`q_init` tilts the tool's axis beyond the first segment's `tool_axis.max_tilt`"),
    Code("TC331", "tool-axis-direction", "a `tool_axis` on a free segment without a `direction`"),
    Code("TC401", "force-without-contact", "`force` on a segment without `contact`"),
    Code("TC402", "pulling-force", "a negative force (the tool can only press)"),
    Code("TC403", "force-jump", "the desired force jumps at a junction crossed at nonzero speed"),
    Code("HM001", "transition-force", "nonzero desired force at a transition point crossed without a stop"),
    Code("HM002", "transition-tangent", "path not tangent to the surface at a transition crossed at nonzero speed"),
]

#: Every code, by id.
CODES: dict[str, Code] = {c.id: c for c in _ALL}


@dataclass(frozen=True, order=True)
class Diagnostic:
    """One finding in a task file, 1-based line and column of the YAML node at fault."""

    file: str
    line: int
    column: int
    code: str
    message: str
    hint: str | None = field(default=None, compare=False)
    end_line: int | None = field(default=None, compare=False)
    end_column: int | None = field(default=None, compare=False)

    @property
    def name(self) -> str:
        return CODES[self.code].name

    @property
    def severity(self) -> Severity:
        return CODES[self.code].severity

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.code} [{self.severity}] {self.message}"


def has_errors(diagnostics: list[Diagnostic]) -> bool:
    """True if any diagnostic is an error (warnings do not fail lint)."""
    return any(d.severity == "error" for d in diagnostics)
