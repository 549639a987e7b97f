"""tcmpc simulate: the MuJoCo model, the contact law it realizes, and replays of built plans."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import task_variant

from tcmpc import compliance
from tcmpc.backends.csv_ import read_csv
from tcmpc.build import build
from tcmpc.cli import main
from tcmpc.simulate import simulate_folder
from tcmpc.simulate.mjcf import CONTACT_IMPEDANCE, TIP_SITE, contact_solref, simulation_model
from tcmpc.simulate.replay import read_plan
from tcmpc.timelaw import dwell
from tcmpc.verify import contact as verify_contact

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _exit_code(argv: list[str]) -> int:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return int(exc.value.code)


def _press_model(mass: float, stiffness: float, damping: float) -> mujoco.MjModel:
    """A sphere of this mass on a slider, pressed into a wall by the contact pair that contact_solref sets up."""
    d = CONTACT_IMPEDANCE
    xml = f"""<mujoco><option timestep="0.0005" gravity="0 0 0" cone="elliptic"/><worldbody>
    <geom name="wall" type="box" size="0.1 0.1 0.1" pos="0.1 0 0" contype="0" conaffinity="0"/>
    <body name="b"><joint name="x" type="slide" axis="1 0 0"/>
    <geom name="tip" type="sphere" size="0.001" mass="{mass}" contype="0" conaffinity="0"/></body></worldbody>
    <contact><pair geom1="tip" geom2="wall" condim="1" solref="-1 -1" solimp="{d} {d} 0.001 0.5 2"/></contact></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    model.pair_solref[0] = contact_solref(stiffness, damping, float(model.body_invweight0[1, 0]))
    return model


@pytest.mark.parametrize("mass", [0.5, 2.0, 8.0])
def test_contact_pair_realizes_the_surface_stiffness_and_damping(mass):
    stiffness, damping = 3.0e4, 100.0
    model = _press_model(mass, stiffness, damping)
    data = mujoco.MjData(model)
    rows = []
    for k in range(4000):
        data.qfrc_applied[0] = 10.0 + 5.0 * np.sin(2 * np.pi * 5 * k * model.opt.timestep)
        mujoco.mj_forward(model, data)
        if data.ncon:
            wrench = np.zeros(6)
            mujoco.mj_contactForce(model, data, 0, wrench)
            rows.append((wrench[0], data.qpos[0] + 0.001, data.qvel[0]))
        mujoco.mj_step(model, data)
    force, penetration, rate = np.array(rows).T
    law = np.maximum(stiffness * penetration + damping * rate, 0.0)  # unilateral: the surface only pushes
    assert len(rows) > 3000
    assert np.max(np.abs(force - law)) < 0.02 * force.max()


def test_not_a_plan_folder_is_a_usage_error(tmp_path, capsys):
    assert _exit_code(["simulate", str(tmp_path)]) == 2
    assert "not a plan folder" in capsys.readouterr().err


@pytest.fixture(scope="module")
def cyclic_plan(built_cyclic) -> Path:
    return built_cyclic[1]


@pytest.mark.slow
def test_model_has_the_plans_kinematics_and_dynamics(cyclic_plan):
    plan = read_plan(cyclic_plan)
    sim = simulation_model(plan.robot, plan.scene, plan.task, plan.rate)
    model = mujoco.MjModel.from_xml_string(sim.xml)
    data = mujoco.MjData(model)
    full = plan.robot.full_model
    pdata = full.createData()
    for k in range(0, len(plan.t), 97):
        data.qpos[:] = plan.q[k]
        data.qvel[:] = plan.qd[k]
        mujoco.mj_forward(model, data)
        assert np.allclose(data.site_xpos[model.site(TIP_SITE).id], plan.tip[k], atol=1e-6)
        mass = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, mass)
        upper = pin.crba(full, pdata, plan.q[k])
        assert np.allclose(mass, np.triu(upper) + np.triu(upper, 1).T, atol=1e-6)


