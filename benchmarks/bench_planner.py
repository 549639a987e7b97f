"""Planning benchmark: both whiteboard examples, each planner, seeds 0..N-1.

Reports, per example and method, the success count and the median / p90 / max planning time over the seeds, and
the naive baseline's outcome for comparison (it is deterministic: one run).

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

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--methods", nargs="+", default=["kinematic", "dynamic"], choices=METHODS)
    parser.add_argument("--time-limit", type=float, default=None, help="planning time limit per task [s]")
    parser.add_argument("--examples", nargs="+", default=["whiteboard_smooth", "whiteboard_nonsmooth"])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    report = {}
    for name in args.examples:
        task, diagnostics = lint_file(str(EXAMPLES / f"{name}.yaml"))
        assert task is not None and not diagnostics, diagnostics
        cell = build_workcell(task)
        naive = plan(cell, plan_options(cell, 0, method="naive"))
        print(f"{name}: naive baseline: {'ok' if naive.ok else naive.failed.message}")
        report[name] = {"naive": naive.ok, "naive_message": naive.failed.message if naive.failed else ""}
        for method in args.methods:
            times, cpu, vertices, failures = [], [], [], []
            for seed in range(args.seeds):
                started = time.process_time()
                planned = plan(cell, plan_options(cell, seed, method=method, time_limit=args.time_limit))
                cpu.append(time.process_time() - started)
                times.append(planned.planning_time)
                vertices.append(planned.vertices)
                if not planned.ok:
                    failures.append((seed, planned.failed.message))
            ok = args.seeds - len(failures)
            p90 = float(np.percentile(times, 90))
            print(
                f"  {method:<9} {ok}/{args.seeds} solved, planning time median {statistics.median(times):.2f} s, "
                f"p90 {p90:.2f} s, max {max(times):.2f} s, CPU median {statistics.median(cpu):.2f} s, "
                f"vertices median {statistics.median(vertices):.0f}"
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
            }
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
