"""The task file's JSON Schema, generated from the task model (`tcmpc schema` prints it).

schemas/task.schema.json is this function's output, committed so that editors can complete task files from it; a
test fails when it is stale.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from collections.abc import Mapping
from typing import Any, Literal, Union

from .fields import model_fields, one_of_groups, requires, yaml_key
from .model import FORMAT_VERSION, Task

SCHEMA_ID = "https://tcmpc.dev/schemas/task.schema.json"

_BOUNDS = {
    "minimum": "minimum",
    "exclusive_minimum": "exclusiveMinimum",
    "maximum": "maximum",
    "exclusive_maximum": "exclusiveMaximum",
}


def _description(meta: Mapping[str, Any]) -> str:
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    return str(meta["doc"]) + unit


class _SchemaWriter:
    def __init__(self) -> None:
        self.definitions: dict[str, dict[str, Any]] = {}

    def of_type(self, tp: Any, meta: Mapping[str, Any]) -> dict[str, Any]:
        origin = typing.get_origin(tp)
        if isinstance(tp, type) and dataclasses.is_dataclass(tp):
            self.define(tp)
            return {"$ref": f"#/$defs/{tp.__name__}"}
        if origin in (Union, types.UnionType):
            options = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(options) == 1:
                return self.of_type(options[0], meta)
            return {"anyOf": [self.of_type(o, meta) for o in options]}
        if origin is Literal:
            return {"enum": list(typing.get_args(tp))}
        if origin is tuple:
            args = typing.get_args(tp)
            if len(args) == 2 and args[1] is Ellipsis:
                out: dict[str, Any] = {"type": "array", "items": self.of_type(args[0], self.item_meta(meta))}
                if meta.get("min_items") is not None:
                    out["minItems"] = meta["min_items"]
                if meta.get("max_items") is not None:
                    out["maxItems"] = meta["max_items"]
                return out
            items = [self.of_type(a, self.item_meta(meta)) for a in args]
            return {"type": "array", "prefixItems": items, "minItems": len(items), "maxItems": len(items)}
        if origin is not None and issubclass(origin, Mapping):
            return {"type": "object", "additionalProperties": self.of_type(typing.get_args(tp)[1], meta)}
        scalars: dict[type, dict[str, Any]] = {
            float: {"type": "number"},
            int: {"type": "integer"},
            bool: {"type": "boolean"},
            str: {"type": "string"},
        }
        out = dict(scalars[tp])
        if tp in (float, int):
            for key, name in _BOUNDS.items():
                if meta.get(key) is not None:
                    out[name] = meta[key]
            if meta.get("minimum_unless_zero") is not None:
                out["not"] = {"exclusiveMinimum": 0, "exclusiveMaximum": meta["minimum_unless_zero"]}
        return out

    @staticmethod
    def item_meta(meta: Mapping[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in meta.items() if k not in ("min_items", "max_items")}

    def define(self, cls: type) -> None:
        name = cls.__name__
        if name in self.definitions:
            return
        self.definitions[name] = {}  # placeholder against recursion
        hints = typing.get_type_hints(cls)
        properties: dict[str, dict[str, Any]] = {}
        required: list[str] = []
        for f in model_fields(cls):
            key = yaml_key(f)
            prop = self.of_type(hints[f.name], f.metadata)
            if "$ref" in prop:
                prop = {"allOf": [prop]}
            prop["description"] = _description(f.metadata)
            default = f.default if f.default is not dataclasses.MISSING else None
            if default is not None and not dataclasses.is_dataclass(default):
                prop["default"] = list(default) if isinstance(default, tuple) else default
            properties[key] = prop
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                required.append(key)
        body: dict[str, Any] = {
            "type": "object",
            "description": (cls.__doc__ or "").strip().splitlines()[0],
            "properties": properties,
            "additionalProperties": False,
        }
        if required:
            body["required"] = required
        groups = one_of_groups(cls)
        if groups:
            body["allOf"] = [{"oneOf": [{"required": [k]} for k in group]} for group in groups]
        for key, needed in requires(cls).items():
            body.setdefault("dependentRequired", {})[key] = [needed]
        self.definitions[name] = body


def task_schema() -> dict[str, Any]:
    """The JSON Schema (2020-12) of a task file, format 1."""
    writer = _SchemaWriter()
    writer.define(Task)
    root = dict(writer.definitions.pop("Task"))
    root["properties"] = dict(root["properties"])
    root["properties"]["tcmpc"] = {"const": FORMAT_VERSION, "description": "format version"}
    # Top-level keys starting with "_" are ignored by tcmpc: room for YAML anchors.
    root["patternProperties"] = {"^_": {}}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "tcmpc task file, format 1",
        **root,
        "$defs": dict(sorted(writer.definitions.items())),
    }


def task_schema_text() -> str:
    """The schema as written to schemas/task.schema.json."""
    return json.dumps(task_schema(), indent=2) + "\n"
