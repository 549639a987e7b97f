"""Standing still on the path: building up or releasing the contact force at a stop, or waiting."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tcmpc.constants import CONTACT_FORCE, REFERENCE_STANDOFF
from tcmpc.model.forces import smoothstep
from tcmpc.model.standoff import build_up_for_closing, standoff_times
from tcmpc.trajectory import TrajectoryPart

from .coefficients import segment_limits
from .reference import TimeLawInfeasible
from .sampling import periods

#: The quintic smoothstep's largest slope is 1.875 times its mean: the build-up lasts 1.875 |df| / force_rate so
#: that the force never changes faster than `time_law.force_rate`, and at least 1.875 |J^T df|_j / torque_rate_j so
#: that no joint's torque (g + J^T f at rest) changes faster than its torque-rate limit.
_PEAK_SLOPE = 1.875


def _closing_time(cell, qf: np.ndarray, segment: int, f_from: np.ndarray, f_to: np.ndarray) -> float:
    """How long [s] a build-up from zero force onto a pressed surface, on arriving there at rest, must last for the
    references' stand-off to close within the share of the limits the law leaves (`model.standoff`; the stand-off
    is closed where the force reaches CONTACT_FORCE, `tcmpc.compliance`); 0 for any other change of force."""
    seg = cell.task.task.path[segment]
    surface = next((f for f in cell.task.scene.surfaces if f.name == seg.contact), None)
    if surface is None or seg.force is None:
        return 0.0
    outward = np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
    pressed = -float(np.asarray(f_to, dtype=float) @ outward)
    if pressed <= 0.0 or np.any(f_from):
        return 0.0
    contact = min(CONTACT_FORCE, 0.5 * pressed)
    acceleration, jerk, torque_rate = cell.limits.margin_shares(np.array([segment]))
    times = standoff_times(cell.robot, qf, outward, REFERENCE_STANDOFF, acceleration[0], jerk[0], torque_rate[0])
    return build_up_for_closing(times, contact / surface.stiffness, contact / pressed)


def force_dwell(
    cell,
    q: np.ndarray,
    s: float,
    segment: int,
    f_from: np.ndarray,
    f_to: np.ndarray,
    period: float,
    label: str,
    *,
    duration: float | None = None,
    segment_before: int | None = None,
    lag: float = 0.0,
) -> TrajectoryPart:
    """Hold q (active joints) at rest while the desired force goes from f_from to f_to (smoothly, C2) [N].

    Its duration, unless given, keeps `time_law.force_rate` and the torque-rate limits; a build-up from zero on
    arriving at a pressed surface (`segment_before` given) lasts at least long enough for the references' stand-off
    to close within the limits' share (`_closing_time`): the robot is at rest, so that costs time only here.

    `lag` [s] is how long before the part's first sample the robot came to rest (a piece ends between two
    samples): the build-up starts then, so the first sample already carries its first bit of force.

    Raises:
        TimeLawInfeasible: the torque to hold the force exceeds a limit during the build-up.
    """
    robot = cell.robot
    delta = np.asarray(f_to, dtype=float) - np.asarray(f_from, dtype=float)
    model, data = robot.full_model, robot.full_model.createData()
    qf = robot.q_full(q)
    zero = np.zeros(model.nv)
    gravity = pin.rnea(model, data, qf, zero, zero).copy()
    J = pin.computeFrameJacobian(model, data, qf, robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    if duration is None:
        _, _, torque_rate = cell.limits.time_law_rates(np.array([segment]))
        duration = _PEAK_SLOPE * max(
            float(np.linalg.norm(delta)) / cell.task.time_law.force_rate,
            float(np.max(np.abs(delta @ J) / torque_rate[0])),
        )
        if segment_before is not None:
            duration = max(duration, _closing_time(cell, qf, segment, f_from, f_to))
    n = max(1, periods(duration - lag, period))
    times = np.arange(n + 1) * period
    alpha = smoothstep((times + lag) / max(n * period + lag, 1e-300))
    force = np.asarray(f_from) + alpha[:, None] * delta
    tau = gravity + force @ J
    segments = np.full(n + 1, segment)
    if segment_before is not None and not np.any(force[0]):
        # The first sample ends the motion before; once it carries force (a build-up that began before it) it is
        # the pressing segment's.
        segments[0] = segment_before
    _, limit = segment_limits(cell.task, robot, segments)
    over = np.abs(tau) > limit
    if over.any():
        k, j = np.argwhere(over)[0]
        raise TimeLawInfeasible(
            f"holding {np.linalg.norm(force[k]):.1f} N at s = {s:.4f} m needs {abs(tau[k, j]):.1f} Nm on "
            f"{robot.joint_names[j]}, above its limit {limit[k, j]:.1f} Nm",
            joint=robot.joint_names[j],
            s=s,
        )
    zeros = np.zeros((n + 1, model.nv))
    tip_d = np.tile(cell.path(s), (n + 1, 1))
    return TrajectoryPart(
        label,
        times,
        np.full(n + 1, s),
        np.tile(qf, (n + 1, 1)),
        zeros,
        zeros.copy(),
        tau,
        tip_d,
        force,
        segments,
        np.ones(n + 1, dtype=bool),
    )
