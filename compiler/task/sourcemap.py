"""Where each node of a task came from: file, line and column by node path."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import PurePath

from .yamlsource import START, Span

#: A node path from the document root: mapping keys and sequence indices, e.g. ("task", "path", 1, "force").
NodePath = tuple[str | int, ...]


@dataclass(frozen=True)
class SourceMap:
    """Spans of the values and keys of a task file, by node path."""

    file: str = "<task>"
    text: str = ""
    values: dict[NodePath, Span] = field(default_factory=dict)
    keys: dict[NodePath, Span] = field(default_factory=dict)

    @property
    def stem(self) -> str:
        return PurePath(self.file).stem

    @property
    def directory(self) -> PurePath:
        return PurePath(self.file).parent

    def span(self, path: NodePath, *, key: bool = False) -> Span:
        """The span of the node at `path` (of its key with `key=True`), else of its nearest ancestor present."""
        table = self.keys if key else self.values
        if path in table:
            return table[path]
        if key and path in self.values:
            return self.values[path]
        while path:
            path = path[:-1]
            if path in self.values:
                return self.values[path]
        return START
