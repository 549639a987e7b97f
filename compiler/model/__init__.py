"""tcmpc.model."""
