"""TC101 unknown-robot: the robot model cannot be used.

Raised for an unknown built-in model, a built-in model whose package is not installed (franka_panda and ur5 come
from example-robot-data: `pip install 'tcmpc[robots]'`), a URDF or SRDF file that does not exist (paths are
relative to the task file) or cannot be parsed, a collision mesh that is not found, a tool frame the model does not
have, and a model without the limits planning needs.

Fails:
    robot: {model: kuka_lwr5}
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator

from tcmpc.errors import UnknownJointError
from tcmpc.lint.context import Finding, LintContext
from tcmpc.model.robot import BUILTIN_MODELS, ROBOTS_EXTRA

CODE = "TC101"

_FIELD_PATHS = {
    "model": ("robot", "model"),
    "urdf": ("robot", "urdf"),
    "srdf": ("robot", "srdf"),
    "tool": ("robot", "tool", "frame"),
    "limits": ("robot", "limits"),
    "frozen": ("robot", "frozen"),
}


def check(context: LintContext) -> Iterator[Finding]:
    if context.joint_names is not None and context.robot is not None:
        return
    error = context.robot_error
    if error is None or isinstance(error, UnknownJointError):
        return
    spec = context.task.robot
    hint = None
    if error.field == "model" and spec.model in BUILTIN_MODELS:
        hint = f"install the package the model comes from: {ROBOTS_EXTRA}"
    elif error.field == "model" and spec.model is not None:
        close = difflib.get_close_matches(spec.model, list(BUILTIN_MODELS), n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"built-in models: {', '.join(BUILTIN_MODELS)}"
    elif error.field in ("urdf", "srdf"):
        hint = "the path is relative to the task file's folder"
    yield Finding(CODE, _FIELD_PATHS.get(error.field, ("robot",)), str(error), hint)
