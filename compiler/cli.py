"""The `tcmpc` command line: lint, build, verify, schema.

Exit statuses: 0 success; 1 lint errors; 2 usage (bad arguments, a missing file); 3 no plan found; 4 certificate
failed; 101 an internal error of tcmpc (a bug: please report it).
"""

from __future__ import annotations

import os
import sys
import traceback

import click

from tcmpc import __version__
from tcmpc.errors import UsageError
from tcmpc.lint.report import FORMATS

EXIT_OK, EXIT_LINT, EXIT_USAGE, EXIT_NO_PLAN, EXIT_CERTIFICATE, EXIT_INTERNAL = 0, 1, 2, 3, 4, 101
REPORT_URL = "https://github.com/tcmpc/tcmpc/issues"


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tcmpc")
def cli() -> None:
    """tcmpc: compile motion-force task files into verified joint trajectories."""


@cli.command()
@click.argument("tasks", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(list(FORMATS)),
    default=None,
    help="Output format (default: github under GitHub Actions, else full).",
)
@click.option("--explain", is_flag=True, help="Also print the segments, transition points and subproblems.")
def lint(tasks: tuple[str, ...], fmt: str | None, explain: bool) -> None:
    """Check task files without planning."""
    from tcmpc.lint import report
    from tcmpc.lint.driver import lint_context, lint_file
    from tcmpc.task.diagnostics import has_errors

    fmt = fmt or ("github" if os.environ.get("GITHUB_ACTIONS") == "true" else "full")
    everything = []
    explained = []
    for path in tasks:
        try:
            task, diagnostics = lint_file(path)
        except UsageError as exc:
            raise click.UsageError(str(exc)) from None
        everything.extend(diagnostics)
        if fmt in ("concise", "full"):
            for d in diagnostics:
                click.echo(report.full(d, task.source.text if task else _read(path)) if fmt == "full" else str(d))
        elif fmt == "github":
            for d in diagnostics:
                click.echo(report.github(d))
        if explain and task is not None and not has_errors(diagnostics):
            from tcmpc.lint.explain import explain as explain_task

            explained.append(explain_task(lint_context(task)))
    if fmt == "json":
        click.echo(report.as_json(everything))
    else:
        for text in explained:
            click.echo(text)
        if fmt != "github":
            click.echo(report.summary(everything, len(tasks)))
    sys.exit(EXIT_LINT if has_errors(everything) else EXIT_OK)


def _read(path: str) -> str | None:
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read(1 << 20)
    except OSError:
        return None


#: The build's log line that ends a stage, and what the status line says while the next one runs.
_NEXT_STAGE = {
    "planned": "timing the path",
    "time law": "checking the certificate",
    "certificate": "writing the plan folder",
}


