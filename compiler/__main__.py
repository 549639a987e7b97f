"""`python -m tcmpc` runs the command line."""

from tcmpc.cli import main

main()
