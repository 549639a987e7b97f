"""references.txt: the table as a Modelica CombiTimeTable text file (format version #1).

Use with Modelica.Blocks.Sources.CombiTimeTable(tableOnFile = true, tableName = "tcmpc",
fileName = ".../references.txt", columns = 2:N); column 1 is time. The header comments list the columns.
"""

from __future__ import annotations

from pathlib import Path

from tcmpc.trajectory import Trajectory

from .table import columns, matrix

FILE = "references.txt"
TABLE = "tcmpc"


def write_modelica(trajectory: Trajectory, folder: Path) -> list[str]:
    """Write references.txt into `folder`; returns the file names written."""
    cols = columns(trajectory)
    values = matrix(trajectory)
    lines = ["#1", "# tcmpc reference table; SI units, angles in rad. Columns:"]
    lines += [f"#   {k + 1}: {c.name} [{c.unit}] {c.description}" for k, c in enumerate(cols)]
    lines.append(f"double {TABLE}({values.shape[0]},{values.shape[1]})")
    lines += [" ".join(repr(float(v)) for v in row) for row in values]
    (folder / FILE).write_text("\n".join(lines) + "\n", encoding="ascii")
    return [FILE]
