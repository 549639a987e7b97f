"""Shared fixtures: the examples, the test task files, and the built-in robot fitted to them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
TASKS = Path(__file__).resolve().parent / "tasks"


@pytest.fixture(scope="session")
def examples_dir() -> Path:
    return EXAMPLES


@pytest.fixture(scope="session")
def smooth_task():
    from tcmpc.loader import load_task

    task, diagnostics = load_task(EXAMPLES / "whiteboard_smooth.yaml")
    assert task is not None, diagnostics
    return task


@pytest.fixture(scope="session")
def nonsmooth_task():
    from tcmpc.loader import load_task

    task, diagnostics = load_task(EXAMPLES / "whiteboard_nonsmooth.yaml")
    assert task is not None, diagnostics
    return task


@pytest.fixture(scope="session")
def lwr(smooth_task):
    """The LWR-IV with the whiteboard tool and A6 frozen."""
    from tcmpc.robot import load_robot

    return load_robot(smooth_task.robot, EXAMPLES)


@pytest.fixture(scope="session")
def lwr_full():
    """The LWR-IV with every joint active and no tool."""
    from tcmpc.robot import load_robot
    from tcmpc.task import Robot

    return load_robot(Robot(model="kuka_lwr4"))
