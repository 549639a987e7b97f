"""The backends that write a plan folder: CSV, FMU, Modelica table, C arrays, plots."""
