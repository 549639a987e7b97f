"""Replaying a plan folder in MuJoCo: the references of trajectory.csv fed to the controller at the plan's rate.

At each row k (time t_k) the controller reads the state, commands torques held over the period, and the row
records the state at t_k with the contact forces MuJoCo computes there.

Friction. MuJoCo's frictional contacts solve the friction cone together with the soft normal force, and raise the
normal force above k p + b p' to let friction through (by about 3 N of 10 N on the whiteboard, with chatter when
the friction is stiff). So the surface pairs are frictionless and the replay applies Coulomb friction at the tip
before every physics step: -mu f_n tanh(|v_t| / FRICTION_SPEED) v_t / |v_t|, with f_n the pair's normal force and
v_t the tip's velocity along the surface relative to it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from tcmpc.backends.csv_ import FILE as CSV
from tcmpc.backends.csv_ import read_csv
from tcmpc.errors import UsageError
from tcmpc.model.robot import Robot, load_robot
from tcmpc.model.scene import Scene, build_scene
from tcmpc.task import model as tm
from tcmpc.task.loader import parse_task

from .controller import ControllerKind, Gains, actuator_input, controller_gains, damping_from_mass
from .mjcf import SUBSTEPS, TIP_GEOM, TIP_SITE, SimulationModel, SimulationModelError, simulation_model

#: Sliding speed [m/s] above which the friction is at its Coulomb value (tanh(1) = 76 % of it at this speed).
FRICTION_SPEED = 0.01

MANIFEST = "plan.json"
TASK_COPY = "task.yaml"


@dataclass(frozen=True)
class Plan:
    """What a plan folder holds for a replay: the task, the robot and scene built from it, the references.

    Shapes: t (n,); q, qd, tau (n, joints) [rad, rad/s, Nm]; tip (the references' tool tip: the path y_d(s) moved
    f_d / k_s into a pressed surface), tip_d (the path), force (n, 3) [m, N].
    """

    folder: Path
    task: tm.Task
    robot: Robot
    scene: Scene
    rate: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    tip: np.ndarray
    tip_d: np.ndarray
    force: np.ndarray


@dataclass(frozen=True)
class OtherContact:
    """A contact of the robot with an obstacle the plan does not press on: geoms, first and last time [s], rows, and
    the deepest penetration [m]."""

    robot_geom: str
    obstacle: str
    first: float
    last: float
    rows: int
    depth: float


@dataclass(frozen=True)
class Replay:
    """The simulated run, row by row like the plan. Shapes: q, qd, torque (n, joints) [rad, rad/s, Nm]; tip (n, 3) [m];
    normal_force, tangential_force, depth (n, surfaces) [N, N, m]: the tip's contact with each surface."""

    plan: Plan
    model: SimulationModel
    gains: Gains
    q: np.ndarray
    qd: np.ndarray
    torque: np.ndarray
    tip: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    depth: np.ndarray
    other_contacts: tuple[OtherContact, ...]


def read_plan(folder: str | Path) -> Plan:
    """A plan folder's task (from its copy task.yaml) and references (from trajectory.csv).

    Raises:
        UsageError: the folder is not a plan folder, or its task copy or table does not load.
    """
    folder = Path(folder)
    for needed in (MANIFEST, TASK_COPY, CSV):
        if not (folder / needed).is_file():
            raise UsageError(f"{folder}: not a plan folder ({needed} is missing); give a folder `tcmpc build` wrote")
    task, diagnostics = parse_task((folder / TASK_COPY).read_text(), str(folder / TASK_COPY))
    if task is None:
        raise UsageError(f"{folder / TASK_COPY}: the task copy does not load ({diagnostics[0]})")
    if task.robot.urdf is not None:
        task = replace(task, robot=replace(task.robot, urdf=f"robot/{Path(task.robot.urdf).name}"))
    try:
        content = json.loads((folder / MANIFEST).read_text())
        names, values = read_csv(folder / CSV)
        rate = float(content["rate"])
        joints = tuple(content["robot"]["joints"])
    except (ValueError, KeyError, TypeError) as exc:
        raise UsageError(f"{folder}: plan.json or {CSV} does not read as a plan ({exc})") from None
    index = {n: k for k, n in enumerate(names)}

    def block(prefix: str, keys) -> np.ndarray:
        missing = [f"{prefix}_{k}" for k in keys if f"{prefix}_{k}" not in index]
        if missing:
            raise UsageError(f"{folder}/{CSV} lacks the column(s) {', '.join(missing)}")
        return values[:, [index[f"{prefix}_{k}"] for k in keys]]

    robot = load_robot(task.robot, folder)
    if tuple(robot.joint_names) != joints:
        raise UsageError(f"{folder}: plan.json's joints {joints} are not the task's robot's {robot.joint_names}")
    return Plan(
        folder,
        task,
        robot,
        build_scene(task.scene),
        rate,
        values[:, index["time"]],
        block("q", joints),
        block("qd", joints),
        block("tau", joints),
        block("tip", "xyz"),
        block("tip_d", "xyz"),
        block("force", "xyz"),
    )


