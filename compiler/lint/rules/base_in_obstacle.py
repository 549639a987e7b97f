"""TC207 base-in-obstacle: the robot's base stands inside an obstacle (a moving one: at some time of its motion).

Bodies fixed to the base are not checked against obstacles, so the planner does not say this; it finds no start
configuration, or none that moves, instead.

    robot: {model: kuka_lwr4, base: {xyz: [0, 0, 0]}}
    scene:
      obstacles:
        - {name: crate, box: [0.5, 0.5, 0.5], pose: {xyz: [0, 0, 0.2]}}
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.sweeps import covering_windows, motion_ordered, window_text

CODE = "TC207"


def check(context: LintContext) -> Iterator[Finding]:
    scene = context.scene
    if scene is None:
        return
    base = np.asarray(context.task.robot.base.xyz, dtype=float)
    at = ", ".join(f"{x:.4f}" for x in base)
    for obstacle in scene.obstacles:
        if not motion_ordered(obstacle):
            continue  # TC203
        windows = covering_windows(obstacle, base, 0.0)
        if not windows:
            continue
        when = "" if not obstacle.moving else f" {window_text(*windows[0])}"
        yield Finding(
            CODE,
            ("robot", "base"),
            f"the robot's base ([{at}]) is inside obstacle {obstacle.name!r}{when}",
            "move the base or the obstacle",
        )
