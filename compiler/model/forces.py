"""The desired contact force f_d(s): a magnitude per contact segment along the surface's inward normal.

The ramp form rises from 0 with a quintic smoothstep (C2: force, its rate and its second derivative continuous), so
that torques stay continuous when a contact is made at speed. The profile form is piecewise linear.

The surface pressed on is compliant (stiffness k_s, damping b_s) and has friction (mu): the references sit as deep
in it as returns f_d (`penetration`: f_d / k_s at a steady force), and the feed-forward overcomes the Coulomb
friction against the tool's sliding (`friction_force`).
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
import numpy.typing as npt

from tcmpc.constants import END_SAMPLES_AT_REST, FRICTION_SPEED, SETTLE_TIME_CONSTANTS
from tcmpc.task import model as tm

from .paths import Path


@overload
def smoothstep(x: float) -> float: ...
@overload
def smoothstep(x: np.ndarray) -> np.ndarray: ...
def smoothstep(x: float | np.ndarray) -> float | np.ndarray:
    """The quintic smoothstep 6x^5 - 15x^4 + 10x^3 on [0, 1] (0 and 1 outside): C2 with zero slope at both ends.
    A float gives a float (a numpy float64), an array an array of the same shape."""
    x = np.clip(x, 0.0, 1.0)
    y: float | np.ndarray = x * x * x * (x * (6.0 * x - 15.0) + 10.0)
    return y


def force_magnitude(force: tm.Force, length: float, d: np.ndarray) -> np.ndarray:
    """The force [N] pressed at distances d [m] from the start of a segment of `length` [m]."""
    d = np.asarray(d, dtype=float)
    if force.profile is not None:
        table = np.asarray(force.profile, dtype=float)
        interpolated: np.ndarray = np.interp(d, table[:, 0], table[:, 1])
        return interpolated
    assert force.normal is not None, "a force has a normal magnitude or a profile (the loader checks that)"
    magnitude = float(force.normal)
    if force.ramp <= 0.0:
        return np.full(d.shape, magnitude)
    rise = smoothstep(d / force.ramp)
    fall = smoothstep((length - d) / force.ramp)
    ramped: np.ndarray = magnitude * np.minimum(rise, fall)
    return ramped


def friction_force(mu: float, force: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """The surface's Coulomb friction [N] on a tool tip pressing `force` [N] (along the inward normal) while it moves
    at `velocity` [m/s] (both world frame, shape (3,)): -mu |f| v_t / sqrt(|v_t|^2 + FRICTION_SPEED^2), with v_t the
    velocity's part along the surface. Zero where nothing is pressed."""
    magnitude = float(np.linalg.norm(force))
    if mu <= 0.0 or magnitude == 0.0:
        return np.zeros(3)
    normal = force / magnitude
    tangential = velocity - normal * float(normal @ velocity)
    scale = mu * magnitude / np.sqrt(float(tangential @ tangential) + FRICTION_SPEED**2)
    friction: np.ndarray = -scale * tangential
    return friction


