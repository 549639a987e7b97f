"""The `tcmpc` command line: lint, build, verify, schema.

Exit statuses: 0 success; 1 lint errors; 2 usage (bad arguments, a missing file); 3 no plan found; 4 certificate
failed; 101 an internal error of tcmpc (a bug: please report it).
"""

from __future__ import annotations

import os
import sys
import traceback

import click

from . import __version__
from .errors import UsageError

EXIT_OK, EXIT_LINT, EXIT_USAGE, EXIT_NO_PLAN, EXIT_CERTIFICATE, EXIT_INTERNAL = 0, 1, 2, 3, 4, 101
REPORT_URL = "https://github.com/tcmpc/tcmpc/issues"


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tcmpc")
def cli() -> None:
    """tcmpc: compile motion-force task files into verified joint trajectories."""


@cli.command()
@click.argument("tasks", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--format", "fmt", type=click.Choice(["concise", "full", "json", "github"]), default=None,
              help="Output format (default: github under GitHub Actions, else full).")
@click.option("--explain", is_flag=True, help="Also print the segments, transition points and subproblems.")
def lint(tasks: tuple[str, ...], fmt: str | None, explain: bool) -> None:
    """Check task files without planning."""
    from . import report
    from .diagnostics import has_errors
    from .lint import LintContext, lint_file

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
            from .explain import explain as explain_task

            explained.append(explain_task(LintContext(task)))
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


@cli.command()
def schema() -> None:
    """Print the task file's JSON Schema."""
    from .schema import task_schema_text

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
        click.echo(f"tcmpc {__version__}: internal error (this is a bug in tcmpc, not in your task file). Please "
                   f"report it at {REPORT_URL} with the task file and the text above.", err=True)
        sys.exit(EXIT_INTERNAL)


if __name__ == "__main__":
    main()
