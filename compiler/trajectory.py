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


@dataclass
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


def join_parts(parts: list[TrajectoryPart], joint_names: tuple[str, ...], rate: float, tip: np.ndarray) -> Trajectory:
    """Concatenate parts sampled on the same period; each part's first sample repeats the previous part's last
    (both at rest), so it is dropped."""
    period = 1.0 / rate
    keys = ("s", "q", "qd", "qdd", "tau", "tip_d", "force", "segment", "rest")
    columns: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    times, phase = [], []
    offset = 0
    for index, part in enumerate(parts):
        start = 0 if index == 0 else 1
        n = len(part.t)
        steps = np.arange(start, n) + offset
        times.append(steps * period)
        phase.append(np.full(n - start, index))
        for k in keys:
            columns[k].append(getattr(part, k)[start:])
        offset += n - 1
    arrays = {k: np.concatenate(v) for k, v in columns.items()}
    return Trajectory(
        joint_names,
        rate,
        np.concatenate(times),
        arrays["s"],
        arrays["q"],
        arrays["qd"],
        arrays["qdd"],
        arrays["tau"],
        tip,
        arrays["tip_d"],
        arrays["force"],
        arrays["segment"].astype(int),
        np.concatenate(phase),
        tuple(p.label for p in parts),
        arrays["rest"].astype(bool),
    )
