"""`python -m tcmpc` runs the command line."""

from .cli import main

main()
