"""What a planner may spend: a deadline on a monotonic clock and a number of extensions.

The deadline is looked at between extensions and inside them: the loops that integrate an edge or check a motion
for collisions look at the clock every CHECK_EVERY steps, so a planner stops within a fraction of a second of its
time limit however long one edge would take. Looking at the clock changes nothing else: until the deadline has
passed every result is the same as without it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from tcmpc.errors import TcmpcError

#: Steps of an edge's loop (integration steps, collision checks) between two looks at the clock.
CHECK_EVERY = 32


class TimeLimitReached(TcmpcError):
    """The planner's time limit passed inside an extension or a refinement (the planner then reports a timeout).

    `limit` is the time limit [s] the deadline was set from.
    """

    def __init__(self, limit: float) -> None:
        self.limit = limit
        super().__init__(f"planning stopped at its time limit ({limit:.3g} s): raise planner.time_limit (--time-limit)")


@dataclass(frozen=True)
class Deadline:
    """A point in time on `time.perf_counter`'s monotonic clock [s], set `limit` seconds after it was made."""

    at: float
    limit: float

    @classmethod
    def after(cls, seconds: float) -> Deadline:
        return cls(time.perf_counter() + seconds, seconds)

    def passed(self) -> bool:
        return time.perf_counter() > self.at

    def check(self) -> None:
        """Raise TimeLimitReached once the deadline has passed."""
        if time.perf_counter() > self.at:
            raise TimeLimitReached(self.limit)


#: No deadline (planning steps used outside a planner's budget, e.g. in tests).
NEVER = Deadline(math.inf, math.inf)


@dataclass(frozen=True)
class Budget:
    """The deadline of a planning run and its largest number of extensions."""

    deadline: Deadline
    max_iterations: int
