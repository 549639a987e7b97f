"""The sampled trajectory: what the verifier checks and the backends export."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """A trajectory sampled every 1/rate seconds, for every joint of the robot model (frozen ones too).

    Shapes: t, s (n,); q [rad], qd [rad/s], qdd [rad/s^2], tau [Nm] (n, joints); tip (from the joints), tip_d
    (desired) [m] and force (desired, world frame) [N] (n, 3). `segment` is the path segment of each sample (-1 in
    the approach and retract moves), `phase` indexes `phases` (a label per part: a subproblem, a force build-up at
    rest, a move), `rest` marks samples where the robot stands still by design.
    """

    joint_names: tuple[str, ...]
    rate: float
    t: np.ndarray
    s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tip: np.ndarray
    tip_d: np.ndarray
    force: np.ndarray
    segment: np.ndarray
    phase: np.ndarray
    phases: tuple[str, ...]
    rest: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def period(self) -> float:
        return 1.0 / self.rate


@dataclass(frozen=True)
class TrajectoryPart:
    """A contiguous part of a trajectory before the parts are joined (times start at 0 within the part)."""

    label: str
    t: np.ndarray
    s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tip_d: np.ndarray
    force: np.ndarray
    segment: np.ndarray
    rest: np.ndarray
