"""The `tcmpc` command line: lint, build, verify, plan, ik, schema.

Every command exits with a code of the one table EXIT_MEANINGS, which each command's --help prints. Nothing a
task file or an option can cause ends in a traceback: tcmpc's own errors become a message and their exit code, a
Ctrl-C exits 130 with no partial output left; any other exception is a bug in tcmpc, told in one line, its
traceback written to a file the line names.
"""

from __future__ import annotations

import enum
import os
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path

import click

from tcmpc import __version__
from tcmpc.errors import OptionOutOfRange, TcmpcError, UsageError
from tcmpc.lint.report import FORMATS
from tcmpc.options import RATE, SEED, TIME_LIMIT, FieldRange
from tcmpc.task.model import DEFAULT_FORMATS, OUTPUT_FORMATS


class ExitCode(enum.IntEnum):
    """The exit status of every command."""

    OK = 0
    LINT = 1
    USAGE = 2
    NO_PLAN = 3
    CERTIFICATE = 4
    SIMULATION = 5
    INTERRUPTED = 130
    INTERNAL = 101


EXIT_MEANINGS = {
    ExitCode.OK: "success",
    ExitCode.LINT: "the task file has lint errors",
    ExitCode.USAGE: "usage: a bad option or argument, a missing file, a folder that is not a plan, "
    "an output folder refused",
    ExitCode.NO_PLAN: "no plan: no start configuration, no path found, no feasible timing, a cycle not closed",
    ExitCode.CERTIFICATE: "the certificate failed (a build then exports nothing)",
    ExitCode.SIMULATION: "`tcmpc simulate`: a tolerance the task sets (simulation.tolerance) was exceeded",
    ExitCode.INTERRUPTED: "interrupted (Ctrl-C); no partial output is left",
    ExitCode.INTERNAL: "internal error of tcmpc; its traceback is written to a file the message names",
}


def _epilog(*examples: str) -> str:
    """The end of a command's --help: examples, then the exit codes (`\\b` keeps click from rewrapping them)."""
    lines = ["\b", "Examples:", *(f"  {e}" for e in examples), "", "\b", "Exit codes:"]
    lines += [f"  {int(code):>3}  {meaning}" for code, meaning in EXIT_MEANINGS.items()]
    lines += ["", "Documentation: docs/cli.md in the tcmpc sources."]
    return "\n".join(lines)


# --- errors and interrupts: one place for every command ------------------------------------------------------------


def _exit_code(exc: TcmpcError, command: str) -> ExitCode:
    """The exit code of one of tcmpc's own errors raised by `command`."""
    if isinstance(exc, UsageError):
        return ExitCode.USAGE
    from tcmpc.build import CertificateFailed, LintFailed, NoCertificate

    if isinstance(exc, LintFailed):
        return ExitCode.LINT
    if isinstance(exc, (CertificateFailed, NoCertificate)):
        return ExitCode.CERTIFICATE
    return {"lint": ExitCode.LINT, "verify": ExitCode.CERTIFICATE}.get(command, ExitCode.NO_PLAN)


