"""The certificate leans on nothing it checks: no import of the planner, the time law, the planner's collision
checker or a later layer, and its own reading of the task's limits and of the contact allowance."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from conftest import EXAMPLES, task_variant

import tcmpc.verify
from tcmpc.task.loader import load_task
from tcmpc.verify.limits import limits_on_segment

VERIFY = Path(tcmpc.verify.__file__).parent
FORBIDDEN = (
    "tcmpc.plan",
    "tcmpc.timelaw",
    "tcmpc.model.collision",
    "coal",
    "tcmpc.backends",
    "tcmpc.build",
    "tcmpc.manifest",
    "tcmpc.cli",
)


def imports(path: Path) -> list[str]:
    """Every module a file imports, relative imports resolved inside tcmpc.verify."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            out.append(f"tcmpc.verify.{base}" if node.level == 1 else ("tcmpc." + base if node.level == 2 else base))
    return out


def test_verify_imports_nothing_from_the_planner_the_time_law_or_a_later_layer():
    found = {
        (path.name, name)
        for path in VERIFY.glob("*.py")
        for name in imports(path)
        if any(name == f or name.startswith(f + ".") for f in FORBIDDEN)
    }
    assert not found


def test_the_import_reader_sees_a_forbidden_import(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("from tcmpc.plan.driver import plan_task\nfrom ..timelaw import law\nimport coal\n")
    assert imports(probe) == ["tcmpc.plan.driver", "tcmpc.timelaw", "coal"]


def test_verify_never_reads_the_planners_collision_world():
    uses = [
        (path.name, node.lineno)
        for path in VERIFY.glob("*.py")
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.Attribute) and node.attr == "world"
    ]
    assert not uses


def test_the_contact_depth_is_the_one_the_task_format_states_for_the_planner_too():
    from tcmpc.constants import CONTACT_PENETRATION
    from tcmpc.model.collision import CONTACT_PENETRATION as planner
    from tcmpc.verify.contact_depth import CONTACT_PENETRATION as certificate

    assert certificate == planner == CONTACT_PENETRATION == 0.5e-3


def scaled_task(tmp_path):
    """whiteboard_smooth with its second segment at half speed and 80 % torque."""
    path = task_variant(
        EXAMPLES / "whiteboard_smooth.yaml",
        tmp_path,
        {
            "      force: {normal: 10, ramp: 0.05}\n": "      force: {normal: 10, ramp: 0.05}\n"
            "      limits: {velocity_scale: 0.5, torque_scale: 0.8}\n"
        },
    )
    task, diagnostics = load_task(path)
    assert task is not None, diagnostics
    return task


def test_segment_limits_scale_the_models_on_their_segment_only(tmp_path, lwr):
    task = scaled_task(tmp_path)
    model = lwr.full_limits
    scaled = limits_on_segment(task, lwr, 1)
    assert np.array_equal(scaled.full_velocity, model.velocity * 0.5)
    assert np.array_equal(scaled.velocity, model.velocity[lwr.active_index] * 0.5)
    assert np.array_equal(scaled.torque, model.torque * 0.8)
    assert scaled.velocity.shape == (lwr.nq,) and scaled.torque.shape == (lwr.full_model.nv,)
    for segment in (-1, 0, 2):
        plain = limits_on_segment(task, lwr, segment)
        assert np.array_equal(plain.full_velocity, model.velocity) and np.array_equal(plain.torque, model.torque)
        assert np.array_equal(plain.lower, model.lower) and np.array_equal(plain.upper, model.upper)


@pytest.mark.parametrize("example", sorted(p.stem for p in EXAMPLES.glob("*.yaml")))
def test_the_certificates_limits_agree_with_the_planners_on_every_segment(example, tmp_path):
    from tcmpc.model.limits import path_limits
    from tcmpc.model.robot import load_robot

    task, diagnostics = load_task(EXAMPLES / f"{example}.yaml")
    assert task is not None, diagnostics
    robot = load_robot(task.robot, EXAMPLES)
    planner = path_limits(task, robot)
    for segment in range(len(task.task.path)):
        ours, theirs = limits_on_segment(task, robot, segment), planner.on_segment(segment)
        np.testing.assert_array_equal(ours.velocity, theirs.velocity)
        np.testing.assert_array_equal(ours.torque, theirs.torque)


def test_scaled_segment_limits_agree_with_the_planners(tmp_path, lwr):
    from tcmpc.model.limits import path_limits

    task = scaled_task(tmp_path)
    planner = path_limits(task, lwr)
    for segment in range(len(task.task.path)):
        ours, theirs = limits_on_segment(task, lwr, segment), planner.on_segment(segment)
        np.testing.assert_array_equal(ours.velocity, theirs.velocity)
        np.testing.assert_array_equal(ours.torque, theirs.torque)
