"""The MuJoCo model of a task, written as MJCF: the robot from Pinocchio's model of the task (the same URDF, inertias,
base placement and tool mass), its tool, every obstacle (moving ones as mocap bodies) and the contact surfaces.

Contacts. Robot links and the tool's shape collide with every obstacle (these are the "other contacts" a simulation
reports); the robot does not collide with itself, and the tool's shape not with the obstacle of a surface it
touches (the tool presses with its tip, the task point). The tip touches a surface through an explicit contact
pair: a small sphere at the tip and a copy of the surface's obstacle moved into it along the surface's normal by
the sphere's radius, so that the contact starts when the tip point crosses the surface plane.

The pair realizes the surface's stiffness k [N/m] and damping b [N s/m]: f = k p + b p' (p the tip's penetration
[m]), unilateral and frictionless; the replay adds the Coulomb friction (tcmpc.simulate.replay). For a
constant impedance d (solimp dmin = dmax = d) and solref = (-k (1 - d) A0, -b (1 - d) A0), MuJoCo's soft contact
force is f = (R (k p + b p') - a0) / (A + R), with R = (1 - d) A0 / d its regularizer, A0 the model's constant
approximation of the contact's inverse mass (the two bodies' body_invweight0), A the true one and a0 the
acceleration along the normal without the contact: f = k p + b p' in every static state, and in motion it differs
by about a0 / R. A small impedance d makes R large and that difference small.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from tcmpc.model.robot import TIP_FRAME, Robot
from tcmpc.model.scene import Scene, SceneObstacle, Shape
from tcmpc.task import model as tm

#: Constant impedance of the surface contacts: small, so that the force follows k p + b p' closely (see above).
CONTACT_IMPEDANCE = 0.01
#: Radius of the sphere at the tool tip that touches the surfaces [m].
TIP_RADIUS = 0.001
#: Physics steps per control period (the controller holds its torques over a period).
SUBSTEPS = 2

TIP_SITE = "tool_tip"
TIP_GEOM = "tool_tip"
TOOL_BODY = "tool"


class SimulationModelError(Exception):
    """The task's robot has something the MuJoCo model cannot hold (a mesh collision shape, a mobile base)."""


@dataclass(frozen=True)
class SurfacePair:
    """The tip-surface contact pair of one surface, with MuJoCo's solref that realizes its stiffness and damping."""

    surface: str
    obstacle: str
    geom: str
    stiffness: float
    damping: float
    friction: float
    solref: tuple[float, float]


@dataclass(frozen=True)
class SimulationModel:
    """The MJCF text and what the replay needs to find in the compiled model."""

    xml: str
    joint_names: tuple[str, ...]
    pairs: tuple[SurfacePair, ...]
    moving: tuple[str, ...]
    timestep: float


def _num(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_num(x) for x in np.asarray(v, dtype=float).ravel())


def _quat(rotation: np.ndarray) -> str:
    q = pin.Quaternion(np.asarray(rotation, dtype=float))
    return _vec([q.w, q.x, q.y, q.z])


def _placement(m: pin.SE3) -> str:
    return f'pos="{_vec(m.translation)}" quat="{_quat(m.rotation)}"'


def _shape_geom(shape: Shape) -> str:
    if shape.kind == "box":
        return f'type="box" size="{_vec(shape.half_extents)}"'
    if shape.kind == "sphere":
        return f'type="sphere" size="{_num(shape.radius)}"'
    return f'type="{shape.kind}" size="{_num(shape.radius)} {_num(shape.half_length)}"'


def _coal_geom(geometry) -> str:
    """MJCF type and size of a Pinocchio collision geometry (coal primitives only)."""
    import coal

    if isinstance(geometry, coal.Box):
        return f'type="box" size="{_vec(geometry.halfSide)}"'
    if isinstance(geometry, coal.Sphere):
        return f'type="sphere" size="{_num(geometry.radius)}"'
    if isinstance(geometry, coal.Cylinder):
        return f'type="cylinder" size="{_num(geometry.radius)} {_num(geometry.halfLength)}"'
    if isinstance(geometry, coal.Capsule):
        return f'type="capsule" size="{_num(geometry.radius)} {_num(geometry.halfLength)}"'
    raise SimulationModelError(
        f"a collision shape of type {type(geometry).__name__} cannot be simulated yet; use boxes, spheres, "
        "cylinders and capsules as the URDF's collision shapes"
    )


def _joint_axis(robot: Robot, j: int) -> tuple[str, np.ndarray]:
    joint = robot.full_model.joints[j]
    name = joint.shortname()
    kind = "hinge" if name.startswith("JointModelR") else "slide"
    if name[-1] in "XYZ":
        return kind, np.eye(3)["XYZ".index(name[-1])]
    return kind, np.asarray(joint.extract().axis if hasattr(joint, "extract") else joint.axis, dtype=float)


