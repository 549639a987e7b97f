"""Junctions of the path and the Huang-McClamroch conditions at its transition points.

A junction is where one segment ends and the next begins. It is a *transition* when contact is made, broken or
moved to another surface there. At a transition crossed at nonzero speed (no stop) the desired force must be zero
and the path must be tangent-continuous and tangent to the surface(s); a transition that fails the tangency
condition is *nonsmooth* and needs a stop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.constants import CORNER_ANGLE_TOLERANCE, TRANSITION_FORCE_TOLERANCE, TRANSITION_TANGENT_TOLERANCE
from tcmpc.task import model as tm

from .forces import ForceProfile
from .paths import Path
from .scene import Scene


@dataclass(frozen=True)
class Junction:
    """The junction after segment `index` (0-based), at arc length `s` [m]."""

    index: int
    s: float
    point: np.ndarray
    tangent_in: np.ndarray
    tangent_out: np.ndarray
    contact_in: str | None
    contact_out: str | None
    stop: bool
    force_in: float
    force_out: float
    #: |t . n| for each surface involved and each side, the largest (0 when no transition) [-]
    tangent_offset: float

    @property
    def corner_angle(self) -> float:
        """Angle between the tangents on both sides [rad]."""
        c = float(np.clip(np.dot(self.tangent_in, self.tangent_out), -1.0, 1.0))
        return float(np.arccos(c))

    @property
    def corner(self) -> bool:
        return self.corner_angle > CORNER_ANGLE_TOLERANCE

    @property
    def transition(self) -> str | None:
        """ "make", "break", "switch" (one surface to another) or None."""
        if self.contact_in == self.contact_out:
            return None
        if self.contact_in is None:
            return "make"
        if self.contact_out is None:
            return "break"
        return "switch"

    @property
    def smooth(self) -> bool:
        """Whether the junction could be crossed at nonzero speed (tangent-continuous, and tangent to the surface at
        a transition); the force condition is separate."""
        return not self.corner and self.tangent_offset <= TRANSITION_TANGENT_TOLERANCE

    @property
    def transition_force(self) -> float:
        """The larger desired force on both sides of a transition [N] (0 when no transition)."""
        return max(self.force_in, self.force_out) if self.transition else 0.0

    @property
    def force_ok(self) -> bool:
        return self.transition_force <= TRANSITION_FORCE_TOLERANCE


def junctions(task: tm.Task, path: Path, scene: Scene, forces: ForceProfile) -> list[Junction]:
    """Every junction of the path, in order."""
    out = []
    segments = task.task.path
    for i in range(len(segments) - 1):
        s = float(path.offsets[i + 1])
        seg_in, seg_out = path.segments[i], path.segments[i + 1]
        t_in, t_out = seg_in.tangent_at_end(), seg_out.tangent_at_start()
        contact_in, contact_out = segments[i].contact, segments[i + 1].contact
        offset = 0.0
        if contact_in != contact_out:
            for name in (contact_in, contact_out):
                surface = scene.surfaces.get(name) if name else None
                if surface is not None:
                    offset = max(
                        offset, abs(float(np.dot(t_in, surface.normal))), abs(float(np.dot(t_out, surface.normal)))
                    )
        f_in = float(forces.magnitude(np.array([s]), np.array([i]))[0])
        f_out = float(forces.magnitude(np.array([s]), np.array([i + 1]))[0])
        out.append(
            Junction(
                i, s, seg_in.end.copy(), t_in, t_out, contact_in, contact_out, segments[i].stop, f_in, f_out, offset
            )
        )
    return out
