"""Batch builds on a Dask distributed cluster (`tcmpc build ... --scheduler tcp://host:8786`, `tcmpc[dask]`).

Each task travels with its job: the task file's bytes and those of the URDF it names by a relative path (a URDF
named by an absolute path must exist on the workers at that path). A worker builds the task in a temporary
folder of its own and sends the plan folder back as the bytes of a tar archive; it is unpacked here beside its
target and moved into place as a local build's folder is, so the folder appears whole or not at all. A task's
build is a pure function of its bytes and the options: a cluster writes the same bytes as a local build.
"""

from __future__ import annotations

import io
import os
import tarfile
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path, PurePosixPath
from typing import Any

from tcmpc.batch import Done, Job, Options, Outcome, Status, build_job, check_targets, settle, trials, write_record
from tcmpc.errors import TcmpcError, UsageError


@dataclass(frozen=True)
class Parcel:
    """What a worker needs to build a task: its file's name and bytes, and robot files by their path relative to
    the task file's folder (POSIX, may go up with `..`)."""

    job: Job
    task_file: str
    task_bytes: bytes
    robot_files: tuple[tuple[str, bytes], ...]


def parcel(job: Job) -> Parcel:
    """The task of `job` with the robot file it loads, read here (a file that cannot be read stays behind: the
    worker's build then reports it missing)."""
    from tcmpc.task.loader import load_task

    robot_files: list[tuple[str, bytes]] = []
    loaded, _ = load_task(job.task)
    urdf = loaded.robot.urdf if loaded is not None else None
    if urdf is not None and not os.path.isabs(urdf):
        try:
            robot_files.append((Path(urdf).as_posix(), (job.task.parent / urdf).read_bytes()))
        except OSError:
            pass
    return Parcel(job, job.task.name, job.task.read_bytes(), tuple(robot_files))


def build_parcel(item: Parcel, options: Options) -> tuple[Outcome, bytes | None]:
    """On a worker: build the task in a temporary folder; its outcome and the plan folder as tar bytes (None when
    the build made no plan)."""
    with tempfile.TemporaryDirectory(prefix="tcmpc-") as scratch:
        ups = max((PurePosixPath(name).parts.count("..") for name, _ in item.robot_files), default=0)
        task_dir = Path(scratch, *(["task"] * (ups + 1)))  # deep enough for the robot files' `..`
        task_dir.mkdir(parents=True)
        (task_dir / item.task_file).write_bytes(item.task_bytes)
        for name, data in item.robot_files:
            target = task_dir / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        folder = Path(scratch, "plans", item.job.name)
        local = Job(task_dir / item.task_file, item.job.name, folder)
        outcome = build_job(local, replace(options, force=False))
        archive = _pack(folder) if outcome.status is Status.OK else None
    message = outcome.message.replace(str(task_dir / item.task_file), str(item.job.task))
    return replace(outcome, job=item.job, message=message.replace(str(folder), str(item.job.folder))), archive


def _pack(folder: Path) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w") as tar:
        tar.add(folder, arcname=".")
    return buffer.getvalue()


def install(archive: bytes, target: Path, force: bool, record: dict[str, Any] | None = None) -> None:
    """Unpack a plan folder beside `target` and move it into place (as a local build does; nothing half-written),
    with a portfolio's `record` added to its plan.json."""
    from tcmpc.build import _remove, _signals_deferred, check_target, replace_folder

    check_target(target, force)
    staging = target.parent / f".{target.name}.tmp-{os.getpid()}"
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        if staging.exists():
            _remove(staging)
        staging.mkdir()
        with tarfile.open(fileobj=io.BytesIO(archive), mode="r") as tar:
            tar.extractall(staging, filter="data")
        if record is not None:
            write_record(staging, record)
        replace_folder(staging, target)
    except BaseException:
        with _signals_deferred():
            _remove(staging)
        raise


def run_on_cluster(scheduler: str, jobs: Sequence[Job], options: Options, done: Done) -> list[Outcome]:
    """Build every job (every seed of each, with a portfolio) on the Dask cluster at `scheduler`, in the jobs'
    order, and write their plan folders here.

    Raises:
        UsageError: Dask is not installed, or the scheduler cannot be reached (exit 2).
    """
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise UsageError("--scheduler needs Dask distributed: pip install 'tcmpc[dask]'") from None

    to_send, outcomes = check_targets(jobs, options, done)  # a refused target is told before anything is sent
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise UsageError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})") from None
    received: dict[str, dict[int, tuple[Outcome, bytes | None]]] = {}
    with client:
        futures = {}
        for k, job in enumerate(to_send):
            item = parcel(job)
            for trial in trials(job, options):
                key = f"tcmpc-build-{job.name}-{k}" + ("" if options.seeds is None else f"-seed-{trial.options.seed}")
                futures[client.submit(build_parcel, item, trial.options, pure=False, key=key)] = trial
        try:
            for future in as_completed(futures):
                trial = futures[future]
                job = trial.job
                if options.seeds is None:
                    outcomes[job.name] = _received(future, job, options)
                else:
                    seed = trial.options.seed
                    assert seed is not None  # every trial of a portfolio has its seed
                    group = received.setdefault(job.name, {})
                    group[seed] = _result(future, job)
                    if len(group) < len(options.seeds):
                        continue
                    outcomes[job.name] = _settled(job, options, group)
                done(outcomes[job.name])
        except BaseException:
            client.cancel(list(futures))
            raise
    return [outcomes[job.name] for job in jobs]


def _result(future, job: Job) -> tuple[Outcome, bytes | None]:
    """A future's outcome and plan folder archive; a failed future (KilledWorker) is a failed task."""
    try:
        return future.result()
    except Exception as exc:  # the worker died (KilledWorker) or the job could not run there
        return Outcome(job, Status.INTERNAL, f"its build on the cluster failed: {type(exc).__name__}: {exc}"), None


def _received(future, job: Job, options: Options) -> Outcome:
    """The outcome of a job's future, its plan folder written here."""
    outcome, archive = _result(future, job)
    if archive is None:
        return outcome
    return _installed(outcome, job, lambda: install(archive, job.folder, options.force))


def _settled(job: Job, options: Options, group: dict[int, tuple[Outcome, bytes | None]]) -> Outcome:
    """A portfolio's outcome once all its seeds came back, the kept seed's plan folder written here."""

    def install_kept(seed: int, record: dict[str, Any]) -> None:
        archive = group[seed][1]
        assert archive is not None  # a kept seed built a plan
        install(archive, job.folder, options.force, record)

    return settle(job, options, {seed: outcome for seed, (outcome, _) in group.items()}, install_kept)


def _installed(outcome: Outcome, job: Job, write) -> Outcome:
    try:
        write()
    except TcmpcError as exc:
        return Outcome(job, Status.USAGE, str(exc))
    except OSError as exc:
        return Outcome(job, Status.USAGE, f"{job.folder}: writing the plan folder failed ({exc}); nothing was changed")
    return outcome