@pytest.mark.slow
def test_simulated_cyclic_plan_follows_its_references(cyclic_plan, tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    assert _exit_code(["simulate", str(cyclic_plan), "-o", str(first)]) == 0
    assert _exit_code(["simulate", str(cyclic_plan), "-o", str(second)]) == 0
    content = json.loads((first / "simulation.json").read_text())
    assert content["tip_error"]["all"]["samples"] == len(read_csv(cyclic_plan / "trajectory.csv")[1])
    assert content["tip_error"]["all"]["max"] < 0.005  # the default impedance keeps the tip within 5 mm
    assert content["other_contacts"] == []
    assert (first / "simulation.json").read_bytes() == (second / "simulation.json").read_bytes()
    assert {p.name for p in first.iterdir()} >= {"simulation.json", "model.xml", "tip_error.png", "torques.png"}


def _without_force_term(folder: Path) -> None:
    """Remove J^T f_d from the plan's feed-forward torques in trajectory.csv."""
    plan = read_plan(folder)
    robot, data = plan.robot, plan.robot.full_model.createData()
    names, values = read_csv(folder / "trajectory.csv")
    columns = [names.index(f"tau_{j}") for j in robot.joint_names]
    for k in range(len(values)):
        J = pin.computeFrameJacobian(robot.full_model, data, plan.q[k], robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)
        values[k, columns] -= J[:3].T @ plan.force[k]
    lines = [",".join(f'"{n}"' for n in names)] + [",".join(repr(float(v)) for v in row) for row in values]
    (folder / "trajectory.csv").write_text("\n".join(lines) + "\n", encoding="ascii")


@pytest.mark.slow
def test_plan_without_its_force_term_fails_the_force_tolerance(tmp_path):
    # The board as the task leaves it: the default stiffness, damping and friction.
    text = (EXAMPLES / "whiteboard_nonsmooth.yaml").read_text()
    # The references sit as deep in the board as it returns f_d: the force within 5 % on average, 15 % everywhere.
    text += "\nsimulation:\n  tolerance: {force_error_mean: 0.05, force_error: 0.15}\n"
    task = tmp_path / "task.yaml"
    task.write_text(text)
    plan = tmp_path / "plan"
    build(task, plan)
    result = simulate_folder(plan)
    assert result.passed
    assert _exit_code(["verify", str(plan)]) == 0  # plan/simulation/ is not part of the plan
    with_term = json.loads((plan / "simulation" / "simulation.json").read_text())
    # On the robot too the board pushes back k p + b p' (p the tip's penetration), and friction stays within mu f.
    run, board = result.run, result.run.plan.task.scene.surfaces[0]
    force, depth = run.normal_force[:, 0], run.depth[:, 0]
    pressing = force > 1.0
    law = board.stiffness * depth + board.damping * np.gradient(depth, run.plan.t)
    assert pressing.sum() > 100
    assert np.median(np.abs(force - law)[pressing]) < 0.05
    assert np.all(run.tangential_force[:, 0] <= board.friction * force + 0.05)  # f_n of the step before
    assert run.tangential_force[pressing, 0].max() > 0.9 * board.friction * force[pressing].max()
    stripped = tmp_path / "stripped"
    shutil.copytree(plan, stripped)
    _without_force_term(stripped)
    assert _exit_code(["simulate", str(stripped)]) == 5
    without = json.loads((stripped / "simulation" / "simulation.json").read_text())
    assert without["passed"] is False
    assert (
        without["surfaces"][0]["force"]["mean_relative_error"]
        > with_term["surfaces"][0]["force"]["mean_relative_error"]
    )


def test_default_gains_follow_the_torque_limits_and_damping_the_mass_matrix():
    from tcmpc.errors import UsageError
    from tcmpc.simulate.controller import STIFFNESS_PER_TORQUE, controller_gains, damping_from_mass
    from tcmpc.task import model as tm

    limits = np.array([176.0, 100.0, 38.0])
    gains = controller_gains(tm.ControllerOptions(), ("a", "b", "c"), limits)
    assert np.allclose(gains.stiffness, STIFFNESS_PER_TORQUE * limits)
    mass = np.array([2.0, 0.5, 0.01])
    damping = damping_from_mass(gains, mass)
    # a joint alone with its diagonal inertia is damped at the default ratio
    assert np.allclose(damping / (2 * np.sqrt(gains.stiffness * mass)), tm.ControllerOptions().damping_ratio)
    with pytest.raises(UsageError, match="one per joint"):
        controller_gains(tm.ControllerOptions(stiffness=(1.0, 2.0)), ("a", "b", "c"), limits)


@pytest.mark.parametrize("example", ["panda_wipe", "mobile_fetch"])
def test_a_robot_with_meshes_or_a_mobile_base_is_refused_with_a_message(example):
    from importlib import metadata

    from tcmpc.model.robot import load_robot
    from tcmpc.model.scene import build_scene
    from tcmpc.simulate.mjcf import SimulationModelError
    from tcmpc.task.loader import load_task

    try:
        metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        if example == "panda_wipe":
            pytest.skip("needs the robots extra (example-robot-data)")
    task, _ = load_task(EXAMPLES / f"{example}.yaml")
    robot = load_robot(task.robot, EXAMPLES)
    with pytest.raises(SimulationModelError, match="cannot be simulated yet"):
        simulation_model(robot, build_scene(task.scene), task, 1000.0)


def _short_touch_task(tmp_path: Path) -> Path:
    """whiteboard_nonsmooth shortened: the tip meets the board at 45 deg and stops, builds 10 N up at rest,
    writes 5 cm at 0.1 m/s, releases at rest and leaves at 45 deg (no lamp: a short path gets by without it)."""
    lamp = "    - name: lamp\n      cylinder: {radius: 0.06, length: 0.6}\n      pose: {xyz: [0.40, 0.05, 1.02]}\n"
    replace = {
        lamp: "",
        "line: {to: [0.70, 0.20, 0.50]}": "line: {to: [0.70, 0.01, 0.50]}",
        "line: {to: [0.45, 0.45, 0.50]}": "line: {to: [0.60, 0.06, 0.50]}",
        "output:": "simulation:\n  tolerance: {contact_timing: 0.01}\n\noutput:",
    }
    return task_variant(EXAMPLES / "whiteboard_nonsmooth.yaml", tmp_path, replace)


@pytest.mark.slow
def test_contact_is_made_and_broken_when_the_plan_makes_and_breaks_it(tmp_path, monkeypatch):
    task = _short_touch_task(tmp_path)
    build(task, tmp_path / "plan")
    result = simulate_folder(tmp_path / "plan")
    (board,) = result.content["surfaces"]
    (contact,) = board["contacts"]
    assert result.passed  # made and broken within 10 ms of the plan's f_d crossing CONTACT_FORCE
    assert abs(contact["made"]) <= 0.01 and abs(contact["broken"]) <= 0.01
    assert board["contacts_unplanned"] == [] and result.content["other_contacts"] == []
    # Before the plan's force makes the contact the simulated tip does not press the board.
    plan, run = result.run.plan, result.run
    first = contact["planned"][0]
    assert run.normal_force[plan.t < first - 0.01, 0].max(initial=0.0) == 0.0  # not even touched
    # References on the board where the path arrives (a stand-off of 1 nm, the build-up as the force rate alone
    # times it): the arm touches the board on arriving, before the plan's force makes the contact.
    monkeypatch.setattr(compliance, "REFERENCE_STANDOFF", 1e-9)
    monkeypatch.setattr(verify_contact, "REFERENCE_STANDOFF", 1e-9)
    monkeypatch.setattr(dwell, "REFERENCE_STANDOFF", 1e-9)
    build(task, tmp_path / "on_the_board")
    bumped = simulate_folder(tmp_path / "on_the_board")
    (board,) = bumped.content["surfaces"]
    early = bumped.run.plan.t < board["contacts"][0]["planned"][0] - 0.01
    assert bumped.run.normal_force[early, 0].max(initial=0.0) > 0.0
