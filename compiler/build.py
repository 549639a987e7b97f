"""`tcmpc build`: lint, split, plan, time law, join, verify, export; the plan folder appears whole or not at all.

The target must be missing, an empty folder or a plan folder tcmpc wrote (anything else only with `force`). The
folder is written beside it under a temporary name and moved into place last: a failure (or Ctrl-C) leaves an
earlier plan untouched and no partial folder behind. The same task and seed give byte-identical files (no
timestamps, no absolute paths; wall-clock planning times only with `record_times`)."""

from __future__ import annotations

import contextlib
import enum
import json
import os
import shutil
import signal
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from tcmpc.compliance import compliant_references
from tcmpc.errors import OptionOutOfRange, TargetRefused, TcmpcError, UsageError
from tcmpc.join import join
from tcmpc.lint.driver import lint_file
from tcmpc.manifest import FILE as MANIFEST
from tcmpc.manifest import FORMAT, TASK_COPY, manifest, sha256, write_manifest
from tcmpc.model.workcell import NoStartConfiguration, Workcell, build_workcell
from tcmpc.options import RATE, SEED, TIME_LIMIT, check_option
from tcmpc.plan.driver import TaskPlan, plan_task
from tcmpc.plan.registry import default_method
from tcmpc.summary import summary_lines
from tcmpc.task.diagnostics import Diagnostic, has_errors
from tcmpc.task.model import OUTPUT_FORMATS, Task
from tcmpc.threads import single_threaded
from tcmpc.timelaw.law import TimedTask, time_task
from tcmpc.timelaw.piece import MIN_WIDTH
from tcmpc.timelaw.reference import TimeLawInfeasible
from tcmpc.timelaw.speed import held_targets
from tcmpc.trajectory import Trajectory
from tcmpc.verify import Certificate, CertificateUnsupported, certify
from tcmpc.verify.folder import verify_folder

if TYPE_CHECKING:
    from tcmpc.timelaw.transcription import TaskReference

__all__ = ["build", "export", "verify_folder"]


class LintFailed(TcmpcError):
    """The task has lint errors (exit 1); `text` is the task file's text when it could be read (for snippets)."""

    def __init__(self, diagnostics: list[Diagnostic], text: str | None = None) -> None:
        self.diagnostics = diagnostics
        self.text = text
        super().__init__(f"{sum(d.severity == 'error' for d in diagnostics)} lint error(s)")


class NoPlanFound(TcmpcError):
    """The planner, or the time law, found no plan (exit 3)."""


class CertificateFailed(TcmpcError):
    """The trajectory failed its certificate and was not exported (exit 4); `rate` [Hz] is the one it was sampled at."""

    def __init__(self, certificate: Certificate, rate: float | None = None) -> None:
        self.certificate = certificate
        self.rate = rate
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
    reference: TaskReference | None = None,
) -> list[str]:
    """Write every requested file and plan.json into an existing empty folder (with T*_smooth if `reference`)."""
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
    written += _copy_robot(cell, folder / "robot")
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
    content = manifest(
        cell, plan, timed, tr, certificate, columns(tr), files, sha256_text(task_text), planning_time, reference
    )
    write_manifest(folder, content)
    return written


def _copy_robot(cell: Workcell, robot_dir: Path) -> list[str]:
    """The task's own robot files in robot/: its URDF (with its collision meshes in robot/meshes/, the URDF's
    copy naming them there) and its SRDF, so that the folder verifies wherever it is moved. Built-in models' files
    are not copied."""
    from tcmpc.model.meshes import self_contained_urdf

    written: list[str] = []
    robot = cell.task.robot
    if robot.urdf is None and robot.srdf is None:
        return written
    robot_dir.mkdir()
    if robot.urdf is not None:
        urdf = Path(cell.robot.urdf)
        text, meshes = self_contained_urdf(urdf, cell.robot.package_dirs)
        (robot_dir / urdf.name).write_bytes(text)
        written.append(f"robot/{urdf.name}")
        if meshes:
            (robot_dir / "meshes").mkdir()
        for name, source in meshes.items():
            shutil.copyfile(source, robot_dir / name)
            written.append(f"robot/{name}")
    if robot.srdf is not None and cell.robot.srdf is not None:
        shutil.copyfile(cell.robot.srdf, robot_dir / Path(robot.srdf).name)
        written.append(f"robot/{Path(robot.srdf).name}")
    return written


