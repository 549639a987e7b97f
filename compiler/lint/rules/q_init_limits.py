"""TC103 q-init-limits: a configuration from the task file does not fit the robot.

`q_init` (and the home configurations of `approach`/`retract`) must give one value per active joint, in model
order, inside the joint limits; frozen joints must be held inside their limits too.

Fails (A2 of the LWR-IV is limited to +-120 deg):
    q_init: [0, 130, 0, -80, 0, 50]
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.constants import JOINT_LIMIT_SLACK
from tcmpc.lint.context import Finding, LintContext

CODE = "TC103"


def _fmt(value: float, revolute: bool) -> str:
    return f"{value:g} deg" if revolute else f"{value:g} m"


def check(context: LintContext) -> Iterator[Finding]:
    robot = context.robot
    if robot is None:
        return
    spec = context.task.robot
    limits = robot.full_limits
    revolute = robot.revolute
    configurations: list[tuple[tuple[str, ...], tuple[float, ...] | None]] = [(("robot", "q_init"), spec.q_init)]
    for move in ("approach", "retract"):
        m = getattr(context.task.task, move)
        if m is not None:
            configurations.append((("task", move, "q"), m.q))
    active = robot.active_joints
    for path, values in configurations:
        if values is None:
            continue
        if len(values) != len(active):
            frozen = [n for n in robot.joint_names if n not in active]
            note = f"; {', '.join(frozen)} frozen" if frozen else ""
            yield Finding(
                CODE,
                path,
                f"{len(values)} values for {len(active)} active joints ({', '.join(active)}{note})",
                "give one value per active joint, in this order",
            )
            continue
        q = robot.to_model_units(values)
        for k, name in enumerate(active):
            j = robot.active_index[k]
            lo, hi = limits.lower[j], limits.upper[j]
            if not (lo - JOINT_LIMIT_SLACK <= q[k] <= hi + JOINT_LIMIT_SLACK):
                unit = np.degrees if revolute[j] else (lambda x: x)
                yield Finding(
                    CODE,
                    path + (k,),
                    f"{name} = {_fmt(values[k], revolute[j])} is outside its limits "
                    f"[{_fmt(unit(lo), revolute[j])}, {_fmt(unit(hi), revolute[j])}]",
                )
    for name, value in spec.frozen.items():
        j = robot.joint_names.index(name)
        q = robot.frozen_q[j]
        if not (limits.lower[j] - JOINT_LIMIT_SLACK <= q <= limits.upper[j] + JOINT_LIMIT_SLACK):
            unit = np.degrees if revolute[j] else (lambda x: x)
            yield Finding(
                CODE,
                ("robot", "frozen", name),
                f"frozen {name} = {_fmt(value, revolute[j])} is outside its "
                f"limits [{_fmt(unit(limits.lower[j]), revolute[j])}, {_fmt(unit(limits.upper[j]), revolute[j])}]",
            )
