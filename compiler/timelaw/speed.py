"""Tool speeds along the path: each segment's `speed` as a bound on lambda-dot, and whether its target is held.

The tool tip moves at |J(q) q'(lambda)| lambda-dot [m/s] (J the tip's translational Jacobian, forward kinematics
of the joint path: the speed the certificate measures), so a speed bound v on a segment bounds the law's
x = lambda-dot^2 by (v / |J q'|)^2 at the grid points there (and a little beyond: SPEED_LAG), next to the joint
velocity limits. A `max` is that
bound; a `target` is the same bound at the target, and the time law, minimum-time under it, then runs at the
target wherever the other limits allow and accelerates to it and away from it as fast as they allow (inside the
segment, or in the free segments next to it). A target is held where the speed is within HOLD_BAND of it; the
build fails where a target is held over less than HELD_FRACTION of its segment's length, or where holding it
exactly would already exceed a limit (`targets`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tcmpc.model.robot import Robot
from tcmpc.task import model as tm

#: Fraction of each speed bound the law keeps in reserve: it bounds the speed at the grid points only, and between
#: them |J q'| varies (the sampled law is checked against the bound itself).
SPEED_RESERVE = 1e-3
#: A target is held at a sample where the speed is within this fraction of it, and must be held over at least
#: HELD_FRACTION of its segment's length (in s).
HOLD_BAND = 0.01
HELD_FRACTION = 0.9
#: How far beyond its segment a bound holds, as time at the bound [s]: the sampled laws pass the law through a moving
#: average, whose sample at t is the mean of the law over the window before t (`piece.average_width`: 8 ms, more on
#: a coarse grid, plus one output period to round the end), so a sample just inside a bounded segment averages the
#: law up to that window's length before it (and one at its end, after it). Bounding the law that much beyond the
#: segment keeps every sample inside within the bound where the window is shorter (the sampled law is checked and
#: corrected where it is not); it costs at most this long at the bound instead of faster.
SPEED_LAG = 0.02


@dataclass(frozen=True)
class SpeedLimits:
    """Per path segment (0-based): the bound on the tool tip's speed [m/s] (inf where none; a target's is the
    target) and the target [m/s] (nan where none), shapes (segments,)."""

    bound: np.ndarray
    target: np.ndarray

    def bound_along(self, segments: np.ndarray) -> np.ndarray:
        """The bound [m/s] at samples on the given segments (-1: off the path, none), shape (n,)."""
        segments = np.asarray(segments, dtype=int)
        return np.where(segments >= 0, self.bound[np.clip(segments, 0, None)], np.inf)

    @property
    def targets(self) -> list[tuple[int, float]]:
        """(segment, target [m/s]) of every segment with a target."""
        return [(int(k), float(v)) for k, v in enumerate(self.target) if np.isfinite(v)]


def speed_limits(task: tm.Task) -> SpeedLimits:
    """The speed bounds and targets of the task's segments."""
    bound, target = [], []
    for seg in task.task.path:
        speed = seg.speed
        given_max = None if speed is None else speed.max
        given_target = None if speed is None else speed.target
        bound.append(given_target if given_target is not None else given_max if given_max is not None else np.inf)
        target.append(np.nan if given_target is None else given_target)
    return SpeedLimits(np.array(bound, dtype=float), np.array(target, dtype=float))


