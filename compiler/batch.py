"""`tcmpc build` of many tasks: each into its own plan folder `OUT/<task name>/`, sequentially or on a process pool.

Each task's build is the single-task build of tcmpc.build (atomic, refusing what it refuses), run as a pure function
of the task file and the options: a pool gives the same bytes as a sequential build. One failing task does not stop
the others; the batch's status is the worst of its tasks' (`Status.severity`). A Ctrl-C stops the workers; a task
whose folder was not complete leaves no folder behind (an older plan stays). With a seed portfolio (`Options.seeds`,
tcmpc.portfolio) each seed of a task is a build of its own, into a staging folder beside the task's folder; once
all of a task's seeds have ended, the best plan is moved into place with its portfolio record.

This module imports the build pipeline only where a task is built: collecting and naming tasks (what `tcmpc lint`
uses for folders) stays quick to import.
"""

from __future__ import annotations

import enum
import glob
import os
import re
import shutil
import signal
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from tcmpc.errors import TcmpcError, UsageError

#: A task file in a folder: a .yaml or .yml file whose top level has the `tcmpc:` format key (other YAML files a
#: folder of tasks may hold, CI or editor settings, are passed over). A file named on the command line is always taken.
TASK_SUFFIXES = (".yaml", ".yml")
_FORMAT_KEY = re.compile(r"^tcmpc\s*:", re.MULTILINE)


def is_task_file(path: Path) -> bool:
    """Whether `path` looks like a task file: a YAML file with a top-level `tcmpc:` key."""
    if path.suffix not in TASK_SUFFIXES or not path.is_file():
        return False
    try:
        return _FORMAT_KEY.search(path.read_text(encoding="utf-8", errors="replace")) is not None
    except OSError:
        return False


def collect_tasks(arguments: Iterable[str | Path]) -> list[Path]:
    """The task files named by command-line arguments: files as given, folders' task files (not recursive), sorted.

    Raises:
        UsageError: an argument does not exist, or a folder holds no task file (exit 2).
    """
    found: list[Path] = []
    for argument in arguments:
        path = Path(argument)
        if path.is_dir():
            inside = sorted(p for p in path.iterdir() if is_task_file(p))
            if not inside:
                raise UsageError(
                    f"{path}: no task file in this folder (a task file is a .yaml file with a top-level `tcmpc:` key)"
                )
            found += inside
        elif path.exists():
            found.append(path)
        else:
            raise UsageError(f"{path}: no such file or folder")
    unique: list[Path] = []
    for path in found:  # a file named twice (itself and through its folder) is built once
        if path.resolve() not in {p.resolve() for p in unique}:
            unique.append(path)
    return unique


def task_name(path: Path) -> str:
    """The name a task's plan folder gets: the task's `name`, else its file's stem (also for a file that does not
    load: its build then fails with its lint errors)."""
    from tcmpc.task.loader import load_task

    task, _ = load_task(path)
    return task.title if task is not None else path.stem


# --- the batch's value types -------------------------------------------------------------------------------------


class Status(enum.Enum):
    """How one task's build ended."""

    OK = "ok"
    CACHED = "cached"
    LINT = "lint errors"
    USAGE = "refused"
    NO_PLAN = "no plan"
    CERTIFICATE = "certificate failed"
    INTERRUPTED = "interrupted"
    INTERNAL = "internal error"

    @property
    def severity(self) -> int:
        """Rank for the batch exit status: the highest of its tasks wins (a cached plan ranks as a built one)."""
        return _SEVERITY[self]


#: From best to worst. A Ctrl-C is not a task's result but the batch's end: it ranks last so that it wins.
_SEVERITY = {
    Status.OK: 0,
    Status.CACHED: 0,
    Status.LINT: 1,
    Status.USAGE: 2,
    Status.NO_PLAN: 3,
    Status.CERTIFICATE: 4,
    Status.INTERNAL: 5,
    Status.INTERRUPTED: 6,
}


