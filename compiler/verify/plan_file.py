"""Reading plan.json, the manifest of a plan folder (what `tcmpc.manifest` writes), and the files it lists."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

#: The version of plan.json's layout that tcmpc writes and reads.
FORMAT = 1
FILE = "plan.json"
TASK_COPY = "task.yaml"
#: The subfolder `tcmpc simulate` writes into a plan folder by default: not part of the plan, not listed.
SIMULATION_FOLDER = "simulation"


def sha256(path: Path) -> str:
    """The sha256 of a file's bytes, in hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def expand_runs(runs: list[list[int]], n: int) -> np.ndarray:
    """The per-row values of [[first row, last row, value], ...] runs, shape (n,) (0 where no run says)."""
    out = np.zeros(n, dtype=int)
    for first, last, value in runs:
        out[first : last + 1] = value
    return out


def read_manifest(folder: Path) -> dict:
    """plan.json's content. Raises ValueError (json.JSONDecodeError) when it is not JSON."""
    return json.loads((folder / FILE).read_text())
