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


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.nodeid in SLOW_CASES:
            item.add_marker(pytest.mark.slow)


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


@pytest.fixture(scope="session")
def built_smooth(tmp_path_factory):
    """whiteboard_smooth built once for the whole session: (BuildResult, folder)."""
    from tcmpc.build import build

    folder = tmp_path_factory.mktemp("smooth") / "plan"
    return build(EXAMPLES / "whiteboard_smooth.yaml", folder), folder


@pytest.fixture(scope="session")
def built_nonsmooth(tmp_path_factory):
    from tcmpc.build import build

    folder = tmp_path_factory.mktemp("nonsmooth") / "plan"
    return build(EXAMPLES / "whiteboard_nonsmooth.yaml", folder), folder


def task_variant(base: Path, tmp_path: Path, replace: dict[str, str], name: str = "variant.yaml") -> Path:
    """A copy of a task file with some text replaced (each key must occur), written into tmp_path."""
    text = base.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path
