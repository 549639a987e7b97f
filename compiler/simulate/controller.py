"""The joint controllers a plan is replayed with: joint impedance and joint PD, both with the plan's feed-forward.

tau = tau_ff + K (q_d - q) + D (qd_d - qd) [Nm], on every joint of the model (a frozen joint is held at its value).
The references and gains change at the plan's rate; the feedback acts at every physics step (MuJoCo's actuators
hold it as ctrl - K q - D qd, with ctrl = tau_ff + K q_d + D qd_d), so that a light wrist stays stable.
Impedance recomputes D = 2 zeta sqrt(K M_jj(q)) from the mass matrix's diagonal at every control step; PD keeps
the damping it starts with (given, or the same formula at the start configuration).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from tcmpc.errors import UsageError
from tcmpc.task import model as tm

#: Default stiffness per Nm of a joint's torque limit [Nm/rad per Nm]: a full-torque error at 0.1 rad.
STIFFNESS_PER_TORQUE = 10.0


class ControllerKind(Enum):
    IMPEDANCE = "impedance"
    PD = "pd"


@dataclass(frozen=True)
class Gains:
    """A controller's gains per joint of the model, in model order: stiffness [Nm/rad], damping [Nm s/rad] (None:
    from the mass matrix with `damping_ratio`)."""

    kind: ControllerKind
    stiffness: np.ndarray
    damping: np.ndarray | None
    damping_ratio: float
    feed_forward: bool


def controller_gains(options: tm.ControllerOptions, joint_names: tuple[str, ...], torque_limits: np.ndarray) -> Gains:
    """The gains of `simulation.controller` for a robot with these joints and torque limits [Nm].

    Raises:
        UsageError: a list of gains does not have one value per joint.
    """
    n = len(joint_names)
    for key in ("stiffness", "damping"):
        values = getattr(options, key)
        if values is not None and len(values) != n:
            raise UsageError(
                f"simulation.controller.{key} has {len(values)} values; give one per joint of the model, frozen ones "
                f"too ({', '.join(joint_names)})"
            )
    stiffness = (
        np.asarray(options.stiffness, dtype=float)
        if options.stiffness is not None
        else STIFFNESS_PER_TORQUE * np.asarray(torque_limits, dtype=float)
    )
    damping = np.asarray(options.damping, dtype=float) if options.damping is not None else None
    return Gains(ControllerKind(options.kind), stiffness, damping, options.damping_ratio, options.feed_forward)


def damping_from_mass(gains: Gains, mass_diagonal: np.ndarray) -> np.ndarray:
    """D = 2 zeta sqrt(K M_jj) [Nm s/rad] for the mass matrix's diagonal M_jj [kg m^2]."""
    return 2.0 * gains.damping_ratio * np.sqrt(gains.stiffness * np.asarray(mass_diagonal, dtype=float))


def actuator_input(
    gains: Gains, damping: np.ndarray, q_ref: np.ndarray, qd_ref: np.ndarray, tau_ff: np.ndarray
) -> np.ndarray:
    """ctrl = tau_ff + K q_d + D qd_d [Nm]: what the actuators add to their feedback -K q - D qd."""
    ctrl = gains.stiffness * q_ref + damping * qd_ref
    return ctrl + tau_ff if gains.feed_forward else ctrl


def joint_torques(
    gains: Gains,
    damping: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    tau_ff: np.ndarray,
) -> np.ndarray:
    """The commanded torques [Nm] at state (q, qd) for references (q_ref, qd_ref, tau_ff), with this damping."""
    tau = gains.stiffness * (q_ref - q) + damping * (qd_ref - qd)
    return tau + tau_ff if gains.feed_forward else tau