def sha256_text(data: bytes) -> str:
    import hashlib

    return hashlib.sha256(data).hexdigest()


# --- options ------------------------------------------------------------------------------------------------------

#: The lowest output rate a plan is sampled at [Hz]. The time law's moving average turns each step of the
#: acceleration into a ramp at least MIN_WIDTH long; the certificate compares neighbouring samples (continuity
#: of q and q-dot, the desired force where contact is made or broken at speed), which holds only when a sample
#: period resolves that ramp. Below this rate those checks fail (the smooth whiteboard example fails at 100 Hz).
MIN_RATE = 1.0 / MIN_WIDTH


def check_rate(rate: float, where: str) -> None:
    """Refuse a rate [Hz] the certificate cannot pass at, before anything is planned (`where`: who set it)."""
    if rate < MIN_RATE:
        raise OptionOutOfRange(
            where,
            rate,
            f"a plan is sampled at {MIN_RATE:g} Hz or more: the time law ramps each step of the acceleration over "
            f"{MIN_WIDTH * 1000:g} ms at least, and a sample period longer than that ramp ({1000 / rate:.3g} ms "
            f"at {rate:g} Hz) lets the certificate's continuity and transition-force checks fail",
        )


# --- the target folder -------------------------------------------------------------------------------------------


class TargetKind(enum.Enum):
    """What `-o DIR` names before the build writes it."""

    MISSING = "missing"
    EMPTY = "empty folder"
    PLAN = "plan folder"
    FOREIGN = "folder"
    FILE = "file"


def foreign_files(folder: Path) -> list[str] | None:
    """The files in `folder` that are not part of the plan its plan.json describes, or None if it describes none.

    A plan folder is one whose plan.json is a tcmpc manifest (its `format` and `tcmpc` fields); its own files are
    plan.json, task.yaml and those plan.json lists.
    """
    try:
        content = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(content, dict) or content.get("format") != FORMAT or "tcmpc" not in content:
        return None
    listed = content.get("files")
    own = {MANIFEST, TASK_COPY, *(listed if isinstance(listed, dict) else ())}
    return sorted(
        name
        for name in (p.relative_to(folder).as_posix() for p in folder.rglob("*") if not p.is_dir())
        if name not in own
    )


def inspect_target(out: Path) -> tuple[TargetKind, list[str]]:
    """What `out` is, and the files in it that a build would delete and did not write (for a refusal's message)."""
    if not out.exists() and not out.is_symlink():
        return TargetKind.MISSING, []
    if not out.is_dir():
        return TargetKind.FILE, []
    try:
        entries = sorted(p.name for p in out.iterdir())
    except OSError:
        return TargetKind.FOREIGN, []
    if not entries:
        return TargetKind.EMPTY, []
    foreign = foreign_files(out)
    if foreign is None:
        return TargetKind.FOREIGN, entries
    return (TargetKind.FOREIGN, foreign) if foreign else (TargetKind.PLAN, [])


