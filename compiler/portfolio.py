"""Seed portfolios (`tcmpc build --seeds 0-7`): several seeds of one task are built, the best one is kept.

The criterion, in order: the fewest stops added (rests inside the trajectory the task does not ask for, plan.json's
`stops.added`), then the shortest duration, then the lowest seed. It reads the seeds' figures only, never the order in
which their builds ended, so the kept seed is the same on one process, on a pool or on a cluster. The kept plan's
plan.json gets a `portfolio` record: every seed's figures and which one was kept, and why.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from tcmpc.errors import UsageError
from tcmpc.options import SEED

CRITERION = "fewest stops added, then shortest duration, then lowest seed"

_USAGE = "give one seed, a range or a comma-separated list of both, e.g. --seeds 0-7, --seeds 0,3,5 or --seeds 0-3,8"
_PART = re.compile(r"^\s*(\d+)\s*(?:-\s*(\d+)\s*)?$")


def parse_seeds(text: str) -> tuple[int, ...]:
    """The seeds `text` names ("0-7", "0,3,5", "0-3,8"): sorted, each once.

    Raises:
        UsageError: a part is not a whole number or a range of them, a range goes down, or a seed is out of the
            planner seed's range; the message shows the accepted forms (exit 2).
    """
    seeds: set[int] = set()
    for part in text.split(","):
        match = _PART.match(part)
        if match is None:
            raise UsageError(f"{text!r}: {part.strip()!r} is not a seed or a range of seeds; {_USAGE}")
        first = int(match.group(1))
        last = first if match.group(2) is None else int(match.group(2))
        if last < first:
            raise UsageError(f"{text!r}: the range {first}-{last} goes down; write it {last}-{first}")
        for seed in (first, last):
            if not SEED.admits(seed):
                raise UsageError(f"{text!r}: seed {seed} is out of range: a seed {SEED.describe()}")
        seeds.update(range(first, last + 1))
    return tuple(sorted(seeds))


def describe_seeds(seeds: Sequence[int]) -> str:
    """The seeds as --seeds writes them, runs of consecutive seeds as ranges: (0, 1, 2, 5) -> "0-2,5"."""
    parts: list[str] = []
    ordered = sorted(seeds)
    start = 0
    for k in range(1, len(ordered) + 1):
        if k == len(ordered) or ordered[k] != ordered[k - 1] + 1:
            first, last = ordered[start], ordered[k - 1]
            parts.append(str(first) if first == last else f"{first}-{last}")
            start = k
    return ",".join(parts)


@dataclass(frozen=True)
class SeedResult:
    """How the build of one seed ended: `ok` with its figures, or the status and message of its failure."""

    seed: int
    ok: bool
    status: str
    duration: float | None = None  # [s] of the trajectory
    time_optimal: float | None = None  # [s]
    stops: int | None = None  # rests the task does not ask for (plan.json's stops.added)
    planning_time: float | None = None  # [s], wall clock; only when the build records times
    message: str = ""


@dataclass(frozen=True)
class Choice:
    """The seed a portfolio keeps (None: no seed gave a plan) and the reason, in words."""

    kept: int | None
    why: str


def _rank(result: SeedResult) -> tuple[int, float, int]:
    assert result.stops is not None and result.duration is not None
    return result.stops, result.duration, result.seed


def choose(results: Sequence[SeedResult]) -> Choice:
    """The best seed by CRITERION among those that gave a plan."""
    built = sorted((r for r in results if r.ok), key=_rank)
    if not built:
        return Choice(None, f"no seed of {describe_seeds([r.seed for r in results])} gave a plan")
    best = built[0]
    if len(built) == 1:
        return Choice(best.seed, f"seed {best.seed} is the only one that gave a plan")
    fewest = [r for r in built if r.stops == best.stops]
    if len(fewest) == 1:
        return Choice(best.seed, f"seed {best.seed} has the fewest stops added ({best.stops}; next {built[1].stops})")
    among = f"of the seeds with the fewest stops added ({best.stops}: {describe_seeds([r.seed for r in fewest])})"
    tied = [r for r in fewest if r.duration == best.duration]
    if len(tied) == 1:
        return Choice(best.seed, f"seed {best.seed} has the shortest duration ({best.duration:.6g} s) {among}")
    return Choice(
        best.seed,
        f"seeds {describe_seeds([r.seed for r in tied])} share the shortest duration ({best.duration:.6g} s) {among}; "
        f"seed {best.seed} is the lowest",
    )


def record(results: Sequence[SeedResult], choice: Choice) -> dict[str, Any]:
    """plan.json's `portfolio` record: the criterion, the kept seed, why, and every seed's figures in seed order."""
    seeds: list[dict[str, Any]] = []
    for r in sorted(results, key=lambda r: r.seed):
        entry: dict[str, Any] = {"seed": r.seed, "status": r.status}
        if r.ok:
            entry |= {"duration": r.duration, "time_optimal_duration": r.time_optimal, "stops_added": r.stops}
            if r.planning_time is not None:
                entry["planning_time"] = r.planning_time
        else:
            entry["message"] = r.message
        seeds.append(entry)
    return {"criterion": CRITERION, "kept": choice.kept, "why": choice.why, "seeds": seeds}
