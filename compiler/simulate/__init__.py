"""`tcmpc simulate`: a plan folder's references replayed in MuJoCo against compliant contact surfaces.

The MuJoCo model comes from the plan's task (`mjcf`), the references drive a joint controller (`controller`) at
the plan's rate (`replay`), and the run is compared with the plan and the task's tolerances (`report`).
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from tcmpc.verify.plan_file import SIMULATION_FOLDER

from .replay import Replay, read_plan, run_plan
from .report import Exceeded, exceeded, figures, write_report

FOLDER = SIMULATION_FOLDER


@dataclass(frozen=True)
class SimulationResult:
    """A simulated plan: the run, its figures (as in simulation.json), the tolerances it exceeds, where it was
    written."""

    run: Replay
    content: dict
    failures: tuple[Exceeded, ...]
    folder: Path
    files: tuple[str, ...]

    @property
    def passed(self) -> bool:
        return not self.failures


def simulate_folder(plan_folder: str | Path, out: str | Path | None = None) -> SimulationResult:
    """Replay a plan folder in MuJoCo and write simulation.json, model.xml and plots into `out` (default:
    PLAN/simulation/), replacing it whole once everything is written.

    Raises:
        UsageError: not a plan folder, MuJoCo missing, a robot or gains the simulation cannot take.
    """
    run = run_plan(read_plan(plan_folder))
    content = figures(run)
    failures = exceeded(run, content)
    target = Path(out) if out is not None else Path(plan_folder) / FOLDER
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".simulation-", dir=target.parent))
    try:
        files = write_report(run, content, failures, staging)
        if target.exists():
            shutil.rmtree(target)
        staging.rename(target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return SimulationResult(run, content, tuple(failures), target, tuple(files))