def check_target(out: Path, force: bool) -> None:
    """Refuse to replace anything but a missing or empty folder or a plan folder, unless `force`.

    Raises:
        TargetRefused: `out` is a file, or a folder that holds files no build of tcmpc wrote (exit 2).
    """
    kind, foreign = inspect_target(out)
    if force or kind in (TargetKind.MISSING, TargetKind.EMPTY, TargetKind.PLAN):
        return
    if kind is TargetKind.FILE:
        raise TargetRefused(str(out), "is a file, not a folder")
    shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
    what = "is not a tcmpc plan folder" if foreign_files(out) is None else "is a plan folder with files of its own"
    raise TargetRefused(str(out), f"{what} (it holds {shown})" if shown else what)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while folders are renamed, so a Ctrl-C lands before or after, never half-way."""
    held = {signal.SIGINT, signal.SIGTERM}
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            path.unlink()


def replace_folder(built: Path, target: Path) -> None:
    """Move `built` to `target`; what was there (a plan, or anything with --force) is deleted once it is replaced."""
    with _signals_deferred():
        if not target.exists() and not target.is_symlink():
            built.rename(target)
            return
        old = target.parent / f".{target.name}.old-{os.getpid()}"
        target.rename(old)
        try:
            built.rename(target)
        except BaseException:
            old.rename(target)
            raise
        _remove(old)


# --- the stages --------------------------------------------------------------------------------------------------


def _linted(task_path: str | Path, log: Log) -> Task:
    """The task of a file without lint errors; its warnings are logged."""
    task, diagnostics = lint_file(str(task_path))
    if task is None or has_errors(diagnostics):
        raise LintFailed(diagnostics, task.source.text if task is not None else _read_text(Path(task_path)))
    for d in diagnostics:
        log(str(d))
    return task


def _read_text(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None


def _check_writable(out: Path) -> None:
    """Fail before planning, not after, when the plan cannot be written."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{out}: cannot write the plan folder there ({exc.strerror})") from None
    if not os.access(out.parent, os.W_OK):
        raise UsageError(f"{out}: cannot write the plan folder there ({out.parent} is not writable)")


def _chosen_formats(formats: tuple[str, ...] | None, task: Task) -> tuple[str, ...]:
    chosen = tuple(formats or task.output.formats)
    unknown = [f for f in chosen if f not in OUTPUT_FORMATS]
    if unknown:
        raise UsageError(f"unknown format(s) {', '.join(unknown)} (known: {', '.join(OUTPUT_FORMATS)})")
    if "ros2" in chosen:
        from tcmpc.backends.ros2 import require_rosbags

        require_rosbags()
    return chosen


def _write_folder(
    cell: Workcell,
    plan: TaskPlan,
    timed: TimedTask,
    trajectory: Trajectory,
    certificate: Certificate,
    out: Path,
    formats: tuple[str, ...],
    task_path: str | Path,
    planning_time: float | None,
    reference: TaskReference | None,
) -> list[str]:
    """Export into a staging folder beside `out`, then move it into place; on any failure nothing is changed."""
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
            cell, plan, timed, trajectory, certificate, staging, formats, task_text, planning_time, reference
        )
        replace_folder(staging, out)
    except OSError as exc:
        with _signals_deferred():
            _remove(staging)
        raise UsageError(
            f"{out}: writing the plan folder failed ({exc.strerror or exc}); nothing was changed"
        ) from None
    except BaseException:  # a Ctrl-C or a bug: no half-written folder stays behind
        with _signals_deferred():
            _remove(staging)
        raise
    return written


def _person_summary(name: str, figures: dict) -> str:
    """One person's figures for the build's summary: the closest approach and the least margin above S_p."""
    return (
        f"{name} {figures['separation_min']:.3f} m at the closest, least margin {figures['margin_min'] * 1000:.0f} mm "
        f"above S_p {figures['protective_distance']:.3f} m ({figures['body']}, t = {figures['time']:.3f} s)"
    )


