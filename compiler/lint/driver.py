"""`tcmpc lint`: every check a task file gets before anything is planned.

Schema-level problems (TC001-TC003) come from the loader. The other checks are rules, one module each under
`tcmpc.lint.rules`, run in code order on a `LintContext` (`tcmpc.lint.context`).
"""

from __future__ import annotations

from tcmpc.task.diagnostics import Diagnostic
from tcmpc.task.loader import load_task, parse_task
from tcmpc.task.model import Task

from .context import Finding, LintContext
from .rules import RULES, SCENE_RULES


def _to_diagnostic(task: Task, finding: Finding) -> Diagnostic:
    span = task.source.span(finding.path, key=finding.key)
    return Diagnostic(
        task.source.file,
        span.line,
        span.column,
        finding.code,
        finding.message,
        finding.hint,
        span.end_line,
        span.end_column,
    )


def lint_context(task: Task) -> LintContext:
    """The context the rules run on, with the scene rules that decide whether the scene is usable."""
    return LintContext(task, SCENE_RULES)


def lint_task(task: Task) -> list[Diagnostic]:
    """Run every rule on a loaded task; diagnostics sorted by position."""
    context = lint_context(task)
    found: list[Diagnostic] = []
    for rule in RULES:
        found.extend(_to_diagnostic(task, f) for f in rule(context))
    return sorted(set(found))


def lint_text(text: str, file: str = "<task>") -> list[Diagnostic]:
    """Lint the text of a task file."""
    task, diagnostics = parse_task(text, file)
    return sorted(diagnostics) if task is None else lint_task(task)


def lint_file(path: str) -> tuple[Task | None, list[Diagnostic]]:
    """Lint a task file. Returns the task (None if it could not be loaded) and the diagnostics.

    Raises:
        UsageError: the file does not exist (exit status 2).
    """
    task, diagnostics = load_task(path)
    if task is None:
        return None, sorted(diagnostics)
    return task, lint_task(task)
