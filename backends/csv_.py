"""trajectory.csv: the table as comma-separated values, readable by numpy, pandas and fmpy.

Conventions of the FMI cross-check rules and fmpy: "time" first, names in double quotes on the first line, no
other header lines, numbers as exact round-trip literals (repr of a double), comma separators, SI units and
radians (the units of each column are in plan.json).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tcmpc.trajectory import Trajectory

from .table import columns, matrix

FILE = "trajectory.csv"


def write_csv(trajectory: Trajectory, folder: Path) -> list[str]:
    """Write trajectory.csv into `folder`; returns the file names written."""
    header = ",".join(f'"{c.name}"' for c in columns(trajectory))
    values = matrix(trajectory)
    if not np.all(np.isfinite(values)):
        raise ValueError("the trajectory holds a non-finite value; refusing to export it")
    lines = [header] + [",".join(map(repr, row)) for row in np.asarray(values, dtype=float).tolist()]
    (folder / FILE).write_text("\n".join(lines) + "\n", encoding="ascii")
    return [FILE]


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Column names and values of a trajectory.csv."""
    with open(path, encoding="ascii") as f:
        names = [n.strip().strip('"') for n in f.readline().strip().split(",")]
    values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return names, values
