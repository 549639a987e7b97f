"""`tcmpc build`: lint, split, plan, time law, join, verify, export; the plan folder appears whole or not at all.

The folder is written beside its target under a temporary name and moved into place last: a failure (or Ctrl-C)
leaves an earlier plan untouched. The same task and seed give byte-identical files (no timestamps, no absolute
paths; wall-clock planning times only with `record_times`).
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tcmpc.errors import TcmpcError, UsageError
from tcmpc.join import join
from tcmpc.lint.driver import lint_file
from tcmpc.manifest import TASK_COPY, manifest, sha256, write_manifest
from tcmpc.model.workcell import NoStartConfiguration, Workcell, build_workcell
from tcmpc.plan.driver import TaskPlan, plan_task
from tcmpc.plan.registry import default_method
from tcmpc.task.diagnostics import Diagnostic, has_errors
from tcmpc.task.model import OUTPUT_FORMATS
from tcmpc.timelaw.law import TimedTask, time_task
from tcmpc.timelaw.reference import TimeLawInfeasible
from tcmpc.trajectory import Trajectory
from tcmpc.verify import Certificate, CertificateUnsupported, certify
from tcmpc.verify.folder import verify_folder

__all__ = ["build", "export", "verify_folder"]


class LintFailed(TcmpcError):
    """The task has lint errors (exit 1)."""

    def __init__(self, diagnostics: list[Diagnostic]) -> None:
        self.diagnostics = diagnostics
        super().__init__(f"{sum(d.severity == 'error' for d in diagnostics)} lint error(s)")


class NoPlanFound(TcmpcError):
    """The planner, or the time law, found no plan (exit 3)."""


class CertificateFailed(TcmpcError):
    """The trajectory failed its certificate and was not exported (exit 4)."""

    def __init__(self, certificate: Certificate) -> None:
        self.certificate = certificate
        super().__init__("; ".join(f.message for f in certificate.failures))


class NoCertificate(TcmpcError):
    """The certificate cannot check this task, so nothing is exported (exit 4)."""


@dataclass(frozen=True)
class BuildResult:
    """What a build produced."""

    folder: Path
    cell: Workcell
    plan: TaskPlan
    timed: TimedTask
    trajectory: Trajectory
    certificate: Certificate
    files: tuple[str, ...]
    planning_time: float


Log = Callable[[str], None]


def export(
    cell: Workcell,
    plan: TaskPlan,
    timed: TimedTask,
    tr: Trajectory,
    certificate: Certificate,
    folder: Path,
    formats: tuple[str, ...],
    task_text: bytes,
    planning_time: float | None,
) -> list[str]:
    """Write every requested file and plan.json into an existing empty folder."""
    from tcmpc.backends.c_arrays import write_c
    from tcmpc.backends.csv_ import write_csv
    from tcmpc.backends.fmu import write_fmu
    from tcmpc.backends.modelica import write_modelica
    from tcmpc.backends.plots import write_plots
    from tcmpc.backends.replay import write_replay
    from tcmpc.backends.ros2 import write_ros2
    from tcmpc.backends.table import columns

    written: list[str] = []
    (folder / TASK_COPY).write_bytes(task_text)
    if cell.task.robot.urdf is not None:
        robot_dir = folder / "robot"
        robot_dir.mkdir()
        shutil.copyfile(cell.robot.urdf, robot_dir / Path(cell.robot.urdf).name)
        written.append(f"robot/{Path(cell.robot.urdf).name}")
    if "csv" in formats:
        written += write_csv(tr, folder)
    if "modelica" in formats:
        written += write_modelica(tr, folder)
    if "c" in formats:
        written += write_c(tr, folder, c_type=cell.task.output.c_type, plan_id=sha256_text(task_text)[:12])
    if "fmu" in formats:
        written += write_fmu(tr, folder, name=cell.task.title)
    if "plots" in formats:
        written += write_plots(tr, folder, cell)
    if "ros2" in formats:
        written += write_ros2(tr, folder)
    if "replay" in formats:
        written += write_replay(cell, tr, folder)
    files = {name: {"sha256": sha256(folder / name), "bytes": (folder / name).stat().st_size} for name in written}
    content = manifest(cell, plan, timed, tr, certificate, columns(tr), files, sha256_text(task_text), planning_time)
    write_manifest(folder, content)
    return written


def sha256_text(data: bytes) -> str:
    import hashlib

    return hashlib.sha256(data).hexdigest()


def _replace_folder(built: Path, target: Path) -> None:
    if target.exists():
        old = target.parent / f".{target.name}.old-{os.getpid()}"
        target.rename(old)
        built.rename(target)
        shutil.rmtree(old, ignore_errors=True)
    else:
        built.rename(target)


def build(  # noqa: C901, PLR0915 -- to be split up
    task_path: str | Path,
    out: str | Path,
    *,
    seed: int | None = None,
    time_limit: float | None = None,
    formats: tuple[str, ...] | None = None,
    rate: float | None = None,
    record_times: bool = False,
    log: Log = lambda _: None,
    progress=None,
) -> BuildResult:
    """Compile a task file into a plan folder.

    Raises:
        UsageError: the task file is missing, or `out` is not a folder (exit 2).
        LintFailed: the task has lint errors (exit 1).
        NoPlanFound: no plan or no feasible timing was found (exit 3).
        CertificateFailed: the trajectory failed its certificate (exit 4); nothing is exported.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{out}: exists and is not a folder")
    task, diagnostics = lint_file(str(task_path))
    if task is None or has_errors(diagnostics):
        raise LintFailed(diagnostics)
    try:  # fail before planning, not after, when the plan cannot be written
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{out}: cannot write the plan folder there ({exc.strerror})") from None
    if not os.access(out.parent, os.W_OK):
        raise UsageError(f"{out}: cannot write the plan folder there ({out.parent} is not writable)")
    formats = tuple(formats or task.output.formats)
    unknown = [f for f in formats if f not in OUTPUT_FORMATS]
    if unknown:
        raise UsageError(f"unknown format(s) {', '.join(unknown)} (known: {', '.join(OUTPUT_FORMATS)})")
    if "ros2" in formats:
        from tcmpc.backends.ros2 import require_rosbags

        require_rosbags()
    started = time.perf_counter()
    cell = build_workcell(task)
    log(
        f"{task.title}: {len(cell.subproblems)} subproblem(s), planner {default_method(cell)}, seed "
        f"{task.planner.seed if seed is None else seed}"
    )
    try:
        plan = plan_task(cell, seed, time_limit=time_limit, progress=progress)
    except NoStartConfiguration as exc:
        raise NoPlanFound(str(exc)) from None
    planning_time = time.perf_counter() - started
    if not plan.ok:
        failed = plan.failed
        sub = cell.subproblems[len(plan.results) - 1]
        raise NoPlanFound(
            f"no plan for subproblem {sub.index + 1} (s {sub.s_start:.4f} .. {sub.s_end:.4f} m): {failed.message}"
        )
    log(f"planned in {planning_time:.2f} s ({plan.vertices} vertices)")
    try:
        timed = time_task(cell, plan, rate=rate)
    except TimeLawInfeasible as exc:
        raise NoPlanFound(f"no feasible timing of the planned path: {exc}") from None
    trajectory = join(timed, cell.robot)
    log(f"time law: {timed.duration:.3f} s (time-optimal {timed.time_optimal_duration:.3f} s)")
    try:
        certificate = certify(cell, trajectory)
    except CertificateUnsupported as exc:
        raise NoCertificate(str(exc)) from None
    if not certificate.passed:
        raise CertificateFailed(certificate)
    log(
        f"certificate passed: task error {certificate.task_error_max.value:.2e} m, clearance margin "
        f"{certificate.clearance_min.value * 1000:.1f} mm"
    )
    staging = out.parent / f".{out.name}.tmp-{os.getpid()}"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if staging.exists():
            shutil.rmtree(staging)
        staging.mkdir()
    except OSError as exc:
        raise UsageError(f"{out}: cannot write the plan folder there ({exc.strerror})") from None
    try:
        task_text = Path(task_path).read_bytes()
        written = export(
            cell,
            plan,
            timed,
            trajectory,
            certificate,
            staging,
            formats,
            task_text,
            planning_time if record_times else None,
        )
        _replace_folder(staging, out)
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise UsageError(
            f"{out}: writing the plan folder failed ({exc.strerror or exc}); nothing was changed"
        ) from None
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return BuildResult(out, cell, plan, timed, trajectory, certificate, tuple(written), planning_time)