def _mocap_poses(plan: Plan, model, data, names: tuple[str, ...], t: float) -> None:
    import mujoco

    for name in names:
        placement = plan.scene.obstacle(name).placement(t)
        mocap = model.body_mocapid[model.body("obstacle_" + name).id]
        data.mocap_pos[mocap] = placement.translation
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(placement.rotation).ravel())
        data.mocap_quat[mocap] = quat


class _Contacts:
    """Reads MuJoCo's contacts into the tip's forces per surface and the other contacts."""

    def __init__(self, model, sim: SimulationModel) -> None:
        self.model = model
        self.tip = model.geom(TIP_GEOM).id
        self.surfaces = {model.geom(p.geom).id: k for k, p in enumerate(sim.pairs)}
        self.other: dict[tuple[str, str], list[float]] = {}

    def read(
        self, data, t: float, normal: np.ndarray, tangential: np.ndarray, depth: np.ndarray, record: bool = True
    ) -> None:
        import mujoco

        wrench = np.zeros(6)
        for i in range(data.ncon):
            contact = data.contact[i]
            geoms = (int(contact.geom1), int(contact.geom2))
            if self.tip in geoms:
                k = self.surfaces[geoms[0] if geoms[1] == self.tip else geoms[1]]
                mujoco.mj_contactForce(self.model, data, i, wrench)
                normal[k] += wrench[0]
                tangential[k] += float(np.hypot(wrench[1], wrench[2]))
                depth[k] = max(depth[k], -float(contact.dist))
                continue
            if not record:
                continue
            names = sorted((self.model.geom(g).name for g in geoms), key=lambda n: not n.startswith(("robot_", "tool")))
            entry = self.other.setdefault((names[0], names[1]), [t, t, 0.0, 0.0])
            entry[1] = t
            entry[2] += 1
            entry[3] = max(entry[3], -float(contact.dist))

    def others(self) -> tuple[OtherContact, ...]:
        return tuple(
            OtherContact(a, b, first, last, int(rows), depth)
            for (a, b), (first, last, rows, depth) in sorted(self.other.items())
        )


class _Friction:
    """Coulomb friction of the tip on each surface, applied as a force at the tip (see the module's docstring)."""

    def __init__(self, plan: Plan, model, sim: SimulationModel) -> None:
        self.model = model
        self.plan = plan
        self.site = model.site(TIP_SITE).id
        self.body = model.site_bodyid[self.site]
        self.surfaces = []
        for pair in sim.pairs:
            surface = next(s for s in plan.task.scene.surfaces if s.name == pair.surface)
            obstacle = plan.scene.obstacle(pair.obstacle)
            normal = np.asarray(surface.normal, dtype=float) / np.linalg.norm(surface.normal)
            self.surfaces.append((pair.friction, obstacle, obstacle.placement(0.0).rotation.T @ normal))

    def apply(self, data, t: float, dt: float, normal_force: np.ndarray) -> np.ndarray:
        """Set data.qfrc_applied to the friction of the tip at time t [s] for these normal forces [N]; returns the
        friction's magnitude per surface [N]."""
        import mujoco

        data.qfrc_applied[:] = 0.0
        magnitudes = np.zeros(len(self.surfaces))
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, self.site, velocity, 0)
        tip = data.site_xpos[self.site].copy()
        for k, (mu, obstacle, local_normal) in enumerate(self.surfaces):
            if mu <= 0.0 or normal_force[k] <= 0.0:
                continue
            now, later = obstacle.placement(t), obstacle.placement(t + dt)
            surface_velocity = (later.act(now.actInv(tip)) - tip) / dt
            normal = now.rotation @ local_normal
            slip = velocity[3:] - surface_velocity
            slip -= normal * (slip @ normal)
            speed = float(np.linalg.norm(slip))
            if speed == 0.0:
                continue
            magnitudes[k] = mu * normal_force[k] * np.tanh(speed / FRICTION_SPEED)
            force = -magnitudes[k] * slip / speed
            mujoco.mj_applyFT(self.model, data, force, np.zeros(3), tip, self.body, data.qfrc_applied)
        return magnitudes


