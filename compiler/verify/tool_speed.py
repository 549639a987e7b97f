"""Check: the tool tip's speed on every segment with a `speed` stays within it, and each target is held.

The speed is |J(q) q-dot| at every sample, J the tip's translational Jacobian at the exported q (forward
kinematics by Pinocchio, as for the task error), q-dot the exported velocity: nothing is taken from the time law.
The rules, read from the task file:
- on a segment with `speed.max` V: speed <= V (1 + SPEED_TOLERANCE) at every sample on it;
- on a segment with `speed.target` V: speed <= V (1 + TARGET_BAND) at every sample on it, and within TARGET_BAND
  of V over at least TARGET_FRACTION of the segment's length: an interval between two consecutive samples on the
  segment counts, with its length in s, where both its samples are within the band.
SPEED_TOLERANCE is round-off (the exported columns are doubles): the speed is bounded at the samples themselves.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .worst import exceeds, worst_index

NAME = "tool speed (from the exported columns)"
#: Relative slack on a speed bound (round-off).
SPEED_TOLERANCE = 1e-6
#: A target is held where the speed is within this fraction of it, over at least TARGET_FRACTION of its segment.
TARGET_BAND = 0.01
TARGET_FRACTION = 0.9


def tip_speed(ctx: CheckContext) -> np.ndarray:
    """|J(q) q-dot| of the tool tip at every sample [m/s], shape (n,)."""
    robot, tr = ctx.robot, ctx.trajectory
    model, data = robot.full_model, robot.full_model.createData()
    out = np.empty(len(tr))
    for k in range(len(tr)):
        J = pin.computeFrameJacobian(model, data, tr.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        out[k] = float(np.linalg.norm(J @ tr.qd[k]))
    return out


def _bounds(ctx: CheckContext) -> tuple[np.ndarray, np.ndarray]:
    """Per segment (with one more for samples off the path): the speed bound with its slack [m/s] (inf where
    none) and the target [m/s] (nan where none)."""
    bound, target = [], []
    for seg in ctx.task.task.path:
        speed = seg.speed
        if speed is not None and speed.target is not None:
            bound.append(speed.target * (1.0 + TARGET_BAND))
            target.append(speed.target)
        else:
            bound.append(np.inf if speed is None or speed.max is None else speed.max * (1.0 + SPEED_TOLERANCE))
            target.append(np.nan)
    return np.array([*bound, np.inf]), np.array([*target, np.nan])


def held_fraction(s: np.ndarray, held: np.ndarray) -> float:
    """The fraction of the length in s of consecutive samples over which both ends of an interval are held."""
    ds = np.abs(np.diff(s))
    total = float(ds.sum())
    return 1.0 if total <= 0.0 else float(ds[held[1:] & held[:-1]].sum()) / total


def target_fractions(ctx: CheckContext, speed: np.ndarray) -> dict[int, float]:
    """Per segment with a target (0-based), the fraction of its length over which it is held."""
    tr = ctx.trajectory
    _, target = _bounds(ctx)
    out = {}
    for k in np.flatnonzero(np.isfinite(target)):
        rows = np.flatnonzero(tr.segment == k)
        if len(rows) >= 2:
            held = np.abs(speed[rows] - target[k]) <= TARGET_BAND * target[k]
            out[int(k)] = held_fraction(tr.s[rows], held)
    return out


def _short_of_target(ctx: CheckContext, speed: np.ndarray, segment: int, target: float, fraction: float) -> Failure:
    """The failure of a target held over too little of its segment: the fraction of its length not held (against
    1 - TARGET_FRACTION), placed at the sample on the segment farthest from the target."""
    tr = ctx.trajectory
    rows = np.flatnonzero(tr.segment == segment)
    k = int(rows[np.argmax(np.abs(speed[rows] - target))])
    return Failure(
        f"speed target {target:g} m/s of segment {segment + 1} held within {100 * TARGET_BAND:g} %",
        tr.t[k],
        tr.s[k],
        "fraction of the segment not held",
        1.0 - fraction,
        1.0 - TARGET_FRACTION,
    )


def check_tool_speed(ctx: CheckContext) -> CheckResult | None:
    """worst: the largest speed / bound on a segment with a speed (a ratio; 1 is the bound with its slack); None
    where no segment has one."""
    if all(seg.speed is None for seg in ctx.task.task.path):
        return None
    tr = ctx.trajectory
    bound, target = _bounds(ctx)
    speed = tip_speed(ctx)
    limit = bound[np.where(tr.segment >= 0, tr.segment, len(bound) - 1)]
    ratio = np.where(np.isfinite(limit), speed / np.where(np.isfinite(limit), limit, 1.0), 0.0)
    (k,) = worst_index(ratio)
    failures = []
    if exceeds(ratio[k], 1.0):
        segment = int(tr.segment[k])
        what = "speed target" if np.isfinite(target[segment]) else "speed max"
        failures.append(
            Failure(f"tool {what} of segment {segment + 1}", tr.t[k], tr.s[k], "tip", speed[k], limit[k], " m/s")
        )
    for segment, fraction in target_fractions(ctx, speed).items():
        if fraction < TARGET_FRACTION:
            failures.append(_short_of_target(ctx, speed, segment, float(target[segment]), fraction))
    where = Where(float(tr.t[k]), float(tr.s[k]), "tip")
    return CheckResult(NAME, float(ratio[k]), where, 1.0, "", tuple(failures))
