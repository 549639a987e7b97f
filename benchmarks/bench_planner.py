"""Planning benchmark: every example, each planner, seeds 0..N-1.

Reports, per example and method, the success count and the median / p90 / max planning time over the seeds, the
median number of collision queries (`CollisionWorld` calls that run coal: yes/no and distance queries) and of
integration steps (Newton projections onto a leaf), the stops the plans add (rests the task does not ask for,
`tcmpc.plan.stops`: median and max over the seeds, waits for moving obstacles counted apart), how many plans run
backwards along the path somewhere (s decreases), and the naive baseline's outcome for comparison (it is
deterministic: one run). `--per-run` prints every run, with the reasons of its added stops.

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


def install_counters() -> tuple[Counter, Counter]:
    """Collision queries (every CollisionWorld method that asks coal) and integration steps (leaf projections)."""
    from tcmpc.model import collision
    from tcmpc.plan import motion, second_order

    world = collision.CollisionWorld
    queries = Counter([(world, name) for name in ("first_collision", "free_distances")])
    steps = Counter([(motion, "project"), (second_order, "project")])
    return queries, steps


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
    queries, steps = install_counters()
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
            added, waits, backwards = [], [], []
            queries.take(), steps.take()
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                started = time.process_time()
                planned = plan(cell, plan_options(cell, seed, method=method, time_limit=args.time_limit))
                cpu.append(time.process_time() - started)
                times.append(planned.planning_time)
                vertices.append(planned.vertices)
                n_queries.append(queries.take())
                n_steps.append(steps.take())
                if planned.ok:
                    added.append(sum(stop.kind is not StopKind.WAIT for stop in planned.stops))
                    waits.append(sum(stop.kind is StopKind.WAIT for stop in planned.stops))
                    backwards.append(any(runs_backwards(r.path) for r in planned.results))
                if args.per_run:
                    stops = "; ".join(stop.describe() for stop in planned.stops) if planned.ok else ""
                    print(
                        f"    {method} seed {seed}: {'ok' if planned.ok else 'failed'}, {times[-1]:.2f} s, "
                        f"{n_queries[-1]} collision queries, {n_steps[-1]} steps"
                        + (f", {len(planned.stops)} added stop(s): {stops}" if planned.ok and stops else "")
                        + (", runs backwards" if planned.ok and backwards[-1] else "")
                    )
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
                "added_stops": added,
                "waits": waits,
                "runs_backwards": backwards,
            }
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
