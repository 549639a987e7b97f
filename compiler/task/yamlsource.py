"""YAML text to a tree of located nodes.

PyYAML composes the text into nodes with marks; this module turns them into `YNode`s that keep a 1-based span for
every node and every mapping key, and it refuses what a task file never needs but an attacker or a typo could
produce: several documents, recursive aliases, alias bombs, very deep nesting, duplicate keys, unknown tags.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Literal

import yaml

from tcmpc.constants import MAX_TASK_DEPTH, MAX_TASK_NODES

from .diagnostics import Diagnostic

_YAML_TAG = "tag:yaml.org,2002:"
_MERGE_TAG = _YAML_TAG + "merge"
_COLLECTION_TAGS = {_YAML_TAG + "seq", _YAML_TAG + "map"}
#: The scalar tags a task file may use, and the kind of value each one is, for messages.
_SCALAR_KINDS = {
    _YAML_TAG + "null": "null",
    _YAML_TAG + "bool": "a boolean",
    _YAML_TAG + "int": "an integer",
    _YAML_TAG + "float": "a number",
    _YAML_TAG + "str": "text",
}
#: What PyYAML's scalar constructors raise on a value they cannot convert (`!!int 0x`, `!!bool maybe`, ...).
_CONSTRUCTOR_ERRORS = (yaml.YAMLError, ValueError, IndexError, KeyError, AttributeError, TypeError, OverflowError)


def _tag_name(tag: str) -> str:
    """A tag as it is written in YAML: `!!timestamp` for the standard ones, else as given."""
    return "!!" + tag.removeprefix(_YAML_TAG) if tag.startswith(_YAML_TAG) else tag


def _excerpt(text: str) -> str:
    """A scalar's text for a message, cut to a readable length."""
    return repr(text) if len(text) <= 40 else repr(text[:30]) + f"... ({len(text)} characters)"


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """PyYAML's safe loader, reading YAML 1.2 floats too: `1e-3` is a number, not the text "1e-3"."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


@dataclass(frozen=True)
class Span:
    """Where a node sits in its file: 1-based line and column of its first and one-past-last character."""

    line: int
    column: int
    end_line: int
    end_column: int

    @staticmethod
    def of(node: yaml.Node) -> Span:
        s, e = node.start_mark, node.end_mark
        return Span(s.line + 1, s.column + 1, e.line + 1, e.column + 1)


START = Span(1, 1, 1, 1)


@dataclass(frozen=True)
class YNode:
    """A YAML node with its location.

    `kind` is "map" (value: tuple of (key, key span, YNode)), "seq" (value: tuple of YNode), "scalar" (value: the
    Python value of a plain YAML scalar: None, bool, int, float or str) or "error" (value: None), a node already
    reported as unusable, kept so that its place is not mistaken for a missing key or a missing list item.
    """

    kind: Literal["map", "seq", "scalar", "error"]
    value: Any
    span: Span
    tag: str = ""


class _Conversion:
    def __init__(self, file: str) -> None:
        self.file = file
        self.count = 0
        self.diagnostics: list[Diagnostic] = []
        constructor = yaml.constructor.SafeConstructor()
        self.constructors = {
            _YAML_TAG + "null": constructor.construct_yaml_null,
            _YAML_TAG + "bool": constructor.construct_yaml_bool,
            _YAML_TAG + "int": constructor.construct_yaml_int,
            _YAML_TAG + "float": constructor.construct_yaml_float,
            _YAML_TAG + "str": constructor.construct_yaml_str,
        }
        self.in_progress: set[int] = set()

    def error(self, span: Span, message: str, hint: str | None = None, code: str = "TC002") -> None:
        self.diagnostics.append(
            Diagnostic(self.file, span.line, span.column, code, message, hint, span.end_line, span.end_column)
        )

    def convert(self, node: yaml.Node, depth: int) -> YNode | None:
        span = Span.of(node)
        self.count += 1
        if self.count > MAX_TASK_NODES:
            raise _Abort(
                span,
                f"the document expands to more than {MAX_TASK_NODES} nodes once its aliases are followed",
                "a task file needs a few hundred nodes; remove the aliases that repeat large collections",
            )
        if depth > MAX_TASK_DEPTH:
            raise _Abort(span, f"collections are nested more than {MAX_TASK_DEPTH} deep", "flatten the document")
        if id(node) in self.in_progress:
            raise _Abort(
                span,
                "an alias refers to the collection that contains it (a recursive alias)",
                "replace the alias by the values it should repeat",
            )
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, span)
        if node.tag not in _COLLECTION_TAGS:
            what = "list" if isinstance(node, yaml.SequenceNode) else "mapping"
            self.error(
                span,
                f"unsupported YAML tag `{_tag_name(node.tag)}` on a {what}",
                "remove the tag: a task file uses plain lists and mappings",
            )
            return YNode("error", None, span)
        self.in_progress.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                items = [self.convert(child, depth + 1) for child in node.value]
                return YNode("seq", tuple(i for i in items if i is not None), span)
            if isinstance(node, yaml.MappingNode):
                return YNode("map", tuple(self.mapping(node, depth)), span)
        finally:
            self.in_progress.discard(id(node))
        self.error(span, f"unsupported YAML node {type(node).__name__}")
        return None

    def scalar(self, node: yaml.ScalarNode, span: Span) -> YNode | None:
        """A plain scalar through PyYAML's own constructor for its tag, each failure a TC002 at the node."""
        kind = _SCALAR_KINDS.get(node.tag)
        if kind is None:
            self.error(
                span,
                f"unsupported YAML value {_excerpt(node.value)} (tag `{_tag_name(node.tag)}`)",
                "write numbers, text, true/false, lists or mappings; put text in quotes",
            )
            return YNode("error", None, span)
        try:
            value = self.constructors[node.tag](node)
        except _CONSTRUCTOR_ERRORS as exc:
            detail = getattr(exc, "problem", None) or str(exc) or type(exc).__name__
            self.error(
                span,
                f"{_excerpt(node.value)} is not {kind} ({' '.join(str(detail).split())[:80]})",
                f"write {kind} as YAML spells it, or put the text in quotes",
            )
            return YNode("error", None, span)
        return YNode("scalar", value, span, node.tag)

    def mapping(self, node: yaml.MappingNode, depth: int) -> list[tuple[str, Span, YNode]]:
        explicit: list[tuple[str, Span, YNode]] = []
        merged: list[tuple[str, Span, YNode]] = []
        seen: dict[str, Span] = {}
        for key_node, value_node in node.value:
            key_span = Span.of(key_node)
            if key_node.tag == _MERGE_TAG:
                merged.extend(self.merge_source(value_node, depth))
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                self.error(key_span, "a mapping key must be a plain name, not a collection")
                continue
            key = key_node.value
            if key in seen:
                first = seen[key]
                self.error(
                    key_span,
                    f"duplicate key {key!r} (first at line {first.line}, column {first.column})",
                    "remove one of them; YAML would silently keep only the last",
                )
                continue
            seen[key] = key_span
            value = self.convert(value_node, depth + 1)
            if value is not None:
                explicit.append((key, key_span, value))
        # Keys written in the mapping override keys merged in with `<<`, as YAML specifies.
        return explicit + [item for item in merged if item[0] not in seen]

    def merge_source(self, node: yaml.Node, depth: int) -> list[tuple[str, Span, YNode]]:
        sources = node.value if isinstance(node, yaml.SequenceNode) else [node]
        out: list[tuple[str, Span, YNode]] = []
        keys: set[str] = set()
        for source in sources:
            if not isinstance(source, yaml.MappingNode):
                self.error(Span.of(source), "`<<` merges mappings only")
                continue
            for item in self.mapping(source, depth + 1):
                if item[0] not in keys:
                    keys.add(item[0])
                    out.append(item)
        return out


