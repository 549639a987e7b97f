"""The package's layers, read from its source with `ast`: a module imports only from its own or an earlier layer,
and no modules import each other in a cycle.

The layers, earliest first, are the pipeline's stages: base (errors, constants, trajectory) < task < model < lint <
plan < timelaw < join < verify < backends < simulate < build < cli. `verify` comes after `join` and before `backends`, so the
certificate reads the task, the world and the exported trajectory and cannot lean on the planner or the time law
it checks. Every import of tcmpc counts: absolute and relative, at module level and inside functions, and under
`if TYPE_CHECKING:` (a type is a dependency too). A module that is in no layer fails the test, so a new module
must be placed.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Source folder of each import package, as in pyproject.toml's [tool.setuptools] package-dir.
PACKAGE_DIRS = {"tcmpc": ROOT / "compiler", "tcmpc.backends": ROOT / "backends", "tcmpc.schemas": ROOT / "schemas"}

LAYERS = ("base", "task", "model", "lint", "plan", "timelaw", "join", "verify", "backends", "simulate", "build", "cli")

# Module or package name -> layer; a module belongs to the layer of its longest listed prefix.
# Package data (tcmpc.schemas: JSON files only) sits in the base layer.
LAYER_OF = {
    "tcmpc": "base",
    "tcmpc.errors": "base",
    "tcmpc.constants": "base",
    "tcmpc.trajectory": "base",
    "tcmpc.threads": "base",
    "tcmpc.schemas": "base",
    "tcmpc.task": "task",
    "tcmpc.options": "task",
    "tcmpc.model": "model",
    "tcmpc.lint": "lint",
    "tcmpc.plan": "plan",
    "tcmpc.timelaw": "timelaw",
    "tcmpc.join": "join",
    "tcmpc.compliance": "join",
    "tcmpc.verify": "verify",
    "tcmpc.backends": "backends",
    "tcmpc.simulate": "simulate",
    "tcmpc.build": "build",
    "tcmpc.batch": "build",
    "tcmpc.pool": "build",
    "tcmpc.cache": "build",
    "tcmpc.cluster": "build",
    "tcmpc.portfolio": "build",
    "tcmpc.manifest": "build",
    "tcmpc.summary": "build",
    "tcmpc.cli": "cli",
    "tcmpc.__main__": "cli",
}

# Packages whose every module must be listed by its own name in LAYER_OF, not covered by the package's prefix:
# the top-level package is a set of one-module stages, so a new module there is a new stage or a misplaced one.
EXPLICIT_PACKAGES = ("tcmpc",)


@dataclass(frozen=True)
class Import:
    """One import statement of a tcmpc module: the module it names, where it stands."""

    importer: str
    imported: str
    line: int

    def __str__(self) -> str:
        return f"{self.importer} (line {self.line}) imports {self.imported}"


def module_files() -> dict[str, Path]:
    """Every module of the package: dotted name -> source file."""
    modules: dict[str, Path] = {}
    for package, folder in PACKAGE_DIRS.items():
        for path in sorted(folder.rglob("*.py")):
            relative = path.relative_to(folder).with_suffix("")
            parts = list(relative.parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join([package, *parts])] = path
    return modules


def is_package(name: str, modules: dict[str, Path]) -> bool:
    return modules[name].name == "__init__.py"


def resolve(importer: str, node: ast.Import | ast.ImportFrom, modules: dict[str, Path]) -> list[str]:
    """The tcmpc modules an import statement in module `importer` loads by name (not the parent packages Python
    runs on the way, which every import of a submodule would otherwise join into one cycle with its package)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names if alias.name == "tcmpc" or alias.name.startswith("tcmpc.")]
    if node.level:
        base = importer.split(".") if is_package(importer, modules) else importer.split(".")[:-1]
        if node.level > 1:
            base = base[: len(base) - (node.level - 1)]
        target = ".".join([*base, *(node.module.split(".") if node.module else [])])
    else:
        target = node.module or ""
    if target != "tcmpc" and not target.startswith("tcmpc."):
        return []
    # `from package import name`: the submodule if there is one, else a name defined by the package.
    names = [f"{target}.{alias.name}" for alias in node.names]
    submodules = [name for name in names if name in modules]
    if len(submodules) == len(names):
        return submodules
    return [target, *submodules]


def imports_of(name: str, modules: dict[str, Path]) -> list[Import]:
    tree = ast.parse(modules[name].read_text(), filename=str(modules[name]))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.extend(Import(name, imported, node.lineno) for imported in resolve(name, node, modules))
    return sorted(found, key=lambda i: (i.line, i.imported))


def layer_of(name: str) -> str | None:
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in LAYER_OF:
            if prefix in EXPLICIT_PACKAGES and prefix != name:
                return None
            return LAYER_OF[prefix]
    return None


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (a list of modules, the first repeated at the end) for each strongly connected component with
    more than one module, or a module that imports itself; by Tarjan's algorithm."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                components.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return [cycle_through(component, graph) for component in sorted(components)]


