"""Mutated task files for fuzzing lint: structured mutations of every valid task file of the repository and byte
mutations, drawn from a seeded numpy Generator (same seed, same cases).

Used by tests/test_fuzz.py and benchmarks/fuzz_lint.py.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
_PLACEHOLDER = "FUZZ_PLACEHOLDER_7f3a"

#: Values a structured mutation may put in place of any node.
RETYPED: list[Any] = [None, True, False, "text", "", [], {}, 0, 1, -1, [1, 2], [[1, 2, 3]], {"a": 1}, [None], 0.5]
#: Numbers at the edges of what a float holds, and integers that are not floats at all.
EXTREME: list[Any] = [1e308, -1e308, 1.8e308, 1e-300, -1e-300, -0.0, 0.0, 1e154, -1e154, 1e9, 1e6, 5e-324, 10**400]
#: Raw YAML that PyYAML's resolvers and constructors handle in surprising ways.
SPELLINGS: list[str] = [
    "!!int 0x",
    "!!int '-'",
    "!!int ''",
    "!!int 0b",
    "!!int 0o",
    "!!int 1_",
    "!!int 3.5",
    "!!float 'x'",
    "!!float ''",
    "!!float ._",
    "!!timestamp 2001-13-45",
    "!!timestamp 2001-02-30",
    "!!timestamp x",
    "2001-12-14",
    "!!bool maybe",
    "!!null 0",
    "!!binary '~~'",
    "!!binary aGVsbG8=",
    "!!str 1",
    "!!set {a, b}",
    "!!omap [{a: 1}]",
    "!!pairs [{a: 1}]",
    "!!seq {a: 1}",
    "!!map [1]",
    "!!python/tuple [1, 2]",
    "!!python/name:os.system ''",
    "!foo 1",
    "!foo [1, 2, 3]",
    "!foo {a: 1}",
    "!<tag:x> [1]",
    "0x1F",
    "0o17",
    "017",
    "1_000",
    "1:30",
    "190:20:30",
    "0b101",
    "+.inf",
    ".NaN",
    "~",
    "yes",
    "on",
    "'1.0'",
    "1e400",
    "-1e-400",
    "1" * 5000,
    "-" + "9" * 4000,
    "0." + "0" * 3000 + "1",
    "1e" + "9" * 50,
    "[" * 40 + "]" * 40,
    "{a: [*x]}",
]
#: A few ways to make geometry degenerate or enormous, as (node path, value).
GEOMETRY: list[tuple[tuple[Any, ...], Any]] = [
    (("task", "start"), [0.0, 0.0, 0.0]),
    (("task", "start"), [10.0, 0.0, 0.5]),
    (("task", "start"), [1e6, 1e6, 1e6]),
    (("robot", "base", "xyz"), [10.0, 0.0, 0.0]),
    (("robot", "base", "xyz"), [1e154, 0.0, 0.0]),
    (("robot", "base", "rpy"), [1e308, 0.0, 0.0]),
    (("robot", "tool", "tip"), [0.0, 0.0, 1e9]),
    (("task", "path"), [{"line": {"to": [10.45, -0.3, 0.5]}}]),
    (("task", "path"), [{"circle": {"center": [1000.45, -0.3, 0.5], "normal": [0, 0, 1]}}]),
    (("task", "path"), [{"circle": {"center": [0.45, -0.2, 0.5], "normal": [0, 0, 1], "turns": 1000000}}]),
    (("task", "path"), [{"circle": {"center": [0.45, -0.2, 0.5], "normal": [0, 0, 1], "turns": 10**30}}]),
    (("task", "path"), [{"circle": {"center": [0.45, -0.3, 0.5], "normal": [0, 0, 1]}}]),
    (("task", "path"), [{"circle": {"center": [0.45, -0.2, 0.5], "normal": [0, 0, 0]}}]),
    (("task", "path"), [{"circle": {"center": [0.45, -0.2, 0.5], "normal": [1e-300, 0, 1e-300]}}]),
    (("task", "path"), [{"arc": {"to": [0.45, -0.1, 0.5], "center": [0.45, -0.2, 0.5]}}]),
    (("task", "path"), [{"arc": {"to": [0.45, -0.3, 0.5], "center": [0.45, -0.2, 0.5]}}]),
    (("task", "path"), [{"arc": {"to": [0.46, -0.3, 0.5], "center": [0.45, -0.3, 0.5], "normal": [1e-300, 0, 0]}}]),
    (("task", "path"), [{"spline": {"through": [[0.45, -0.3, 0.5]]}}]),
    (("task", "path"), [{"spline": {"through": [[0.5, -0.3, 0.5], [0.5, -0.3, 0.5 + 1e-300]]}}]),
    (("task", "path"), [{"spline": {"through": [[0.5, -0.3, 0.5], [1e154, 0, 0]]}}]),
    (("task", "path"), [{"spline": {"through": [[0.5, -0.3, 0.5]], "end_tangent": [0, 0, 0]}}]),
    (("task", "path"), [{"line": {"to": [0.45 + 1e-12, -0.3, 0.5]}}]),
    (("task", "path"), [{"line": {"to": [0.55, -0.3, 0.5]}}] * 5000),
    (("scene", "clearance"), 1e-300),
    (("scene", "clearance"), 1e308),
    (("scene", "obstacles"), [{"name": "o", "box": [1e-300, 1e-300, 1e-300]}] * 3),
    (("scene", "obstacles"), [{"name": f"o{i}", "sphere": {"radius": 0.01}} for i in range(3000)]),
    (("scene", "obstacles"), [{"name": "o", "box": [1e154, 1e154, 1e154]}]),
    (("scene", "obstacles"), [{"name": "o", "sphere": {"radius": 0.1}, "motion": [{"t": 1e308, "xyz": [0, 0, 0]}]}]),
    (("scene", "obstacles"), [{"name": "o", "sphere": None}]),
    (("scene", "surfaces"), [{"name": "s", "obstacle": "o", "point": [0, 0, 0], "normal": [0, 0, 0]}]),
    (("planner", "step"), 1e-300),
    (("planner", "time_limit"), 1e308),
    (("planner", "max_iterations"), 10**30),
    (("robot", "q_init"), [1e308] * 6),
    (("robot", "q_init"), [1e-300] * 6),
    (("robot", "frozen"), {"A6": 1e308}),
    (("robot", "model"), None),
    (("robot", "urdf"), "x" * 5000),
    (("robot", "urdf"), "/dev/zero"),
    (("robot", "urdf"), "/"),
    (("robot", "urdf"), "\x00"),
    (("robot", "urdf"), "../" * 50 + "etc/passwd"),
    (("robot", "limits", "joints"), {"A1": {"position": [1e308, -1e308]}}),
    (("robot", "limits", "joints"), {"A1": {"velocity": 1e-300, "torque": 1e308}}),
    (("task", "approach"), {"q": [0, 0, 0, 0, 0, 0], "acceleration": 1e-300, "jerk": 1e308}),
    (("task", "retract"), {"q": [1e308] * 6}),
    (("time_law", "force_rate"), 1e-300),
    (("output", "rate"), 1e-300),
]


@dataclass(frozen=True)
class Case:
    """One mutated task file: where it came from, what was done to it, and its bytes."""

    source: Path
    mutation: str
    data: bytes

    def __str__(self) -> str:
        return f"{self.source.relative_to(ROOT)}: {self.mutation}"


def valid_task_files() -> list[Path]:
    """Every task file of the repository that lints clean or nearly (the mutations start from these)."""
    tasks = ROOT / "tests" / "tasks"
    return (
        sorted(ROOT.glob("examples/*.yaml")) + sorted(tasks.glob("good_*.yaml")) + [tasks / "format_page_example.yaml"]
    )


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _paths(value, prefix + (i,))


def _get(tree: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        tree = tree[key]
    return tree


def _set(tree: Any, path: tuple[Any, ...], value: Any) -> None:
    """Set the node at `path`, creating the mappings on the way."""
    for key in path[:-1]:
        if isinstance(tree, dict):
            tree = tree.setdefault(key, {})
            if not isinstance(tree, (dict, list)):
                return
        else:
            tree = tree[key]
    tree[path[-1]] = value


def _dump(tree: Any) -> str:
    return yaml.safe_dump(tree, default_flow_style=None, sort_keys=False, width=100000)


class _Mutator:
    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def pick(self, items: list[Any]) -> Any:
        return items[int(self.rng.integers(len(items)))]

    def structured(self, text: str) -> tuple[str, str]:
        tree = yaml.safe_load(text)
        paths = [p for p in _paths(tree) if p]
        kind = self.pick(["delete", "retype", "extreme", "scale", "spelling", "geometry", "unknown", "duplicate"])
        path = self.pick(paths)
        tree = copy.deepcopy(tree)
        if kind == "delete":
            parent = _get(tree, path[:-1])
            del parent[path[-1]]
            return _dump(tree), f"delete {path}"
        if kind == "retype":
            value = self.pick(RETYPED)
            _set(tree, path, value)
            return _dump(tree), f"{path} = {value!r}"
        if kind == "extreme":
            numbers = [
                p for p in paths if isinstance(_get(tree, p), (int, float)) and not isinstance(_get(tree, p), bool)
            ]
            path = self.pick(numbers) if numbers else path
            value = self.pick(EXTREME)
            _set(tree, path, value)
            return _dump(tree), f"{path} = {str(value)[:40]}"
        if kind == "scale":
            numbers = [
                p for p in paths if isinstance(_get(tree, p), (int, float)) and not isinstance(_get(tree, p), bool)
            ]
            if numbers:
                path = self.pick(numbers)
                factor = self.pick([1e9, 1e6, 1e3, -1.0, 0.0, 1e-9, 10.0])
                _set(tree, path, _get(tree, path) * factor)
                return _dump(tree), f"{path} *= {factor:g}"
            return _dump(tree), "unchanged"
        if kind == "spelling":
            raw = self.pick(SPELLINGS)
            _set(tree, path, _PLACEHOLDER)
            return _dump(tree).replace(_PLACEHOLDER, raw, 1), f"{path} = {raw[:40]}"
        if kind == "geometry":
            where, value = self.pick(GEOMETRY)
            _set(tree, where, copy.deepcopy(value))
            return _dump(tree), f"{where} = {str(value)[:60]}"
        if kind == "unknown":
            parent = _get(tree, path[:-1])
            if isinstance(parent, dict):
                parent[str(path[-1]) + "x"] = 1
            return _dump(tree), f"unknown key beside {path}"
        lines = text.splitlines(keepends=True)
        keyed = [i for i, line in enumerate(lines) if ":" in line and not line.lstrip().startswith("#")]
        i = self.pick(keyed)
        return "".join(lines[: i + 1] + [lines[i]] + lines[i + 1 :]), f"duplicate line {i + 1}"

    def bytewise(self, data: bytes) -> tuple[bytes, str]:
        buf = bytearray(data)
        kind = self.pick(["flip", "insert", "delete", "truncate", "swap"])
        n = int(self.rng.integers(1, 6))
        for _ in range(n):
            if not buf:
                break
            i = int(self.rng.integers(len(buf)))
            if kind == "flip":
                buf[i] ^= 1 << int(self.rng.integers(8))
            elif kind == "insert":
                buf.insert(i, int(self.pick(list(b"{}[]:,-&*!|>'\"#%@`\t\n 0123456789.eE") + [0, 0xFF, 0xC3])))
            elif kind == "delete":
                del buf[i]
            elif kind == "truncate":
                del buf[i:]
            else:
                j = int(self.rng.integers(len(buf)))
                buf[i], buf[j] = buf[j], buf[i]
        return bytes(buf), f"{kind} x{n}"


def cases(count: int, seed: int = 0) -> Iterator[Case]:
    """`count` mutated task files from a seeded generator: about four in five structured, the rest byte mutations."""
    rng = np.random.default_rng(seed)
    sources = [(p, p.read_text()) for p in valid_task_files()]
    mutator = _Mutator(rng)
    for _ in range(count):
        path, text = mutator.pick(sources)
        if rng.random() < 0.8:
            mutated, what = mutator.structured(text)
            yield Case(path, what, mutated.encode("utf-8"))
        else:
            data, what = mutator.bytewise(text.encode("utf-8"))
            yield Case(path, what, data)
