"""tcmpc: a task-constrained motion plan compiler.

A task file (YAML) says which robot, what is around it, the path the tool tip must follow and the force it must
press where it touches a surface. tcmpc checks it (`lint`), splits it at every stop (`split`), plans a joint path
on the task-constrained space (`planner`), times it under torque limits (`timelaw`), re-checks the result
independently (`verify`) and exports controller-ready references (`backends`).
"""

__version__ = "0.1.0"
