"""The planners by name: one `Planner` protocol, a registry, and the choice of a task's default method.

Each planner searches one subproblem (`search`) and names the refinements its paths take (`refine`) and the
planner that plans a cyclic task's last subproblem in its place (`cycle_end`: the cyclic planner closes the loop
for the first-order planner; the state-time planner has none).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from tcmpc.errors import TcmpcError
from tcmpc.model.workcell import Workcell

from .budget import Budget
from .cyclic import plan_cyclic
from .dynamic import plan_dynamic
from .naive import plan_naive
from .problem import Problem
from .refine import Refinement
from .result import PlanResult, PlanStatus
from .search import Progress
from .tcmp import plan_kinematic


class UnknownPlanner(TcmpcError):
    """A planner method that is not in the registry; `known` are the valid ones."""

    def __init__(self, method: str, known: tuple[str, ...]) -> None:
        self.method = method
        self.known = known
        super().__init__(f"unknown planner method {method!r}: use one of {', '.join(known)} (planner.method)")


@dataclass(frozen=True)
class PlanRequest:
    """One subproblem to plan: the problem, its budget, the seed (reported with the result), the task's start
    configuration `q_home` [rad] (where a cyclic task's last subproblem must end) and a progress callback."""

    problem: Problem
    budget: Budget
    seed: int
    q_home: np.ndarray
    progress: Progress | None = None


class Planner(Protocol):
    """A planning method."""

    @property
    def name(self) -> str:
        """The method's name (planner.method, --method)."""
        ...

    @property
    def refinements(self) -> tuple[Refinement, ...]:
        """What the refine step does to this planner's paths."""
        ...

    @property
    def cycle_end(self) -> str | None:
        """The planner of a cyclic task's last subproblem for this method (None: the method cannot close a cycle)."""
        ...

    def search(self, request: PlanRequest, rng: np.random.Generator) -> PlanResult:
        """Plan one subproblem with the seeded generator (the search alone, before any refinement)."""
        ...


@dataclass(frozen=True)
class RegisteredPlanner:
    """A planner of the registry: its name, its search function and what the driver does around it."""

    name: str
    run: Callable[[PlanRequest, np.random.Generator], PlanResult]
    refinements: tuple[Refinement, ...] = ()
    cycle_end: str | None = None

    def search(self, request: PlanRequest, rng: np.random.Generator) -> PlanResult:
        return self.run(request, rng)


def _kinematic(request: PlanRequest, rng: np.random.Generator) -> PlanResult:
    return plan_kinematic(request.problem, rng, request.budget, seed=request.seed, progress=request.progress)


def _dynamic(request: PlanRequest, rng: np.random.Generator) -> PlanResult:
    return plan_dynamic(request.problem, rng, request.budget, seed=request.seed, progress=request.progress)


def _cyclic(request: PlanRequest, rng: np.random.Generator) -> PlanResult:
    return plan_cyclic(
        request.problem, request.q_home, rng, request.budget, seed=request.seed, progress=request.progress
    )


def _naive(request: PlanRequest, rng: np.random.Generator) -> PlanResult:
    return plan_naive(request.problem, request.budget, seed=request.seed)


PLANNERS: dict[str, Planner] = {
    "kinematic": RegisteredPlanner("kinematic", _kinematic, (Refinement.SHORTCUT, Refinement.RELAX), "cyclic"),
    "dynamic": RegisteredPlanner("dynamic", _dynamic, (Refinement.SHORTCUT,), None),
    "cyclic": RegisteredPlanner("cyclic", _cyclic, (Refinement.SHORTCUT, Refinement.RELAX), "cyclic"),
    "naive": RegisteredPlanner("naive", _naive, (), "naive"),
}
#: The methods a task or the command line may ask for (the cyclic planner is chosen through `cycle_end`).
METHODS = ("kinematic", "dynamic", "naive")


def planner(method: str) -> Planner:
    """The planner of a method a task or the command line asks for (one of METHODS).

    Raises:
        UnknownPlanner: no such method.
    """
    if method not in METHODS:
        raise UnknownPlanner(method, METHODS)
    return PLANNERS[method]


def subproblem_planner(method: str, closes_cycle: bool) -> Planner | None:
    """The planner of a subproblem for `method`: the method's own, or for the last subproblem of a cyclic task
    (`closes_cycle`) the one that closes the cycle for it (None when the method has none)."""
    chosen = planner(method)
    if not closes_cycle:
        return chosen
    return None if chosen.cycle_end is None else PLANNERS[chosen.cycle_end]


def default_method(cell: Workcell) -> str:
    """The planner method: the task's, else kinematic for cyclic tasks (C-TCMP is first order), else dynamic when
    it presses a force or avoids moving obstacles, else kinematic."""
    chosen = cell.task.planner.method
    if chosen is not None:
        return chosen
    if cell.task.task.cyclic:
        return "kinematic"
    return "dynamic" if (cell.forces.any or cell.scene.moving) else "kinematic"


def cannot_close_cycle(method: str, seed: int) -> PlanResult:
    """The result for a cyclic task's last subproblem when the method has no planner that closes the cycle."""
    return PlanResult(
        PlanStatus.INFEASIBLE,
        method,
        seed,
        None,
        0,
        0,
        0,
        0,
        0.0,
        message=(
            "cyclic tasks are planned by the first-order planner and its loop closure: set planner.method: "
            "kinematic (the time law then respects the torque limits)"
        ),
    )
