"""The lint stage: a task file's diagnostics (`lint_file`), and the explanation of a task that lints clean."""

from .driver import lint_context, lint_file, lint_task, lint_text

__all__ = ["lint_context", "lint_file", "lint_task", "lint_text"]
