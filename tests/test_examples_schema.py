"""What an editor does with a task file: follow its `# yaml-language-server: $schema=` line to the committed
schemas/task.schema.json and validate the document with it. Every example must pass, every test task file that only
lint's later checks reject (not TC001..TC003) too, and the schema errors an editor can show are shown."""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path

import jsonschema
import pytest
import yaml
from conftest import EXAMPLES, ROOT, TASKS

SCHEMA_LINE = re.compile(r"^# yaml-language-server: \$schema=(?P<target>\S+)$", re.M)
EXAMPLE_FILES = sorted(EXAMPLES.glob("*.yaml"))


@functools.cache  # checking the schema against the meta-schema is most of a test's time: once per file
def _validator(target: Path) -> jsonschema.Draft202012Validator:
    schema = json.loads(target.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def test_there_are_examples():
    assert len(EXAMPLE_FILES) >= 4


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.name)
def test_example_points_to_the_committed_schema_and_validates(path):
    text = path.read_text()
    match = SCHEMA_LINE.search(text)
    assert match is not None and text.startswith(match.group()), "the schema line must be the first line"
    target = (path.parent / match["target"]).resolve()
    assert target == ROOT / "schemas" / "task.schema.json"
    errors = list(_validator(target).iter_errors(yaml.safe_load(text)))
    assert errors == [], [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in errors]


@pytest.mark.parametrize(
    "path",
    sorted(p for p in (TASKS / "bad").glob("*.yaml") if not p.name.startswith(("TC001", "TC002", "TC003"))),
    ids=lambda p: p.name,
)
def test_tasks_lint_rejects_later_still_validate(path):
    """The schema says what a task may look like; geometry, kinematics and transitions are lint's."""
    errors = list(_validator(ROOT / "schemas" / "task.schema.json").iter_errors(yaml.safe_load(path.read_text())))
    assert errors == [], [e.message for e in errors]


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("TC002_missing_field.yaml", "'to' is a required property"),
        ("TC002_out_of_range.yaml", "less than the minimum"),
        ("TC002_unknown_key.yaml", "'q_inti' was unexpected"),
        ("TC002_wrong_type.yaml", "is too short"),
        ("TC003_version.yaml", "1 was expected"),
    ],
)
def test_an_editor_flags_what_the_schema_can_state(name, message):
    document = yaml.safe_load((TASKS / "bad" / name).read_text())
    errors = [e.message for e in _validator(ROOT / "schemas" / "task.schema.json").iter_errors(document)]
    assert any(message in e for e in errors), errors
