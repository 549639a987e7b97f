"""Built-in robot models, as URDF files written for tcmpc from published data."""
