"""The documentation in the repository: its task-file examples lint as they say, it names every key and code of the
format, and its links stay inside the repository and lead to files that exist."""

from __future__ import annotations

import dataclasses
import re
import typing
from pathlib import Path

import pytest
import yaml

from tcmpc.lint.driver import lint_text
from tcmpc.task import model as tm
from tcmpc.task.diagnostics import CODES
from tcmpc.task.fields import model_fields, yaml_key

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
FORMAT_PAGE = DOCS / "task-format.md"
_BLOCK = re.compile(r"^```yaml\n(.*?)^```", re.MULTILINE | re.DOTALL)
_FAILS = re.compile(r"#\s*fails:\s*([A-Z0-9, ]+)")
_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
_REPOSITORY_PATH = re.compile(
    r"`((?:compiler|backends|schemas|examples|tests|docs|benchmarks)/[A-Za-z0-9_./-]*[A-Za-z0-9_])`"
)


def yaml_blocks(page: Path) -> list[tuple[int, str]]:
    """The ```yaml blocks of a page: (line of the block's first line, text)."""
    text = page.read_text()
    return [(text.count("\n", 0, m.start(1)) + 1, m.group(1)) for m in _BLOCK.finditer(text)]


def is_task_file(text: str) -> bool:
    """A whole task file (it says its format version), not a fragment."""
    data = yaml.safe_load(text)
    return isinstance(data, dict) and "tcmpc" in data


def expected_codes(text: str) -> list[str]:
    """The codes a block says it fails with (`# fails: TC302, HM002` as its first line), else none."""
    first = text.splitlines()[0] if text else ""
    found = _FAILS.match(first.strip())
    return sorted(c.strip() for c in found.group(1).split(",")) if found else []


BLOCKS = [(page, line, text) for page in sorted(DOCS.glob("*.md")) for line, text in yaml_blocks(page)]
TASK_BLOCKS = [b for b in BLOCKS if is_task_file(b[2])]


def test_the_format_page_has_whole_task_examples_that_pass_and_that_fail():
    on_page = [text for page, _, text in TASK_BLOCKS if page == FORMAT_PAGE]
    assert sum(not expected_codes(t) for t in on_page) >= 2
    assert sum(bool(expected_codes(t)) for t in on_page) >= 3


@pytest.mark.parametrize("page, line, text", BLOCKS, ids=[f"{p.name}:{n}" for p, n, _ in BLOCKS])
def test_every_yaml_block_is_valid_yaml(page, line, text):
    yaml.safe_load(text)


@pytest.mark.parametrize("page, line, text", TASK_BLOCKS, ids=[f"{p.name}:{n}" for p, n, _ in TASK_BLOCKS])
def test_every_task_example_lints_as_it_says(page, line, text):
    """A block without `# fails:` lints clean; one with it gives exactly the codes it names."""
    diagnostics = lint_text(text, str(page.parent / f"{page.stem}-line{line}.yaml"))
    assert sorted({d.code for d in diagnostics}) == expected_codes(text), [str(d) for d in diagnostics]


def _model_keys(cls: type, prefix: str = "") -> list[str]:
    """Every YAML key of the task model below `cls`, dotted ("robot.tool.tip")."""
    keys = []
    hints = typing.get_type_hints(cls)
    for f in model_fields(cls):
        key = f"{prefix}{yaml_key(f)}"
        keys.append(key)
        for inner in _dataclasses_in(hints[f.name]):
            keys += _model_keys(inner, f"{key}.")
    return keys


def _dataclasses_in(tp) -> list[type]:
    if dataclasses.is_dataclass(tp):
        return [tp]
    return [c for arg in typing.get_args(tp) for c in _dataclasses_in(arg)]


def test_the_format_page_names_every_key_of_the_task_model():
    """Each key is the first (or, under its segment kind, the second) cell of a row of a table."""
    rows = set()
    for line in FORMAT_PAGE.read_text().splitlines():
        if line.startswith("| "):
            rows |= set(re.findall(r"`([a-z_]+)`", "|".join(line.split("|")[1:3])))
    missing = [key for key in _model_keys(tm.Task) if key.rsplit(".", 1)[-1] not in rows]
    assert not missing


def test_the_format_page_lists_every_diagnostic_code():
    page = FORMAT_PAGE.read_text()
    for code in CODES.values():
        assert re.search(rf"^\| {code.id} \| {code.name} \|", page, re.MULTILINE), code.id


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_links_stay_inside_the_repository_and_lead_to_files(page):
    text = page.read_text()
    assert "../shared" not in text and "/work/" not in text
    for target in _LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        resolved = (page.parent / target.split("#")[0]).resolve()
        assert resolved.is_relative_to(ROOT), target
        assert resolved.exists(), target


@pytest.mark.parametrize("page", sorted(DOCS.glob("*.md")), ids=lambda p: p.name)
def test_the_repository_paths_the_docs_name_exist(page):
    for path in _REPOSITORY_PATH.findall(page.read_text()):
        assert (ROOT / path).exists(), path


def test_ci_runs_the_readme_test_command_and_stops_at_the_first_failing_step():
    """.ci/run ends with the README's test command; under `set -e` the script exits with the first failing status,
    pytest's 5 (no test collected) included."""
    readme = (ROOT / "README.md").read_text().splitlines()
    command = readme[next(n for n, line in enumerate(readme) if "(what CI runs: .ci/run)" in line) + 1]
    script = (ROOT / ".ci" / "run").read_text().splitlines()
    assert script[-1] == command and "set -euo pipefail" in script
    assert command.endswith("pytest -q -n 2")  # both cores of CI's machine, the xdist groups of tests/conftest.py
