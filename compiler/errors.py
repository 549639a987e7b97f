"""The exceptions tcmpc raises. Each carries the data a caller needs to explain or fix the problem."""

from __future__ import annotations


class TcmpcError(Exception):
    """Base of every error tcmpc raises on purpose (anything else is a bug in tcmpc)."""


class RobotModelError(TcmpcError):
    """A robot model could not be loaded or does not fit the task (unknown model, URDF missing or unreadable)."""

    def __init__(self, message: str, *, field: str = "model") -> None:
        self.field = field
        super().__init__(message)


class UnknownJointError(RobotModelError):
    """A joint named in the task does not exist in the robot model."""

    def __init__(self, joint: str, available: list[str], *, where: str) -> None:
        self.joint = joint
        self.available = list(available)
        self.where = where
        super().__init__(
            f"joint {joint!r} named in {where} is not a joint of the robot (joints: {', '.join(available)})",
            field=where,
        )


class PathGeometryError(TcmpcError):
    """A path segment is degenerate (zero length, an arc whose end is not on its circle, an ambiguous arc)."""

    def __init__(self, segment: int, field: str, message: str, hint: str | None = None, code: str = "TC301") -> None:
        self.segment = segment
        self.field = field
        self.hint = hint
        self.code = code
        self.reason = message
        super().__init__(f"segment {segment + 1}: {message}")


class UsageError(TcmpcError):
    """The command line was used wrongly (a missing file, a bad option); exit status 2."""


class OptionOutOfRange(UsageError):
    """A command-line option (or a build argument) outside the range the task format allows for the same setting."""

    def __init__(self, option: str, value: float, allowed: str) -> None:
        self.option = option
        self.value = value
        self.allowed = allowed
        super().__init__(f"{option} {value:g} is out of range: {allowed}")


class TargetRefused(UsageError):
    """The build's target exists and is neither empty nor a plan folder tcmpc wrote; it is left as it is."""

    def __init__(self, target: str, reason: str) -> None:
        self.target = target
        self.reason = reason
        super().__init__(
            f"{target}: {reason}; tcmpc writes only into a missing or empty folder or replaces a plan folder it "
            f"wrote. Choose another output folder, or pass --force to replace it (everything in it is deleted)"
        )
