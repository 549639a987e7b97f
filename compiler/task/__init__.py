"""tcmpc.task."""