@dataclass(frozen=True)
class Options:
    """The build options every task of a batch gets (None: the task's own setting)."""

    seed: int | None = None
    time_limit: float | None = None
    formats: tuple[str, ...] | None = None
    rate: float | None = None
    record_times: bool = False
    force: bool = False
    seeds: tuple[int, ...] | None = None  # a seed portfolio: each seed is built, the best kept (tcmpc.portfolio)

    def keywords(self) -> dict[str, Any]:
        """The options as `tcmpc.build.build`'s keyword arguments (the fields are named as its parameters)."""
        return {k: v for k, v in asdict(self).items() if k != "seeds"}


@dataclass(frozen=True)
class Job:
    """One task of a batch: its file, its name and the plan folder it is built into."""

    task: Path
    name: str
    folder: Path


@dataclass(frozen=True)
class Outcome:
    """How one task's build ended, with its figures when it produced a plan."""

    job: Job
    status: Status
    message: str = ""
    duration: float | None = None  # [s] of the trajectory
    time_optimal: float | None = None  # [s]
    stops: int | None = None  # rests inside the trajectory the task does not ask for (plan.json's stops.added)
    planning_time: float | None = None  # [s], wall clock
    cpu_time: float | None = None  # [s], CPU time of the whole build (to schedule the next batch; not in plans)


def plan_jobs(tasks: Sequence[Path], out: Path) -> list[Job]:
    """One job per task, into `out/<task name>/`.

    Raises:
        UsageError: two tasks have the same name (their folders would collide), naming both files (exit 2).
    """
    jobs: list[Job] = []
    by_name: dict[str, Path] = {}
    for path in tasks:
        name = task_name(path)
        if name in by_name:
            raise UsageError(
                f"{by_name[name]} and {path} are both named {name!r}: each task is built into {out}/<task name>/; "
                "give one of them another `name:`"
            )
        if not name or name in (".", "..") or "/" in name or os.sep in name:
            raise UsageError(f"{path}: the task name {name!r} cannot be a folder name; give it another `name:`")
        by_name[name] = path
        jobs.append(Job(path, name, out / name))
    return jobs


# --- one task ----------------------------------------------------------------------------------------------------


