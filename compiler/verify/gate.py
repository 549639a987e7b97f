"""The gate's failures: what `tcmpc verify` found wrong in a plan folder before (or instead of) its certificate."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from tcmpc.errors import TcmpcError


class Gate(Enum):
    """The checks of a plan folder, in the order they run; the physical certificate runs only after all pass."""

    MANIFEST = "plan.json is a complete manifest"
    FILE_HASH = "every listed file exists with its sha256"
    TASK_HASH = "task.yaml is the task the plan was built for"
    TASK_LOADS = "task.yaml loads"
    COLUMNS = "the table has exactly the declared columns"
    VALUES = "every value is a finite number"
    TIME = "time starts at 0 and increases at the declared rate"
    ROWS = "the rows are the ones plan.json describes"
    TIP = "the tip columns are forward kinematics and the path"
    FORCE = "the force columns are the task's force profile"
    EXPORT = "the exported copy holds the table's numbers"
    FIGURES = "plan.json's figures are the recomputed ones"


@dataclass(frozen=True)
class GateFailure:
    """One failed check of a plan folder: the file, the check, the first offending row or key, and what is wrong."""

    file: str
    gate: Gate
    where: str
    detail: str

    @property
    def message(self) -> str:
        return f"{self.file}: {self.gate.value}: {self.where}: {self.detail}"


class FolderRejected(TcmpcError):
    """The plan folder failed a check before its certificate: a file is missing, altered or inconsistent (exit 4)."""

    def __init__(self, failures: tuple[GateFailure, ...]) -> None:
        self.failures = failures
        super().__init__("; ".join(f.message for f in failures))
