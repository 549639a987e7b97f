"""Items for tcmpc.pool's tests, in a module of their own so that the pool's spawned workers import only this."""

import os


def exit_on_negative(item: int) -> int:
    """An item < 0 kills its own worker with that signal."""
    if item < 0:
        os.kill(os.getpid(), -item)
    return item