def run_plan(plan: Plan) -> Replay:
    """Run the plan's references through the task's controller in MuJoCo.

    Raises:
        UsageError: MuJoCo is not installed, the robot cannot be modelled, or the controller's gains do not fit.
    """
    try:
        import mujoco
    except ImportError:
        raise UsageError("tcmpc simulate needs MuJoCo: pip install 'tcmpc[sim]'") from None
    robot = plan.robot
    try:
        sim = simulation_model(robot, plan.scene, plan.task, plan.rate)
    except SimulationModelError as exc:
        raise UsageError(str(exc)) from None
    gains = controller_gains(plan.task.simulation.controller, robot.joint_names, robot.full_limits.torque)
    model = mujoco.MjModel.from_xml_string(sim.xml)
    data = mujoco.MjData(model)
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in robot.joint_names])
    vadr = np.array([model.jnt_dofadr[model.joint(n).id] for n in robot.joint_names])
    actuators = np.array([model.actuator(n).id for n in robot.joint_names])
    tip_site = model.site(TIP_SITE).id
    n, nj, ns = len(plan.t), len(robot.joint_names), len(sim.pairs)
    out = {k: np.zeros((n, nj)) for k in ("q", "qd", "torque")}
    tip = np.zeros((n, 3))
    normal, tangential, depth = np.zeros((n, ns)), np.zeros((n, ns)), np.zeros((n, ns))
    contacts = _Contacts(model, sim)
    friction = _Friction(plan, model, sim)
    data.qpos[qadr] = plan.q[0]
    data.qvel[vadr] = plan.qd[0]
    _mocap_poses(plan, model, data, sim.moving, float(plan.t[0]))
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    damping = gains.damping
    for k in range(n):
        q, qd = data.qpos[qadr].copy(), data.qvel[vadr].copy()
        if damping is None or (gains.kind is ControllerKind.IMPEDANCE and gains.damping is None):
            mujoco.mj_fullM(model, data, mass)
            damping = damping_from_mass(gains, np.diag(mass)[vadr])
        model.actuator_biasprm[actuators, 1] = -gains.stiffness
        model.actuator_biasprm[actuators, 2] = -damping
        data.ctrl[actuators] = actuator_input(gains, damping, plan.q[k], plan.qd[k], plan.tau[k])
        for step in range(SUBSTEPS):
            t = float(plan.t[k]) + step * sim.timestep
            _mocap_poses(plan, model, data, sim.moving, t)
            mujoco.mj_forward(model, data)
            now_normal, now_depth = np.zeros(ns), np.zeros(ns)
            contacts.read(data, t, now_normal, np.zeros(ns), now_depth, record=False)
            slip_force = friction.apply(data, t, sim.timestep, now_normal)
            mujoco.mj_step(model, data)
            if step == 0:  # the contacts, positions and forces of the first step are those of the state at t_k
                tip[k] = data.site_xpos[tip_site]
                out["torque"][k] = data.actuator_force[actuators]
                contacts.read(data, float(plan.t[k]), normal[k], tangential[k], depth[k])
                tangential[k] = slip_force
        out["q"][k], out["qd"][k] = q, qd
        if not np.all(np.isfinite(data.qpos)):
            raise UsageError(f"the simulation diverged at t = {plan.t[k]:.3f} s; lower the controller's gains")
    return Replay(
        plan, sim, gains, out["q"], out["qd"], out["torque"], tip, normal, tangential, depth, contacts.others()
    )
