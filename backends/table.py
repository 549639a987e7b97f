"""The exported table: one row per sample, columns named as in trajectory.csv, with their units."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcmpc.trajectory import Trajectory


@dataclass(frozen=True)
class Column:
    """One column: its name in every backend (CSV header, FMU variable, C index), unit, description."""

    name: str
    unit: str
    description: str


def columns(trajectory: Trajectory) -> list[Column]:
    """The columns, in order: time, s, then q, qd, qdd, tau per joint, then tip, tip_d, force per axis."""
    out = [Column("time", "s", "time from the start of the plan"), Column("s", "m", "path parameter (arc length)")]
    for prefix, unit, what in (
        ("q", "rad", "joint position"),
        ("qd", "rad/s", "joint velocity"),
        ("qdd", "rad/s2", "joint acceleration"),
        ("tau", "N.m", "feed-forward joint torque"),
    ):
        out += [Column(f"{prefix}_{j}", unit, f"{what} of {j}") for j in trajectory.joint_names]
    for prefix, unit, what in (
        ("tip", "m", "tool tip position from the joints"),
        ("tip_d", "m", "desired tool tip position"),
        ("force", "N", "desired contact force on the surface"),
    ):
        out += [Column(f"{prefix}_{axis}", unit, f"{what}, world {axis}") for axis in "xyz"]
    return out


def matrix(trajectory: Trajectory) -> np.ndarray:
    """The table's values, shape (samples, columns), SI units and radians."""
    tr = trajectory
    return np.column_stack([tr.t, tr.s, tr.q, tr.qd, tr.qdd, tr.tau, tr.tip, tr.tip_d, tr.force]).astype(float)


def from_matrix(
    names: list[str],
    values: np.ndarray,
    joint_names: tuple[str, ...],
    rate: float,
    segment: np.ndarray,
    phase: np.ndarray,
    phases: tuple[str, ...],
    rest: np.ndarray,
) -> Trajectory:
    """A Trajectory back from a table (e.g. read from trajectory.csv)."""
    index = {n: k for k, n in enumerate(names)}

    def block(prefix: str, keys) -> np.ndarray:
        return values[:, [index[f"{prefix}_{k}"] for k in keys]]

    return Trajectory(
        joint_names,
        rate,
        values[:, index["time"]],
        values[:, index["s"]],
        block("q", joint_names),
        block("qd", joint_names),
        block("qdd", joint_names),
        block("tau", joint_names),
        block("tip", "xyz"),
        block("tip_d", "xyz"),
        block("force", "xyz"),
        segment,
        phase,
        phases,
        rest,
    )