def coulomb_direction(force: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """The unit direction [-] of the unregularised Coulomb friction against `velocity` along the surface pressed
    with `force` (shape (3,)); zero when the tip does not slide or nothing is pressed."""
    magnitude = float(np.linalg.norm(force))
    if magnitude == 0.0:
        return np.zeros(3)
    normal = force / magnitude
    tangential = velocity - normal * float(normal @ velocity)
    speed = float(np.linalg.norm(tangential))
    if speed <= 1e-12 * max(1.0, float(np.linalg.norm(velocity))):
        return np.zeros(3)
    direction: np.ndarray = -tangential / speed
    return direction


class ForceProfile:
    """f_d(s) in the world frame [N]: what the tool tip presses on the surfaces, zero off contact."""

    def __init__(self, task: tm.Task, path: Path) -> None:
        surfaces = {s.name: s for s in task.scene.surfaces}
        self.path = path
        self.inward: list[np.ndarray | None] = []
        self.forces: list[tm.Force | None] = []
        #: Per segment: the pressed surface's friction coefficient mu (0 off contact).
        self.friction: list[float] = []
        for segment in task.task.path:
            surface = surfaces.get(segment.contact) if segment.contact else None
            if surface is None or segment.force is None:
                self.inward.append(None)
                self.forces.append(None)
                self.friction.append(0.0)
                continue
            n = np.asarray(surface.normal, dtype=float)
            self.inward.append(-n / np.linalg.norm(n))
            self.forces.append(segment.force)
            self.friction.append(float(surface.friction))

    @property
    def any(self) -> bool:
        """True if the task presses anywhere."""
        return any(f is not None for f in self.forces)

    def magnitude(self, s: npt.ArrayLike, segment: int | np.ndarray | None = None) -> np.ndarray:
        """|f_d| [N] at s (shape like s). `segment` chooses the segment at junctions (default: the one starting)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        idx = self.path.segment_index(s) if segment is None else np.broadcast_to(segment, s.shape)
        out = np.zeros(s.shape)
        for k in np.unique(idx):
            force = self.forces[k]
            if force is None:
                continue
            mask = idx == k
            length = self.path.segments[k].length
            out[mask] = force_magnitude(force, length, s[mask] - self.path.offsets[k])
        return out

    def __call__(self, s: npt.ArrayLike, segment: int | np.ndarray | None = None) -> np.ndarray:
        """f_d [N] at s, world frame. Shape (n, 3) for an array s, (3,) for a scalar."""
        scalar = np.ndim(s) == 0
        s = np.atleast_1d(np.asarray(s, dtype=float))
        idx = self.path.segment_index(s) if segment is None else np.broadcast_to(segment, s.shape)
        mags = self.magnitude(s, idx)
        out = np.zeros((s.size, 3))
        for k in np.unique(idx):
            inward = self.inward[k]
            if inward is not None:
                mask = idx == k
                out[mask] = mags[mask, None] * inward
        return out[0] if scalar else out

    def mu(self, segment: int | np.ndarray) -> np.ndarray:
        """The friction coefficient mu [-] of the surface each segment presses on (0 where it presses none, and on
        the moves off the path, segment -1)."""
        index = np.asarray(segment, dtype=int)
        table = np.asarray(self.friction, dtype=float)
        friction: np.ndarray = np.where(index >= 0, table[np.clip(index, 0, len(table) - 1)], 0.0)
        return friction


def penetration(force: np.ndarray, stiffness: float, damping: float, period: float) -> np.ndarray:
    """The depth p [m] at which a Kelvin-Voigt surface, k_s p + b_s p' = f, returns the normal force `force` [N]
    sampled every `period` [s] (shape (n,)), from p = 0 before the first sample.

    p is f / k_s through the first-order lag 1 / (1 + tau s), tau = b_s / k_s, solved exactly for a force linear
    between samples: the only depth that returns f with p' bounded (it trails f / k_s by about tau while the force
    changes, and relaxes as exp(-t / tau) once f is 0, where the surface returns nothing). b_s = 0 gives f / k_s.
    A plan may end before the depth has relaxed (a release at its end): the depth is brought to 0 over the
    SETTLE_TIME_CONSTANTS tau before its last END_SAMPLES_AT_REST samples (a quintic smoothstep: the surface then
    returns less than f, never more), so that it ends at rest on its path.
    """
    depth = np.asarray(force, dtype=float) / stiffness
    tau = damping / stiffness
    if tau > 0.0:
        decay = math.exp(-period / tau)
        lag = tau * (1.0 - decay) / period
        p = previous = 0.0
        for k, g in enumerate(depth.copy()):
            p = decay * p + g - decay * previous - lag * (g - previous)
            depth[k] = p
            previous = g
    settle = max(1, math.ceil(SETTLE_TIME_CONSTANTS * tau / period))
    end = len(depth) - END_SAMPLES_AT_REST
    window: np.ndarray = 1.0 - smoothstep((np.arange(len(depth)) - (end - settle)) / settle)
    settled: np.ndarray = depth * window
    return settled
