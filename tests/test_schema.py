"""The task JSON Schema: generated from the model, committed, and agreeing with the loader."""

from __future__ import annotations

import json

import jsonschema
import pytest
import yaml
from conftest import EXAMPLES, ROOT, TASKS

from tcmpc.task.schema import task_schema, task_schema_text


def test_committed_schema_is_current():
    committed = (ROOT / "schemas" / "task.schema.json").read_text()
    assert committed == task_schema_text(), (
        "schemas/task.schema.json is stale: run `tcmpc schema > schemas/task.schema.json`"
    )


def test_schema_is_a_valid_json_schema():
    jsonschema.Draft202012Validator.check_schema(task_schema())


def test_packaged_schema_is_the_committed_one():
    from importlib import resources

    packaged = resources.files("tcmpc.schemas").joinpath("task.schema.json").read_text()
    assert json.loads(packaged) == task_schema()


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")) + [TASKS / "good_minimal.yaml"], ids=lambda p: p.name)
def test_examples_validate_and_point_editors_to_the_schema(path):
    text = path.read_text()
    jsonschema.validate(yaml.safe_load(text), task_schema())
    if path.parent == EXAMPLES:
        assert text.startswith("# yaml-language-server: $schema=../schemas/task.schema.json")


@pytest.mark.parametrize(
    "fragment",
    [
        {"robot": {"model": "kuka_lwr4", "speed": 1}},
        {"planner": {"samples": 1}},
        {"planner": {"method": "fast"}},
        {"scene": {"clearance": -1}},
    ],
)
def test_schema_rejects_what_the_loader_rejects(fragment):
    from tcmpc.task.loader import parse_task

    document = {
        "tcmpc": 1,
        "robot": {"model": "kuka_lwr4"},
        "task": {"start": [0.5, 0, 0.5], "path": [{"line": {"to": [0.6, 0, 0.5]}}]},
    }
    document.update(fragment)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(document, task_schema())
    task, diagnostics = parse_task(yaml.safe_dump(document), "f.yaml")
    assert task is None and diagnostics[0].code == "TC002"