def _inertial(inertia: pin.Inertia) -> str:
    mass = max(float(inertia.mass), 1e-6)  # MuJoCo wants a mass on every moving body
    I = np.asarray(inertia.inertia, dtype=float) + np.eye(3) * 1e-9
    full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    return f'<inertial pos="{_vec(inertia.lever)}" mass="{_num(mass)}" fullinertia="{_vec(full)}"/>'


def _tool_geom(shape: tm.ToolShape, tip: np.ndarray) -> str:
    """The tool's shape as in tcmpc.model.robot: along the flange's z axis from the flange."""
    if shape.cylinder is not None:
        c = shape.cylinder
        return f'type="cylinder" size="{_num(c.radius)} {_num(c.length / 2)}" pos="0 0 {_num(c.length / 2)}"'
    if shape.capsule is not None:
        k = shape.capsule
        return f'type="capsule" size="{_num(k.radius)} {_num(k.length / 2)}" pos="0 0 {_num(k.radius + k.length / 2)}"'
    if shape.sphere is not None:
        return f'type="sphere" size="{_num(shape.sphere.radius)}" pos="{_vec(tip / 2)}"'
    assert shape.box is not None, "a tool shape has exactly one kind (the loader checks that)"
    return f'type="box" size="{_vec(np.asarray(shape.box) / 2)}" pos="{_vec(tip / 2)}"'


def _robot_geoms(robot: Robot) -> dict[int, list[str]]:
    """Collision geoms per full-model joint (0: the base, in the world body), from the URDF."""
    from pathlib import Path

    from tcmpc.model.meshes import is_mesh
    from tcmpc.model.mobile import BASE_JOINTS

    if any(is_mesh(obj.geometry) for obj in robot.geometry.geometryObjects):
        raise SimulationModelError(
            "a robot with collision meshes cannot be simulated yet; use boxes, spheres, cylinders and capsules as "
            "the URDF's collision shapes"
        )
    if set(BASE_JOINTS) & set(robot.joint_names):
        raise SimulationModelError("a robot on a mobile base cannot be simulated yet")
    urdf = Path(robot.urdf)
    geometry = pin.buildGeomFromUrdf(robot.full_model, str(urdf), pin.COLLISION, package_dirs=[str(urdf.parent)])
    out: dict[int, list[str]] = {}
    for k, obj in enumerate(geometry.geometryObjects):
        out.setdefault(int(obj.parentJoint), []).append(
            f'<geom name="robot_{k}" {_coal_geom(obj.geometry)} {_placement(obj.placement)} '
            f'contype="1" conaffinity="0" rgba="1 0.5 0 1"/>'
        )
    return out


def _robot_body(robot: Robot, j: int, geoms: dict[int, list[str]], children: dict[int, list[int]], tool: str) -> str:
    model = robot.full_model
    kind, axis = _joint_axis(robot, j)
    lines = [
        f"<body name={quoteattr('link_of_' + model.names[j])} {_placement(model.jointPlacements[j])}>",
        f'<joint name={quoteattr(model.names[j])} type="{kind}" axis="{_vec(axis)}"/>',
        _inertial(model.inertias[j]),
        *geoms.get(j, []),
    ]
    lines += [_robot_body(robot, c, geoms, children, tool) for c in children.get(j, [])]
    tip_frame = model.frames[model.getFrameId(TIP_FRAME)]
    if tip_frame.parentJoint == j:
        lines.append(tool)
    lines.append("</body>")
    return "\n".join(lines)


def _tool_body(robot: Robot, task: tm.Task) -> str:
    """The tool: a body on the flange (its shape, the tip site and the tip's contact sphere)."""
    model = robot.full_model
    tip_frame = model.frames[model.getFrameId(TIP_FRAME)]
    flange = model.frames[tip_frame.parentFrame]
    tip = np.asarray(task.robot.tool.tip, dtype=float)
    lines = [f'<body name="{TOOL_BODY}" {_placement(flange.placement)}>']
    if task.robot.tool.shape is not None:
        lines.append(
            f'<geom name="tool_shape" {_tool_geom(task.robot.tool.shape, tip)} mass="0" contype="1" conaffinity="0"/>'
        )
    lines.append(f'<site name="{TIP_SITE}" pos="{_vec(tip)}" size="0.002"/>')
    lines.append(
        f'<geom name="{TIP_GEOM}" type="sphere" size="{_num(TIP_RADIUS)}" pos="{_vec(tip)}" mass="0" '
        'contype="0" conaffinity="0"/>'
    )
    lines.append("</body>")
    return "\n".join(lines)


