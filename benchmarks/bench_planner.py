"""Planning benchmark: every example, each planner, seeds 0..N-1.

Reports, per example and method, the success count and the median / p90 / max planning time over the seeds, the
median number of collision queries (`CollisionWorld` calls that run coal: yes/no and distance queries) and of
integration steps (Newton projections onto a leaf), the stops the plans add (rests the task does not ask for,
`tcmpc.plan.stops`: median and max over the seeds, waits for moving obstacles counted apart), how many plans run
backwards along the path somewhere (s decreases), and the naive baseline's outcome for comparison (it is
deterministic: one run), and where the planning time goes: per integration step, the time in the kinematics
(Pinocchio), in the projections' own work and in the collision queries, and the rest (the planner's Python).
`--per-run` prints every run, with the reasons of its added stops and its phases.

    python benchmarks/bench_planner.py [--seeds 20] [--methods kinematic dynamic] [--time-limit S] [--json out.json]

Each run is the plan stage as a build runs it (`tcmpc.plan.driver.plan`: search, then refine); the CPU time is
reported beside the wall-clock time, which depends on the load of the machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan, plan_options
from tcmpc.plan.registry import METHODS
from tcmpc.plan.stops import StopKind, runs_backwards

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


class Counter:
    """Counts the calls of some functions while installed (wraps them in their modules, in place)."""

    def __init__(self, targets: list[tuple[object, str]]) -> None:
        self.calls = 0
        self.saved = []
        for owner, name in targets:
            if not hasattr(owner, name):
                continue
            original = getattr(owner, name)
            self.saved.append((owner, name, original))
            setattr(owner, name, self._counting(original))

    def _counting(self, function):
        def counted(*args, **kwargs):
            self.calls += 1
            return function(*args, **kwargs)

        return counted

    def take(self) -> int:
        calls, self.calls = self.calls, 0
        return calls


class Phases:
    """Wall-clock time spent in groups of functions (phases) while installed, each call's own time only: a phase
    entered inside another one (the kinematics of a projection) is counted for itself and not for the outer one.

    perf_counter costs ~0.3 us a call, process_time several us, too much per planning step: the phases are
    wall-clock times, to be read as fractions of the run's wall-clock time (which its CPU time is reported beside).
    """

    def __init__(self, groups: dict[str, list[tuple[object, str]]]) -> None:
        self.totals = dict.fromkeys(groups, 0.0)
        self.saved = []
        self._inner = [0.0]  # per open call: the time of the phases entered inside it
        for phase, targets in groups.items():
            wrapped: dict[int, object] = {}  # one wrapper per function, so that aliases in other modules share it
            for owner, name in targets:
                if not hasattr(owner, name):
                    continue
                original = owner.__dict__[name] if isinstance(owner, type) else getattr(owner, name)
                if id(original) not in wrapped:
                    wrapped[id(original)] = self._timed(phase, original)
                self.saved.append((owner, name, original))
                setattr(owner, name, wrapped[id(original)])

    def _timed(self, phase: str, function):
        if isinstance(function, staticmethod):
            return staticmethod(self._timed(phase, function.__func__))
        totals, inner, clock = self.totals, self._inner, time.perf_counter

        def timed(*args, **kwargs):
            inner.append(0.0)
            started = clock()
            try:
                return function(*args, **kwargs)
            finally:
                elapsed = clock() - started
                nested = inner.pop()
                totals[phase] += elapsed - nested
                inner[-1] += elapsed

        return timed

    def take(self) -> dict[str, float]:
        totals = dict(self.totals)
        for phase in self.totals:
            self.totals[phase] = 0.0
        return totals


def install_counters() -> tuple[Counter, Counter, Phases]:
    """Collision queries (every CollisionWorld method that asks coal), integration steps (leaf projections) and the
    time per phase: kinematics (every Pinocchio evaluation of `Kinematics`: tip, Jacobian, pseudoinverse, drift,
    torques), projection (the Newton corrections' own work, their kinematics apart) and collision (the queries)."""
    from tcmpc.model import collision, kinematics
    from tcmpc.plan import motion, relax, second_order, shortcut

    world = collision.CollisionWorld
    kin = kinematics.Kinematics
    queries = Counter([(world, name) for name in ("first_collision", "free_distances")])
    steps = Counter([(motion, "project"), (second_order, "project")])
    projections = [(module, "project") for module in (motion, second_order, shortcut, relax)]
    phases = Phases(
        {
            "kinematics": [
                (kin, name)
                for name in ("tip_jacobian", "tip_position", "pseudoinverse", "drift", "torques", "holding_torques")
            ],
            "projection": projections,
            "collision": [(world, "first_collision"), (world, "free_distances")],
        }
    )
    return queries, steps, phases


def phase_line(phases: dict[str, float], wall: float, steps: int) -> str:
    """Each phase's share of the planning time and its time per integration step [us]."""
    per_step = ", ".join(
        f"{name} {1e6 * seconds / max(steps, 1):.0f} us ({100 * seconds / max(wall, 1e-12):.0f} %)"
        for name, seconds in phases.items()
    )
    rest = wall - sum(phases.values())
    return f"per step: {per_step}, other {1e6 * rest / max(steps, 1):.0f} us ({100 * rest / max(wall, 1e-12):.0f} %)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first-seed .. first-seed + seeds - 1")
    parser.add_argument("--methods", nargs="+", default=["kinematic", "dynamic"], choices=METHODS)
    parser.add_argument("--time-limit", type=float, default=None, help="planning time limit per task [s]")
    parser.add_argument("--examples", nargs="+", default=sorted(p.stem for p in EXAMPLES.glob("*.yaml")))
    parser.add_argument("--json", type=Path)
    parser.add_argument("--per-run", action="store_true", help="print every run")
    args = parser.parse_args(argv)
    queries, steps, phases = install_counters()
    report = {}
    for name in args.examples:
        task, diagnostics = lint_file(str(EXAMPLES / f"{name}.yaml"))
        assert task is not None and not diagnostics, diagnostics
        cell = build_workcell(task)
        naive = plan(cell, plan_options(cell, 0, method="naive"))
        print(f"{name}: naive baseline: {'ok' if naive.ok else naive.failed.message}")
        report[name] = {"naive": naive.ok, "naive_message": naive.failed.message if naive.failed else ""}
        for method in args.methods:
            times, cpu, vertices, failures, n_queries, n_steps = [], [], [], [], [], []
            added, waits, backwards, phase_times = [], [], [], []
            queries.take(), steps.take(), phases.take()
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                started = time.process_time()
                planned = plan(cell, plan_options(cell, seed, method=method, time_limit=args.time_limit))
                cpu.append(time.process_time() - started)
                times.append(planned.planning_time)
                vertices.append(planned.vertices)
                n_queries.append(queries.take())
                n_steps.append(steps.take())
                phase_times.append(phases.take())
                if planned.ok:
                    added.append(sum(stop.kind is not StopKind.WAIT for stop in planned.stops))
                    waits.append(sum(stop.kind is StopKind.WAIT for stop in planned.stops))
                    backwards.append(any(runs_backwards(r.path) for r in planned.results))
                if args.per_run:
                    stops = "; ".join(stop.describe() for stop in planned.stops) if planned.ok else ""
                    print(
                        f"    {method} seed {seed}: {'ok' if planned.ok else 'failed'}, {times[-1]:.2f} s, "
                        f"(CPU {cpu[-1]:.2f} s), {n_queries[-1]} collision queries, {n_steps[-1]} steps"
                        + (f", {len(planned.stops)} added stop(s): {stops}" if planned.ok and stops else "")
                        + (", runs backwards" if planned.ok and backwards[-1] else "")
                    )
                    print("        " + phase_line(phase_times[-1], times[-1], n_steps[-1]))
                if not planned.ok:
                    failures.append((seed, planned.failed.message))
            ok = args.seeds - len(failures)
            p90 = float(np.percentile(times, 90))
            print(
                f"  {method:<9} {ok}/{args.seeds} solved, planning time median {statistics.median(times):.2f} s, "
                f"p90 {p90:.2f} s, max {max(times):.2f} s, CPU median {statistics.median(cpu):.2f} s, "
                f"vertices median {statistics.median(vertices):.0f}, collision queries median "
                f"{statistics.median(n_queries):.0f}, steps median {statistics.median(n_steps):.0f}"
            )
            if added:
                print(
                    f"            added stops median {statistics.median(added):g}, max {max(added)}; waits median "
                    f"{statistics.median(waits):g}, max {max(waits)}; plans that run backwards: "
                    f"{sum(backwards)} of {len(backwards)}"
                )
            total = {name: sum(p[name] for p in phase_times) for name in phase_times[0]}
            print("            " + phase_line(total, sum(times), sum(n_steps)))
            for seed, message in failures:
                print(f"    seed {seed}: {message}")
            report[name][method] = {
                "solved": ok,
                "seeds": args.seeds,
                "median_s": statistics.median(times),
                "p90_s": p90,
                "max_s": max(times),
                "times_s": times,
                "cpu_s": cpu,
                "collision_queries": n_queries,
                "steps": n_steps,
                "phases_s": phase_times,
                "added_stops": added,
                "waits": waits,
                "runs_backwards": backwards,
            }
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
