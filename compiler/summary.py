"""The quality of a built plan in a few lines: its stops, its clearances, how close it runs to its limits.

The stops (rests inside the trajectory) come from the time law, which knows why each is there; the other figures
from the certificate, recomputed from the exported trajectory; the certificate's own count of rests is shown
beside the time law's.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import TYPE_CHECKING

from tcmpc.constants import CONTACT_PENETRATION
from tcmpc.verify.certificate import Certificate, Extreme

if TYPE_CHECKING:  # `tcmpc verify` prints the clearances without loading the time law
    from tcmpc.timelaw.law import TimedTask
    from tcmpc.timelaw.stops import Stop

#: Stops listed one by one up to this many per kind; beyond, counted by reason.
LISTED_STOPS = 3


def stops_record(timed: TimedTask) -> dict:
    """plan.json's `stops`: how many the task asks for and the plan adds, and each with its reason."""
    return {
        "asked": sum(stop.asked for stop in timed.stops),
        "added": sum(not stop.asked for stop in timed.stops),
        "list": [stop.as_dict() for stop in timed.stops],
    }


def _stops_text(stops: list[Stop]) -> str:
    if not stops:
        return "0"
    if len(stops) <= LISTED_STOPS:
        where = "; ".join(f"{s.reason.value} at s = {s.s:.4f} m, t = {s.time:.3f} s" for s in stops)
        return f"{len(stops)} ({where})"
    reasons = Counter(s.reason.value for s in stops)
    return f"{len(stops)} ({', '.join(f'{n} {reason}' for reason, n in reasons.most_common())})"


def _at(extreme: Extreme) -> str:
    return f"{extreme.subject}, t = {extreme.time:.3f} s" if extreme.subject else f"t = {extreme.time:.3f} s"


def _largest(ratios: dict[str, Extreme]) -> str:
    name = max(ratios, key=lambda k: ratios[k].value)
    worst = ratios[name]
    return f"{worst.value:.2f} ({name}, t = {worst.time:.3f} s)"


def clearance_lines(certificate: Certificate, clearance: float | None = None) -> list[str]:
    """The margin to each obstacle above the clearance required (`clearance` [m], when known), where it is least."""
    if not certificate.clearance_by_obstacle:
        return []
    required = "required" if clearance is None else f"{clearance * 1000:g} mm required"
    lines = [f"  clearance margin above the {required}, per obstacle:"]
    width = max(len(name) for name in certificate.clearance_by_obstacle)
    for name, margin in certificate.clearance_by_obstacle.items():
        lines.append(f"    {name:<{width}}  {margin.value * 1000:7.1f} mm  ({_at(margin)})")
    return lines


def summary_lines(timed: TimedTask, certificate: Certificate, clearance: float) -> list[str]:
    """The build's quality block: stops asked for and added, the margin to each obstacle above `clearance` [m],
    the largest torque, velocity and torque-rate ratios to their limits and the tool's largest tilt."""
    asked = [s for s in timed.stops if s.asked]
    added = [s for s in timed.stops if not s.asked]
    lines = [
        "quality:",
        f"  stops asked for: {_stops_text(asked)}",
        f"  stops added: {_stops_text(added)}",
        f"  rests inside the exported trajectory (the certificate's count): {len(certificate.rests)}",
    ]
    lines += clearance_lines(certificate, clearance)
    rate = certificate.torque_rate_ratio_max
    lines.append(
        f"  largest ratio to the limit: torque {_largest(certificate.torque_ratio_max)}, velocity "
        f"{_largest(certificate.velocity_ratio_max)}, torque rate "
        + ("not limited" if rate is None else f"{rate.value:.2f} ({_at(rate)})")
    )
    tilt = certificate.tool_tilt_max
    if tilt is not None:
        lines.append(
            f"  largest tool tilt from the contact surface's normal: {math.degrees(tilt.value):.1f} deg ({_at(tilt)})"
        )
    depth = certificate.contact_depth_max
    if depth is not None:
        lines.append(
            f"  deepest tool in its contact obstacle: {depth.value * 1000:.2f} mm of {CONTACT_PENETRATION * 1000:g} mm"
            f" ({_at(depth)})"
        )
    return lines
