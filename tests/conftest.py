"""Shared fixtures: the examples, the test task files, and the built-in robot fitted to them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
TASKS = Path(__file__).resolve().parent / "tasks"

# Cases of a parametrized test that are slow while the test's other cases are not: the parameters come from a glob,
# so they cannot carry the mark themselves. TC303's bad task makes the reachability rule run IK along a whole path.
SLOW_CASES = frozenset({"tests/test_lint.py::test_bad_task_fires_its_code_at_the_node_at_fault[TC303_unreachable]"})


# Session fixtures that build or plan. Under pytest-xdist (`-n 2 --dist loadgroup`, the README's command) every test
# that shares one of them, or a module-scoped fixture, with another test runs on the same worker: each is then made
# once per run, not once per worker. The other session fixtures only read a file and stay out of the grouping.
BUILT_ONCE = frozenset({"built_smooth", "built_nonsmooth", "built_cyclic", "smooth_kinematic_plan"})


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook, which appends the group to the node id
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.nodeid in SLOW_CASES:
            item.add_marker(pytest.mark.slow)
    for item, group in _worker_groups(items).items():
        item.add_marker(pytest.mark.xdist_group(group))


def _shared_fixtures(item: pytest.Item) -> list[str]:
    """The costly fixtures an item uses that outlive it: module-scoped ones (named with their module) and BUILT_ONCE."""
    definitions = getattr(item, "_fixtureinfo", None)
    if definitions is None:
        return []
    shared = []
    for name, defs in definitions.name2fixturedefs.items():
        if defs[-1].scope == "module":
            shared.append(f"{item.path.stem}.{name}")
        elif name in BUILT_ONCE:
            shared.append(name)
    return shared


def _worker_groups(items: list[pytest.Item]) -> dict[pytest.Item, str]:
    """Items that share a costly fixture, directly or through other items, in one group named after its first fixture."""
    parent: dict[str, str] = {}

    def root(name: str) -> str:
        while parent.setdefault(name, name) != name:
            name = parent[name]
        return name

    uses = {item: _shared_fixtures(item) for item in items}
    for names in uses.values():
        for other in names[1:]:
            parent[root(other)] = root(names[0])
    return {item: root(names[0]) for item, names in uses.items() if names}


@pytest.fixture(scope="session")
def examples_dir() -> Path:
    return EXAMPLES


@pytest.fixture(scope="session")
def smooth_task():
    from tcmpc.task.loader import load_task

    task, diagnostics = load_task(EXAMPLES / "whiteboard_smooth.yaml")
    assert task is not None, diagnostics
    return task


@pytest.fixture(scope="session")
def nonsmooth_task():
    from tcmpc.task.loader import load_task

    task, diagnostics = load_task(EXAMPLES / "whiteboard_nonsmooth.yaml")
    assert task is not None, diagnostics
    return task


@pytest.fixture(scope="session")
def lwr(smooth_task):
    """The LWR-IV with the whiteboard tool and A6 frozen."""
    from tcmpc.model.robot import load_robot

    return load_robot(smooth_task.robot, EXAMPLES)


@pytest.fixture(scope="session")
def lwr_full():
    """The LWR-IV with every joint active and no tool."""
    from tcmpc.model.robot import load_robot
    from tcmpc.task.model import Robot

    return load_robot(Robot(model="kuka_lwr4"))


@pytest.fixture(scope="session")
def smooth_cell(smooth_task):
    from tcmpc.model.workcell import build_workcell

    return build_workcell(smooth_task)


@pytest.fixture(scope="session")
def nonsmooth_cell(nonsmooth_task):
    from tcmpc.model.workcell import build_workcell

    return build_workcell(nonsmooth_task)


def build_example(tmp_path_factory, name: str):
    """An example built into a fresh folder: (BuildResult, folder)."""
    from tcmpc.build import build

    folder = tmp_path_factory.mktemp(name) / "plan"
    return build(EXAMPLES / f"{name}.yaml", folder), folder


def example_cell(name: str):
    """The workcell of an example, which lints clean."""
    from tcmpc.lint.driver import lint_file
    from tcmpc.model.workcell import build_workcell

    task, diagnostics = lint_file(str(EXAMPLES / f"{name}.yaml"))
    assert task is not None and not diagnostics
    return build_workcell(task)


@pytest.fixture(scope="session")
def built_smooth(tmp_path_factory):
    """whiteboard_smooth built once for the whole session: (BuildResult, folder)."""
    return build_example(tmp_path_factory, "whiteboard_smooth")


@pytest.fixture(scope="session")
def built_nonsmooth(tmp_path_factory):
    return build_example(tmp_path_factory, "whiteboard_nonsmooth")


@pytest.fixture(scope="session")
def built_cyclic(tmp_path_factory):
    """cyclic_circle (the fastest example to build) built once for the whole session: (BuildResult, folder)."""
    return build_example(tmp_path_factory, "cyclic_circle")


@pytest.fixture(scope="session")
def smooth_kinematic_plan(smooth_cell):
    """whiteboard_smooth planned once by the kinematic planner with seed 0 (a TaskPlan)."""
    from tcmpc.plan.driver import plan_task

    return plan_task(smooth_cell, 0, method="kinematic")


def task_variant(base: Path, tmp_path: Path, replace: dict[str, str], name: str = "variant.yaml") -> Path:
    """A copy of a task file with some text replaced (each key must occur), written into tmp_path."""
    text = base.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path