def _write_traceback(command: str, params: dict, told: str | None = None) -> Path | None:
    """Write the current exception's traceback (or `told`, one a worker process sent) into the temp folder; its
    path, or None if it could not be written."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    unique = "" if told is None else f"-{time.perf_counter_ns()}"  # a batch may write several in one second
    path = Path(tempfile.gettempdir()) / f"tcmpc-{command}-{stamp}-{os.getpid()}{unique}.txt"
    given = ", ".join(f"{k}={v!r}" for k, v in params.items())
    text = f"tcmpc {__version__}, command `tcmpc {command}` ({given})\n\n{told or traceback.format_exc()}"
    try:
        path.write_text(text, encoding="utf-8")
    except OSError:
        return None
    return path


class _Command(click.Command):
    """A command whose errors end in a message and an exit code of EXIT_MEANINGS, never in a traceback."""

    def invoke(self, ctx: click.Context):
        name = self.name or "tcmpc"
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.ClickException, click.Abort):
            raise
        except UsageError as exc:
            raise click.UsageError(str(exc), ctx) from None
        except TcmpcError as exc:
            click.echo(f"tcmpc: {exc}", err=True)
            ctx.exit(_exit_code(exc, name))
        except KeyboardInterrupt:
            left = "; no partial plan folder is left (an older plan stays until a new one is complete)"
            click.echo(f"tcmpc: interrupted{left if name == 'build' else ''}", err=True)
            ctx.exit(ExitCode.INTERRUPTED)
        except Exception as exc:  # a bug in tcmpc: one line here, the traceback in a file
            path = _write_traceback(name, ctx.params)
            where = f"the traceback is in {path}" if path else "the traceback follows\n" + traceback.format_exc()
            summary = " ".join(str(exc).split())  # one line, however the exception words it
            summary = summary if len(summary) <= 200 else summary[:200] + " ..."
            click.echo(
                f"tcmpc {__version__}: internal error in `tcmpc {name}`: {type(exc).__name__}: {summary}; {where}",
                err=True,
            )
            ctx.exit(ExitCode.INTERNAL)


class _Group(click.Group):
    command_class = _Command


# --- option types: the task format's ranges ----------------------------------------------------------------------


class _InRange(click.ParamType):
    """A number within the range of the task-file setting it overrides (`then` may refuse more)."""

    def __init__(self, allowed: FieldRange, kind: type = float, then: Callable[[float, str], None] | None = None):
        self.allowed = allowed
        self.kind = kind
        self.then = then
        self.name = "integer" if kind is int else "number"

    def convert(self, value, param, ctx):
        if isinstance(value, self.kind) and not isinstance(value, bool):
            number = value
        else:
            try:
                number = self.kind(str(value).strip())
            except ValueError:
                self.fail(f"{value!r} is not {'a whole number' if self.kind is int else 'a number'}", param, ctx)
        if not self.allowed.admits(number):
            self.fail(f"{value} is out of range: {self.allowed.describe()}", param, ctx)
        if self.then is not None:
            try:
                self.then(number, param.opts[0] if param else "value")
            except OptionOutOfRange as exc:
                self.fail(f"{value} is too low: {exc.allowed}", param, ctx)
        return number


class _Seeds(click.ParamType):
    """Seeds of a portfolio: a range, a comma-separated list, or both (tcmpc.portfolio.parse_seeds)."""

    name = "seeds"

    def convert(self, value, param, ctx):
        from tcmpc.portfolio import parse_seeds

        if isinstance(value, tuple):
            return value
        try:
            return parse_seeds(str(value))
        except UsageError as exc:
            self.fail(str(exc), param, ctx)


class _Formats(click.ParamType):
    """A comma-separated list of the output formats."""

    name = "list"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        chosen = tuple(f.strip() for f in str(value).split(",") if f.strip())
        unknown = [f for f in chosen if f not in OUTPUT_FORMATS]
        if not chosen or unknown:
            self.fail(
                f"{', '.join(unknown) or 'nothing'} is not a format (comma-separated from {', '.join(OUTPUT_FORMATS)})",
                param,
                ctx,
            )
        return chosen


def _rate_floor(rate: float, option: str) -> None:
    from tcmpc.build import check_rate  # the time law is slow to import; only a build needs it

    check_rate(rate, option)


class _LazyHelpOption(click.Option):
    """An option whose help text is made when --help shows it (it names a figure of a module slow to import)."""

    def __init__(self, *args, help_text: Callable[[], str], **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.help_text = help_text

    def get_help_record(self, ctx: click.Context):
        self.help = self.help_text()
        return super().get_help_record(ctx)


def _rate_help() -> str:
    from tcmpc.build import MIN_RATE

    return (
        f"Samples per second of the exported tables [Hz]: {RATE.words()}, and at least {MIN_RATE:g} Hz for the "
        f"time law's ramps (default: the task's {RATE.key}, else {RATE.default:g} Hz)."
    )


SEED_HELP = (
    f"Seed of the planner's random generator, an integer {SEED.words()} (default: the task's {SEED.key}, "
    f"else {SEED.default})."
)
TIME_LIMIT_HELP = (
    f"Planning time before giving up [s], {TIME_LIMIT.words()} (default: the task's {TIME_LIMIT.key}, "
    f"else {TIME_LIMIT.default:g} s)."
)


def _seed_option():
    return click.option("--seed", type=_InRange(SEED, int), default=None, metavar="N", help=SEED_HELP)


def _time_limit_option():
    return click.option(
        "--time-limit", type=_InRange(TIME_LIMIT), default=None, metavar="SECONDS", help=TIME_LIMIT_HELP
    )


# --- output --------------------------------------------------------------------------------------------------------


def _read(path: str) -> str | None:
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read(1 << 20)
    except OSError:
        return None


def _show_diagnostics(diagnostics: Iterable, text: str | None) -> None:
    """Diagnostics with their source line, caret and hint, on stderr."""
    from tcmpc.lint import report

    for d in diagnostics:
        click.echo(report.full(d, text), err=True)


@click.group(
    cls=_Group,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 120},
    epilog=_epilog("tcmpc lint task.yaml", "tcmpc build task.yaml -o plan/", "tcmpc verify plan/"),
)
@click.version_option(__version__, prog_name="tcmpc")
def cli() -> None:
    """tcmpc: compile motion-force task files into verified joint trajectories.

    A task file (YAML, format 1) names the robot, the obstacles, the path the tool tip follows and the force it
    presses; `tcmpc build` turns it into a plan folder. `tcmpc COMMAND --help` tells each command's options and
    exit codes.
    """


# --- lint ----------------------------------------------------------------------------------------------------------


@cli.command(
    epilog=_epilog(
        "tcmpc lint examples/whiteboard_smooth.yaml",
        "tcmpc lint --explain --format json task.yaml",
    )
)
@click.argument("tasks", nargs=-1, required=True, metavar="TASK...", type=click.Path())
@click.option(
    "--format",
    "fmt",
    type=click.Choice(list(FORMATS)),
    default=None,
    help="Output format: concise (one line each), full (with the source line, a caret and a hint), json (a list; "
    "an object with --explain), github (annotations) (default: github under GitHub Actions, else full).",
)
@click.option(
    "--explain",
    is_flag=True,
    help="Also tell what tcmpc understood: segments, transition points, subproblems (as far as a file with errors "
    "could be built; in json an `explain` object per file).",
)
def lint(tasks: tuple[str, ...], fmt: str | None, explain: bool) -> None:
    """Check task files without planning: every diagnostic, with its file:line:col, code and a hint.

    A folder stands for its task files: the .yaml and .yml files in it (not in its subfolders) with a top-level
    `tcmpc:` key.
    """
    from tcmpc.lint import report
    from tcmpc.lint.driver import lint_context, lint_file
    from tcmpc.lint.explain import explanation, render
    from tcmpc.task.diagnostics import has_errors

    fmt = fmt or ("github" if os.environ.get("GITHUB_ACTIONS") == "true" else "full")
    everything = []
    explained: dict[str, dict | None] = {}
    if any(Path(t).is_dir() for t in tasks):
        from tcmpc.batch import collect_tasks  # and multiprocessing with it: only for a folder

        tasks = tuple(str(p) for p in collect_tasks(tasks))
    for path in tasks:
        task, diagnostics = lint_file(path)
        everything.extend(diagnostics)
        if fmt in ("concise", "full"):
            for d in diagnostics:
                click.echo(report.full(d, task.source.text if task else _read(path)) if fmt == "full" else str(d))
        elif fmt == "github":
            for d in diagnostics:
                click.echo(report.github(d))
        if explain:
            explained[path] = explanation(lint_context(task)) if task is not None else None
    if fmt == "json":
        click.echo(report.as_json(everything, explained if explain else None))
    else:
        for path, facts in explained.items():
            click.echo(render(facts) if facts else f"{path}: nothing to explain: it does not load as a task")
        if fmt != "github":
            click.echo(report.summary(everything, len(tasks)))
    click.get_current_context().exit(ExitCode.LINT if has_errors(everything) else ExitCode.OK)


# --- build ---------------------------------------------------------------------------------------------------------

#: The build's log line that ends a stage, and what the status line says while the next one runs.
_NEXT_STAGE = {
    "planned": "timing the path",
    "time law": "checking the certificate",
    "certificate": "writing the plan folder",
}


#: Least time between two progress lines on a stream that is not a terminal [s] (a subproblem's first always shows).
PROGRESS_INTERVAL = 1.0


def _progress_text(leaf: int, leaves: int, vertices: int, elapsed: float, subproblem: int, subproblems: int) -> str:
    return (
        f"planning subproblem {subproblem + 1}/{subproblems}: leaf {leaf + 1}/{leaves} reached, "
        f"{vertices} vertices, {elapsed:.1f} s"
    )


class _ProgressLines:
    """The planner's progress as plain lines on stderr, one a PROGRESS_INTERVAL at most (`--progress` without a
    terminal). It only writes: the plan does not depend on it."""

    def __init__(self) -> None:
        self.shown_at = -float("inf")
        self.subproblem = -1

    def __call__(self, leaf: int, leaves: int, vertices: int, elapsed: float, subproblem: int, subproblems: int):
        now = time.monotonic()
        if subproblem == self.subproblem and now - self.shown_at < PROGRESS_INTERVAL:
            return
        self.shown_at, self.subproblem = now, subproblem
        click.echo(_progress_text(leaf, leaves, vertices, elapsed, subproblem, subproblems), err=True)


def _show_progress(flag: bool | None) -> bool:
    """--progress / --no-progress, else progress only when stderr is a terminal."""
    return sys.stderr.isatty() if flag is None else flag


def _progress_option():
    return click.option(
        "--progress/--no-progress",
        default=None,
        help="Show the planner's progress on stderr (leaf reached of total, vertices, elapsed) (default: only when "
        "stderr is a terminal).",
    )


class _Reporter:
    """What a build tells its user: plain lines, and on a terminal a live status line under them; the planner's
    progress in that status line, or as lines of their own (`show_progress` without a terminal)."""

    def __init__(self, quiet: bool, show_progress: bool = False) -> None:
        self.quiet = quiet
        self.status = None
        self.show_progress = show_progress
        self.lines = _ProgressLines() if show_progress and not sys.stderr.isatty() else None
        if not quiet and sys.stderr.isatty():
            from rich.console import Console

            self.console = Console(stderr=True)
            self.status = self.console.status("loading the task")
            self.status.start()

    def log(self, line: str) -> None:
        if self.quiet:
            return
        if self.status is not None:
            self.console.print(line, highlight=False)
            for prefix, text in _NEXT_STAGE.items():
                if line.startswith(prefix):
                    self.status.update(text)
        else:
            click.echo(line)

    def progress(
        self, leaf: int, leaves: int, vertices: int, elapsed: float, subproblem: int, subproblems: int
    ) -> None:
        if not self.show_progress:
            return
        if self.lines is not None:
            self.lines(leaf, leaves, vertices, elapsed, subproblem, subproblems)
        elif self.status is not None:
            self.status.update(_progress_text(leaf, leaves, vertices, elapsed, subproblem, subproblems))

    def stop(self) -> None:
        if self.status is not None:
            self.status.stop()


#: Certificate checks that compare neighbouring samples: a low rate is a likely cause when one of them fails.
_SAMPLE_CHECKS = ("continuity of q", "continuity of q-dot", "force at a transition point")


@cli.command(
    epilog=_epilog(
        "tcmpc build examples/whiteboard_smooth.yaml -o plan/",
        "tcmpc build task.yaml -o plan/ --formats csv,c --rate 500 --seed 3",
        "tcmpc build tasks/ -o plans/ --jobs 2 --seeds 0-7",
    )
)
@click.argument("tasks", nargs=-1, required=True, metavar="TASK...", type=click.Path())
@click.option(
    "-o",
    "--output",
    "out",
    required=True,
    metavar="DIR",
    type=click.Path(),
    help="The plan folder to write: a missing or empty folder, or a plan folder tcmpc wrote (replaced whole, "
    "only once the new plan is complete). Anything else is refused unless --force. With several tasks or a folder "
    "of tasks: the folder that gets one plan folder DIR/<task name>/ per task.",
)
@click.option(
    "--force", is_flag=True, help="Replace the output folder whatever it holds (a file, a folder of other files)."
)
@_seed_option()
@click.option(
    "--seeds",
    type=_Seeds(),
    default=None,
    metavar="LIST",
    help="Build each task with each of these seeds (0-7, 0,3,5 or 0-3,8) and keep the best plan: the fewest stops "
    "added, then the shortest duration, then the lowest seed; plan.json records every seed's figures.",
)
@_time_limit_option()
@click.option(
    "--formats",
    type=_Formats(),
    default=None,
    help=f"Files to write besides plan.json, comma-separated from {', '.join(OUTPUT_FORMATS)} (default: the "
    f"task's output.formats, else {','.join(DEFAULT_FORMATS)}).",
)
@click.option(
    "--rate",
    cls=_LazyHelpOption,
    help_text=_rate_help,
    type=_InRange(RATE, float, _rate_floor),
    default=None,
    metavar="HZ",
)
@click.option(
    "--record-times",
    is_flag=True,
    help="Record wall-clock planning times in plan.json (then two builds differ in that field).",
)
@click.option(
    "--reference",
    is_flag=True,
    help="Also compute T*_smooth, the minimum time of every piece under every limit (a direct transcription "
    "solved by IPOPT: slow), and record it in plan.json as reference_duration.",
)
@click.option(
    "-j",
    "--jobs",
    type=click.IntRange(min=1),
    default=None,
    metavar="N",
    help="With several tasks: build N at a time, each in a process of its own (default: the machine's cores).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="With several tasks: build them on the Dask distributed cluster of this scheduler, e.g. tcp://host:8786 "
    "(pip install 'tcmpc[dask]'); the plan folders are written here.",
)
@click.option(
    "--no-cache",
    is_flag=True,
    help="With several tasks: build every task, also those whose plan folder in DIR is up to date (DIR/.tcmpc-cache).",
)
@click.option("-q", "--quiet", is_flag=True, help="Print errors only.")
@_progress_option()
def build(
    tasks: tuple[str, ...],
    out: str,
    force: bool,
    seed: int | None,
    seeds: tuple[int, ...] | None,
    time_limit: float | None,
    formats: tuple[str, ...] | None,
    rate: float | None,
    record_times: bool,
    reference: bool,
    jobs: int | None,
    scheduler: str | None,
    no_cache: bool,
    quiet: bool,
    progress: bool | None,
) -> None:
    """Compile a task file into a plan folder: trajectory.csv, an FMU, a Modelica table, C arrays, plots, plan.json.

    Lint, plan, time law, certificate, export: the folder appears whole, and only for a trajectory that passed its
    certificate; a failure or a Ctrl-C leaves the output folder as it was. Several task files, or folders of them,
    are each built into DIR/<task name>/; a table of their results ends the output, and the exit code is the
    worst task's. With --seeds, each task is built with each seed and the best plan is kept.
    """
    from tcmpc.batch import Options

    if seed is not None and seeds is not None:
        raise UsageError("--seed and --seeds both given: --seed N builds with one seed, --seeds LIST keeps the best")
    options = Options(seed, time_limit, formats, rate, record_times, force, seeds, reference)
    if len(tasks) > 1 or Path(tasks[0]).is_dir():
        _build_many(tasks, Path(out), options, jobs, not no_cache, quiet, scheduler)
    elif seeds is not None:
        _build_portfolio(tasks[0], Path(out), options, jobs, quiet, scheduler)
    else:
        _build_one(tasks[0], out, options, quiet, _show_progress(progress) and not quiet)


def _build_one(task: str, out: str, options, quiet: bool, show_progress: bool) -> None:
    """One task into the plan folder `out`, telling its stages as they end (and the planner's progress)."""
    from tcmpc.build import CertificateFailed, LintFailed
    from tcmpc.build import build as run_build

    ctx = click.get_current_context()
    reporter = _Reporter(quiet, show_progress)
    try:
        result = run_build(task, out, **options.keywords(), log=reporter.log, progress=reporter.progress)
    except LintFailed as exc:
        reporter.stop()
        _show_diagnostics(exc.diagnostics, exc.text)
        click.echo(f"tcmpc: {exc}; nothing was built", err=True)
        ctx.exit(ExitCode.LINT)
    except CertificateFailed as exc:
        reporter.stop()
        for failure in exc.certificate.failures:
            click.echo(f"tcmpc: certificate failed: {failure.message}", err=True)
        if (
            exc.rate is not None
            and exc.rate < RATE.default
            and any(f.requirement in _SAMPLE_CHECKS for f in exc.certificate.failures)
        ):
            click.echo(
                f"tcmpc: these checks compare neighbouring samples, {1000 / exc.rate:.3g} ms apart at {exc.rate:g} "
                f"Hz: a higher --rate resolves the trajectory better ({RATE.key} is {RATE.default:g} Hz unless set)",
                err=True,
            )
        ctx.exit(ExitCode.CERTIFICATE)
    finally:
        reporter.stop()
    reporter.log(f"wrote {result.folder}/: plan.json, {', '.join(result.files)}")


def _batch_exit(status) -> ExitCode:
    """The exit code of a batch's worst task status (tcmpc.batch.Status)."""
    from tcmpc.batch import Status

    return {
        Status.OK: ExitCode.OK,
        Status.CACHED: ExitCode.OK,
        Status.LINT: ExitCode.LINT,
        Status.USAGE: ExitCode.USAGE,
        Status.NO_PLAN: ExitCode.NO_PLAN,
        Status.CERTIFICATE: ExitCode.CERTIFICATE,
        Status.INTERNAL: ExitCode.INTERNAL,
        Status.INTERRUPTED: ExitCode.INTERRUPTED,
    }[status]


def _build_many(
    tasks: tuple[str, ...], out: Path, options, jobs: int | None, use_cache: bool, quiet: bool, scheduler: str | None
) -> None:
    """Each task into out/<task name>/, `jobs` at a time, but those up to date by the cache; one line per task as it
    ends, then the summary table."""
    from tcmpc import batch

    if out.exists() and not out.is_dir():
        raise UsageError(f"{out}: is a file; with several tasks -o names the folder their plan folders go into")
    planned = batch.plan_jobs(batch.collect_tasks(tasks), out)
    workers = batch.default_jobs() if jobs is None else jobs
    started = time.perf_counter()
    runner = _cluster_runner(scheduler, options)
    outcomes = batch.build_all(planned, options, workers, out, use_cache, _batch_done(quiet), runner)
    _batch_end(outcomes, started, quiet)


def _build_portfolio(task: str, out: Path, options, jobs: int | None, quiet: bool, scheduler: str | None) -> None:
    """One task's seed portfolio into the plan folder `out` (no cache: `out` is the plan folder itself)."""
    from tcmpc import batch

    planned = [batch.Job(Path(task), batch.task_name(Path(task)), out)]
    workers = batch.default_jobs() if jobs is None else jobs
    started = time.perf_counter()
    runner = _cluster_runner(scheduler, options)
    done = _batch_done(quiet)
    outcomes = batch.run(planned, options, workers, done) if runner is None else runner(planned, done)
    _batch_end(outcomes, started, quiet)


def _batch_done(quiet: bool):
    """What a batch tells of each task as it ends."""
    from tcmpc.batch import Status

    def done(outcome) -> None:
        if outcome.status is Status.INTERNAL:
            path = _write_traceback("build", {"task": str(outcome.job.task)}, outcome.message)
            where = f"; the traceback is in {path}" if path else ""
            click.echo(f"tcmpc: {outcome.job.task}: internal error: {outcome.message.splitlines()[0]}{where}", err=True)
        elif outcome.status not in (Status.OK, Status.CACHED):
            click.echo(f"tcmpc: {outcome.job.task}: {outcome.status.value}: {outcome.message}", err=True)
        elif not quiet:
            why = f" ({outcome.message})" if outcome.message else ""
            click.echo(f"{outcome.job.name}: {outcome.status.value} -> {outcome.job.folder}/{why}")

    return done


def _cluster_runner(scheduler: str | None, options):
    """The batch runner of --scheduler's Dask cluster (None: this machine)."""
    if scheduler is None:
        return None
    from tcmpc.cluster import run_on_cluster

    def runner(jobs, done):
        return run_on_cluster(scheduler, jobs, options, done)

    return runner


def _batch_end(outcomes, started: float, quiet: bool) -> None:
    """The summary table, and the exit code of the worst task."""
    from tcmpc import batch

    if not quiet:
        click.echo(batch.summary(outcomes, time.perf_counter() - started))
    click.get_current_context().exit(_batch_exit(batch.worst(outcomes)))


# --- verify --------------------------------------------------------------------------------------------------------


@cli.command(epilog=_epilog("tcmpc verify plan/"))
@click.argument("folder", type=click.Path(file_okay=False))
def verify(folder: str) -> None:
    """Check an exported plan folder (its files, sha256s, table and exported copies), then re-run its certificate."""
    from tcmpc.build import verify_folder
    from tcmpc.verify.gate import FolderRejected

    try:
        certificate, notes = verify_folder(folder)
    except FolderRejected as exc:
        for failure in exc.failures:
            click.echo(f"verify failed: {failure.message}")
        click.get_current_context().exit(ExitCode.CERTIFICATE)
    for note in notes:
        click.echo(f"note: {note}")
    if not certificate.passed:
        for failure in certificate.failures:
            click.echo(f"certificate failed: {failure.message}")
        click.get_current_context().exit(ExitCode.CERTIFICATE)
    click.echo(
        f"certificate passed: {len(certificate.checks)} checks, task error {certificate.task_error_max.value:.2e} m, "
        f"clearance margin {certificate.clearance_min.value * 1000:.1f} mm, duration {certificate.duration:.3f} s"
    )
    from tcmpc.summary import clearance_lines

    for line in clearance_lines(certificate):
        click.echo(line)


# --- plan ----------------------------------------------------------------------------------------------------------


def _linted_task(path: str, ignore: frozenset[str] = frozenset()):
    """The task of a file that lints clean (but for codes in `ignore`); else its errors are shown and lint's exit."""
    from tcmpc.lint.driver import lint_file

    loaded, diagnostics = lint_file(path)
    errors = [d for d in diagnostics if d.severity == "error" and d.code not in ignore]
    if loaded is None or errors:
        _show_diagnostics(errors or diagnostics, loaded.source.text if loaded else _read(path))
        click.echo(f"tcmpc: {len(errors or diagnostics)} lint error(s) in {path}", err=True)
        click.get_current_context().exit(ExitCode.LINT)
    _show_diagnostics([d for d in diagnostics if d.severity != "error"], loaded.source.text)
    return loaded


@cli.command(
    epilog=_epilog(
        "tcmpc plan examples/whiteboard_nonsmooth.yaml",
        "tcmpc plan examples/whiteboard_smooth.yaml --method naive",
    )
)
@click.argument("task", type=click.Path(dir_okay=False))
@_seed_option()
@click.option(
    "--method",
    type=click.Choice(["kinematic", "dynamic", "naive"]),
    default=None,
    help="Planner: kinematic (first order), dynamic (state-time, torque limits while planning), naive (the pure "
    "pseudoinverse baseline) (default: the task's planner.method, else dynamic for tasks with forces or moving "
    "obstacles, kinematic otherwise and for cyclic tasks).",
)
@_time_limit_option()
@_progress_option()
def plan(task: str, seed: int | None, method: str | None, time_limit: float | None, progress: bool | None) -> None:
    """Run the planner alone and report what it found: per subproblem its tree, rejections and stops.

    A cyclic task must bring the joints back to their start: a plan that misses it by more than the certificate's
    closure tolerance is no plan (exit 3).
    """
    from tcmpc.model.workcell import build_workcell
    from tcmpc.plan.driver import plan_task
    from tcmpc.plan.result import describe_rejections
    from tcmpc.verify.tolerances import CLOSURE_TOLERANCE

    loaded = _linted_task(task)
    cell = build_workcell(loaded)
    shown = _ProgressLines() if _show_progress(progress) else None
    result = plan_task(cell, seed, method=method, time_limit=time_limit, progress=shown)
    for sub, r in zip(cell.subproblems, result.results):
        click.echo(
            f"subproblem {sub.index + 1} (s {sub.s_start:.4f} .. {sub.s_end:.4f} m): {r.status.value}, "
            f"{r.vertices} vertices, {r.edges_tried} extensions, {r.planning_time:.2f} s; rejections: "
            f"{describe_rejections(r.rejections)}"
        )
        if not r.ok:
            click.echo(f"  {r.message}")
        else:
            added = [stop for stop in result.stops if stop.subproblem == sub.index]
            found = (
                ""
                if r.state_time is None or r.state_time is r.path
                else (f" (the branch found had {int(r.state_time.rest[1:-1].sum())}; the path follows it forward)")
            )
            click.echo(f"  {len(added)} stop(s) on the way{found}")
            for stop in added:
                click.echo(f"    {stop.describe()}")
    found = result.ok
    if loaded.task.cyclic and result.ok:
        closure = result.closure
        found = closure <= CLOSURE_TOLERANCE
        click.echo(
            f"joint-space closure |q(T) - q(0)| = {closure:.3g} rad"
            + (
                ""
                if found
                else f", more than the {CLOSURE_TOLERANCE:g} rad a cyclic task allows (the certificate's closure "
                "tolerance): the joints do not come back to their start"
            )
        )
    click.echo(
        f"{result.method} planner, seed {result.seed}: {'plan found' if found else 'no plan'} in "
        f"{result.planning_time:.2f} s"
    )
    click.get_current_context().exit(ExitCode.OK if found else ExitCode.NO_PLAN)


# --- ik ------------------------------------------------------------------------------------------------------------

#: Lint codes `tcmpc ik` looks past: those about q_init (what it is for) and the rest of the path, not the start.
_IK_IGNORES = frozenset(
    {
        "TC103",
        "TC104",
        "TC330",
        "TC220",
        "TC221",
        "TC302",
        "TC303",
        "TC304",
        "TC305",
        "TC306",
        "TC401",
        "TC402",
        "TC403",
        "HM001",
        "HM002",
    }
)


@cli.command(
    epilog=_epilog(
        "tcmpc ik examples/cyclic_circle.yaml",
        "tcmpc ik task.yaml --s 0.25 --seed 4",
    )
)
@click.argument("task", type=click.Path(dir_okay=False))
@click.option(
    "--s",
    "s",
    type=float,
    default=None,
    metavar="METRES",
    help="Arc length along the path where the tip is put [m], from 0 to the path's length (default: 0, task.start).",
)
@_seed_option()
def ik(task: str, s: float | None, seed: int | None) -> None:
    """Print a start configuration for the task, as a `q_init:` line to paste under `robot:`.

    The configuration puts the tool tip at task.start (or at --s), within the joint limits, collision-free with
    the scene's clearance (moving obstacles at t = 0) and away from singularities; among the solutions from 64
    random starts, the one farthest from its joint limits. Values are in the task's units (deg; m for prismatic
    joints), one per active joint in model order (frozen joints are not part of q_init).
    """
    import numpy as np

    from tcmpc.model.workcell import build_workcell

    loaded = _linted_task(task, ignore=_IK_IGNORES)
    cell = build_workcell(replace(loaded, robot=replace(loaded.robot, q_init=None)))
    s = 0.0 if s is None else s
    if not 0.0 <= s <= cell.path.length:
        raise click.BadParameter(
            f"{s:g} m is not on the path, which runs from s = 0 to {cell.path.length:.4f} m", param_hint="'--s'"
        )
    rng = np.random.default_rng(loaded.planner.seed if seed is None else seed)
    q = _start_configuration(cell, s, rng)
    where = "task.start" if s == 0.0 else f"s = {s:g} m"
    if q is None:
        click.echo(
            f"tcmpc: no configuration within the joint limits puts the tool tip at {where} "
            f"({', '.join(f'{x:g}' for x in cell.path(s))}) collision-free and away from singularities: move "
            "task.start or the robot's base, or look at the obstacles around it",
            err=True,
        )
        click.get_current_context().exit(ExitCode.NO_PLAN)
    text, error = _pasteable(cell, q, s)
    robot = cell.robot
    prismatic = [n for n, r in zip(robot.active_joints, robot.revolute[robot.active_index]) if not r]
    units = f"[deg; m: {' '.join(prismatic)}]" if prismatic else "[deg]"
    click.echo(
        f"# {' '.join(robot.active_joints)} {units}: tool tip at {where} to {error:.1e} m, within the joint limits, "
        f"clearance {cell.task.scene.clearance:g} m kept"
    )
    click.echo(f"q_init: [{text}]")


def _start_configuration(cell, s: float, rng):
    """A regular, collision-free IK solution with the tip at y_d(s) [rad], or None (as the planner finds one)."""
    from tcmpc.model.ik import initial_configuration
    from tcmpc.model.kinematics import Kinematics
    from tcmpc.model.tool_axis import preferred_axis

    kin = Kinematics(cell.robot)
    segment = int(cell.path.segment_index(s))

    def acceptable(q) -> bool:
        sigma = kin.pseudoinverse(kin.tip_jacobian(q)[1])[1]
        return not kin.singular(sigma) and cell.world.first_collision(q, segment, 0.0) is None

    axis = preferred_axis(cell.task.task.path[segment], cell.scene) if cell.task.task.path else None
    return initial_configuration(cell.robot, cell.path(s), rng, acceptable, axis=axis)


def _pasteable(cell, q, s: float) -> tuple[str, float]:
    """q in the task's units with as few decimals as keep it valid (tip within a tenth of lint's q_init tolerance,
    limits, collisions), and its tip error [m]."""
    import numpy as np

    from tcmpc.constants import Q_INIT_TOLERANCE

    robot = cell.robot
    revolute = robot.revolute[robot.active_index]
    values = np.where(revolute, np.degrees(q), q)
    target = cell.path(s)
    segment = int(cell.path.segment_index(s))
    for decimals in (2, 3, 4, 6, 9):
        rounded = np.round(values, decimals) + 0.0  # no "-0"
        q_r = robot.to_model_units(rounded)
        error = float(np.linalg.norm(robot.tip_position(q_r) - target))
        inside = np.all(q_r >= robot.limits.lower) and np.all(q_r <= robot.limits.upper)
        if error <= Q_INIT_TOLERANCE / 10 and inside and cell.world.first_collision(q_r, segment, 0.0) is None:
            return ", ".join(f"{v:.{decimals}f}".rstrip("0").rstrip(".") for v in rounded), error
    return ", ".join(repr(float(v)) for v in values), float(np.linalg.norm(robot.tip_position(q) - target))


# --- schema --------------------------------------------------------------------------------------------------------


# --- simulate ------------------------------------------------------------------------------------------------------


@cli.command(epilog=_epilog("tcmpc simulate plan/", "tcmpc simulate plan/ -o sim/"))
@click.argument("folder", type=click.Path(file_okay=False))
@click.option(
    "-o", "--out", type=click.Path(file_okay=False), default=None, help="Output folder (default: FOLDER/simulation)."
)
def simulate(folder: str, out: str | None) -> None:
    """Replay a plan folder in MuJoCo (pip install 'tcmpc[sim]') against compliant contact surfaces.

    Writes simulation.json, model.xml and plots; exit 5 when a tolerance set in the task's `simulation.tolerance`
    is exceeded.
    """
    from tcmpc.simulate import simulate_folder

    try:
        result = simulate_folder(folder, out)
    except UsageError as exc:
        raise click.UsageError(str(exc)) from None
    figures = result.content
    tip = figures["tip_error"]["all"]
    click.echo(f"tip error max {tip['max'] * 1000:.3f} mm, RMS {tip['rms'] * 1000:.3f} mm")
    for surface in figures["surfaces"]:
        force = surface["force"]
        if force["samples"]:
            click.echo(
                f"{surface['surface']}: contact force relative error mean {force['mean_relative_error']:.1%}, "
                f"largest {force['max_relative_error']:.1%} where f_d >= floor"
            )
        for event in surface["contacts"]:
            if event["made"] is None:
                click.echo(f"  planned contact at {event['planned'][0]:.3f} s not made")
            else:
                click.echo(
                    f"  contact made {event['made'] * 1000:+.1f} ms, broken {event['broken'] * 1000:+.1f} ms vs plan"
                )
        for first, _ in surface["contacts_unplanned"]:
            click.echo(f"  unplanned contact at {first:.3f} s")
    for contact in figures["other_contacts"]:
        click.echo(f"contact of {contact['robot']} with {contact['obstacle']} at {contact['first']:.3f} s")
    if not figures["torques_within_limits"]:
        click.echo("joint torques exceed their limits (see torques in simulation.json)")
    for failure in result.failures:
        click.echo(str(failure))
    click.echo(f"wrote {result.folder}/: {', '.join(result.files)}")
    click.get_current_context().exit(ExitCode.OK if result.passed else ExitCode.SIMULATION)


@cli.command(epilog=_epilog("tcmpc schema > task.schema.json"))
def schema() -> None:
    """Print the task file's JSON Schema (what editors complete task files against)."""
    from tcmpc.task.schema import task_schema_text

    click.echo(task_schema_text(), nl=False)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the `tcmpc` console script."""
    try:
        code = cli.main(args=argv, prog_name="tcmpc", standalone_mode=False)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except (click.Abort, KeyboardInterrupt):  # before or after a command ran (its own are handled there)
        click.echo("tcmpc: interrupted", err=True)
        sys.exit(ExitCode.INTERRUPTED)
    sys.exit(code if isinstance(code, int) else ExitCode.OK)


if __name__ == "__main__":
    main()
