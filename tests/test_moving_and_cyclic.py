"""Moving obstacles (TCMP_MO and the state-time planner) and cyclic tasks (C-TCMP)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXAMPLES, example_cell, task_variant

from tcmpc.build import build
from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.plan.result import PlanStatus

CROSSING = 0.3  # s where the path crosses the part's line [m]


@pytest.fixture(scope="module")
def moving_cell():
    return example_cell("moving_obstacle")


def assert_the_part_has_passed(cell, t: float) -> None:
    """At time t [s], when the tip is on the conveyor's line (s = CROSSING), the part has gone past the path: its
    centre downstream of the tip, its surface at least the clearance away from the tip."""
    part = cell.scene.obstacle("part")
    tip = cell.path(np.array([CROSSING]))[0]
    centre = part.placement(t).translation
    assert centre[0] > tip[0], (t, centre)  # the part moves along +x
    assert part.signed_distance(tip[None, :], t)[0] >= cell.scene.clearance - 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("method", ["kinematic", "dynamic"])
def test_the_robot_lets_the_part_pass(moving_cell, method):
    plan = plan_task(moving_cell, 0, method=method)
    assert plan.ok, plan.failed.message
    path = plan.results[0].path
    # The part creeps across the path's line until t = 1.5 s: the tip may only cross once it has gone.
    crossing = path.t[np.argmin(np.abs(path.s - CROSSING))]
    assert_the_part_has_passed(moving_cell, float(crossing))


@pytest.mark.slow
def test_the_part_frozen_on_the_crossing_is_reported(tmp_path):
    frozen = task_variant(
        EXAMPLES / "moving_obstacle.yaml",
        tmp_path,
        {
            "        - {t: 1.5, xyz: [0.52, 0.0, 0.50]}\n        - {t: 2.5, xyz: [0.95, 0.0, 0.50]}": "        - {t: 1.5, xyz: [0.45, 0.0, 0.50]}",
            "  seed: 0": "  seed: 0\n  time_limit: 8\n  max_iterations: 2500",
        },
    )
    task, diagnostics = lint_file(str(frozen))
    assert not diagnostics
    plan = plan_task(build_workcell(task), 0)
    assert not plan.ok
    assert plan.failed.status in (PlanStatus.TIMEOUT, PlanStatus.EXHAUSTED)
    assert "part" in plan.failed.message and "collision" in plan.failed.message


@pytest.mark.slow
def test_moving_obstacle_build_keeps_its_clearance_at_every_time(tmp_path, moving_cell):
    result = build(EXAMPLES / "moving_obstacle.yaml", tmp_path / "plan")
    assert result.certificate.passed
    tr = result.trajectory
    crossing = tr.t[np.argmin(np.abs(tr.s - CROSSING))]
    assert_the_part_has_passed(moving_cell, float(crossing))


@pytest.fixture(scope="module")
def cyclic_cell():
    return example_cell("cyclic_circle")


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cyclic_plan_closes_in_joint_space(cyclic_cell, seed):
    plan = plan_task(cyclic_cell, seed)
    assert plan.ok, plan.failed.message
    assert plan.closure <= 1e-6
    path = plan.results[0].path
    robot = cyclic_cell.robot
    tips = np.array([robot.tip_position(q) for q in path.q])
    assert np.linalg.norm(tips - cyclic_cell.path(path.s), axis=1).max() <= 1e-6


@pytest.mark.slow
def test_the_pseudoinverse_drifts_over_one_cycle(cyclic_cell):
    naive = plan_task(cyclic_cell, 0, method="naive")
    assert naive.ok and naive.closure > 1e-3


@pytest.mark.slow
def test_cyclic_build_certifies_the_closure(tmp_path):
    result = build(EXAMPLES / "cyclic_circle.yaml", tmp_path / "plan")
    assert result.certificate.passed and result.certificate.closure <= 1e-6
    tr = result.trajectory
    np.testing.assert_allclose(tr.q[-1], tr.q[0], atol=1e-9)


@pytest.mark.slow
def test_cyclic_with_the_dynamic_method_says_what_to_change(tmp_path):
    variant = task_variant(EXAMPLES / "cyclic_circle.yaml", tmp_path, {"  method: kinematic": "  method: dynamic"})
    task, _ = lint_file(str(variant))
    plan = plan_task(build_workcell(task), 0)
    assert not plan.ok and "planner.method: kinematic" in plan.failed.message
