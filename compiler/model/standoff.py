"""How fast a reference may stand off a pressed surface: the durations of a quintic smoothstep along the surface's
normal that keep the joints within the share of their limits the time law leaves to export-time corrections.

The time law bounds the joints' acceleration and jerk by (1 - velocity_margin) of their limits and the torque
rate by (1 - torque_margin) of its limit (`PathLimits.with_margins`); the references a build exports are moved
after it (`tcmpc.compliance`), so a stand-off h(t) along the outward normal n must fit in the rest: the margins'
share. At a configuration q, a tip displacement along n moves the active joints by J^+ n per metre (the
minimum-norm Newton step of the correction; J the tip's translational Jacobian of the active joints) and the
torques by M J^+ n per m/s^2 of tip acceleration. A smoothstep of height h over T has its largest acceleration
SMOOTHSTEP_ACCELERATION h / T^2 and its largest jerk SMOOTHSTEP_JERK h / T^3, so each limit gives the shortest T
that keeps it: sqrt(SMOOTHSTEP_ACCELERATION h |J^+ n|_j / share_j) for acceleration, the cube root of
SMOOTHSTEP_JERK h |J^+ n|_j / share_j for jerk, of SMOOTHSTEP_JERK h |M J^+ n|_j / share_j for torque rate. A
smoothstep that must be shorter than that keeps the limits by being lower (`StandoffTimes.scale`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .forces import smoothstep
from .robot import Robot

#: The quintic smoothstep's largest second derivative on [0, 1] (10 / sqrt(3), at x = 1/2 -+ sqrt(3)/6) [-].
SMOOTHSTEP_ACCELERATION = 10.0 / math.sqrt(3.0)
#: ... and its largest third derivative (at both ends) [-].
SMOOTHSTEP_JERK = 60.0


@dataclass(frozen=True)
class StandoffTimes:
    """The shortest durations [s] of a smoothstep of `height` [m] along the normal that keep every joint's
    acceleration, jerk and torque rate within the share the time law leaves (inf: no share left)."""

    height: float
    acceleration: float
    jerk: float
    torque_rate: float

    @property
    def duration(self) -> float:
        """The shortest duration [s] that keeps all three."""
        return max(self.acceleration, self.jerk, self.torque_rate)

    def scale(self, length: float) -> float:
        """The largest fraction [-] of `height` a smoothstep over `length` [s] may move and keep all three: 1 when
        `length` is at least `duration`; lower by the square of the ratio for acceleration, its cube for jerk and
        torque rate."""
        if length <= 0.0 or not math.isfinite(self.duration):
            return 0.0
        bounds = ((self.acceleration, 2.0), (self.jerk, 3.0), (self.torque_rate, 3.0))
        return float(min([1.0] + [(length / shortest) ** power for shortest, power in bounds if shortest > 0.0]))


def _shortest(coefficient: float, gain: np.ndarray, share: np.ndarray, power: float) -> float:
    """max_j (coefficient |gain_j| / share_j)^(1 / power) [s] over the joints with a finite share; inf where a
    joint that moves has no share at all."""
    gain, share = np.abs(np.asarray(gain, dtype=float)), np.asarray(share, dtype=float)
    limited = np.isfinite(share) & (gain > 0.0)
    if np.any(limited & (share <= 0.0)):
        return math.inf
    if not limited.any():
        return 0.0
    return float(np.max(coefficient * gain[limited] / share[limited]) ** (1.0 / power))


def standoff_times(
    robot: Robot,
    q: np.ndarray,
    normal: np.ndarray,
    height: float,
    acceleration_share: np.ndarray,
    jerk_share: np.ndarray,
    torque_rate_share: np.ndarray,
) -> StandoffTimes:
    """`StandoffTimes` of a stand-off of `height` [m] along `normal` at the full-model configuration q.

    acceleration_share [rad/s^2] and jerk_share [rad/s^3]: the active joints' share of their limits, shape (nq,);
    torque_rate_share [Nm/s]: every joint's of the full model, shape (nv,) (inf where a joint has no limit)."""
    model, data = robot.full_model, robot.full_model.createData()
    active = robot.active_index
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    J = pin.computeFrameJacobian(model, data, q, robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3, active]
    gain = J.T @ np.linalg.solve(J @ J.T, n)
    inertia = pin.crba(model, data, q)
    inertia = np.triu(inertia) + np.triu(inertia, 1).T
    torque_gain = inertia[:, active] @ gain
    return StandoffTimes(
        height,
        _shortest(SMOOTHSTEP_ACCELERATION * height, gain, acceleration_share, 2.0),
        _shortest(SMOOTHSTEP_JERK * height, gain, jerk_share, 3.0),
        _shortest(SMOOTHSTEP_JERK * height, torque_gain, torque_rate_share, 3.0),
    )


def inverse_smoothstep(y: float) -> float:
    """x in [0, 1] with smoothstep(x) = y [-] (bisection: the quintic is increasing there)."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if smoothstep(mid) < y else (lo, mid)
    return 0.5 * (lo + hi)


def closing_fraction(closed: float, height: float) -> float:
    """Where [-] a closing smoothstep of a stand-off of `height` [m] has `closed` [m] of it left (at most half of
    it: on a surface so soft that `closed` is more, the reference reaches it with half the stand-off left)."""
    return inverse_smoothstep(1.0 - min(closed / height, 0.5))


def build_up_for_closing(times: StandoffTimes, closed: float, contact_share: float) -> float:
    """The shortest force build-up at rest [s] (a smoothstep of the force from 0) that leaves a stand-off room to
    close within its limits' share: the closing, `times.duration` long, has `closed` [m] left where the force
    reaches `contact_share` [-] of its final value (the surface's lag only delays that, so it is left out)."""
    if not math.isfinite(times.duration) or times.duration <= 0.0:
        return 0.0
    return times.duration * closing_fraction(closed, times.height) / inverse_smoothstep(contact_share)