class _Reporter:
    """What a build tells its user: plain lines, and on a terminal a live status line under them."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.status = None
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
        if self.status is not None:
            self.status.update(
                f"planning subproblem {subproblem + 1}/{subproblems}: leaf {leaf + 1}/{leaves}, "
                f"{vertices} vertices, {elapsed:.1f} s"
            )

    def stop(self) -> None:
        if self.status is not None:
            self.status.stop()


@cli.command()
@click.argument("task", type=click.Path(dir_okay=False))
@click.option(
    "-o", "--output", "out", required=True, type=click.Path(file_okay=False), help="The plan folder to write."
)
@click.option("--seed", type=int, default=None, help="Seed of the planner (default: planner.seed of the task).")
@click.option("--time-limit", type=float, default=None, help="Seconds of planning before giving up.")
@click.option(
    "--formats",
    default=None,
    help="Comma-separated: csv, fmu, modelica, c, plots, ros2, replay (default: output.formats).",
)
@click.option("--rate", type=float, default=None, help="Samples per second of the exported tables.")
@click.option(
    "--record-times",
    is_flag=True,
    help="Record wall-clock planning times in plan.json (then two builds differ in that field).",
)
@click.option("-q", "--quiet", is_flag=True, help="Print errors only.")
def build(
    task: str,
    out: str,
    seed: int | None,
    time_limit: float | None,
    formats: str | None,
    rate: float | None,
    record_times: bool,
    quiet: bool,
) -> None:
    """Compile a task file into a plan folder (CSV, FMU, Modelica table, C arrays, plots, plan.json)."""
    from tcmpc.build import CertificateFailed, LintFailed, NoCertificate, NoPlanFound
    from tcmpc.build import build as run_build

    reporter = _Reporter(quiet)
    try:
        result = run_build(
            task,
            out,
            seed=seed,
            time_limit=time_limit,
            formats=tuple(f.strip() for f in formats.split(",")) if formats else None,
            rate=rate,
            record_times=record_times,
            log=reporter.log,
            progress=reporter.progress,
        )
    except UsageError as exc:
        raise click.UsageError(str(exc)) from None
    except LintFailed as exc:
        for d in exc.diagnostics:
            click.echo(str(d), err=True)
        click.echo(f"tcmpc: {exc}; nothing was built", err=True)
        sys.exit(EXIT_LINT)
    except NoPlanFound as exc:
        click.echo(f"tcmpc: {exc}", err=True)
        sys.exit(EXIT_NO_PLAN)
    except CertificateFailed as exc:
        for failure in exc.certificate.failures:
            click.echo(f"tcmpc: certificate failed: {failure.message}", err=True)
        sys.exit(EXIT_CERTIFICATE)
    except NoCertificate as exc:
        click.echo(f"tcmpc: no certificate, nothing exported: {exc}", err=True)
        sys.exit(EXIT_CERTIFICATE)
    finally:
        reporter.stop()
    reporter.log(f"wrote {result.folder}/: plan.json, {', '.join(result.files)}")


@cli.command()
@click.argument("folder", type=click.Path(file_okay=False))
def verify(folder: str) -> None:
    """Check an exported plan folder (its files, sha256s, table and exported copies), then re-run its certificate."""
    from tcmpc.build import verify_folder
    from tcmpc.verify.gate import FolderRejected

    try:
        certificate, notes = verify_folder(folder)
    except UsageError as exc:
        raise click.UsageError(str(exc)) from None
    except FolderRejected as exc:
        for failure in exc.failures:
            click.echo(f"verify failed: {failure.message}")
        sys.exit(EXIT_CERTIFICATE)
    for note in notes:
        click.echo(f"note: {note}")
    if not certificate.passed:
        for failure in certificate.failures:
            click.echo(f"certificate failed: {failure.message}")
        sys.exit(EXIT_CERTIFICATE)
    click.echo(
        f"certificate passed: {len(certificate.checks)} checks, task error {certificate.task_error_max.value:.2e} m, "
        f"clearance margin {certificate.clearance_min.value * 1000:.1f} mm, duration {certificate.duration:.3f} s"
    )


@cli.command()
@click.argument("task", type=click.Path(dir_okay=False))
@click.option("--seed", type=int, default=None, help="Seed of the planner (default: planner.seed of the task).")
@click.option(
    "--method",
    type=click.Choice(["kinematic", "dynamic", "naive"]),
    default=None,
    help="Planner (default: planner.method of the task; naive is the pure pseudoinverse baseline).",
)
@click.option("--time-limit", type=float, default=None, help="Seconds of planning before giving up.")
def plan(task: str, seed: int | None, method: str | None, time_limit: float | None) -> None:
    """Run the planner alone and report what it found (no time law, no export)."""
    from tcmpc.lint.driver import lint_file
    from tcmpc.model.workcell import build_workcell
    from tcmpc.plan.driver import plan_task
    from tcmpc.plan.result import describe_rejections
    from tcmpc.task.diagnostics import has_errors

    try:
        loaded, diagnostics = lint_file(task)
    except UsageError as exc:
        raise click.UsageError(str(exc)) from None
    if loaded is None or has_errors(diagnostics):
        for d in diagnostics:
            click.echo(str(d), err=True)
        sys.exit(EXIT_LINT)
    cell = build_workcell(loaded)
    result = plan_task(cell, seed, method=method, time_limit=time_limit)
    for sub, r in zip(cell.subproblems, result.results):
        click.echo(
            f"subproblem {sub.index + 1} (s {sub.s_start:.4f} .. {sub.s_end:.4f} m): {r.status.value}, "
            f"{r.vertices} vertices, {r.edges_tried} extensions, {r.planning_time:.2f} s; rejections: "
            f"{describe_rejections(r.rejections)}"
        )
        if not r.ok:
            click.echo(f"  {r.message}")
        else:
            stops = int(r.path.rest[1:-1].sum())
            found = (
                ""
                if r.state_time is None or r.state_time is r.path
                else (f" (the branch found had {int(r.state_time.rest[1:-1].sum())}; the path follows it forward)")
            )
            click.echo(f"  {stops} stop(s) on the way{found}")
    if loaded.task.cyclic and result.ok:
        click.echo(f"joint-space closure |q(T) - q(0)| = {result.closure:.3g} rad")
    click.echo(
        f"{result.method} planner, seed {result.seed}: {'plan found' if result.ok else 'no plan'} in "
        f"{result.planning_time:.2f} s"
    )
    sys.exit(EXIT_OK if result.ok else EXIT_NO_PLAN)


@cli.command()
def schema() -> None:
    """Print the task file's JSON Schema."""
    from tcmpc.task.schema import task_schema_text

    click.echo(task_schema_text(), nl=False)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the `tcmpc` console script."""
    try:
        cli.main(args=argv, prog_name="tcmpc", standalone_mode=True)
    except SystemExit:
        raise
    except KeyboardInterrupt:
        click.echo("tcmpc: interrupted", err=True)
        sys.exit(130)
    except Exception:  # a bug in tcmpc: say so, and how to report it
        click.echo(traceback.format_exc(), err=True)
        click.echo(
            f"tcmpc {__version__}: internal error (this is a bug in tcmpc, not in your task file). Please "
            f"report it at {REPORT_URL} with the task file and the text above.",
            err=True,
        )
        sys.exit(EXIT_INTERNAL)


if __name__ == "__main__":
    main()
