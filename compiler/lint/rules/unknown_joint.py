"""TC102 unknown-joint: a joint named in `robot.frozen` or `robot.limits.joints` that the model does not have.

Fails (the LWR-IV's wrist roll is A6):
    frozen: {A7: 0}
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator

from tcmpc.lint.context import Finding, LintContext

CODE = "TC102"


def check(context: LintContext) -> Iterator[Finding]:
    names = context.joint_names
    if names is None:
        return
    spec = context.task.robot
    for section, entries in (("frozen", spec.frozen), ("limits", spec.limits.joints)):
        for joint in entries:
            if joint in names:
                continue
            close = difflib.get_close_matches(joint, names, n=1)
            hint = f"did you mean {close[0]!r}?" if close else f"the robot's joints are {', '.join(names)}"
            path = ("robot", "frozen", joint) if section == "frozen" else ("robot", "limits", "joints", joint)
            yield Finding(CODE, path, f"{joint!r} is not a joint of the robot", hint, key=True)
