"""Lint on mutated task files: every mutation of every valid task file of the repository (tests/fuzzcases.py) gets
diagnostics or a clean bill, never an exception. The mutations are seeded: a failure names its case, and
`python benchmarks/fuzz_lint.py --count N --seed S` reruns it (with timings)."""

from __future__ import annotations

import pytest
from fuzzcases import cases, valid_task_files

from tcmpc.lint.driver import lint_file
from tcmpc.task.diagnostics import CODES, Diagnostic, has_errors


def lint_case(case, tmp_path) -> list[Diagnostic]:
    path = tmp_path / case.source.name
    path.write_bytes(case.data)
    try:
        task, diagnostics = lint_file(str(path))
    except Exception as exc:  # noqa: BLE001 -- the property under test: nothing escapes
        pytest.fail(f"{case}: lint raised {type(exc).__name__}: {exc}")
    assert task is not None or has_errors(diagnostics), f"{case}: refused without an error"
    for d in diagnostics:
        assert d.code in CODES and d.message and d.line >= 1 and d.column >= 1, f"{case}: {d!r}"
    return diagnostics


def test_the_mutations_start_from_valid_files():
    files = valid_task_files()
    assert len(files) >= 6
    for path in files:
        _, diagnostics = lint_file(str(path))
        # The format page's example carries a q_init for its own robot posture (TC104); every other file is clean.
        assert {d.code for d in diagnostics} <= ({"TC104"} if path.name == "format_page_example.yaml" else set())


def test_the_mutations_are_reproducible():
    assert [c.data for c in cases(20, seed=3)] == [c.data for c in cases(20, seed=3)]
    assert [c.data for c in cases(20, seed=3)] != [c.data for c in cases(20, seed=4)]


def test_lint_never_raises_on_a_hundred_mutants(tmp_path):
    found = [lint_case(case, tmp_path) for case in cases(100, seed=0)]
    # The mutations are not all harmless: most of them get an error.
    assert sum(has_errors(d) for d in found) > 50


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lint_never_raises_on_thousands_of_mutants(tmp_path, seed):
    for case in cases(1000, seed=seed):
        lint_case(case, tmp_path)
