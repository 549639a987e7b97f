"""The distribution: the wheel carries the schemas, the robot model and the FMU template."""

from __future__ import annotations

import subprocess
import sys
import zipfile

import pytest
from conftest import ROOT


@pytest.mark.slow
def test_wheel_carries_the_package_data(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    [wheel] = tmp_path.glob("tcmpc-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for needed in (
        "tcmpc/model/robots/kuka_lwr4.urdf",
        "tcmpc/schemas/task.schema.json",
        "tcmpc/backends/templates/fmu_model.c",
        "tcmpc/cli.py",
        "tcmpc/backends/fmu.py",
        "tcmpc/plan/dynamic.py",
        "tcmpc/timelaw/law.py",
        "tcmpc/lint/rules/transition_force.py",
    ):
        assert needed in names, needed
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    assert "tcmpc = tcmpc.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()