def tip_speeds(robot: Robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """|J(q) v| of the tool tip [m/s (per unit of v)] for full-model configurations q and joint rates v, shapes
    (n, nq): shape (n,)."""
    model, data = robot.full_model, robot.full_model.createData()
    out = np.empty(len(q))
    for k in range(len(q)):
        J = pin.computeFrameJacobian(model, data, q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        out[k] = float(np.linalg.norm(J @ v[k]))
    return out


def grid_bounds(task: tm.Task, offsets: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The speed bound [m/s] at grid points at s [m] of one joint path (inf where none): each segment's bound v
    holds from SPEED_LAG v before its start to SPEED_LAG v after its end (`offsets` [m], the segments' starts and
    the path's end), and at the grid points just outside that (x is linear in lambda between grid points)."""
    bound = np.full(len(s), np.inf)
    for k, v in enumerate(speed_limits(task).bound):
        if not np.isfinite(v):
            continue
        inside = (s >= offsets[k] - SPEED_LAG * v) & (s <= offsets[k + 1] + SPEED_LAG * v)
        grown = inside.copy()
        grown[:-1] |= inside[1:]
        grown[1:] |= inside[:-1]
        bound[grown] = np.minimum(bound[grown], v)
    return bound


def speed_xmax(
    task: tm.Task, robot: Robot, offsets: np.ndarray, s: np.ndarray, q: np.ndarray, q_prime: np.ndarray
) -> np.ndarray:
    """The largest lambda-dot^2 the segments' speed bounds allow at the grid points of one joint path (at s [m],
    active-joint q and q'; `offsets` the segments' starts [m]) [rad^2/s^2], inf where none applies, shape (n,)."""
    bound = grid_bounds(task, offsets, s)
    if not np.isfinite(bound).any():
        return np.full(len(s), np.inf)
    gain = tip_speeds(robot, robot.q_full(q), robot.v_full(q_prime))
    with np.errstate(divide="ignore", invalid="ignore"):
        allowed = (bound * (1.0 - SPEED_RESERVE) / gain) ** 2
    return np.where(np.isfinite(bound) & (gain > 1e-12), allowed, np.inf)


def speed_ratio(task: tm.Task, robot: Robot, q: np.ndarray, qd: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """The tool tip's speed over its segment's bound at every sample (0 where there is none), shape (n,)."""
    bound = speed_limits(task).bound_along(segments)
    if not np.isfinite(bound).any():
        return np.zeros(len(segments))
    return np.where(np.isfinite(bound), tip_speeds(robot, q, qd) / bound, 0.0)


def held_mask(speed: np.ndarray, target: float) -> np.ndarray:
    """Where a speed [m/s] is within HOLD_BAND of its target."""
    return np.abs(speed - target) <= HOLD_BAND * target


def held_fraction(s: np.ndarray, held: np.ndarray) -> float:
    """The fraction of the length in s of samples (in order along one segment) over which the target is held: an
    interval between two samples counts where both ends are held."""
    ds = np.abs(np.diff(s))
    total = float(ds.sum())
    if total <= 0.0:
        return 1.0
    return float(ds[held[1:] & held[:-1]].sum()) / total


@dataclass(frozen=True)
class HeldTarget:
    """How a segment's target was held: segment (0-based), target [m/s], the fraction of its length held, and the
    longest stretch where it falls short, as first and last sample rows (-1, -1 where there is none)."""

    segment: int
    target: float
    fraction: float
    short_rows: tuple[int, int] = (-1, -1)


def _longest_short_stretch(held: np.ndarray, ds: np.ndarray) -> tuple[int, int] | None:
    """First and last sample of the longest run of intervals not held (by length in s), or None."""
    short = np.flatnonzero(~held[:-1] | ~held[1:])
    if not len(short):
        return None
    breaks = np.flatnonzero(np.diff(short) > 1)
    starts, ends = np.r_[short[0], short[breaks + 1]], np.r_[short[breaks], short[-1]]
    longest = int(np.argmax([ds[a : b + 1].sum() for a, b in zip(starts, ends)]))
    return int(starts[longest]), int(ends[longest]) + 1


def held_targets(
    task: tm.Task, robot: Robot, s: np.ndarray, segment: np.ndarray, q: np.ndarray, qd: np.ndarray
) -> list[HeldTarget]:
    """How every target of the task is held by a trajectory's samples (s [m], segment, full-model q and q-dot);
    a segment without samples is left out."""
    out = []
    for k, target in speed_limits(task).targets:
        rows = np.flatnonzero(segment == k)
        if len(rows) < 2:
            continue
        held = held_mask(tip_speeds(robot, q[rows], qd[rows]), target)
        stretch = _longest_short_stretch(held, np.abs(np.diff(s[rows])))
        short = (-1, -1) if stretch is None else (int(rows[stretch[0]]), int(rows[stretch[1]]))
        out.append(HeldTarget(k, target, held_fraction(s[rows], held), short))
    return out


def binding_limit(
    velocity_ratio: np.ndarray, torque_ratio: np.ndarray, names: tuple[str, ...], active: np.ndarray
) -> tuple[str, float]:
    """The limit closest to binding at one sample or grid point, e.g. ("A2 torque", 0.99), from the joints' |q-dot|
    / limit (active joints, shape (nq,)) and |tau| / limit (every joint, shape (nv,))."""
    jv, jt = int(np.argmax(velocity_ratio)), int(np.argmax(torque_ratio))
    if velocity_ratio[jv] >= torque_ratio[jt]:
        return f"{names[int(active[jv])]} velocity", float(velocity_ratio[jv])
    return f"{names[jt]} torque", float(torque_ratio[jt])
