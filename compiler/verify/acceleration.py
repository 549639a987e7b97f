"""Check: every joint's acceleration within the robot's limit, at every sample (see .rates for how it is
measured from the exported columns and the slack sampling allows)."""

from __future__ import annotations

from .context import CheckContext
from .rates import Rate, check_rate
from .result import CheckResult

NAME = "acceleration limits (from the exported columns)"


def check_acceleration(ctx: CheckContext) -> CheckResult | None:
    """worst: the largest |acceleration| / limit (a ratio; 1 is the limit); None where the robot has no such limit."""
    return check_rate(ctx, Rate.ACCELERATION, NAME)