def build_job(job: Job, options: Options) -> Outcome:
    """Build one task into its folder and say how it ended (never raises but for a Ctrl-C)."""
    from tcmpc.build import CertificateFailed, LintFailed, NoCertificate
    from tcmpc.build import build as build_task

    started = time.process_time()
    try:
        result = build_task(job.task, job.folder, **options.keywords())
    except LintFailed as exc:
        first = next((d for d in exc.diagnostics if d.severity == "error"), None)
        return Outcome(job, Status.LINT, f"{exc}" + (f"; first: {first}" if first else ""))
    except UsageError as exc:
        return Outcome(job, Status.USAGE, str(exc))
    except (CertificateFailed, NoCertificate) as exc:
        return Outcome(job, Status.CERTIFICATE, str(exc))
    except TcmpcError as exc:
        return Outcome(job, Status.NO_PLAN, str(exc))
    except Exception as exc:  # a bug in tcmpc: this task fails, the others go on
        import traceback

        return Outcome(job, Status.INTERNAL, f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
    stops = sum(not stop.asked for stop in result.timed.stops)
    return Outcome(
        job,
        Status.OK,
        duration=result.timed.duration,
        time_optimal=result.timed.time_optimal_duration,
        stops=stops,
        planning_time=result.planning_time,
        cpu_time=time.process_time() - started,
    )


def _worker_start() -> None:
    """A pool worker leaves Ctrl-C to the main process, and turns the SIGTERM it is stopped with into the
    KeyboardInterrupt a build cleans its staging folder up on."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _interrupt)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


# --- many tasks --------------------------------------------------------------------------------------------------


def default_jobs() -> int:
    """The machine's cores."""
    return os.cpu_count() or 1


Done = Callable[[Outcome], None]
#: Builds jobs somewhere, telling each outcome to `done` as it ends; the outcomes in the jobs' order.
Runner = Callable[[Sequence[Job], Done], list[Outcome]]


@dataclass(frozen=True)
class Trial:
    """One build of a batch: a task's job with the options of one seed, built into `folder` (the job's folder, or
    with a portfolio, the seed's folder inside the task's staging folder)."""

    job: Job
    options: Options
    folder: Path


def seeds_folder(job: Job) -> Path:
    """The staging folder the seeds of a task's portfolio are built in, beside its folder (see remove_staging)."""
    return job.folder.parent / f".{job.name}.tmp-seeds-{os.getpid()}"


def trials(job: Job, options: Options) -> list[Trial]:
    """The builds of a job: one, or one per seed of the portfolio."""
    if options.seeds is None:
        return [Trial(job, options, job.folder)]
    return [
        Trial(job, replace(options, seed=seed, seeds=None), seeds_folder(job) / f"seed-{seed}")
        for seed in options.seeds
    ]


def build_trial(trial: Trial) -> Outcome:
    """Build one trial (in a pool worker)."""
    return build_job(Job(trial.job.task, trial.job.name, trial.folder), trial.options)


def longest_first(jobs: Sequence[Job], seconds: Mapping[str, float]) -> list[Job]:
    """The jobs in the order a pool should start them: those of unknown build time [s of CPU] first (as given),
    then the others from the longest to the shortest, so that no long build starts last while the other workers
    idle."""
    unknown = [job for job in jobs if job.name not in seconds]
    known = sorted((job for job in jobs if job.name in seconds), key=lambda job: -seconds[job.name])
    return unknown + known


#: Installs the plan of the kept seed (the seed, plan.json's portfolio record) into its task's folder.
Install = Callable[[int, dict[str, Any]], None]


def settle(job: Job, options: Options, by_seed: Mapping[int, Outcome], install: Install) -> Outcome:
    """A task's outcome once every seed of its portfolio has ended: the kept seed's plan installed (`install`),
    or, when no seed gave a plan, the least severe failure (of the lowest seed)."""
    from tcmpc import portfolio

    results = [_seed_result(seed, by_seed[seed], options, job) for seed in sorted(by_seed)]
    choice = portfolio.choose(results)
    if choice.kept is None:
        seed, failed = min(by_seed.items(), key=lambda item: (item[1].status.severity, item[0]))
        return Outcome(job, failed.status, f"{choice.why}; seed {seed}: {_first_line(failed, job)}")
    try:
        install(choice.kept, portfolio.record(results, choice))
    except TcmpcError as exc:
        return Outcome(job, Status.USAGE, str(exc))
    except OSError as exc:
        return Outcome(job, Status.USAGE, f"{job.folder}: writing the plan folder failed ({exc}); nothing was changed")
    kept = by_seed[choice.kept]
    spent = sum(o.cpu_time for o in by_seed.values() if o.cpu_time is not None)
    return replace(kept, job=job, message=choice.why, cpu_time=spent)


def _first_line(outcome: Outcome, job: Job) -> str:
    """A seed's message as its task's: its first line, naming the task's folder rather than the seed's."""
    lines = outcome.message.splitlines()
    return (lines[0] if lines else "").replace(str(outcome.job.folder), str(job.folder))


def _seed_result(seed: int, outcome: Outcome, options: Options, job: Job):
    from tcmpc.portfolio import SeedResult

    ok = outcome.status is Status.OK
    return SeedResult(
        seed,
        ok,
        outcome.status.value,
        duration=outcome.duration,
        time_optimal=outcome.time_optimal,
        stops=outcome.stops,
        planning_time=outcome.planning_time if options.record_times else None,
        message="" if ok else _first_line(outcome, job),
    )


def write_record(folder: Path, record: dict[str, Any]) -> None:
    """Add the portfolio record to the plan.json of a plan folder (its last key; the others keep their bytes)."""
    from tcmpc.manifest import read_manifest, write_manifest

    content = read_manifest(folder)
    content["portfolio"] = record
    write_manifest(folder, content)


def check_targets(jobs: Sequence[Job], options: Options, done: Done) -> tuple[list[Job], dict[str, Outcome]]:
    """The jobs whose folders may be written, and the refused ones' outcomes (told to `done`), before any build."""
    from tcmpc.build import check_target

    allowed: list[Job] = []
    refused: dict[str, Outcome] = {}
    for job in jobs:
        try:
            check_target(job.folder, options.force)
            allowed.append(job)
        except UsageError as exc:
            refused[job.name] = Outcome(job, Status.USAGE, str(exc))
            done(refused[job.name])
    return allowed, refused


def _install_here(job: Job, options: Options) -> Install:
    """Move the kept seed's folder from the staging folder into the task's folder, with its portfolio record."""

    def install(seed: int, record: dict[str, Any]) -> None:
        from tcmpc.build import check_target, replace_folder

        built = seeds_folder(job) / f"seed-{seed}"
        write_record(built, record)
        check_target(job.folder, options.force)
        replace_folder(built, job.folder)

    return install


def run(jobs: Sequence[Job], options: Options, workers: int, done: Done = lambda _: None) -> list[Outcome]:
    """Build every job (every seed of each, with a portfolio), `workers` at a time; the outcomes in the jobs' order.
    `done` is told each task's outcome as it ends (with a portfolio: once all its seeds have).

    With one worker (or one build) the builds run in this process; else on a pool of processes (tcmpc.pool) in
    which a worker that dies fails only the build it was running.

    Raises:
        KeyboardInterrupt: after the workers were stopped and their unfinished folders removed.
    """
    outcomes: dict[str, Outcome] = {}
    if options.seeds is not None:
        jobs_left, outcomes = check_targets(jobs, options, done)
    else:
        jobs_left = list(jobs)
    by_seed: dict[str, dict[int, Outcome]] = {}

    def ended(trial: Trial, outcome: Outcome) -> None:
        job = trial.job
        if options.seeds is None:
            outcomes[job.name] = outcome
        else:
            seed = trial.options.seed
            assert seed is not None  # every trial of a portfolio has its seed
            group = by_seed.setdefault(job.name, {})
            group[seed] = outcome
            if len(group) < len(options.seeds):
                return
            try:
                outcomes[job.name] = settle(job, options, group, _install_here(job, options))
            finally:
                shutil.rmtree(seeds_folder(job), ignore_errors=True)
        done(outcomes[job.name])

    work = [trial for job in jobs_left for trial in trials(job, options)]
    try:
        if workers <= 1 or len(work) <= 1:
            for trial in work:
                ended(trial, build_trial(trial))
        else:
            _run_pool(work, workers, ended)
    except KeyboardInterrupt:
        for job in jobs:
            remove_staging(job.folder)
        raise
    return [outcomes[job.name] for job in jobs]


def build_all(
    jobs: Sequence[Job],
    options: Options,
    workers: int,
    out: Path,
    use_cache: bool = True,
    done: Done = lambda _: None,
    runner: Runner | None = None,
) -> list[Outcome]:
    """`run` (or `runner`, e.g. tcmpc.cluster's), but for the tasks whose plan folders are up to date by `out`'s
    cache (tcmpc.cache): those are told as cached and not built. The others start longest first, by the CPU
    times of their builds the cache recorded. The cache is brought up to date once every build has ended
    (`use_cache` False: every task is built, and still recorded); after a Ctrl-C it is left as it was."""
    from tcmpc import cache

    entries = cache.read(out)
    keys = {job.name: cache.build_key(job.task, options) for job in jobs}
    outcomes: dict[str, Outcome] = {}
    for job in jobs:
        if use_cache and cache.is_fresh(entries, job.name, keys[job.name], job.folder):
            outcomes[job.name] = _cached(job)
            done(outcomes[job.name])
    remaining = longest_first([job for job in jobs if job.name not in outcomes], cache.cpu_times(entries))
    if runner is None:
        built = run(remaining, options, workers, done)
    else:
        built = runner(remaining, done) if remaining else []
    for outcome in built:
        outcomes[outcome.job.name] = outcome
        if outcome.status is Status.OK:
            cache.record(entries, outcome.job.name, keys[outcome.job.name], outcome.job.folder, outcome.cpu_time)
        else:
            entries.pop(outcome.job.name, None)
    cache.write(out, entries)
    return [outcomes[job.name] for job in jobs]


def _cached(job: Job) -> Outcome:
    """A cached task's outcome, with the figures its plan.json holds."""
    import json

    from tcmpc.manifest import FILE as MANIFEST

    content = json.loads((job.folder / MANIFEST).read_text(encoding="utf-8"))
    return Outcome(
        job,
        Status.CACHED,
        duration=content.get("duration"),
        time_optimal=content.get("time_optimal_duration"),
        stops=content.get("stops", {}).get("added"),
        planning_time=content.get("planner", {}).get("planning_time"),
    )


def _run_pool(work: Sequence[Trial], workers: int, ended: Callable[[Trial, Outcome], None]) -> None:
    from tcmpc.pool import WorkerDied, run_pool

    def told(index: int, result: Outcome | WorkerDied) -> None:
        trial = work[index]
        if isinstance(result, WorkerDied):  # killed, out of memory: this task failed, the others go on
            remove_staging(trial.folder)
            result = Outcome(Job(trial.job.task, trial.job.name, trial.folder), Status.INTERNAL, f"{result}")
        ended(trial, result)

    run_pool(work, workers, build_trial, told, initializer=_worker_start)


def remove_staging(folder: Path) -> None:
    """Remove staging folders a stopped build of `folder` may have left beside it (`.NAME.tmp-PID`, and a
    portfolio's `.NAME.tmp-seeds-PID`)."""
    parent = folder.parent
    if not parent.is_dir():
        return
    for staging in parent.glob(f".{glob.escape(folder.name)}.tmp-*"):
        shutil.rmtree(staging, ignore_errors=True)


def worst(outcomes: Iterable[Outcome]) -> Status:
    """The batch's status: its worst task's (OK for no task)."""
    return max((o.status for o in outcomes), key=lambda s: s.severity, default=Status.OK)


def summary(outcomes: Sequence[Outcome], wall: float | None = None) -> str:
    """The table a batch ends with: one row per task (duration, T/T*, stops, planning time)."""
    header = ("task", "status", "duration [s]", "T/T*", "stops", "planning [s]")
    rows = [header]
    for o in outcomes:
        ratio = o.duration / o.time_optimal if o.duration is not None and o.time_optimal else None
        rows.append(
            (
                o.job.name,
                o.status.value,
                _number(o.duration, ".3f"),
                _number(ratio, ".3f"),
                "" if o.stops is None else str(o.stops),
                _number(o.planning_time, ".2f"),
            )
        )
    widths = [max(len(r[c]) for r in rows) for c in range(len(header))]
    lines = [
        "  ".join(cell.ljust(w) if c < 2 else cell.rjust(w) for c, (cell, w) in enumerate(zip(r, widths))) for r in rows
    ]
    counts: dict[str, int] = {}
    for o in outcomes:
        counts[o.status.value] = counts.get(o.status.value, 0) + 1
    tail = ", ".join(f"{n} {status}" for status, n in counts.items())
    lines.append(f"{len(outcomes)} task(s): {tail}" + (f" in {wall:.1f} s" if wall is not None else ""))
    return "\n".join(lines)


def _number(value: float | None, spec: str) -> str:
    return "" if value is None else format(value, spec)