def _reference(cell: Workcell, plan: TaskPlan, timed: TimedTask, log: Log) -> TaskReference:
    """T*_smooth of the timed task.

    Raises:
        NoPlanFound: the transcription finds no minimum-time law on a piece (exit 3).
    """
    from tcmpc.timelaw.transcription import ReferenceFailed, task_reference

    try:
        smooth = task_reference(cell, plan, timed)
    except ReferenceFailed as exc:
        raise NoPlanFound(f"no reference minimum time (--reference): {exc}") from None
    log(f"reference T*_smooth {smooth.duration:.3f} s: T / T*_smooth = {timed.duration / smooth.duration:.4f}")
    return smooth


def _tilt_text(largest: dict) -> str:
    """One segment's largest tool tilt for the build's summary, e.g. "segment 2 11.8 deg (bound 15 deg)"."""
    bound = f" (bound {largest['max_tilt']:g} deg)" if largest["max_tilt"] is not None else ""
    return f"segment {largest['segment']} {largest['value']:.1f} deg{bound}"


def build(
    task_path: str | Path,
    out: str | Path,
    *,
    seed: int | None = None,
    time_limit: float | None = None,
    formats: tuple[str, ...] | None = None,
    rate: float | None = None,
    record_times: bool = False,
    force: bool = False,
    reference: bool = False,
    log: Log = lambda _: None,
    progress=None,
) -> BuildResult:
    """Compile a task file into a plan folder.

    `out` must be missing, an empty folder or a plan folder (its files are replaced), unless `force`. `seed`,
    `time_limit` [s] and `rate` [Hz] override the task's settings and must be within the same ranges. With
    `reference`, T*_smooth (`tcmpc.timelaw.transcription`: the minimum time under every limit) is computed for
    every piece and recorded in plan.json; it is slow.

    Raises:
        UsageError: the task file is missing, an argument is out of range, or `out` cannot be written or is refused
            (TargetRefused) (exit 2).
        LintFailed: the task has lint errors (exit 1).
        NoPlanFound: no plan or no feasible timing was found (exit 3).
        CertificateFailed: the trajectory failed its certificate (exit 4); nothing is exported.
    """
    single_threaded()
    out = Path(out)
    check_option("--seed", seed, SEED)
    check_option("--time-limit", time_limit, TIME_LIMIT)
    check_option("--rate", rate, RATE)
    check_target(out, force)
    task = _linted(task_path, log)
    formats = _chosen_formats(formats, task)
    check_rate(rate or task.output.rate, "--rate" if rate else "output.rate")
    _check_writable(out)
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
    trajectory = compliant_references(cell, join(timed, cell.robot))
    log(f"time law: {timed.duration:.3f} s (time-optimal {timed.time_optimal_duration:.3f} s)")
    try:
        certificate = certify(cell, trajectory)
    except CertificateUnsupported as exc:
        raise NoCertificate(str(exc)) from None
    if not certificate.passed:
        raise CertificateFailed(certificate, trajectory.rate)
    log(
        f"certificate passed: task error {certificate.task_error_max.value:.2e} m, clearance margin "
        f"{certificate.clearance_min.value * 1000:.1f} mm"
    )
    for line in summary_lines(timed, certificate, cell.scene.clearance):
        log(line)
    for held in held_targets(cell.task, cell.robot, trajectory.s, trajectory.segment, trajectory.q, trajectory.qd):
        log(
            f"speed target {held.target:g} m/s held within 1 % over {100 * held.fraction:.1f} % of segment "
            f"{held.segment + 1}"
        )
    if certificate.people:
        log("people: " + "; ".join(_person_summary(name, f) for name, f in certificate.people.items()))
    if certificate.tool_tilt_by_segment:
        log("tool tilt per segment: " + ", ".join(_tilt_text(d) for d in certificate.tool_tilt_by_segment))
    smooth = _reference(cell, plan, timed, log) if reference else None
    written = _write_folder(
        cell,
        plan,
        timed,
        trajectory,
        certificate,
        out,
        formats,
        task_path,
        planning_time if record_times else None,
        smooth,
    )
    return BuildResult(out, cell, plan, timed, trajectory, certificate, tuple(written), planning_time)
