"""TC220 person-on-path: the tool tip's path comes closer to a static person than the protective separation
distance at rest.

A person's parts ask every robot body to keep S_p with the robot at rest, v_h (T_r + T_s) + C + Z_d + Z_r
(`tcmpc.model.people`); where the tip itself passes closer, no plan can keep it, however slowly it goes. A
moving person on the path is the planner's: the robot waits until it has passed. Path points at most
PATH_CHECK_STEP apart are checked.

Fails (the path runs through the person's torso):
    humans: [{name: visitor, pose: {xyz: [0.6, 0.0, -0.75]}}]
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from tcmpc.lint.context import Finding, LintContext

CODE = "TC220"


def check(context: LintContext) -> Iterator[Finding]:
    scene, path = context.scene, context.path
    if scene is None or path is None:
        return
    s = np.concatenate([c[0] for c in context.checked_points])
    points = np.concatenate([c[1] for c in context.checked_points])
    for i, person in enumerate(scene.people):
        if person.moving:
            continue
        distance = np.min([part.signed_distance(points) for part in person.parts], axis=0)
        worst = int(np.argmin(distance))
        if distance[worst] >= person.rest_distance:
            continue
        inside = s[distance < person.rest_distance]
        at = ", ".join(f"{x:.3f}" for x in points[worst])
        yield Finding(
            CODE,
            ("scene", "humans", i, "name"),
            f"the path comes within {distance[worst]:.3f} m of person {person.name!r} at s = {s[worst]:.3f} m "
            f"([{at}]); the robot must keep {person.rest_distance:.3f} m even at rest (closer than that from "
            f"s = {inside.min():.3f} to {inside.max():.3f} m)",
            "move the person or the path apart, or lower the separation parameters (approach speed, reaction and "
            "stopping time, uncertainties) if the cell's sensors allow",
        )