def _obstacle_body(obstacle: SceneObstacle, surfaces: list[tm.Surface]) -> str:
    placement = obstacle.placement(0.0)
    mocap = ' mocap="true"' if obstacle.moving else ""
    lines = [
        f"<body name={quoteattr('obstacle_' + obstacle.name)} {_placement(placement)}{mocap}>",
        f'<geom name={quoteattr(obstacle.name)} {_shape_geom(obstacle.shape)} contype="0" conaffinity="1" '
        'rgba="0.6 0.6 0.7 0.5"/>',
    ]
    for surface in surfaces:
        # The surface's copy for the tip's pair, moved in by the tip sphere's radius (in the obstacle's frame).
        normal = np.asarray(surface.normal, dtype=float)
        offset = -placement.rotation.T @ (normal / np.linalg.norm(normal)) * TIP_RADIUS
        lines.append(
            f'<geom name={quoteattr("surface_" + surface.name)} {_shape_geom(obstacle.shape)} pos="{_vec(offset)}" '
            'contype="0" conaffinity="0" rgba="0 0 0 0"/>'
        )
    lines.append("</body>")
    return "\n".join(lines)


def contact_solref(stiffness: float, damping: float, invweight: float) -> tuple[float, float]:
    """MuJoCo's solref (-K, -B) that gives a contact force k p + b p' at impedance CONTACT_IMPEDANCE, for a pair whose
    bodies' constant inverse weights add up to `invweight` [1/kg] (see the module's docstring)."""
    scale = (1.0 - CONTACT_IMPEDANCE) * invweight
    return -stiffness * scale, -damping * scale


def _pair(pair: SurfacePair) -> str:
    d = CONTACT_IMPEDANCE
    return (
        f'<pair geom1="{TIP_GEOM}" geom2={quoteattr(pair.geom)} condim="1" solref="{_vec(pair.solref)}" '
        f'solimp="{_num(d)} {_num(d)} 0.001 0.5 2"/>'
    )


def _xml(robot: Robot, scene: Scene, task: tm.Task, pairs: list[SurfacePair], timestep: float) -> str:
    model = robot.full_model
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(j)
    geoms = _robot_geoms(robot)
    tool = _tool_body(robot, task)
    by_obstacle: dict[str, list[tm.Surface]] = {}
    for surface in task.scene.surfaces:
        by_obstacle.setdefault(surface.obstacle, []).append(surface)
    touched = sorted(by_obstacle)
    gravity = np.asarray(model.gravity.linear, dtype=float)
    lines = [
        f"<mujoco model={quoteattr(task.title)}>",
        '<compiler angle="radian" autolimits="true"/>',
        f'<option timestep="{_num(timestep)}" gravity="{_vec(gravity)}" cone="elliptic" integrator="implicitfast"/>',
        "<worldbody>",
        *geoms.get(0, []),
        *[_robot_body(robot, c, geoms, children, tool) for c in children.get(0, [])],
        *[_obstacle_body(o, by_obstacle.get(o.name, [])) for o in scene.obstacles],
        "</worldbody>",
        "<contact>",
        *[_pair(p) for p in pairs],
        *[f'<exclude body1="{TOOL_BODY}" body2={quoteattr("obstacle_" + name)}/>' for name in touched],
        "</contact>",
        "<actuator>",
        # tau = ctrl - K q - D qd: the controller writes ctrl = tau_ff + K q_d + D qd_d and its K, D into biasprm,
        # so MuJoCo applies the feedback at every physics step, the damping implicitly.
        *[
            f'<general name={quoteattr(n)} joint={quoteattr(n)} gainprm="1" biastype="affine" biasprm="0 0 0"/>'
            for n in robot.joint_names
        ],
        "</actuator>",
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n"


def simulation_model(robot: Robot, scene: Scene, task: tm.Task, rate: float) -> SimulationModel:
    """The MuJoCo model of a task whose plan is replayed at `rate` [Hz].

    Raises:
        SimulationModelError: the robot has a collision shape MuJoCo's model here cannot hold.
    """
    import mujoco

    timestep = 1.0 / rate / SUBSTEPS
    pairs = [
        SurfacePair(s.name, s.obstacle, f"surface_{s.name}", s.stiffness, s.damping, s.friction, (-1.0, -1.0))
        for s in task.scene.surfaces
    ]
    # The inverse weights are known once the model is compiled: compile, then write the solref that needs them.
    draft = mujoco.MjModel.from_xml_string(_xml(robot, scene, task, pairs, timestep))
    tool = draft.body(TOOL_BODY).id
    final = []
    for p in pairs:
        invweight = float(
            draft.body_invweight0[tool, 0] + draft.body_invweight0[draft.body("obstacle_" + p.obstacle).id, 0]
        )
        final.append(
            SurfacePair(
                p.surface,
                p.obstacle,
                p.geom,
                p.stiffness,
                p.damping,
                p.friction,
                contact_solref(p.stiffness, p.damping, invweight),
            )
        )
    moving = tuple(o.name for o in scene.obstacles if o.moving)
    return SimulationModel(_xml(robot, scene, task, final, timestep), robot.joint_names, tuple(final), moving, timestep)
