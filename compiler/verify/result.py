"""What a check of the certificate returns: its worst value, where it occurs, its limit and its failures."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from tcmpc.errors import TcmpcError


class CertificateUnsupported(TcmpcError):
    """The certificate cannot check this task (a collision body it does not handle)."""


@dataclass(frozen=True)
class Failure:
    """One violated requirement: where (time [s], s [m], joint or obstacle) and by how much."""

    requirement: str
    time: float
    s: float
    subject: str
    value: float
    limit: float
    unit: str = ""

    @property
    def message(self) -> str:
        return (
            f"{self.requirement}: {self.subject} {self.value:.6g}{self.unit} exceeds {self.limit:.6g}{self.unit} "
            f"at t = {self.time:.3f} s (s = {self.s:.4f} m)"
        ).replace("  ", " ")


@dataclass(frozen=True)
class Where:
    """A place on the trajectory: time [s], path parameter s [m], and the joint, body pair or point concerned."""

    time: float
    s: float
    subject: str = ""


class Bound(Enum):
    """Which side of its limit a check's worst value must stay on."""

    AT_MOST = "at most"
    AT_LEAST = "at least"


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check: `name` as listed in plan.json's checks, the worst value found over the whole
    trajectory and where, the limit it is held to (in `unit`; `bound` says on which side), the failures (none
    when it passed) and, for some checks, the worst value per subject."""

    name: str
    worst: float
    where: Where
    limit: float
    unit: str
    failures: tuple[Failure, ...] = ()
    bound: Bound = Bound.AT_MOST
    #: The worst value per subject where a check reports them (the clearance: per obstacle, with its nearest body).
    by_subject: tuple[tuple[str, float, Where], ...] = ()

    @property
    def passed(self) -> bool:
        return not self.failures

    @property
    def within(self) -> bool:
        """The worst value is on the right side of the limit (False for a NaN)."""
        return self.worst <= self.limit if self.bound is Bound.AT_MOST else self.worst >= self.limit