def cycle_through(component: list[str], graph: dict[str, set[str]]) -> list[str]:
    """A shortest cycle through the component's first module (breadth first inside the component)."""
    start, members = component[0], set(component)
    parent: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for v in frontier:
            for w in sorted(graph[v] & members):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(parent[path[-1]])
                    return [start, *reversed(path[:-1]), start] if v != start else [start, start]
                if w not in parent:
                    parent[w] = v
                    following.append(w)
        frontier = following
    raise AssertionError(f"no cycle through {start} in {component}")


@pytest.fixture(scope="module")
def modules() -> dict[str, Path]:
    return module_files()


@pytest.fixture(scope="module")
def imports(modules) -> list[Import]:
    return [i for name in sorted(modules) for i in imports_of(name, modules)]


def test_the_package_is_found(modules):
    # A wrong folder would make every other test here pass on nothing.
    for name in ("tcmpc", "tcmpc.task.loader", "tcmpc.model.scene", "tcmpc.plan.driver", "tcmpc.verify", "tcmpc.cli"):
        assert name in modules, name
    assert "tcmpc.backends" in modules and "tcmpc.backends.fmu" in modules


def test_imports_are_read_absolute_relative_and_inside_functions(modules, imports):
    # Every import of tcmpc names a module of the package (so none is misread), and the package's relative imports
    # and its imports inside functions are among those read.
    unknown = [str(i) for i in imports if i.imported not in modules]
    assert not unknown, "imports of modules that are not in the package:\n" + "\n".join(unknown)
    assert ("tcmpc.__main__", "tcmpc.cli") in {(i.importer, i.imported) for i in imports}
    read = {(i.importer, i.line) for i in imports}
    relative, nested = set(), set()
    for name in modules:
        tree = ast.parse(modules[name].read_text())
        relative |= {(name, n.lineno) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level}
        for function in ast.walk(tree):
            if isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef):
                nested |= {
                    (name, n.lineno)
                    for n in ast.walk(function)
                    if isinstance(n, ast.ImportFrom) and (n.level or (n.module or "").startswith("tcmpc"))
                }
    assert relative and nested, "the package has relative imports and imports inside functions to read"
    assert relative <= read and nested <= read


def test_resolve_relative_imports():
    modules = {
        "tcmpc": Path("compiler/__init__.py"),
        "tcmpc.lint": Path("compiler/lint/__init__.py"),
        "tcmpc.lint.driver": Path("compiler/lint/driver.py"),
        "tcmpc.lint.rules": Path("compiler/lint/rules/__init__.py"),
        "tcmpc.lint.rules.bad_geometry": Path("compiler/lint/rules/bad_geometry.py"),
    }

    def imported(importer: str, source: str) -> list[str]:
        return resolve(importer, ast.parse(source).body[0], modules)

    assert imported("tcmpc.lint.rules.bad_geometry", "from .. import driver") == ["tcmpc.lint.driver"]
    assert imported("tcmpc.lint.rules.bad_geometry", "from ..driver import lint_file") == ["tcmpc.lint.driver"]
    assert imported("tcmpc.lint.rules", "from . import bad_geometry") == ["tcmpc.lint.rules.bad_geometry"]
    assert imported("tcmpc.lint.rules", "from .bad_geometry import RULE") == ["tcmpc.lint.rules.bad_geometry"]
    assert imported("tcmpc.lint.driver", "from . import rules") == ["tcmpc.lint.rules"]
    assert imported("tcmpc.lint.driver", "from .. import __version__") == ["tcmpc"]
    assert imported("tcmpc.lint.driver", "import numpy") == []


def test_find_cycles_reports_each_cycle_once():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"d"}, "e": {"a"}}
    assert find_cycles(graph) == [["a", "b", "c", "a"], ["d", "d"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_every_module_has_a_layer(modules):
    unplaced = [name for name in sorted(modules) if layer_of(name) is None]
    assert not unplaced, f"modules in no layer (add them to LAYER_OF in {Path(__file__).name}): {unplaced}"


def test_no_module_imports_from_a_later_layer(imports):
    violations = []
    for i in imports:
        importer, imported = layer_of(i.importer), layer_of(i.imported)
        if importer is None or imported is None:
            continue  # reported by test_every_module_has_a_layer
        if LAYERS.index(imported) > LAYERS.index(importer):
            violations.append(f"{i}: layer {importer} imports from the later layer {imported}")
    assert not violations, "imports against the layers " + " < ".join(LAYERS) + ":\n" + "\n".join(violations)


def test_verify_reads_nothing_of_the_planner_or_the_time_law(imports):
    # Implied by the layer order; stated on its own because the certificate's independence rests on it.
    leaning = [
        str(i) for i in imports if layer_of(i.importer) == "verify" and layer_of(i.imported) in ("plan", "timelaw")
    ]
    assert not leaning, "the certificate must recompute, not import the checked code:\n" + "\n".join(leaning)


def test_no_import_cycle(modules, imports):
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for i in imports:
        if i.imported in graph:
            graph[i.importer].add(i.imported)
    lines = {(i.importer, i.imported): i.line for i in imports}
    cycles = find_cycles(graph)
    described = [
        " -> ".join(cycle) + "  (" + ", ".join(f"{a}:{lines[a, b]}" for a, b in zip(cycle, cycle[1:])) + ")"
        for cycle in cycles
    ]
    assert not cycles, "modules that import each other (importer:line):\n" + "\n".join(described)
