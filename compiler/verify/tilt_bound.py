"""Check: the tool's axis within each segment's `tool_axis.max_tilt` at every sample.

Read here on its own from the task: the tool's axis is the tip frame's z axis (from the flange towards the tip) by
forward kinematics; the direction is the segment's `direction`, or on a contact segment without one the surface's
inward normal (the tool points into the surface). Samples of a move before or after the task (segment -1) and of
segments without a bound are not checked.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from tcmpc.constants import DEG

from .context import CheckContext
from .result import CheckResult, Failure, Where
from .worst import exceeds

NAME = "tool axis within each segment's max_tilt"
#: Round-off slack on the tilt [rad].
TILT_TOLERANCE = 1e-9


def _directions(ctx: CheckContext) -> list[tuple[np.ndarray, float] | None]:
    """Per segment of the path: (unit direction, max_tilt [rad]), max_tilt inf on a contact segment without a bound
    (its tilt from the surface's normal is reported, not checked); None for a free segment without a bound."""
    out: list[tuple[np.ndarray, float] | None] = []
    for segment in ctx.task.task.path:
        axis = segment.tool_axis
        direction = None
        if axis is not None and axis.direction is not None:
            direction = np.asarray(axis.direction, dtype=float)
        elif segment.contact is not None:
            surface = next((s for s in ctx.task.scene.surfaces if s.name == segment.contact), None)
            direction = -np.asarray(surface.normal, dtype=float) if surface is not None else None
        norm = float(np.linalg.norm(direction)) if direction is not None else 0.0
        bound = axis.max_tilt * DEG if axis is not None else math.inf
        out.append((direction / norm, bound) if direction is not None and norm > 0 else None)
    return out


def largest_tilts(ctx: CheckContext) -> list[dict]:
    """Per segment with a direction (a bound's, or a contact's normal): its largest tilt [deg], where, and its bound
    [deg] (None without one), for plan.json."""
    tr = ctx.trajectory
    tilt, bound = sample_tilts(ctx)
    out = []
    for index in range(len(ctx.task.task.path)):
        rows = np.flatnonzero((tr.segment == index) & ~np.isnan(tilt))
        if not len(rows):
            continue
        k = int(rows[np.argmax(tilt[rows])])
        out.append(
            {
                "segment": index + 1,
                "value": float(tilt[k] / DEG),
                "time": float(tr.t[k]),
                "s": float(tr.s[k]),
                "max_tilt": axis.max_tilt if (axis := ctx.task.task.path[index].tool_axis) is not None else None,
            }
        )
    return out


def sample_tilts(ctx: CheckContext) -> tuple[np.ndarray, np.ndarray]:
    """Each sample's tilt from its segment's direction and its bound [rad], shape (n,) each; NaN where the segment
    has no direction (and samples of moves before or after the task)."""
    robot, tr = ctx.robot, ctx.trajectory
    bounds = _directions(ctx)
    tilt, bound = np.full(len(tr), math.nan), np.full(len(tr), math.nan)
    model, data = robot.model, robot.model.createData()
    q_active = tr.q[:, robot.active_index]
    for k in range(len(tr)):
        segment = int(tr.segment[k])
        found = bounds[segment] if 0 <= segment < len(bounds) else None
        if found is None:
            continue
        pin.framesForwardKinematics(model, data, q_active[k])
        z = data.oMf[robot.tip_frame].rotation[:, 2]
        tilt[k] = math.acos(float(np.clip(z @ found[0], -1.0, 1.0)))
        bound[k] = found[1]
    return tilt, bound


def check_tilt_bound(ctx: CheckContext) -> CheckResult | None:
    """worst: the largest tilt over its bound, tilt - max_tilt [deg], over the bounded samples (None when no segment
    bounds the tool's axis)."""
    if all(b is None or not math.isfinite(b[1]) for b in _directions(ctx)):
        return None
    tr = ctx.trajectory
    tilt, bound = sample_tilts(ctx)
    over = tilt - bound
    checked = np.flatnonzero(np.isfinite(over))
    if not len(checked):
        return CheckResult(NAME, -math.inf, Where(0.0, 0.0, "tool axis"), TILT_TOLERANCE / DEG, " deg")
    k = int(checked[np.argmax(over[checked])])
    worst = float(over[k]) / DEG
    where = Where(float(tr.t[k]), float(tr.s[k]), "tool axis")
    failures: tuple[Failure, ...] = ()
    if exceeds(float(over[k]), TILT_TOLERANCE):
        failures = (Failure("tool tilt", where.time, where.s, "tool axis", tilt[k] / DEG, bound[k] / DEG, " deg"),)
    return CheckResult(NAME, worst, where, TILT_TOLERANCE / DEG, " deg", failures)
