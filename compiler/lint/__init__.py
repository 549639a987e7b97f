"""tcmpc.lint."""
