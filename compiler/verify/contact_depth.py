"""Check: the tool no deeper than CONTACT_PENETRATION in the obstacle of the surface it touches, with python-fcl.

The rule of the task format, read here on its own: on a contact segment, and on the free segments right before and
after it (where the tip reaches the surface), the tool may touch its surface's obstacle, and its collision shape may
go into that obstacle by at most CONTACT_PENETRATION: a flat-ended tool tilted on the surface digs its rim in, and
fails here. The depth is python-fcl's penetration depth of the tool's shape and the obstacle's, at every sample (the
clearance check leaves that one pair to this check; every other body keeps the clearance from the obstacle).
A pressing reference sits inside its compliant surface by design, as deep as the surface returns f_d
(`_pressed_depth`): the obstacle is moved in along the surface's inward normal by that depth first, so that the
depth counted is the tool's beyond the surface pressed in under its tip.
"""

from __future__ import annotations

import fcl
import numpy as np
import pinocchio as pin

from tcmpc.constants import CONTACT_PENETRATION
from tcmpc.model.robot import TOOL_BODY, body_labels
from tcmpc.task import model as tm

from .clearance import _obstacle_shape, _robot_shape
from .contact import pressed_offset
from .context import CheckContext
from .result import CheckResult, Failure, Where
from .tolerances import DISTANCE_TOLERANCE
from .worst import exceeds

NAME = "tool's depth in the obstacle of its contact surface, with python-fcl"
#: Contacts python-fcl reports per query; the depth is the deepest of them.
_CONTACTS = 8


def touched_obstacle(path: tuple[tm.Segment, ...], surface_obstacle: dict[str, str], segment: int) -> str | None:
    """The obstacle the tool may touch on `segment`: its own contact surface's, or on a free segment a neighbouring
    contact segment's (-1, a move before or after the task: none)."""
    if segment < 0:
        return None
    for k in (segment, segment - 1, segment + 1):
        contact = path[k].contact if 0 <= k < len(path) else None
        if contact is not None and contact in surface_obstacle and (k == segment or path[segment].contact is None):
            return surface_obstacle[contact]
    return None


def _pressed_depth(ctx: CheckContext) -> np.ndarray:
    """How deep the reference's tip sits in each pressed surface [m], shape (n, 3), along its inward normal: the
    task-error check's reading of the references' depth (`contact.pressed_offset`). Only the depth counts here:
    the stand-off moves the references off a surface (away from the obstacle) and does not press the obstacle in."""
    tr = ctx.trajectory
    return pressed_offset(ctx.task, tr.segment, tr.force, tr.period)


def penetration_depth(a: fcl.CollisionObject, b: fcl.CollisionObject) -> float:
    """How deep two placed python-fcl objects go into each other [m] (0 when they do not collide)."""
    result = fcl.CollisionResult()
    if not fcl.collide(a, b, fcl.CollisionRequest(num_max_contacts=_CONTACTS, enable_contact=True), result):
        return 0.0
    return max((float(c.penetration_depth) for c in result.contacts), default=0.0)


def _placed(obj: fcl.CollisionObject, M: pin.SE3) -> fcl.CollisionObject:
    obj.setTransform(fcl.Transform(M.rotation, M.translation))
    return obj


def check_contact_depth(ctx: CheckContext) -> CheckResult | None:
    """worst: the deepest the tool goes into its contact surface's obstacle, pressed in as deep as the reference, at
    any sample [m] (None without a tool body or without a contact segment)."""
    robot, tr = ctx.robot, ctx.trajectory
    labels = body_labels(robot)
    path = ctx.task.task.path
    surface_obstacle = {name: s.obstacle for name, s in ctx.scene.surfaces.items()}
    if TOOL_BODY not in labels or not any(seg.contact in surface_obstacle for seg in path):
        return None
    body = robot.geometry.geometryObjects[labels.index(TOOL_BODY)]
    tool = fcl.CollisionObject(_robot_shape(body.geometry))
    obstacles = {o.name: (o, fcl.CollisionObject(_obstacle_shape(o))) for o in ctx.scene.obstacles}
    model, data = robot.model, robot.model.createData()
    q_active = tr.q[:, robot.active_index]
    pressed = _pressed_depth(ctx)
    worst, where = 0.0, Where(float(tr.t[0]), float(tr.s[0]), "")
    for k in range(len(tr)):
        touched = touched_obstacle(path, surface_obstacle, int(tr.segment[k]))
        if touched is None:
            continue
        obstacle, obj = obstacles[touched]
        pin.forwardKinematics(model, data, q_active[k])
        surface = pin.SE3(np.eye(3), pressed[k]) * obstacle.placement(float(tr.t[k]))
        depth = penetration_depth(_placed(tool, data.oMi[body.parentJoint] * body.placement), _placed(obj, surface))
        if depth > worst:
            worst, where = depth, Where(float(tr.t[k]), float(tr.s[k]), f"{TOOL_BODY} / {touched}")
    failures: tuple[Failure, ...] = ()
    if exceeds(worst, CONTACT_PENETRATION + DISTANCE_TOLERANCE):
        requirement = "tool depth in the contact obstacle"
        failures = (Failure(requirement, where.time, where.s, where.subject, worst, CONTACT_PENETRATION, " m"),)
    return CheckResult(NAME, worst, where, CONTACT_PENETRATION + DISTANCE_TOLERANCE, " m", failures)