class _Abort(Exception):
    def __init__(self, span: Span, message: str, hint: str) -> None:
        self.span, self.message, self.hint = span, message, hint


_NODE_EVENTS = (yaml.ScalarEvent, yaml.SequenceStartEvent, yaml.MappingStartEvent, yaml.AliasEvent)


def _first_node_over_limit(text: str) -> Span | None:
    """Where the text's node count (aliases counted once) first exceeds MAX_TASK_NODES, else None.

    Counted on the parser's events before anything is composed, so that a large file is refused after a bounded
    amount of work.
    """
    count = 0
    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, _NODE_EVENTS):
            count += 1
            if count > MAX_TASK_NODES:
                mark = event.start_mark
                return Span(mark.line + 1, mark.column + 1, mark.line + 1, mark.column + 1)
    return None


def parse_yaml(text: str, file: str) -> tuple[YNode | None, list[Diagnostic]]:
    """Parse one YAML document into located nodes.

    Returns the root node (None if the text has no usable document) and the diagnostics found on the way: TC001 for
    text that is not YAML, TC002 for YAML a task file may not use (duplicate keys, unknown tags, alias bombs).
    """
    try:
        too_many = _first_node_over_limit(text)
        if too_many is not None:
            return None, [
                Diagnostic(
                    file,
                    too_many.line,
                    too_many.column,
                    "TC002",
                    f"the document has more than {MAX_TASK_NODES} nodes",
                    "a task file needs a few hundred nodes; is this the task file you meant?",
                )
            ]
        documents = list(yaml.compose_all(text, Loader=_Loader))
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        context = f" ({exc.context})" if exc.context and exc.problem else ""
        return None, [Diagnostic(file, line, col, "TC001", f"not valid YAML: {problem}{context}")]
    except (yaml.YAMLError, RecursionError, ValueError) as exc:
        return None, [Diagnostic(file, 1, 1, "TC001", f"not valid YAML: {exc}")]
    documents = [d for d in documents if d is not None]
    if not documents:
        return None, [
            Diagnostic(
                file,
                1,
                1,
                "TC002",
                "the file holds no YAML document (it is empty)",
                "a task file needs at least `tcmpc: 1`, `robot:` and `task:`",
            )
        ]
    if len(documents) > 1:
        span = Span.of(documents[1])
        return None, [
            Diagnostic(
                file,
                span.line,
                span.column,
                "TC001",
                "the file holds more than one YAML document",
                "keep one task per file",
            )
        ]
    conversion = _Conversion(file)
    try:
        root = conversion.convert(documents[0], 0)
    except _Abort as abort:
        return None, [Diagnostic(file, abort.span.line, abort.span.column, "TC002", abort.message, abort.hint)]
    except RecursionError:
        return None, [Diagnostic(file, 1, 1, "TC002", "collections are nested too deeply")]
    return root, conversion.diagnostics
