"""Task file to `Task`: strict, located, and complete in its complaints.

The loader walks the located YAML tree (`tcmpc.yamlsource`) against the task model's type hints (`tcmpc.task`):
unknown keys are errors with a "did you mean", wrong types, missing fields, values out of the declared ranges, NaN
and infinity are TC002, the format version is TC003. Every error is reported, not only the first; a Task is built
only when there is none.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import operator
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, Union

from tcmpc.constants import MAX_INTEGER, MAX_TASK_FILE_BYTES
from tcmpc.errors import UsageError

from .diagnostics import Diagnostic
from .fields import model_fields, one_of_groups, requires, yaml_key
from .model import FORMAT_VERSION, Task
from .sourcemap import NodePath, SourceMap
from .yamlsource import START, Span, YNode, parse_yaml

_INVALID: Any = object()


def _describe(node: YNode) -> str:
    if node.kind == "map":
        return "a mapping"
    if node.kind == "seq":
        return "a list"
    v = node.value
    if v is None:
        return "null"
    if isinstance(v, bool):
        return f"{'true' if v else 'false'} (a boolean)"
    if isinstance(v, (int, float)):
        return f"{v!r} (a number)"
    return f"{v!r} (text)"


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "text"
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if origin in (Union, types.UnionType):
        parts = [_type_name(a) for a in typing.get_args(tp) if a is not type(None)]
        return " or ".join(parts)
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_type_name(args[0]).removeprefix('a ').removeprefix('an ')}s"
        return f"a list of {len(args)} numbers" if all(a is float for a in args) else f"a list of {len(args)} items"
    if origin in (Mapping, dict) or tp is Mapping:
        return "a mapping"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return str(tp)


#: Keys earlier versions of the format had, by (parent key, key): why they went and what to do instead.
REMOVED_KEYS: dict[tuple[str | None, str], str] = {
    ("time_law", "smoothing"): "removed: the time law holds the torque-rate, jerk and acceleration limits at every "
    "sample itself; delete the key (set `robot.limits` or a segment's `limits` to make the motion smoother)",
    ("time_law", "law"): "removed: there is one time law, which holds every limit at every sample; delete the key",
}


class _Builder:
    def __init__(self, file: str) -> None:
        self.file = file
        self.diagnostics: list[Diagnostic] = []
        self.values: dict[NodePath, Span] = {}
        self.keys: dict[NodePath, Span] = {}
        self._hints: dict[type, dict[str, Any]] = {}

    def error(self, span: Span, message: str, hint: str | None = None, code: str = "TC002") -> None:
        self.diagnostics.append(
            Diagnostic(self.file, span.line, span.column, code, message, hint, span.end_line, span.end_column)
        )

    def hints(self, cls: type) -> dict[str, Any]:
        if cls not in self._hints:
            self._hints[cls] = typing.get_type_hints(cls)
        return self._hints[cls]

    # --- one value of a declared type ------------------------------------------------------------------------
    def build(self, tp: Any, node: YNode, path: NodePath, meta: Mapping[str, Any]) -> Any:
        self.values[path] = node.span
        if node.kind == "error":  # reported where it was read
            return _INVALID
        origin = typing.get_origin(tp)
        if isinstance(tp, type) and dataclasses.is_dataclass(tp):
            return self.build_dataclass(tp, node, path)
        if origin in (Union, types.UnionType):
            return self.build_union(tp, node, path, meta)
        if origin is Literal:
            return self.build_literal(tp, node)
        if origin is tuple:
            return self.build_tuple(tp, node, path, meta)
        if origin in (Mapping, dict) or origin is typing.get_origin(Mapping[str, int]):
            return self.build_mapping(tp, node, path, meta)
        return self.build_scalar(tp, node, meta)

    def build_union(self, tp: Any, node: YNode, path: NodePath, meta: Mapping[str, Any]) -> Any:
        options = [a for a in typing.get_args(tp) if a is not type(None)]
        if node.kind == "scalar" and node.value is None:
            if type(None) in typing.get_args(tp):
                return None
            self.error(node.span, f"expected {_type_name(tp)}, got null")
            return _INVALID
        if len(options) == 1:
            return self.build(options[0], node, path, meta)
        # Choose the variant by the node's kind: a number or a list.
        for option in options:
            wants_seq = typing.get_origin(option) is tuple
            if wants_seq == (node.kind == "seq"):
                return self.build(option, node, path, meta)
        self.error(node.span, f"expected {_type_name(tp)}, got {_describe(node)}")
        return _INVALID

    def build_literal(self, tp: Any, node: YNode) -> Any:
        choices = typing.get_args(tp)
        if node.kind == "scalar" and node.value in choices and isinstance(node.value, str):
            return node.value
        close = (
            difflib.get_close_matches(str(node.value), [str(c) for c in choices], n=1) if node.kind == "scalar" else []
        )
        hint = f"did you mean {close[0]!r}?" if close else None
        self.error(node.span, f"expected {_type_name(tp)}, got {_describe(node)}", hint)
        return _INVALID

    def build_tuple(self, tp: Any, node: YNode, path: NodePath, meta: Mapping[str, Any]) -> Any:
        args = typing.get_args(tp)
        if node.kind != "seq":
            self.error(node.span, f"expected {_type_name(tp)}, got {_describe(node)}")
            return _INVALID
        items = node.value
        if len(args) == 2 and args[1] is Ellipsis:
            item_types = [args[0]] * len(items)
            lo, hi = meta.get("min_items"), meta.get("max_items")
            if lo is not None and len(items) < lo:
                self.error(node.span, f"expected at least {lo} item(s), got {len(items)}")
                return _INVALID
            if hi is not None and len(items) > hi:
                self.error(node.span, f"expected at most {hi} items, got {len(items)}")
                return _INVALID
        else:
            if len(items) != len(args):
                self.error(node.span, f"expected {_type_name(tp)}, got {len(items)} item(s)")
                return _INVALID
            item_types = list(args)
        item_meta = {k: v for k, v in meta.items() if k not in ("min_items", "max_items")}
        out = [self.build(t, item, path + (i,), item_meta) for i, (t, item) in enumerate(zip(item_types, items))]
        return _INVALID if any(v is _INVALID for v in out) else tuple(out)

    def build_mapping(self, tp: Any, node: YNode, path: NodePath, meta: Mapping[str, Any]) -> Any:
        if node.kind != "map":
            self.error(node.span, f"expected a mapping, got {_describe(node)}")
            return _INVALID
        value_type = typing.get_args(tp)[1]
        out = {}
        for key, key_span, value in node.value:
            self.keys[path + (key,)] = key_span
            out[key] = self.build(value_type, value, path + (key,), meta)
        if any(v is _INVALID for v in out.values()):
            return _INVALID
        return types.MappingProxyType(out)

    def build_scalar(self, tp: Any, node: YNode, meta: Mapping[str, Any]) -> Any:
        value = node.value if node.kind == "scalar" else None
        if node.kind != "scalar" or value is None:
            self.error(node.span, f"expected {_type_name(tp)}, got {_describe(node)}")
            return _INVALID
        if tp is bool:
            if isinstance(value, bool):
                return value
        elif tp is str:
            if isinstance(value, str):
                return value
            self.error(node.span, f"expected text, got {_describe(node)}", "put the value in quotes")
            return _INVALID
        elif tp in (int, float):
            if isinstance(value, (int, float)) and not isinstance(value, bool) and (tp is float or type(value) is int):
                return self.number(value, node, meta, tp)
        self.error(node.span, f"expected {_type_name(tp)}, got {_describe(node)}")
        return _INVALID

    def number(self, value: float, node: YNode, meta: Mapping[str, Any], tp: type) -> Any:
        """A number checked before any arithmetic on it: finite, of a size a float holds, inside its range."""
        if isinstance(value, float) and not math.isfinite(value):
            self.error(node.span, f"{value} is not a finite number", "write a finite number")
            return _INVALID
        # Compared as Python numbers, exactly: an integer of a thousand digits is never converted to a float.
        if abs(value) > MAX_INTEGER and not _bounded(meta):
            self.error(
                node.span,
                f"{_short(value)} is too large a number (at most {MAX_INTEGER:.3g} here)",
                "write a number of a physical size",
            )
            return _INVALID
        return self.check_range(value, node, meta, tp)

    def check_range(self, value: float, node: YNode, meta: Mapping[str, Any], tp: type = float) -> Any:
        unit = f" {meta['unit']}" if meta.get("unit") else ""
        checks = [
            ("minimum", operator.ge, "at least"),
            ("exclusive_minimum", operator.gt, "greater than"),
            ("maximum", operator.le, "at most"),
            ("exclusive_maximum", operator.lt, "less than"),
        ]
        for key, ok, words in checks:
            bound = meta.get(key)
            if bound is not None and not ok(value, bound):
                self.error(
                    node.span,
                    f"value {_short(value)}{unit} out of range: must be {words} {bound:g}{unit}",
                    f"the allowed range is {_range_text(meta)}",
                )
                return _INVALID
        floor = meta.get("minimum_unless_zero")
        if floor is not None and 0 < value < floor:
            self.error(
                node.span,
                f"value {_short(value)}{unit} out of range: must be 0 or at least {floor:g}{unit}",
                f"the allowed range is 0, or {_range_text({**meta, 'minimum': floor})}",
            )
            return _INVALID
        return tp(value)

    # --- a mapping into a dataclass -------------------------------------------------------------------------
    def build_dataclass(
        self, cls: type, node: YNode, path: NodePath, skip: tuple[str, ...] = (), extra: Mapping[str, Any] | None = None
    ) -> Any:
        if node.kind != "map":
            self.error(node.span, f"expected a mapping, got {_describe(node)}", _mapping_hint(cls, path))
            return _INVALID
        fields = {yaml_key(f): f for f in model_fields(cls)}
        given, misspelt, unknown = self.given_keys(fields, node, path, skip)
        ok = self.check_choices(cls, node, given, misspelt) and not unknown
        kwargs = {}
        hints = self.hints(cls)
        for key, f in fields.items():
            if key in given:
                key_span, value = given[key]
                self.keys[path + (key,)] = key_span
                built = self.build(hints[f.name], value, path + (key,), f.metadata)
                ok = ok and built is not _INVALID
                kwargs[f.name] = built
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                if key in skip or key in misspelt:
                    continue
                where = f"`{path[-1]}`" if path and isinstance(path[-1], str) else "this mapping"
                self.error(node.span, f"missing required key `{key}` in {where}", f"add `{key}:` ({f.metadata['doc']})")
                ok = False
        if not ok:
            return _INVALID
        return cls(**kwargs, **(extra or {}))

    def given_keys(
        self, fields: Mapping[str, dataclasses.Field[Any]], node: YNode, path: NodePath, skip: tuple[str, ...]
    ) -> tuple[dict[str, tuple[Span, YNode]], set[str], int]:
        """The known keys of a mapping with their key span and value, the known keys an unknown key may be a
        misspelling of, and the number of unknown keys (each reported)."""
        given: dict[str, tuple[Span, YNode]] = {}
        misspelt: set[str] = set()
        unknown = 0
        for key, key_span, value in node.value:
            if key in skip or (not path and key.startswith("_")):
                continue
            if key not in fields:
                close = difflib.get_close_matches(key, list(fields), n=1, cutoff=0.6)
                misspelt.update(close)
                hint = f"did you mean `{close[0]}`?" if close else f"known keys: {', '.join(fields)}"
                parent = path[-1] if path and isinstance(path[-1], str) else None
                hint = REMOVED_KEYS.get((parent, key), hint)
                where = f" in `{path[-1]}`" if path and isinstance(path[-1], str) else ""
                self.error(key_span, f"unknown key `{key}`{where}", hint)
                unknown += 1
                continue
            given[key] = (key_span, value)
        return given, misspelt, unknown

    def check_choices(
        self, cls: type, node: YNode, given: Mapping[str, tuple[Span, YNode]], misspelt: set[str]
    ) -> bool:
        """Exactly one key of each one-of group, not null; keys that need another present with it."""
        ok = True
        for group in one_of_groups(cls):
            names = ", ".join("`" + k + "`" for k in group)
            present = [k for k in group if k in given]
            if not present and not misspelt.intersection(group):
                self.error(node.span, f"expected one of {names}")
                ok = False
            for key in present:
                value = given[key][1]
                if value.kind == "scalar" and value.value is None:
                    self.error(
                        value.span,
                        f"`{key}` is null: it chooses nothing",
                        f"give `{key}` its value, or write another of {names} instead",
                    )
                    ok = False
            for other in present[1:]:
                self.error(
                    given[other][0],
                    f"`{other}` given together with `{present[0]}`; only one of {names} may be given",
                )
                ok = False
        for key, needed in requires(cls).items():
            if key in given and needed not in given:
                self.error(given[key][0], f"`{key}` is only meaningful with `{needed}`")
                ok = False
        return ok


def _mapping_hint(cls: type, path: NodePath) -> str:
    """How to write a mapping of `cls`: its required keys, else its keys (`sphere: {radius: ...}`)."""
    fields = model_fields(cls)
    required = [f for f in fields if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    shown = [yaml_key(f) for f in (required or fields)[:4]]
    body = "{" + ", ".join(f"{k}: ..." for k in shown) + "}"
    name = f"{path[-1]}: " if path and isinstance(path[-1], str) else ""
    return f"write `{name}{body}`"


def _bounded(meta: Mapping[str, Any]) -> bool:
    """The field has both a lower and an upper bound of its own."""
    lower = meta.get("minimum") is not None or meta.get("exclusive_minimum") is not None
    upper = meta.get("maximum") is not None or meta.get("exclusive_maximum") is not None
    return lower and upper


def _short(value: float) -> str:
    """A number for a message: `%g` for a float, the first digits and the digit count of a very long integer."""
    if isinstance(value, int) and abs(value) > MAX_INTEGER:
        digits = int(value.bit_length() * math.log10(2)) + 1
        return f"an integer of about {digits} digits" if digits > 20 else str(value)
    return f"{value:g}"


def _range_text(meta: Mapping[str, Any]) -> str:
    """The range a field allows, as `[lo, hi] unit`, with `(` or `)` for an open end."""
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if meta.get("exclusive_minimum") is not None:
        lower = f"({meta['exclusive_minimum']:g}"
    elif meta.get("minimum") is not None:
        lower = f"[{meta['minimum']:g}"
    else:
        lower = "(-inf"
    if meta.get("exclusive_maximum") is not None:
        upper = f"{meta['exclusive_maximum']:g})"
    elif meta.get("maximum") is not None:
        upper = f"{meta['maximum']:g}]"
    else:
        upper = "inf)"
    return f"{lower}, {upper}{unit}"


def parse_task(text: str, file: str = "<task>") -> tuple[Task | None, list[Diagnostic]]:
    """Parse the text of a task file. Returns the Task (None on any error) and every diagnostic found."""
    root, diagnostics = parse_yaml(text, file)
    if root is None:
        return None, diagnostics
    builder = _Builder(file)
    builder.diagnostics.extend(diagnostics)
    if root.kind == "error":
        return None, builder.diagnostics
    if root.kind != "map":
        builder.error(root.span, f"a task file is a mapping (tcmpc, robot, task, ...), got {_describe(root)}")
        return None, builder.diagnostics
    entries = {key: (key_span, value) for key, key_span, value in root.value}
    if "tcmpc" not in entries:
        builder.error(
            START,
            "`tcmpc:` (the format version) is missing",
            f"add `tcmpc: {FORMAT_VERSION}` as the first line",
            code="TC003",
        )
        return None, builder.diagnostics
    key_span, version = entries["tcmpc"]
    if version.kind == "error":  # its own diagnostic says why
        return None, builder.diagnostics
    if version.kind != "scalar" or version.value != FORMAT_VERSION or isinstance(version.value, bool):
        builder.error(
            version.span,
            f"unsupported format version {version.value if version.kind == 'scalar' else _describe(version)}; "
            f"this tcmpc reads format {FORMAT_VERSION}",
            f"write `tcmpc: {FORMAT_VERSION}`",
            code="TC003",
        )
        return None, builder.diagnostics
    builder.values[("tcmpc",)] = version.span
    builder.keys[("tcmpc",)] = key_span
    source = SourceMap(file=file, text=text, values=builder.values, keys=builder.keys)
    task = builder.build_dataclass(Task, root, (), skip=("tcmpc",), extra={"version": FORMAT_VERSION, "source": source})
    builder.values[()] = root.span
    if task is _INVALID or builder.diagnostics:
        return None, builder.diagnostics
    return task, builder.diagnostics


def read_task_text(path: str | Path) -> tuple[str | None, list[Diagnostic]]:
    """Read a task file's text, refusing files that cannot be task files (too large, not UTF-8).

    Raises:
        UsageError: the file does not exist or is not a regular file (exit status 2).
    """
    p = Path(path)
    if not p.exists():
        raise UsageError(f"{path}: no such file")
    if not p.is_file():
        raise UsageError(f"{path}: not a file")
    size = p.stat().st_size
    file = str(path)
    if size > MAX_TASK_FILE_BYTES:
        return None, [
            Diagnostic(
                file,
                1,
                1,
                "TC001",
                f"the file is too large to be a task file ({size / 1e6:.1f} MB; at most "
                f"{MAX_TASK_FILE_BYTES // 1024} KiB)",
                "check that this is the task file you meant",
            )
        ]
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise UsageError(f"{path}: cannot read the file ({exc.strerror})") from None
    try:
        return data.decode("utf-8-sig"), []
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        return None, [
            Diagnostic(file, line, column, "TC001", "the file is not UTF-8 text", "save the task file as UTF-8")
        ]


def load_task(path: str | Path) -> tuple[Task | None, list[Diagnostic]]:
    """Read and parse a task file (schema-level checks only; `tcmpc.lint` runs the rest)."""
    text, diagnostics = read_task_text(path)
    if text is None:
        return None, diagnostics
    return parse_task(text, str(path))
