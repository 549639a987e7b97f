"""The task JSON Schema: generated from the model, committed, and agreeing with the loader."""

from __future__ import annotations

import functools
import json

import jsonschema
import pytest
import yaml
from conftest import EXAMPLES, ROOT, TASKS

from tcmpc.task.schema import task_schema, task_schema_text


@functools.cache
def validator() -> jsonschema.Draft202012Validator:
    """The schema's validator, made once: test_schema_is_a_valid_json_schema checks the schema itself."""
    return jsonschema.Draft202012Validator(task_schema())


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
    validator().validate(yaml.safe_load(text))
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
        validator().validate(document)
    task, diagnostics = parse_task(yaml.safe_dump(document), "f.yaml")
    assert task is None and diagnostics[0].code == "TC002"


def _numbers_and_lists(schema, where="$"):
    """Every number or integer schema and every list schema of unbounded length, with where it sits."""
    if isinstance(schema, dict):
        if schema.get("type") in ("number", "integer"):
            yield where, schema
        if schema.get("type") == "array" and "items" in schema:
            yield where, schema
        for key, value in schema.items():
            yield from _numbers_and_lists(value, f"{where}.{key}")
    elif isinstance(schema, list):
        for i, value in enumerate(schema):
            yield from _numbers_and_lists(value, f"{where}[{i}]")


def test_every_number_and_list_in_the_format_is_bounded():
    for where, schema in _numbers_and_lists(task_schema()):
        if schema["type"] == "array":
            assert "maxItems" in schema, f"{where}: a list without a bound on its length"
        else:
            assert "minimum" in schema or "exclusiveMinimum" in schema, f"{where}: a number without a lower bound"
            assert "maximum" in schema or "exclusiveMaximum" in schema, f"{where}: a number without an upper bound"


def test_the_schema_refuses_a_clearance_between_zero_and_its_floor():
    validator = jsonschema.Draft202012Validator(task_schema()["$defs"]["Scene"] | {"$defs": task_schema()["$defs"]})
    assert validator.is_valid({"clearance": 0}) and validator.is_valid({"clearance": 0.01})
    assert not validator.is_valid({"clearance": 1e-300}) and not validator.is_valid({"clearance": 2.0})
